//! Integrators render whole passes into the film (DESIGN.md), so that
//! integrators that splat (BDPT) or share state between pixels (ReSTIR) fit
//! the same trait as per-pixel ones. Per-pixel integrators implement
//! [`PixelIntegrator`] and get tiling, seeding and NaN accounting from
//! [`render_pixel_pass`].

mod debug;
mod path;

pub use debug::{DebugIntegrator, DebugView};
pub use path::{PathIntegrator, Strategy};

use crate::registry::{builtin, param, IntegratorRegistry, ParamKind as K, ParamValue as V};

use crate::film::Film;
use crate::math::{hash_u64, Pcg32, Ray, Rgb};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// One pass of `spp` samples per pixel, numbered from `first_sample`.
pub struct PassContext<'a> {
    pub first_sample: u32,
    pub spp: u32,
    pub seed: u64,
    pub cancel: &'a AtomicBool,
    /// Called with a count of samples as they complete (progress bars).
    pub progress: &'a (dyn Fn(u64) + Sync),
}

#[derive(Clone, Copy, Debug, Default)]
pub struct PassStats {
    pub samples: u64,
    pub rays: u64,
    /// Samples discarded because they were NaN or infinite.
    pub nonfinite: u64,
    /// The pass was cut short by cancellation.
    pub cancelled: bool,
}

impl PassStats {
    pub fn add(&mut self, o: &PassStats) {
        self.samples += o.samples;
        self.rays += o.rays;
        self.nonfinite += o.nonfinite;
        self.cancelled |= o.cancelled;
    }
}

pub trait Integrator: Send + Sync {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats;
}

/// Radiance along one camera ray; `rays` counts the rays traced.
pub trait PixelIntegrator: Send + Sync {
    fn li(&self, scene: &Scene, ray: Ray, rng: &mut Pcg32, rays: &mut u64) -> Rgb;
}

/// Registers the built-in integrators.
pub fn register_builtins(r: &mut IntegratorRegistry) -> crate::Result<()> {
    r.register(
        "path",
        builtin(
            "MIS path tracer: next-event estimation and BSDF sampling, power heuristic, Russian roulette",
            vec![
                param("max_depth", K::Int, V::Int(-1), "scattering events per path (-1: the scene's render setting, else 5)"),
                param("strategy", K::String, V::String("mis".into()), "mis, light (light sampling only) or bsdf (BSDF sampling only)"),
                param("rr_depth", K::Int, V::Int(3), "scattering events before Russian roulette may end a path"),
            ],
            |p, ctx: &crate::registry::IntegratorContext| {
                let strategy = p.string("strategy").parse::<Strategy>().map_err(crate::Error::Invalid)?;
                let max_depth = match p.int("max_depth") {
                    d if d >= 0 => d as u32,
                    _ => ctx.max_depth.unwrap_or(5),
                };
                Ok(Box::new(PathIntegrator { max_depth, strategy, rr_depth: p.int("rr_depth").max(0) as u32 }) as Box<dyn Integrator>)
            },
        ),
    )?;
    r.register(
        "direct",
        builtin("direct lighting only: emitters seen directly plus one bounce, with MIS", vec![], |_, _| {
            Ok(Box::new(PathIntegrator { max_depth: 1, ..Default::default() }) as Box<dyn Integrator>)
        }),
    )?;
    for (name, view, doc) in [
        ("normals", DebugView::Normals, "debug view: shading normals mapped to [0, 1]"),
        ("albedo", DebugView::Albedo, "debug view: directional albedo of the first surface"),
        ("depth", DebugView::Depth, "debug view: distance to the first hit"),
    ] {
        r.register(name, builtin(doc, vec![], move |_, _| Ok(Box::new(DebugIntegrator { view }) as Box<dyn Integrator>)))?;
    }
    Ok(())
}

const TILE: u32 = 16;

/// Renders a pass of a per-pixel integrator over tiles in parallel. Each
/// sample's random stream depends only on (seed, pixel, sample index), so the
/// image is the same bit for bit whatever the thread count.
pub fn render_pixel_pass<I: PixelIntegrator>(integrator: &I, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
    let tiles = film.tiles(TILE);
    let rays = AtomicU64::new(0);
    let nonfinite = AtomicU64::new(0);
    let cam = &scene.camera;
    let done: Vec<Option<crate::film::Tile>> = tiles
        .into_par_iter()
        .map(|mut tile| {
            if ctx.cancel.load(Ordering::Relaxed) {
                return None;
            }
            let (mut r, mut bad) = (0u64, 0u64);
            for y in tile.y0..tile.y0 + tile.h {
                for x in tile.x0..tile.x0 + tile.w {
                    let pixel_seed = hash_u64(ctx.seed ^ hash_u64(((y as u64) << 32) | x as u64));
                    for s in ctx.first_sample..ctx.first_sample + ctx.spp {
                        let mut rng = Pcg32::new(pixel_seed, s as u64);
                        let [jx, jy] = rng.next_2d();
                        let ray = if cam.aperture > 0.0 {
                            cam.generate_ray_lens(x as f32 + jx, y as f32 + jy, rng.next_2d())
                        } else {
                            cam.generate_ray(x as f32 + jx, y as f32 + jy)
                        };
                        let l = integrator.li(scene, ray, &mut rng, &mut r);
                        if l.is_finite() {
                            tile.add_sample(x, y, l);
                        } else {
                            bad += 1;
                        }
                    }
                }
            }
            rays.fetch_add(r, Ordering::Relaxed);
            nonfinite.fetch_add(bad, Ordering::Relaxed);
            (ctx.progress)((tile.w * tile.h * ctx.spp) as u64);
            Some(tile)
        })
        .collect();
    let mut stats = PassStats { rays: rays.into_inner(), nonfinite: nonfinite.into_inner(), ..Default::default() };
    for t in done.iter() {
        match t {
            Some(t) => {
                film.merge(t);
                stats.samples += (t.w * t.h * ctx.spp) as u64;
            }
            None => stats.cancelled = true,
        }
    }
    stats
}
