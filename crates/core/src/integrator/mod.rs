//! Integrators render whole passes into the film (DESIGN.md), so that
//! integrators that splat (BDPT) or share state between pixels (ReSTIR) fit
//! the same trait as per-pixel ones. Per-pixel integrators implement
//! [`PixelIntegrator`] and get tiling, seeding and NaN accounting from
//! [`render_pixel_pass`].

#[macro_use]
mod builtin;

pub use builtin::BuiltinIntegrator;

use crate::registry::Registry;

builtin_integrators! {
    path: PathIntegrator;
    volpath: VolPathIntegrator;
    direct: DirectIntegrator;
    debug: NormalsView, AlbedoView, DepthView;
}

/// The parameter an integrator's path length goes by. Its default, -1,
/// means the scene's render setting (`IntegratorContext::max_depth`); the
/// viewer and `--max-depth` set that one control for every integrator.
pub const MAX_DEPTH_PARAM: &str = "max_depth";

/// Scattering events before Russian roulette may end a path: the default
/// `rr_depth` of `path` and `volpath`, Mitsuba's. Chosen by time x relMSE
/// on the course datasets at their depth of 5 (docs/performance.md): 0.77-
/// 0.88x that of starting at the third event on three of them, 1.04x on
/// `veach-mis`.
pub const RR_DEPTH: u32 = 5;

/// The spec of [`MAX_DEPTH_PARAM`], the same for every integrator.
pub fn max_depth_param() -> crate::registry::ParamSpec {
    use crate::registry::{param, ParamKind, ParamValue};
    param(
        MAX_DEPTH_PARAM,
        ParamKind::Int,
        ParamValue::Int(-1),
        "scattering events per path (-1: the scene's render setting, else 5)",
    )
    .range(-1.0, 1e4)
}

/// The path length [`MAX_DEPTH_PARAM`] asks for: its value, or for -1 the
/// scene's render setting, else 5.
pub fn max_depth(p: &crate::registry::CheckedParams, ctx: &IntegratorContext) -> u32 {
    match p.int(MAX_DEPTH_PARAM) {
        d if d >= 0 => d as u32,
        _ => ctx.max_depth.unwrap_or(5),
    }
}

pub type IntegratorRegistry = Registry<Box<dyn Integrator>, IntegratorContext>;

/// Settings an integrator factory may default to (the scene's render
/// settings; a parameter given explicitly wins).
#[derive(Clone, Debug, Default)]
pub struct IntegratorContext {
    pub max_depth: Option<u32>,
}

use crate::bxdf::{BsdfSample, Bxdf, BxdfModel, TransportMode};
use crate::film::{Film, Splats, Tile};
use crate::math::{Ray, Rgb, Vec3};
use crate::sampler::{layout, Sampler};
use crate::scene::{Scene, SurfaceHit};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

/// Runs `f(0..n)` in parallel. The host's is [`host_parallel_for`]: a
/// plugin compiled with its own copy of rayon must not start that copy's
/// pool (DESIGN.md: the host owns parallelism), so an integrator runs its
/// parallel work through the function its pass context carries, and a
/// function pointer made by the host runs in the host's pool.
pub type ParallelFor = fn(n: usize, f: &(dyn Fn(usize) + Sync));

/// The host's [`ParallelFor`]: rayon's pool of the copy of the core this
/// is compiled into.
pub fn host_parallel_for(n: usize, f: &(dyn Fn(usize) + Sync)) {
    use rayon::prelude::*;
    (0..n).into_par_iter().for_each(f);
}

/// One pass of `spp` samples per pixel, numbered from `first_sample`.
pub struct PassContext<'a> {
    pub first_sample: u32,
    pub spp: u32,
    pub seed: u64,
    pub cancel: &'a AtomicBool,
    /// Called with a count of samples as they complete (progress bars).
    pub progress: &'a (dyn Fn(u64) + Sync),
    /// Where the pass's parallel work runs.
    pub parallel: ParallelFor,
}

impl<'a> PassContext<'a> {
    /// A pass run on the pool of the caller's copy of the core (the host's,
    /// when the host makes it).
    pub fn new(
        first_sample: u32,
        spp: u32,
        seed: u64,
        cancel: &'a AtomicBool,
        progress: &'a (dyn Fn(u64) + Sync),
    ) -> Self {
        PassContext { first_sample, spp, seed, cancel, progress, parallel: host_parallel_for }
    }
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
    /// Whether it renders participating media. One that does not is
    /// refused a scene with media (`caustic_scene::check_media`), rather
    /// than rendering it as if the media were vacuum.
    fn handles_media(&self) -> bool {
        false
    }
    /// Whether sample `s` of a pixel depends only on (seed, pixel, `s`),
    /// never on the passes before it, so that sample ranges rendered
    /// apart (`--shard`, `--resume`) add up to the render of all of them.
    /// Per-pixel integrators ([`render_pixel_pass`]) are; ones that carry
    /// state from pass to pass (Markov chains, reservoirs of the last
    /// frame) are not, and are refused shards and resumes. The default is
    /// the safe answer, no.
    fn independent_samples(&self) -> bool {
        false
    }
}

/// Radiance along one camera ray; `rays` counts the rays traced.
pub trait PixelIntegrator: Send + Sync {
    /// Whether `li_splat` traces one light path per camera sample whose
    /// contributions it splats (the film then counts them: `film`; one
    /// traced with probability p splats its estimate divided by p).
    const SPLATS: bool = false;
    /// `sampler` has drawn the film position and lens point (dimensions
    /// 0..4, `sampler::layout`); `li` draws from `layout::bounce` on.
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64) -> Rgb;
    /// `li`, with splats to any pixel (light tracing). Integrators that
    /// set `SPLATS` implement this; the default is `li`.
    fn li_splat(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64, splats: &mut Splats) -> Rgb {
        let _ = splats;
        self.li(scene, ray, sampler, rays)
    }
    /// Whether `li_from` uses the camera ray's closest hit it is given:
    /// the pass then traces camera rays in packets along tile rows
    /// (`Scene::trace_packet`). Not with `SPLATS`.
    const FIRST_HIT: bool = false;
    /// `li` of a camera ray already traced: `hit` is `scene.intersect(&ray)`
    /// (`rays` counts it here, as `li` would). The default traces it again.
    fn li_from(&self, scene: &Scene, ray: Ray, hit: Option<SurfaceHit>, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        let _ = hit;
        self.li(scene, ray, sampler, rays)
    }
}

/// Below this probability a chosen light's stretched number
/// ([`choose_light`]) would keep fewer than 12 of its 24 bits, and its
/// points would fall on a few fixed lines; such a light's point takes a
/// number of its own.
pub const REUSE_MIN_PMF: f32 = 1.0 / 4096.0;

/// The light for next-event estimation at the vertex after `depth`
/// scattering events at `p` (shading normal `n`), its probability, and the
/// 2D number for the point on it. The light sample's first number chooses
/// and is stretched back for the point ([`LightSampler::choose`]), so the
/// points stay stratified over all lights together; a light chosen with
/// probability below [`REUSE_MIN_PMF`] takes the light-choice dimension's
/// number instead, which is independent of the choice (`sampler::layout`).
///
/// [`LightSampler::choose`]: crate::light_sampler::LightSampler::choose
#[inline]
pub fn choose_light(
    scene: &Scene,
    sampler: &mut Sampler,
    depth: u32,
    p: Vec3,
    n: Vec3,
) -> Option<(usize, f32, [f32; 2])> {
    sampler.set_dimension(layout::bounce(depth, layout::Slot::Light));
    let [uc, uv] = sampler.next_2d();
    let (light, pmf, stretched) = scene.light_sampler.choose(p, n, uc)?;
    let u0 = if pmf >= REUSE_MIN_PMF {
        stretched
    } else {
        sampler.set_dimension(layout::bounce(depth, layout::Slot::LightChoice));
        sampler.next_1d()
    };
    Some((light, pmf, [u0, uv]))
}

/// A BSDF sample at the vertex after `depth` scattering events, drawn at
/// the bounce's lobe and direction dimensions (`sampler::layout`). A BxDF
/// of one lobe ([`BxdfModel::chooses_lobe`]) gets no lobe number: the draw
/// would be thrown away. With `sobol` skipping it changes no other draw
/// (each has its dimension); `independent` draws in sequence, so the later
/// numbers of the path shift, which leaves their distribution alone.
#[inline]
pub fn sample_bsdf(
    bxdf: &Bxdf<'_>,
    wo: Vec3,
    sampler: &mut Sampler,
    depth: u32,
    mode: TransportMode,
) -> Option<BsdfSample> {
    let uc = if bxdf.chooses_lobe() {
        sampler.set_dimension(layout::bounce(depth, layout::Slot::Lobe));
        sampler.next_1d()
    } else {
        0.5
    };
    sampler.set_dimension(layout::bounce(depth, layout::Slot::Bsdf));
    bxdf.sample_f(wo, uc, sampler.next_2d(), mode)
}

/// The camera ray of sample `s` of `pixel`: the sampler started there,
/// the film position jittered through the pixel filter and the lens point
/// drawn (dimensions 0..4, `sampler::layout`). Every per-pixel integrator's
/// camera sample, and any integrator that wants the same one.
#[inline]
pub fn camera_ray(scene: &Scene, sampler: &mut Sampler, pixel: [u32; 2], s: u32) -> Ray {
    let cam = &scene.camera;
    sampler.start_pixel_sample(pixel, s);
    let [jx, jy] = cam.filter.offset(sampler.pixel_2d());
    let (x, y) = (pixel[0] as f32 + jx, pixel[1] as f32 + jy);
    if cam.aperture > 0.0 {
        sampler.set_dimension(layout::LENS);
        cam.generate_ray_lens(x, y, sampler.next_2d())
    } else {
        cam.generate_ray(x, y)
    }
}

const TILE: u32 = 16;
/// Camera rays traced together by integrators with `FIRST_HIT`.
const PACKET: usize = 8;

/// Renders a pass of a per-pixel integrator over tiles in parallel. Each
/// sample's values depend only on (seed, pixel, sample index, dimension)
/// (`sampler`), so the image is the same bit for bit whatever the thread
/// count, and samples N..M equal those of a longer render. Splats are
/// collected per tile and summed after the pass
/// ([`Film::merge_splat_lists`], integers: in any order).
///
/// A panic in a tile is caught here, in the copy of the core the
/// integrator was compiled with (a plugin's panic cannot cross the host's
/// pool), and raised again once the pool is done, for the integrator's
/// guard to report.
pub fn render_pixel_pass<I: PixelIntegrator>(
    integrator: &I,
    scene: &Scene,
    film: &mut Film,
    ctx: &PassContext,
) -> PassStats {
    let rays = AtomicU64::new(0);
    let nonfinite = AtomicU64::new(0);
    let cam = &scene.camera;
    let (fw, fh) = (film.width, film.height);
    // A tile, its splats and whether it was finished: one task renders it,
    // under its slot's lock (which no other task takes).
    let slots: Vec<Mutex<(Tile, Splats, bool)>> =
        film.tiles(TILE).into_iter().map(|t| Mutex::new((t, Splats::new(fw, fh, cam.filter), false))).collect();
    let panic: Mutex<Option<Box<dyn std::any::Any + Send>>> = Mutex::new(None);
    let failed = AtomicBool::new(false);
    let render_tile = |i: usize| {
        if ctx.cancel.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
            return;
        }
        let mut slot = slots[i].lock().unwrap_or_else(|e| e.into_inner());
        let (tile, splats, done) = &mut *slot;
        let (mut r, mut bad) = (0u64, 0u64);
        let mut sampler: Sampler = scene.sampler.with_seed(ctx.seed);
        let (x_start, y0, w, h) = (tile.x0, tile.y0, tile.w, tile.h);
        let mut add = |x: u32, y: u32, l: Rgb| {
            if l.is_finite() {
                tile.add_sample(x, y, l);
            } else {
                bad += 1;
            }
        };
        if I::FIRST_HIT && !I::SPLATS {
            // Camera rays of up to PACKET neighbours in a row at one sample
            // index are traced together; each pixel keeps its own sampler,
            // so every value, and the image, is what one pixel at a time
            // gives.
            let mut samplers: [Sampler; PACKET] = std::array::from_fn(|_| sampler.clone());
            let mut cam_rays = [Ray::new(Vec3::ZERO, Vec3::Z); PACKET];
            let mut hits = [None; PACKET];
            for y in y0..y0 + h {
                for x0 in (x_start..x_start + w).step_by(PACKET) {
                    let n = (x_start + w - x0).min(PACKET as u32) as usize;
                    for s in ctx.first_sample..ctx.first_sample + ctx.spp {
                        for k in 0..n {
                            cam_rays[k] = camera_ray(scene, &mut samplers[k], [x0 + k as u32, y], s);
                        }
                        scene.trace_packet(&cam_rays[..n], &mut hits[..n]);
                        for k in 0..n {
                            let hit = hits[k].map(|h| scene.surface_at(h));
                            let l = integrator.li_from(scene, cam_rays[k], hit, &mut samplers[k], &mut r);
                            add(x0 + k as u32, y, l);
                        }
                    }
                }
            }
        } else {
            for y in y0..y0 + h {
                for x in x_start..x_start + w {
                    for s in ctx.first_sample..ctx.first_sample + ctx.spp {
                        let ray = camera_ray(scene, &mut sampler, [x, y], s);
                        let l = if I::SPLATS {
                            integrator.li_splat(scene, ray, &mut sampler, &mut r, splats)
                        } else {
                            integrator.li(scene, ray, &mut sampler, &mut r)
                        };
                        add(x, y, l);
                    }
                }
            }
        }
        if I::SPLATS {
            splats.light_paths = (tile.w * tile.h * ctx.spp) as u64;
        }
        rays.fetch_add(r, Ordering::Relaxed);
        nonfinite.fetch_add(bad, Ordering::Relaxed);
        (ctx.progress)((tile.w * tile.h * ctx.spp) as u64);
        *done = true;
    };
    (ctx.parallel)(slots.len(), &|i| {
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| render_tile(i))) {
            failed.store(true, Ordering::Relaxed);
            panic.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(p);
        }
    });
    if let Some(p) = panic.into_inner().unwrap_or_else(|e| e.into_inner()) {
        std::panic::resume_unwind(p);
    }
    let mut stats = PassStats { rays: rays.into_inner(), nonfinite: nonfinite.into_inner(), ..Default::default() };
    let mut finished = Vec::with_capacity(slots.len());
    for slot in slots {
        match slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            (t, splats, true) => {
                film.merge(&t);
                stats.samples += (t.w * t.h * ctx.spp) as u64;
                finished.push(splats);
            }
            _ => stats.cancelled = true,
        }
    }
    film.merge_splat_lists(&finished, ctx.parallel);
    stats
}
