//! ReSTIR DI and GI, the `restir` plugin's integrator `restir` (Bitterli et al.
//! 2020, "Spatiotemporal reservoir resampling for real-time ray tracing
//! with dynamic direct lighting"), for offline progressive rendering: the
//! camera is still, and each sample index of the render is a frame. Build
//! it with `cargo build --release -p restir`, load it with
//! `--plugin restir`, pick it with `--integrator restir`.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `max_depth` | int | -1 | as `path`'s (-1: the scene's render setting, else 5) |
//! | `candidates` | int | 4 | light-sampler candidates per pixel per frame, 1-32 (stratified, one descent of the light BVH) |
//! | `bsdf_candidates` | int | 1 | BSDF-sampled candidates per pixel per frame |
//! | `temporal_cap` | float | 0 | temporal reuse: the last frame's reservoir counts at most this many times the new one (0: off) |
//! | `spatial_neighbors` | int | 3 | neighbours per spatial pass |
//! | `spatial_iterations` | int | 4 | spatial passes over the light samples per frame (0: none) |
//! | `radius` | float | 2 | pixels within which neighbours are picked |
//! | `biased` | bool | false | Bitterli's biased combination (for comparison) |
//! | `visibility_reuse` | bool | true | shadow rays for every sample drawn and every target across pixels; false: unshadowed targets throughout and one shadow ray when shading (unbiased too, fewer rays, occluded samples kept) |
//! | `gi` | bool | true | ReSTIR GI: the light of the first bounce resampled across pixels too |
//! | `gi_iterations` | int | 4 | spatial passes over the GI samples per frame (0: none) |
//! | `light_candidates` | int | 4 | light samples per next-event estimate from the second surface on, one kept by RIS and traced (`path`'s parameter; 1: one light sample) |
//!
//! The defaults are the fastest to converge of those measured at equal
//! time (docs/restir.md): Bitterli et al.'s 32 candidates, temporal cap 20
//! and radius 30 are for one frame at 1080p; a progressive render averages
//! frames, and temporal reuse makes consecutive frames share samples, so
//! their average converges more slowly than independent frames'.
//!
//! **What a frame does.** Every pixel traces its camera ray (the same
//! sample the path tracer would take) and, at the first surface, draws
//! `candidates` lights from the scene's light sampler (their numbers from
//! the pixel's sampler, so they stratify across frames) and
//! `bsdf_candidates` BSDF directions, and keeps one in a reservoir by
//! resampled importance sampling (RIS) with the target p̂ = the luminance
//! of the unshadowed contribution f·L·cos·G. The candidate weights are
//! p̂ / (M_l p_l + M_b p_b), the balance heuristic over the two techniques
//! (Talbot 2005), so the mix is unbiased. The kept sample's shadow ray
//! is traced (visibility reuse): occluded, its contribution weight W is
//! 0. Then the reservoir is combined with the same pixel's reservoir of
//! the last frame (temporal reuse; that one's count M capped at
//! `temporal_cap` times the new one's) and, `spatial_iterations` times,
//! with `spatial_neighbors` pixels within `radius` whose surfaces look
//! alike (normals within 25 degrees, depths within 10%). The pixel's
//! direct light is f·L·G of the final sample times its W.
//!
//! **Samples and their measure.** A sample is a light and a point on it
//! (area lights, by area), a direction (lights at infinity, by solid
//! angle) or the light alone (delta lights, which have one point or
//! direction). None of these depends on the shading point, so moving a
//! sample to another pixel is the identity with Jacobian 1, and p̂ at a
//! pixel carries the geometry term cos_l / d² of area samples.
//!
//! **Unbiased combination** (the default): generalised RIS (Lin et al.
//! 2022) with pairwise MIS weights (Bitterli 2022; Wyman et al. 2023 "A
//! Gentle Introduction to ReSTIR", section 6.3) and confidence weights
//! M. For the canonical reservoir c and k neighbours i:
//! m_i(y) = (1/k) · M_i p̂_i(y) / (M_i p̂_i(y) + M_c p̂_c(y)) for a
//! neighbour's sample and m_c(y) = (1/k) Σ_i M_c p̂_c(y) / (M_c p̂_c(y) +
//! M_i p̂_i(y)) for the canonical one, which sum to 1 wherever any of them
//! can make y. Every p̂ here includes visibility: the target of pixel i
//! evaluated for another pixel's sample traces that shadow ray (2k per
//! spatial pass, 2 for the temporal one). A sample a reservoir keeps is
//! therefore visible from its pixel, and shading needs no shadow ray.
//! With `visibility_reuse` off, every p̂ is unshadowed (samples drawn are
//! not tested either), the same weights partition unity over the
//! unshadowed supports, and shading traces the final sample's shadow ray:
//! unbiased as well, with one shadow ray per pixel per frame instead of
//! 1 + 2k per spatial pass, but occluded samples are kept and reused.
//!
//! **Biased mode**: weights M_i / Σ M and no visibility in p̂ across
//! pixels (the final sample's shadow ray is traced when shading), as
//! Bitterli et al.'s biased variant: cheaper, and darker where occluders
//! separate neighbours (docs/restir.md has the measured bias).
//!
//! **ReSTIR GI** (Ouyang et al. 2021; `gi`, on by default): the light
//! the first surface gets from its first non-delta BSDF bounce is
//! resampled across pixels too. A GI sample is the path's second surface
//! x₂ (a point, in area measure) with the radiance the path found from
//! there on (`FirstBounce::suffix`: the second surface's next-event
//! estimate and everything beyond, without its emission, which is the
//! first surface's direct light above); its source density is the BSDF
//! pdf times roulette's survival times |cos₂|/d², so at its own pixel the
//! sample gives exactly the path's estimate. It moves to another pixel by
//! reconnection: the same x₂ and the same radiance, with p̂ = luminance of
//! f·|cos₁|·L·|cos₂|/d² and visibility, Jacobian 1 in area measure. That
//! is exact only where x₂ sends the same radiance toward the new pixel as
//! toward the old one: its BxDF Lambertian and its shading (frame and
//! normals, which `Scene::shade` orients toward the viewer) the same from
//! both; elsewhere the shift is refused (p̂ = 0), and pairwise MIS gives
//! the sample's own pixel all of its weight. The suffix's roulette looks
//! at the suffix's own throughput, so that what the path found beyond x₂
//! does not depend on the pixel it came from. Visibility is in every GI
//! target whatever `visibility_reuse` says: a GI sample is a ray's hit,
//! so a pixel can only have made points it sees, and pairwise weights
//! without visibility would count pixels that could not have made the
//! sample (only the biased mode leaves it out, and traces the final
//! sample's ray). GI passes share each pass's draw of neighbours with the
//! light samples' passes. The pixel's value is then its emission and
//! delta-lobe light (from the path tracer), the direct light's reservoir
//! and the GI reservoir. A scene with null surfaces (media boundaries)
//! keeps the path tracer's first bounce.
//!
//! **The rest of the image** is the path tracer's (`PathIntegrator` with
//! `direct_at_first_hit` off): emitters seen directly, light through a
//! delta lobe of the first surface, and (with `gi` off) all indirect
//! light, with the light sampler's next-event estimation from the second
//! vertex on (resampled over `light_candidates` light samples: the GI
//! samples' radiance is then less noisy, which the reuse spreads).
//!
//! **Determinism.** Every random decision is drawn from the pixel's sampler or a stream keyed by
//! (seed, pixel, sample index, phase), and phases run pixel by pixel from
//! the last phase's buffers, so an image is the same on any thread count.
//! The integrator holds the last frame's buffers between passes (one render
//! at a time uses it); a render starting at sample 0 starts afresh.

use caustic_plugin::bxdf::{Bxdf, BxdfFlags, BxdfModel, TransportMode};
use caustic_plugin::film::Film;
use caustic_plugin::integrator::{
    camera_ray, light_candidate_numbers, max_depth, max_depth_param, FirstBounce, Integrator, IntegratorContext,
    PassContext, PassStats, PathIntegrator, MAX_LIGHT_CANDIDATES,
};
use caustic_plugin::light::{Light, LightHit, LightModel, LightSample};
use caustic_plugin::math::{hash_u64, offset_ray_origin, Frame, Pcg32, Ray, Rgb, Vec2, Vec3};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, Entry, ParamKind, ParamValue};
use caustic_plugin::sampler::Sampler;
use caustic_plugin::scene::{Scene, SurfaceHit, NONE};
use caustic_plugin::Plugin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

pub const NAME: &str = "restir";

/// Normals of a spatial neighbour within this cosine (25 degrees).
const NORMAL_COS: f32 = 0.906;
/// Camera depths of a spatial neighbour within this fraction.
const DEPTH_FRACTION: f32 = 0.1;

pub struct Restir {
    /// The rest of the image: the path tracer without direct light at the
    /// first surface.
    pub path: PathIntegrator,
    pub candidates: u32,
    pub bsdf_candidates: u32,
    /// 0: no temporal reuse.
    pub temporal_cap: f32,
    pub spatial_neighbors: u32,
    pub spatial_iterations: u32,
    pub radius: f32,
    pub biased: bool,
    /// Samples are visibility-tested when drawn and in every target across
    /// pixels (off: unshadowed targets, one shadow ray when shading).
    pub visibility_reuse: bool,
    /// ReSTIR GI for the first bounce's light as well.
    pub gi: bool,
    /// Spatial passes over the GI reservoirs per frame.
    pub gi_iterations: u32,
    /// The last frame of the render in progress.
    history: Mutex<Option<History>>,
}

impl Restir {
    pub fn new(max_depth: u32) -> Restir {
        Restir {
            path: PathIntegrator { max_depth, direct_at_first_hit: false, light_candidates: 4, ..Default::default() },
            candidates: 4,
            bsdf_candidates: 1,
            temporal_cap: 0.0,
            spatial_neighbors: 3,
            spatial_iterations: 4,
            radius: 2.0,
            biased: false,
            visibility_reuse: true,
            gi: true,
            gi_iterations: 4,
            history: Mutex::new(None),
        }
    }
}

impl Default for Restir {
    fn default() -> Self {
        Restir::new(5)
    }
}

/// Where a sample lies on its light, in the measure it is counted in.
#[derive(Clone, Copy, Debug, PartialEq)]
enum At {
    /// A point of an area light (area measure); `n` its emission normal.
    Area { p: Vec3, n: Vec3, p_err: Vec3 },
    /// A direction toward a light at infinity (solid angle).
    Dir(Vec3),
    /// A delta light: its one point or direction (counting measure).
    Delta,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct LightPoint {
    light: u32,
    at: At,
    /// The pixel whose initial reservoir drew it in this frame (each draws
    /// one), [`NONE`] for one from an earlier frame: the same id is the
    /// same sample within a frame.
    id: u32,
}

/// A ReSTIR GI sample (Ouyang et al. 2021): the second surface of a
/// pixel's path, in area measure, with the radiance the path found from
/// there on (`FirstBounce::suffix`).
#[derive(Clone, Copy, Debug)]
struct GiPoint {
    hit: SurfaceHit,
    /// Toward the first surface it was found from, without that bounce's
    /// throughput.
    lr: Rgb,
    /// The geometric normal and shading frame `Scene::shade` gave it seen
    /// from the pixel that found it.
    ng: Vec3,
    frame: Frame,
    /// Its BxDF is Lambertian: what it reflects is the same toward every
    /// direction it shades alike from.
    diffuse: bool,
    /// Its material's frame rule is plain: `Scene::shade` takes the hit's
    /// oriented normals and a frame about the shading normal, so the
    /// normals alone tell whether it shades alike from another direction.
    plain: bool,
    /// The pixel whose path found it.
    from: u32,
}

/// What a reservoir can hold.
trait Sample: Copy + PartialEq {
    const NONE: Self;
    fn exists(&self) -> bool;
    /// What identifies it within a frame ([`NONE`]: nothing).
    fn id(&self) -> u32;
}

impl Sample for LightPoint {
    const NONE: LightPoint = LightPoint { light: NONE, at: At::Delta, id: NONE };
    fn exists(&self) -> bool {
        self.light != NONE
    }
    fn id(&self) -> u32 {
        self.id
    }
}

/// A GI reservoir's sample: the pixel whose path found it, an index into
/// the frame's [`GiPoint`]s (each pixel makes at most one), so that the
/// reservoirs the passes copy stay 16 bytes instead of carrying a whole
/// surface hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct GiRef(u32);

impl Sample for GiRef {
    const NONE: GiRef = GiRef(NONE);
    fn exists(&self) -> bool {
        self.0 != NONE
    }
    fn id(&self) -> u32 {
        self.0
    }
}

impl GiRef {
    fn get(self, points: &[Option<GiPoint>]) -> Option<&GiPoint> {
        points.get(self.0 as usize)?.as_ref()
    }
}

/// A reservoir: the sample kept, its unbiased contribution weight `w`
/// (W), its confidence `m` (M) and p̂ of the sample at the reservoir's own
/// pixel (with visibility in the unbiased mode), for the next reuse.
#[derive(Clone, Copy, Debug)]
struct Reservoir<Y = LightPoint> {
    y: Y,
    w: f32,
    m: f32,
    p_hat: f32,
}

impl<Y: Sample> Reservoir<Y> {
    const EMPTY: Reservoir<Y> = Reservoir { y: Y::NONE, w: 0.0, m: 0.0, p_hat: 0.0 };
}

type GiReservoir = Reservoir<GiRef>;

/// Weighted reservoir sampling of a stream of candidates.
struct Stream<Y = LightPoint> {
    pick: Reservoir<Y>,
    w_sum: f64,
}

impl<Y: Sample> Stream<Y> {
    fn new() -> Stream<Y> {
        Stream { pick: Reservoir::EMPTY, w_sum: 0.0 }
    }

    fn add(&mut self, y: Y, w: f32, p_hat: f32, rng: &mut Pcg32) {
        if !(w > 0.0) || !w.is_finite() {
            return;
        }
        self.w_sum += w as f64;
        if (rng.next_f32() as f64) * self.w_sum < w as f64 {
            self.pick.y = y;
            self.pick.p_hat = p_hat;
        }
    }

    /// The reservoir: W = Σw / p̂(Y), with confidence `m`.
    fn finish(mut self, m: f32) -> Reservoir<Y> {
        self.pick.m = m;
        self.pick.w = if self.pick.p_hat > 0.0 { (self.w_sum / self.pick.p_hat as f64) as f32 } else { 0.0 };
        if !self.pick.w.is_finite() {
            self.pick.w = 0.0;
        }
        self.pick
    }
}

/// A pixel's first surface, where its direct light is resampled.
#[derive(Clone, Copy, Debug)]
struct Surface {
    p: Vec3,
    p_err: Vec3,
    /// The geometric normal and the shading frame (z: the shading
    /// normal), oriented as the BxDF shades (`Scene::shade`).
    ng: Vec3,
    frame: Frame,
    /// Toward the camera.
    wo: Vec3,
    uv: Vec2,
    material: u32,
    /// Distance from the camera.
    depth: f32,
    /// Its pixel's index.
    pixel: u32,
}

/// A surface with its BxDF, ready to evaluate samples.
struct Shading<'a> {
    s: &'a Surface,
    bxdf: Bxdf<'a>,
    flags: BxdfFlags,
    frame: Frame,
    wo: Vec3,
    cos_go: f32,
}

const MODE: TransportMode = TransportMode::Radiance;

impl<'a> Shading<'a> {
    fn new(scene: &'a Scene, s: &'a Surface) -> Shading<'a> {
        let bxdf = scene.materials[s.material as usize].bxdf(s.uv);
        let flags = bxdf.flags();
        let frame = s.frame;
        Shading { s, wo: frame.to_local(s.wo), cos_go: s.ng.dot(s.wo), bxdf, flags, frame }
    }

    /// f·|cos| toward world direction `wi`, the geometric normal deciding
    /// reflection versus transmission (as the path tracer does).
    fn f_cos(&self, wi: Vec3) -> Rgb {
        let cos_gi = self.s.ng.dot(wi);
        let allowed = if cos_gi * self.cos_go > 0.0 { self.flags.reflection } else { self.flags.transmission };
        if !allowed || cos_gi == 0.0 {
            return Rgb::BLACK;
        }
        let wl = self.frame.to_local(wi);
        self.bxdf.f(self.wo, wl, MODE) * wl.z.abs()
    }

    fn bsdf_pdf(&self, wi: Vec3) -> f32 {
        self.bxdf.pdf(self.wo, self.frame.to_local(wi), MODE)
    }

    /// Where rays toward `wi` leave the surface.
    fn origin(&self, wi: Vec3) -> Vec3 {
        offset_ray_origin(self.s.p, self.s.p_err, if self.s.ng.dot(wi) > 0.0 { self.s.ng } else { -self.s.ng })
    }

    /// The unshadowed contribution of `y` here in `y`'s measure
    /// (f·L·|cos|, times |cos_l|/d² for area samples), the light sample
    /// its shadow ray goes to, and the Jacobian |cos_l|/d² from solid
    /// angle to `y`'s measure (1 but for area samples).
    fn eval(&self, scene: &Scene, y: &LightPoint) -> Option<(Rgb, LightSample, f32)> {
        let light = &scene.lights[y.light as usize];
        let x = self.s.p;
        let (ls, jac) = match y.at {
            At::Area { p, n, p_err } => {
                let to = p - x;
                let d2 = to.length_squared();
                if !(d2 > 0.0) {
                    return None;
                }
                let dist = d2.sqrt();
                let wi = to / dist;
                let cos_l = n.dot(wi);
                let radiance = light.radiance(&LightHit::Surface { p }, -wi);
                let n = if cos_l > 0.0 { -n } else { n };
                (LightSample { p, p_err, wi, dist, n, radiance, pdf: 0.0, infinite: false }, cos_l.abs() / d2)
            }
            At::Dir(d) => {
                let radiance = light.radiance(&LightHit::Infinite { dir: d }, -d);
                let ls = LightSample {
                    p: Vec3::ZERO,
                    p_err: Vec3::ZERO,
                    wi: d,
                    dist: f32::INFINITY,
                    n: -d,
                    radiance,
                    pdf: 0.0,
                    infinite: true,
                };
                (ls, 1.0)
            }
            At::Delta => (light.sample_li(x, [0.5, 0.5], &scene.sphere)?, 1.0),
        };
        if ls.radiance.is_black() {
            return None;
        }
        let c = self.f_cos(ls.wi) * ls.radiance * jac;
        (!c.is_black()).then_some((c, ls, jac))
    }

    fn visible(&self, scene: &Scene, y: &LightPoint, ls: &LightSample, rays: &mut u64) -> bool {
        *rays += 1;
        ls.shadow_ray(self.origin(ls.wi)).is_some_and(|r| !scene.occluded_toward(&r, &scene.lights[y.light as usize]))
    }

    /// p̂ of `y` here: the luminance of its contribution, with visibility
    /// when `shadowed`.
    fn target(&self, scene: &Scene, y: &LightPoint, shadowed: bool, rays: &mut u64) -> f32 {
        match self.eval(scene, y) {
            Some((c, ls, _)) if !shadowed || self.visible(scene, y, &ls, rays) => p_hat(c),
            _ => 0.0,
        }
    }

    /// The unshadowed contribution of the GI sample `y` here (pixel
    /// `pixel`) in area measure, f·|cos|·L·|cos₂|/d², and the direction
    /// to it; `None` where it contributes nothing or cannot be moved here:
    /// the reconnection shift keeps the second surface and what the path
    /// found beyond it, which is exact only if that surface is Lambertian
    /// and shades the same from here as from the pixel that found it.
    fn gi_eval(&self, scene: &Scene, y: &GiPoint, pixel: u32) -> Option<(Rgb, Vec3, f32)> {
        let to = y.hit.p - self.s.p;
        let d2 = to.length_squared();
        if !(d2 > 0.0) {
            return None;
        }
        let dist = d2.sqrt();
        let wi = to / dist;
        if y.from != pixel {
            if !y.diffuse {
                return None;
            }
            let alike = if y.plain {
                // What `Scene::shade` does with a plain rule, without
                // making the BxDF (which texture lookups may cost).
                let (ng, ns) = y.hit.oriented_normals(-wi, false);
                ng == y.ng && ns == y.frame.z
            } else {
                let there = scene.shade(&y.hit, -wi);
                there.ng == y.ng
                    && there.frame.x == y.frame.x
                    && there.frame.y == y.frame.y
                    && there.frame.z == y.frame.z
            };
            if !alike {
                return None;
            }
        }
        let c = self.f_cos(wi) * y.lr * (y.hit.ng.dot(wi).abs() / d2);
        (!c.is_black()).then_some((c, wi, dist))
    }

    /// Whether nothing lies between this surface and the GI sample's.
    fn gi_visible(&self, scene: &Scene, y: &GiPoint, wi: Vec3, rays: &mut u64) -> bool {
        *rays += 1;
        let o = self.origin(wi);
        let side = if y.hit.ng.dot(wi) < 0.0 { y.hit.ng } else { -y.hit.ng };
        let to = offset_ray_origin(y.hit.p, y.hit.p_err, side) - o;
        let len = to.length();
        len > 0.0 && !scene.occluded(&Ray { o, d: to / len, t_max: len })
    }

    /// p̂ of the GI sample `y` here, with visibility when `shadowed`.
    fn gi_target(&self, scene: &Scene, y: &GiPoint, pixel: u32, shadowed: bool, rays: &mut u64) -> f32 {
        match self.gi_eval(scene, y, pixel) {
            Some((c, wi, _)) if !shadowed || self.gi_visible(scene, y, wi, rays) => p_hat(c),
            _ => 0.0,
        }
    }
}

fn p_hat(c: Rgb) -> f32 {
    c.luminance().max(0.0)
}

/// Lights a BSDF-sampled ray can reach: emitting triangles and lights at
/// infinity that are not deltas.
fn reached_by_rays(light: &Light) -> bool {
    let f = light.flags();
    !f.delta && (f.infinite || matches!(light, Light::Area(a) if a.prim.is_some()))
}

/// A random stream for one (seed, pixel, sample, phase).
fn stream(seed: u64, pixel: usize, sample: u32, phase: u64) -> Pcg32 {
    Pcg32::new(hash_u64(seed ^ hash_u64(((pixel as u64) << 32) ^ sample as u64 ^ (phase << 60))), phase)
}

/// What the next frame reuses.
struct History {
    width: u32,
    height: u32,
    /// The sample index the next frame must have to continue.
    next: u32,
    surfaces: Vec<Option<Surface>>,
    reservoirs: Vec<Reservoir>,
}

/// One pixel of the first phase: the rest of the image (path tracer) and
/// the surface with its fresh reservoir.
struct Primary {
    rest: Rgb,
    surface: Option<Surface>,
    reservoir: Reservoir,
    /// The GI sample of the path's first BSDF bounce (`gi` on; `rest`
    /// then leaves that bounce's light out) and its reservoir.
    gi_point: Option<GiPoint>,
    gi: GiReservoir,
}

impl Restir {
    /// The camera sample of (pixel, sample index), as `render_pixel_pass`
    /// takes it, traced by the path tracer for everything but the direct
    /// light of its first surface, and that surface with its initial
    /// reservoir.
    fn primary(
        &self,
        scene: &Scene,
        sampler: &mut Sampler,
        [x, y]: [u32; 2],
        s: u32,
        seed: u64,
        rays: &mut u64,
    ) -> Primary {
        let cam = &scene.camera;
        let ray = camera_ray(scene, sampler, [x, y], s);
        // The path tracer's first hit and first BSDF sample serve here too:
        // the surface, and the first BSDF candidate.
        let gi = self.gi_on(scene);
        let mut first = FirstBounce { track_suffix: gi, ..Default::default() };
        let rest = self.path.li_observed(scene, ray, sampler, rays, Some(&mut first));
        let none = Primary { rest, surface: None, reservoir: Reservoir::EMPTY, gi_point: None, gi: Reservoir::EMPTY };
        if self.path.max_depth == 0 || !scene.has_lights() {
            return none;
        }
        let Some(hit) = first.hit else { return none };
        let pixel = (y * cam.width + x) as usize;
        let Some(surface) = surface(scene, &hit, -ray.d, pixel as u32) else { return none };
        let mut rng = stream(seed, pixel, s, 1);
        let reservoir = self.initial(scene, &surface, &first, sampler, &mut rng, rays);
        let (rest, (gi_point, gi)) = match first.sample {
            Some((wi, pdf, false)) if gi => (first.before, initial_gi(scene, &surface, &first, wi, pdf, pixel as u32)),
            _ => (rest, (None, Reservoir { m: 1.0, ..Reservoir::EMPTY })),
        };
        Primary { rest, surface: Some(surface), reservoir, gi_point, gi }
    }

    /// Whether the light of the first bounce is resampled too: `gi` on, a
    /// path long enough to have a second surface's light, and no null
    /// surfaces (their boundaries would need the path tracer's walk
    /// through them in the reuse's visibility).
    fn gi_on(&self, scene: &Scene) -> bool {
        self.gi && self.path.max_depth >= 2 && !scene.null_surfaces
    }

    /// RIS over the light sampler's and the BSDF's candidates, then the
    /// kept sample's shadow ray. The first BSDF candidate is the path
    /// tracer's own first BSDF sample (`first`): drawn from the same BxDF
    /// at the same surface, it has the same distribution as one drawn here.
    fn initial(
        &self,
        scene: &Scene,
        s: &Surface,
        first: &FirstBounce,
        sampler: &mut Sampler,
        rng: &mut Pcg32,
        rays: &mut u64,
    ) -> Reservoir {
        let sh = Shading::new(scene, s);
        const M: usize = MAX_LIGHT_CANDIDATES as usize;
        let m = (self.candidates as usize).min(M);
        let (ml, mb) = (m as f32, self.bsdf_candidates as f32);
        let mut st = Stream::new();
        // The light candidates' numbers come from the pixel's sampler, in
        // the first bounce's light-sampling dimensions (which the path
        // tracer leaves free without direct light at its first hit), so
        // that they stratify across frames as the path tracer's do, drawn
        // as `path`'s resampled candidates are (`light_candidate_numbers`:
        // choices stratified by one number, answered in one descent of the
        // light BVH, points shifted on the torus).
        let (mut us, mut points, mut picks) = ([0.0f32; M], [[0.0f32; 2]; M], [None; M]);
        light_candidate_numbers(sampler, 0, &mut us[..m], &mut points[..m]);
        scene.light_sampler.sample_many(s.p, s.frame.z, &us[..m], &mut picks[..m]);
        for (j, &(i, pmf)) in picks[..m].iter().enumerate().filter_map(|(j, p)| p.as_ref().map(|p| (j, p))) {
            let light = &scene.lights[i];
            let Some(ls) = light.sample_li(s.p, points[j], &scene.sphere) else { continue };
            let f = light.flags();
            let at = if f.delta {
                At::Delta
            } else if ls.infinite {
                At::Dir(ls.wi)
            } else {
                At::Area { p: ls.p, n: ls.n, p_err: ls.p_err }
            };
            let y = LightPoint { light: i as u32, at, id: s.pixel };
            let Some((c, _, jac)) = sh.eval(scene, &y) else { continue };
            let p_l = pmf * ls.pdf * jac;
            let p_b = if reached_by_rays(light) { sh.bsdf_pdf(ls.wi) * jac } else { 0.0 };
            st.add(y, p_hat(c) / (ml * p_l + mb * p_b), p_hat(c), rng);
        }
        for j in 0..self.bsdf_candidates {
            let (wi, pdf, hit) = if j == 0 {
                // A path that drew no usable sample is a failed draw.
                let Some((wi, pdf, delta)) = first.sample else { continue };
                if delta {
                    continue;
                }
                (wi, pdf, first.next)
            } else {
                let uc = rng.next_f32();
                let u = [rng.next_f32(), rng.next_f32()];
                let Some(bs) = sh.bxdf.sample_f(sh.wo, uc, u, MODE) else { continue };
                let wi = sh.frame.to_world(bs.wi);
                let cos_gi = s.ng.dot(wi);
                if bs.delta || (bs.wi.z * sh.wo.z > 0.0) != (cos_gi * sh.cos_go > 0.0) || cos_gi == 0.0 {
                    continue;
                }
                (wi, bs.pdf, None)
            };
            if !(pdf > 0.0) {
                continue;
            }
            let hit = hit.unwrap_or_else(|| {
                *rays += 1;
                scene.intersect(&Ray::new(sh.origin(wi), wi))
            });
            let found: Vec<(LightPoint, LightHit)> = match hit {
                Some(h) if h.light != NONE => {
                    let at = At::Area { p: h.p, n: h.ng, p_err: h.p_err };
                    let y = LightPoint { light: h.light, at, id: s.pixel };
                    vec![(y, LightHit::Surface { p: h.p })]
                }
                Some(_) => Vec::new(),
                None => scene
                    .infinite_lights
                    .iter()
                    .filter(|&&i| reached_by_rays(&scene.lights[i as usize]))
                    .map(|&i| (LightPoint { light: i, at: At::Dir(wi), id: s.pixel }, LightHit::Infinite { dir: wi }))
                    .collect(),
            };
            for (y, at) in found {
                let Some((c, _, jac)) = sh.eval(scene, &y) else { continue };
                let light = &scene.lights[y.light as usize];
                let p_l = scene.light_sampler.pmf(s.p, s.frame.z, y.light as usize) * light.pdf_li(s.p, &at) * jac;
                let p_b = pdf * jac;
                st.add(y, p_hat(c) / (ml * p_l + mb * p_b), p_hat(c), rng);
            }
        }
        let mut r = st.finish(1.0);
        // Visibility reuse: an occluded sample contributes nothing, here or
        // to the pixels that would reuse it.
        if r.w > 0.0 && self.visibility_reuse {
            let visible = sh.eval(scene, &r.y).is_some_and(|(_, ls, _)| sh.visible(scene, &r.y, &ls, rays));
            if !visible {
                r.w = 0.0;
                r.p_hat = 0.0;
            }
        }
        r
    }

    /// Visibility in the targets across pixels: where samples are
    /// visibility-tested (the default), and never in the biased mode.
    fn shadowed_targets(&self) -> bool {
        self.visibility_reuse && !self.biased
    }

    /// The canonical reservoir `c` at `here` combined with `others` (each
    /// with its pixel's surface), by generalised RIS.
    #[allow(clippy::too_many_arguments)]
    fn combine(
        &self,
        scene: &Scene,
        here: &Shading,
        c: &Reservoir,
        others: &[(&Shading, &Reservoir)],
        rng: &mut Pcg32,
        seen: &mut Seen,
        rays: &mut u64,
    ) -> Reservoir {
        if others.is_empty() {
            return *c;
        }
        let shadowed = self.shadowed_targets();
        self.combine_by(c, others, rng, seen, &mut |at, y| match at {
            None => here.target(scene, y, shadowed, rays),
            Some(s) => s.target(scene, y, shadowed, rays),
        })
    }

    /// [`Self::combine`] for any sample type, `target(None, y)` being p̂ of
    /// `y` at the canonical pixel and `target(Some(s), y)` at surface `s`;
    /// `seen` holds p̂ at the canonical pixel of samples it evaluated before
    /// in this frame.
    fn combine_by<Y: Sample>(
        &self,
        c: &Reservoir<Y>,
        others: &[(&Shading, &Reservoir<Y>)],
        rng: &mut Pcg32,
        seen: &mut Seen,
        target: &mut dyn FnMut(Option<&Shading>, &Y) -> f32,
    ) -> Reservoir<Y> {
        if others.is_empty() {
            return *c;
        }
        if c.w > 0.0 {
            seen.put(c.y.id(), c.p_hat);
        }
        let k = others.len() as f32;
        let m_total: f32 = c.m + others.iter().map(|(_, r)| r.m).sum::<f32>();
        let mut st = Stream::new();
        let mut m_c = 0.0f32;
        for (s, r) in others {
            // A neighbour holding the canonical reservoir's own sample (as
            // reuse spreads samples, one in six on many-lights): each p̂ it
            // needs is one a reservoir holds already, without its shadow
            // ray. (The same values bit for bit, but for a GI point at the
            // pixel that found it, whose p̂ there has no shadow ray: the
            // path reached it, though a shadow ray toward it is occluded
            // for about one point in 13,000 on the Cornell box.)
            let same = c.w > 0.0 && r.w > 0.0 && r.y == c.y;
            if r.w > 0.0 && r.y.exists() {
                let a = if same { c.p_hat } else { seen.get_or(r.y.id(), || target(None, &r.y)) };
                let m = if self.biased { r.m / m_total } else { pairwise(r.m, r.p_hat, c.m, a) / k };
                st.add(r.y, m * a * r.w, a, rng);
            }
            if !self.biased && c.w > 0.0 {
                let there = if same { r.p_hat } else { target(Some(s), &c.y) };
                m_c += pairwise(c.m, c.p_hat, r.m, there);
            }
        }
        let m_c = if self.biased { c.m / m_total } else { m_c / k };
        if c.w > 0.0 {
            st.add(c.y, m_c * c.p_hat * c.w, c.p_hat, rng);
        }
        st.finish(m_total)
    }

    /// Whether the final sample still needs its shadow ray: its targets did
    /// not include visibility.
    fn shades_with_a_shadow_ray(&self) -> bool {
        self.biased || !self.visibility_reuse
    }

    /// Spatial neighbours of pixel `i`: up to `spatial_neighbors` pixels
    /// within `radius` with a surface like its own.
    fn neighbours(
        &self,
        i: usize,
        w: u32,
        h: u32,
        radius: f32,
        surfaces: &[Option<Surface>],
        rng: &mut Pcg32,
    ) -> Vec<usize> {
        let Some(sc) = &surfaces[i] else { return Vec::new() };
        let (x0, y0) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
        // Uniform over the other pixels within `radius` (integer offsets,
        // by rejection from the square: no square root, sine or rounding
        // per draw; with them, drawing was 15% of the time with four
        // passes).
        let reach = radius.min(1e4).floor() as i64;
        let side = (2 * reach + 1) as u64;
        let r2 = (radius as f64) * (radius as f64);
        let mut out = Vec::with_capacity(self.spatial_neighbors as usize);
        for _ in 0..self.spatial_neighbors {
            let mut offset = None;
            for _ in 0..8 {
                let (dx, dy) = (
                    ((rng.next_u32() as u64 * side) >> 32) as i64 - reach,
                    ((rng.next_u32() as u64 * side) >> 32) as i64 - reach,
                );
                if (dx, dy) != (0, 0) && ((dx * dx + dy * dy) as f64) <= r2 {
                    offset = Some((dx, dy));
                    break;
                }
            }
            let Some((dx, dy)) = offset else { continue };
            let (x, y) = (x0 + dx, y0 + dy);
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            let j = (y as u32 * w + x as u32) as usize;
            if j == i || out.contains(&j) {
                continue;
            }
            let Some(sq) = &surfaces[j] else { continue };
            if sq.frame.z.dot(sc.frame.z) < NORMAL_COS || (sq.depth - sc.depth).abs() > DEPTH_FRACTION * sc.depth {
                continue;
            }
            out.push(j);
        }
        out
    }
}

/// Samples a pixel's earlier spatial passes of the frame evaluated at its
/// surface, by id, with their p̂ there (the last [`SEEN`]): the neighbours
/// of later passes offer many of them again (27% of the neighbour samples
/// that are not the pixel's own on many-lights), and p̂ here of the same
/// sample is the same number, so it costs no shadow ray the second time.
#[derive(Clone, Copy)]
struct Seen {
    ids: [u32; SEEN],
    p_hat: [f32; SEEN],
    /// How many were put in (the next goes to `next % SEEN`).
    next: u32,
}

/// Entries of a [`Seen`]: two passes of three neighbours (on many-lights
/// a frame traced as many rays with twelve, and 1.1% more with four).
const SEEN: usize = 6;

impl Seen {
    const EMPTY: Seen = Seen { ids: [NONE; SEEN], p_hat: [0.0; SEEN], next: 0 };

    fn find(&self, id: u32) -> Option<usize> {
        if id == NONE {
            return None;
        }
        self.ids.iter().position(|&k| k == id)
    }

    /// Records p̂ of sample `id` (nothing for [`NONE`]).
    fn put(&mut self, id: u32, p_hat: f32) {
        if id == NONE {
            return;
        }
        let k = self.find(id).unwrap_or_else(|| {
            self.next += 1;
            (self.next - 1) as usize % SEEN
        });
        self.ids[k] = id;
        self.p_hat[k] = p_hat;
    }

    /// p̂ of sample `id` as recorded, or `eval()` recorded.
    fn get_or(&mut self, id: u32, eval: impl FnOnce() -> f32) -> f32 {
        if let Some(k) = self.find(id) {
            return self.p_hat[k];
        }
        let v = eval();
        self.put(id, v);
        v
    }
}

/// The pairwise MIS weight of technique a (confidence `ma`, p̂ `pa`)
/// against b for one sample; 0 where neither can make it.
fn pairwise(ma: f32, pa: f32, mb: f32, pb: f32) -> f32 {
    let (a, b) = (ma * pa, mb * pb);
    if a + b > 0.0 {
        a / (a + b)
    } else {
        0.0
    }
}

/// The surface a pixel's direct light is resampled at; `None` where no
/// light can be resampled (no BxDF lobe but deltas).
fn surface(scene: &Scene, hit: &SurfaceHit, wo: Vec3, pixel: u32) -> Option<Surface> {
    let sh = scene.shade(hit, wo);
    if sh.flags.specular_only {
        return None;
    }
    Some(Surface {
        p: hit.p,
        p_err: hit.p_err,
        ng: sh.ng,
        frame: sh.frame,
        wo,
        uv: hit.uv,
        material: hit.material,
        depth: hit.t,
        pixel,
    })
}

/// The GI reservoir of a pixel whose path left its first surface `s` by
/// the non-delta BSDF sample (`wi`, solid-angle `pdf`): the path's second
/// surface and what the path found from there, the one candidate, whose
/// source density in area measure is pdf · survival · |cos₂| / d². Its
/// contribution at its own pixel is then exactly the path's (the first
/// bounce's throughput times the suffix). A sample that escaped, or that roulette ended, is a failed
/// draw: confidence 1, weight 0. Returns the sample and its reservoir.
fn initial_gi(
    scene: &Scene,
    s: &Surface,
    first: &FirstBounce,
    wi: Vec3,
    pdf: f32,
    pixel: u32,
) -> (Option<GiPoint>, GiReservoir) {
    let failed = (None, Reservoir { m: 1.0, ..Reservoir::EMPTY });
    let Some(Some(hit)) = first.next else { return failed };
    let d2 = (hit.p - s.p).length_squared();
    let source = pdf * first.survival * hit.ng.dot(wi).abs() / d2;
    if !(source > 0.0) || !source.is_finite() || first.suffix.is_black() {
        return failed;
    }
    let there = scene.shade(&hit, -wi);
    let y = GiPoint {
        hit,
        lr: first.suffix,
        ng: there.ng,
        frame: there.frame,
        diffuse: matches!(there.bxdf, Bxdf::Diffuse(_)) && !there.flags.transmission,
        plain: scene.frame_rules[hit.material as usize].is_plain(),
        from: pixel,
    };
    let Some((c, _, _)) = Shading::new(scene, s).gi_eval(scene, &y, pixel) else { return failed };
    let p = p_hat(c);
    if !(p > 0.0) {
        return failed;
    }
    (Some(y), Reservoir { y: GiRef(pixel), w: 1.0 / source, m: 1.0, p_hat: p })
}

/// Runs `f` for each of `n` items through the pass's pool and collects the
/// results in order. A panic in `f` is caught in this copy of the core's
/// code (it cannot cross the host's pool) and raised again afterwards.
fn par_map<T: Send>(ctx: &PassContext, n: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    let out: Vec<Mutex<Option<T>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let panic: Mutex<Option<Box<dyn std::any::Any + Send>>> = Mutex::new(None);
    (ctx.parallel)(n, &|i| match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(i))) {
        Ok(v) => *out[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(v),
        Err(p) => {
            panic.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(p);
        }
    });
    if let Some(p) = panic.into_inner().unwrap_or_else(|e| e.into_inner()) {
        std::panic::resume_unwind(p);
    }
    out.into_iter().map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every item ran")).collect()
}

impl Restir {
    /// One frame (sample index `s`) over the film, continuing `history`.
    fn frame(
        &self,
        scene: &Scene,
        film: &mut Film,
        ctx: &PassContext,
        s: u32,
        history: &mut History,
        rays: &AtomicU64,
    ) -> u64 {
        let (w, h) = (film.width, film.height);
        let seed = ctx.seed;
        // Phase 1, by rows: camera samples, the rest of the image, initial
        // reservoirs.
        let rows = par_map(ctx, h as usize, &|y| {
            let mut sampler = scene.sampler.with_seed(seed);
            let mut r = 0u64;
            let row: Vec<Primary> =
                (0..w).map(|x| self.primary(scene, &mut sampler, [x, y as u32], s, seed, &mut r)).collect();
            rays.fetch_add(r, Ordering::Relaxed);
            row
        });
        let mut rest = Vec::with_capacity((w * h) as usize);
        let mut surfaces = Vec::with_capacity((w * h) as usize);
        let mut res = Vec::with_capacity((w * h) as usize);
        let mut gi = Vec::with_capacity((w * h) as usize);
        let mut points = Vec::with_capacity((w * h) as usize);
        for p in rows.into_iter().flatten() {
            rest.push(p.rest);
            surfaces.push(p.surface);
            res.push(p.reservoir);
            gi.push(p.gi);
            points.push(p.gi_point);
        }
        let points = &points;
        // Each surface's BxDF, made once for the frame's many evaluations
        // (made per evaluation, its texture lookups were 6% of a frame on
        // cornell-box-cg21).
        let shades: Vec<Option<Shading>> = par_map(ctx, h as usize, &|y| {
            let row = &surfaces[y * w as usize..(y + 1) * w as usize];
            row.iter().map(|sf| sf.as_ref().map(|sf| Shading::new(scene, sf))).collect::<Vec<_>>()
        })
        .into_iter()
        .flatten()
        .collect();
        // Phase 2: temporal reuse, the same pixel's reservoir of the last
        // frame, its confidence capped.
        let continues = history.next == s && history.width == w && history.height == h;
        if self.temporal_cap > 0.0 && continues {
            let (prev_s, prev_r, fresh) = (&history.surfaces, &history.reservoirs, &res);
            let reused = self.by_pixel(ctx, w, h, rays, Reservoir::EMPTY, &|i, r| {
                let (Some(here), Some(sp)) = (&shades[i], &prev_s[i]) else { return fresh[i] };
                let sc = here.s;
                if sp.frame.z.dot(sc.frame.z) < NORMAL_COS || (sp.depth - sc.depth).abs() > DEPTH_FRACTION * sc.depth {
                    return fresh[i];
                }
                let mut prev = prev_r[i];
                prev.m = prev.m.min(self.temporal_cap * fresh[i].m);
                // Ids name this frame's samples.
                prev.y.id = NONE;
                let mut rng = stream(seed, i, s, 2);
                let mut seen = Seen::EMPTY;
                let there = Shading::new(scene, sp);
                self.combine(scene, here, &fresh[i], &[(&there, &prev)], &mut rng, &mut seen, r)
            });
            res = reused;
        }
        // Phase 3: spatial reuse, each pass from the last one's
        // reservoirs: the light samples' for `spatial_iterations` passes and
        // the GI samples' for `gi_iterations`, both over one draw of
        // neighbours per pixel and pass (the draw does not look at the
        // samples, so sharing it keeps both unbiased).
        let gi_on = self.gi_on(scene);
        let passes = if self.spatial_neighbors == 0 {
            0
        } else {
            self.spatial_iterations.max(if gi_on { self.gi_iterations } else { 0 })
        };
        // A GI sample is a ray's hit, so a pixel can only have made points
        // it sees: its targets must include visibility for the pairwise
        // weights to sum to 1 over the pixels that could have made a
        // sample, whatever `visibility_reuse` says (which is about light
        // samples, drawn without a ray). Only the biased mode leaves it out.
        let gi_shadowed = !self.biased;
        let mut both: Vec<(Reservoir, GiReservoir)> = res.into_iter().zip(gi).collect();
        let mut seen = vec![(Seen::EMPTY, Seen::EMPTY); (w * h) as usize];
        for it in 0..passes {
            let (di_pass, gi_pass) = (it < self.spatial_iterations, gi_on && it < self.gi_iterations);
            let input = &both;
            let fill = (Reservoir::EMPTY, Reservoir::EMPTY);
            let next = self.by_pixel_with(ctx, w, h, rays, fill, &mut seen, &|i, (seen_di, seen_gi), r| {
                let Some(here) = &shades[i] else { return input[i] };
                let mut rng = stream(seed, i, s, 3 + it as u64);
                let near: Vec<(&Shading, usize)> = self
                    .neighbours(i, w, h, self.radius, &surfaces, &mut rng)
                    .into_iter()
                    .filter_map(|j| shades[j].as_ref().map(|sj| (sj, j)))
                    .collect();
                let (mut di, mut gi) = input[i];
                if di_pass {
                    let others: Vec<(&Shading, &Reservoir)> = near.iter().map(|&(sj, j)| (sj, &input[j].0)).collect();
                    di = self.combine(scene, here, &input[i].0, &others, &mut rng, seen_di, r);
                }
                if gi_pass {
                    let mut rng = stream(seed, i, s, 20 + it as u64);
                    let others: Vec<(&Shading, &GiReservoir)> = near.iter().map(|&(sj, j)| (sj, &input[j].1)).collect();
                    let mut target = |at: Option<&Shading>, y: &GiRef| {
                        let Some(y) = y.get(points) else { return 0.0 };
                        match at {
                            None => here.gi_target(scene, y, i as u32, gi_shadowed, r),
                            Some(s) => s.gi_target(scene, y, s.s.pixel, gi_shadowed, r),
                        }
                    };
                    gi = self.combine_by(&input[i].1, &others, &mut rng, seen_gi, &mut target);
                }
                (di, gi)
            });
            both = next;
        }
        // Phase 4: shading.
        let direct = self.by_pixel(ctx, w, h, rays, Rgb::BLACK, &|i, r| {
            let Some(sh) = &shades[i] else { return Rgb::BLACK };
            let mut l = Rgb::BLACK;
            let (rv, gv) = &both[i];
            if rv.w > 0.0 {
                match sh.eval(scene, &rv.y) {
                    Some((c, ls, _)) if !self.shades_with_a_shadow_ray() || sh.visible(scene, &rv.y, &ls, r) => {
                        l += c * rv.w
                    }
                    _ => {}
                }
            }
            if let (Some(y), true) = (gv.y.get(points), gv.w > 0.0) {
                match sh.gi_eval(scene, y, i as u32) {
                    Some((c, wi, _)) if !self.biased || sh.gi_visible(scene, y, wi, r) => l += c * gv.w,
                    _ => {}
                }
            }
            l
        });
        let mut nonfinite = 0;
        for (i, (d, rest)) in direct.iter().zip(&rest).enumerate() {
            let l = *d + *rest;
            if l.is_finite() {
                film.add_sample(i as u32 % w, i as u32 / w, l);
            } else {
                nonfinite += 1;
            }
        }
        drop(shades);
        *history = History {
            width: w,
            height: h,
            next: s + 1,
            surfaces,
            reservoirs: both.into_iter().map(|(r, _)| r).collect(),
        };
        (ctx.progress)((w * h) as u64);
        nonfinite
    }

    /// `f(pixel, rays)` for every pixel, in parallel by rows, each written
    /// once into its place (collecting rows and joining them would move
    /// every value twice more). `fill` is what the buffer holds before.
    fn by_pixel<T: Send + Copy>(
        &self,
        ctx: &PassContext,
        w: u32,
        h: u32,
        rays: &AtomicU64,
        fill: T,
        f: &(dyn Fn(usize, &mut u64) -> T + Sync),
    ) -> Vec<T> {
        let mut none = vec![(); (w * h) as usize];
        self.by_pixel_with(ctx, w, h, rays, fill, &mut none, &|i, _, r| f(i, r))
    }

    /// [`Self::by_pixel`] with `f` given the pixel's entry of `state` too.
    #[allow(clippy::too_many_arguments)]
    fn by_pixel_with<T: Send + Copy, S: Send>(
        &self,
        ctx: &PassContext,
        w: u32,
        h: u32,
        rays: &AtomicU64,
        fill: T,
        state: &mut [S],
        f: &(dyn Fn(usize, &mut S, &mut u64) -> T + Sync),
    ) -> Vec<T> {
        let w = w as usize;
        let mut out = vec![fill; w * h as usize];
        {
            let rows: Vec<Mutex<(&mut [T], &mut [S])>> =
                out.chunks_mut(w).zip(state.chunks_mut(w)).map(Mutex::new).collect();
            par_map(ctx, h as usize, &|y| {
                let mut row = rows[y].lock().unwrap_or_else(|e| e.into_inner());
                let (values, states) = &mut *row;
                let mut r = 0u64;
                for (x, (v, st)) in values.iter_mut().zip(states.iter_mut()).enumerate() {
                    *v = f(y * w + x, st, &mut r);
                }
                rays.fetch_add(r, Ordering::Relaxed);
            });
        }
        out
    }
}

impl Integrator for Restir {
    /// Each sample index of the pass is a frame; a render that starts at
    /// sample 0 (or does not continue the last frame) starts without
    /// history.
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        let (w, h) = (film.width, film.height);
        let rays = AtomicU64::new(0);
        let mut guard = self.history.lock().unwrap_or_else(|e| e.into_inner());
        let history = guard.get_or_insert_with(|| History {
            width: w,
            height: h,
            next: u32::MAX,
            surfaces: Vec::new(),
            reservoirs: Vec::new(),
        });
        let mut stats = PassStats::default();
        for s in ctx.first_sample..ctx.first_sample + ctx.spp {
            if ctx.cancel.load(Ordering::Relaxed) {
                stats.cancelled = true;
                break;
            }
            if s == 0 {
                history.next = u32::MAX;
            }
            stats.nonfinite += self.frame(scene, film, ctx, s, history, &rays);
            stats.samples += (w * h) as u64;
        }
        stats.rays = rays.into_inner();
        stats
    }
}

pub struct RestirPlugin;

impl Plugin for RestirPlugin {
    fn name(&self) -> &str {
        NAME
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let d = Restir::default();
        let params = vec![
            max_depth_param(),
            param(
                "candidates",
                ParamKind::Int,
                ParamValue::Int(d.candidates as i64),
                "light-sampler candidates per pixel per frame",
            )
            .range(1.0, MAX_LIGHT_CANDIDATES as f64),
            param(
                "bsdf_candidates",
                ParamKind::Int,
                ParamValue::Int(d.bsdf_candidates as i64),
                "BSDF-sampled candidates per pixel per frame",
            )
            .range(0.0, 1e3),
            param(
                "temporal_cap",
                ParamKind::Float,
                ParamValue::Float(d.temporal_cap as f64),
                "the last frame's reservoir counts at most this many frames (0: no temporal reuse)",
            )
            .range(0.0, 1e6),
            param(
                "spatial_neighbors",
                ParamKind::Int,
                ParamValue::Int(d.spatial_neighbors as i64),
                "neighbours per spatial pass",
            )
            .range(0.0, 64.0),
            param(
                "spatial_iterations",
                ParamKind::Int,
                ParamValue::Int(d.spatial_iterations as i64),
                "spatial passes per frame",
            )
            .range(0.0, 16.0),
            param(
                "radius",
                ParamKind::Float,
                ParamValue::Float(d.radius as f64),
                "pixels within which neighbours are picked",
            )
            .range(1.0, 1e4),
            param(
                "biased",
                ParamKind::Bool,
                ParamValue::Bool(false),
                "Bitterli et al.'s biased combination (cheaper, darker at occluders)",
            ),
            param(
                "visibility_reuse",
                ParamKind::Bool,
                ParamValue::Bool(true),
                "shadow rays for every sample drawn and every target across pixels (false: unshadowed targets, one shadow ray when shading)",
            ),
            param(
                "gi",
                ParamKind::Bool,
                ParamValue::Bool(d.gi),
                "ReSTIR GI: the light of the first bounce (the path's second surface and what it found from there) resampled across pixels too",
            ),
            param(
                "gi_iterations",
                ParamKind::Int,
                ParamValue::Int(d.gi_iterations as i64),
                "spatial passes over the GI reservoirs per frame (spatial_neighbors each)",
            )
            .range(0.0, 16.0),
            param(
                "light_candidates",
                ParamKind::Int,
                ParamValue::Int(d.path.light_candidates as i64),
                "light samples per next-event estimate from the second surface on (path's light_candidates)",
            )
            .range(1.0, MAX_LIGHT_CANDIDATES as f64),
        ];
        let cases = vec![
            Case::new("defaults", Default::default()),
            Case::with("biased", &[("biased", ParamValue::Bool(true))]),
            Case::with("no visibility reuse", &[("visibility_reuse", ParamValue::Bool(false))]),
            Case::with("no gi", &[("gi", ParamValue::Bool(false))]),
            Case::with(
                "no reuse",
                &[
                    ("temporal_cap", ParamValue::Float(0.0)),
                    ("spatial_iterations", ParamValue::Int(0)),
                    ("gi_iterations", ParamValue::Int(0)),
                ],
            ),
        ];
        let entry = Entry::new(
            "ReSTIR DI (Bitterli et al. 2020) and GI (Ouyang et al. 2021): resampled direct light and first-bounce light with spatial (and temporal) reuse, unbiased pairwise MIS; the path tracer for the rest",
            params,
            |p, ctx: &IntegratorContext| {
                let mut r = Restir::new(max_depth(p, ctx));
                r.candidates = p.int("candidates").clamp(1, MAX_LIGHT_CANDIDATES as i64) as u32;
                r.path.light_candidates = p.int("light_candidates").clamp(1, MAX_LIGHT_CANDIDATES as i64) as u32;
                r.bsdf_candidates = p.int("bsdf_candidates").max(0) as u32;
                r.temporal_cap = p.float("temporal_cap") as f32;
                r.spatial_neighbors = p.int("spatial_neighbors").max(0) as u32;
                r.spatial_iterations = p.int("spatial_iterations").max(0) as u32;
                r.radius = p.float("radius") as f32;
                r.biased = p.bool("biased");
                r.visibility_reuse = p.bool("visibility_reuse");
                r.gi = p.bool("gi");
                r.gi_iterations = p.int("gi_iterations").max(0) as u32;
                Ok(Box::new(r) as Box<dyn Integrator>)
            },
        )
        .with_cases(cases);
        r.integrators.register(NAME, entry)
    }
}

caustic_plugin::export_plugin!(RestirPlugin);
