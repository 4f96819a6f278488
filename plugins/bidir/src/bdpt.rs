//! The bidirectional path tracer.
//!
//! Per camera sample: with probability `light_paths`, one light subpath (a
//! light chosen by power, a ray from `sample_le`, its throughput divided
//! by that probability), every vertex of it connected to the camera (t =
//! 1, splatted onto the film) and stored; then the camera subpath, whose
//! every vertex takes the emission it hits (s = 0), a light sample (s = 1,
//! its light chosen by the scene's light sampler there, as the path tracer
//! chooses) and a connection to each stored light vertex (s >= 2).
//!
//! **MIS in O(1) per connection.** The weight of strategy (s, t) of a path
//! is `1 / sum_i (p_i / p_s)^b` (b = 1 balance, 2 power) over the
//! strategies that could have made the path. The sum splits into the
//! strategies with more light vertices and those with more camera vertices,
//! and each half is carried along its subpath as two numbers per vertex
//! (`d_vcm`, `d_vc`, Georgiev 2012 without the merging terms), updated in
//! O(1) per bounce, so a connection costs one evaluation of each end's
//! BSDF both ways. A delta BSDF sets `d_vcm` to 0 (no connection can end
//! there) and a delta light `d_vc` (no camera path can hit it), so
//! strategies that cannot make a path get weight 0. The pdfs that convert
//! between solid angle and area use geometric normals; throughput uses
//! shading normals, with pbrt's correction of the adjoint in importance
//! transport (Veach 1997, section 5.3).
//!
//! Russian roulette is not in the weights: a strategy's estimate divides
//! by its survival probabilities, and any weights that sum to one over the
//! strategies keep the sum unbiased.
//!
//! The camera's importance is the film's: a light path's splat is its
//! estimate for the whole film, divided by the light paths traced
//! (`caustic_core::film`), and the camera's pdf is per unit area of the
//! whole image plane (pbrt's convention), so the camera strategies and
//! light tracing weigh against each other with `light_paths` light paths
//! per camera sample (`mis` has how the weights take it).

use crate::mis::{weight, Emission, Heuristic, MisState};
use caustic_plugin::bxdf::{Bxdf, BxdfFlags, BxdfModel, TransportMode};
use caustic_plugin::film::{Film, Splats};
use caustic_plugin::integrator::{render_pixel_pass, Integrator, PassContext, PassStats, PixelIntegrator};
use caustic_plugin::light::{LightHit, LightModel};
use caustic_plugin::math::{offset_ray_origin, Frame, Ray, Rgb, Vec3, ONE_MINUS_EPSILON};
use caustic_plugin::sampler::layout::{bounce, Slot};
use caustic_plugin::sampler::Sampler;
use caustic_plugin::scene::{Scene, SurfaceHit, NONE};
use smallvec::SmallVec;

#[derive(Clone, Debug)]
pub struct Bdpt {
    pub max_depth: u32,
    pub rr_depth: u32,
    pub mis: Heuristic,
    /// The t = 1 strategies.
    pub light_tracing: bool,
    /// Only these (s, t) strategies (debugging); `None`: all.
    pub only: Option<Vec<(u32, u32)>>,
    /// With `only`: each strategy without its MIS weight.
    pub unweighted: bool,
    /// The probability that a sample traces its light subpath (the light
    /// paths per camera sample, in (0, 1]): the strategies s >= 2 and
    /// light tracing cost that fraction and are that much less likely in
    /// the MIS weights; the light sample and emission hits are always there.
    pub light_paths: f32,
}

/// Light subpaths per camera sample by default: chosen by time x relMSE
/// (docs/bdpt.md, "Light paths per camera sample").
pub const DEFAULT_LIGHT_PATHS: f32 = 0.25;

impl Default for Bdpt {
    fn default() -> Self {
        Bdpt {
            max_depth: 5,
            rr_depth: 3,
            mis: Heuristic::Power,
            light_tracing: true,
            only: None,
            unweighted: false,
            light_paths: DEFAULT_LIGHT_PATHS,
        }
    }
}

impl Bdpt {
    /// The sample dimensions one sample draws from (all below this): for
    /// samplers that hold a sample as a vector (MLT).
    pub fn dimensions(&self) -> u32 {
        dimensions_for(self.max_depth)
    }
}

/// The dimensions the strategies of paths of up to `depth` scattering
/// events draw from (all below this).
pub fn dimensions_for(depth: u32) -> u32 {
    bounce(2 * depth + 2, Slot::LightChoice)
}

/// The strategies one sample evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategies {
    /// Every strategy of every path length (the `bdpt` integrator; its
    /// `debug_strategies` list still applies).
    All,
    /// Only strategy (s, t), with subpaths of exactly the vertices it
    /// joins (s light vertices, t camera vertices) and nothing traced
    /// past them: multiplexed MLT's sample of one path length.
    One(u32, u32),
}

/// Where a sampler that picks one strategy per sample (multiplexed MLT)
/// draws its choice: the emission vertex draws no BSDF lobe.
pub const STRATEGY_DIM: u32 = bounce(EMISSION, Slot::Lobe);

/// `s,t;s,t...` to pairs; empty is `None` (every strategy).
pub fn parse_strategies(text: &str) -> Result<Option<Vec<(u32, u32)>>, String> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    let mut v = Vec::new();
    for pair in text.split(';') {
        let nums: Vec<&str> = pair.split(',').map(str::trim).collect();
        let parsed = match nums.as_slice() {
            [s, t] => s.parse::<u32>().ok().zip(t.parse::<u32>().ok()),
            _ => None,
        };
        match parsed {
            Some((s, t)) if t >= 1 && s + t >= 2 => v.push((s, t)),
            _ => {
                return Err(format!(
                    "'{pair}' is not a strategy: expected two numbers `s,t` with t >= 1 and s + t >= 2"
                ))
            }
        }
    }
    Ok(Some(v))
}

impl Integrator for Bdpt {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        render_pixel_pass(self, scene, film, ctx)
    }

    fn independent_samples(&self) -> bool {
        true
    }
}

impl PixelIntegrator for Bdpt {
    const SPLATS: bool = true;

    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        // Without a film to splat on, light tracing's share is lost; only
        // `li_splat` is called by the pass.
        let w = scene.camera.width;
        let h = scene.camera.height;
        self.li_splat(scene, ray, sampler, rays, &mut Splats::new(w, h, scene.camera.filter))
    }

    fn li_splat(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64, splats: &mut Splats) -> Rgb {
        self.sample(scene, ray, sampler, rays, splats, Strategies::All)
    }
}

impl Bdpt {
    /// One sample of `strategies`: the camera ray's estimate (returned) and
    /// light tracing's splats (into `splats`), each weighted by its MIS
    /// weight over all the strategies of its path length.
    pub fn sample(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut u64,
        splats: &mut Splats,
        strategies: Strategies,
    ) -> Rgb {
        let mut path = LightPath::new();
        let light_walk = match strategies {
            Strategies::All => true,
            Strategies::One(s, _) => s >= 2,
        };
        if light_walk && scene.has_lights() {
            self.light_subpath(scene, sampler, rays, splats, &mut path, strategies);
        }
        if strategies == Strategies::All || matches!(strategies, Strategies::One(_, t) if t >= 2) {
            self.camera_subpath(scene, ray, sampler, rays, &path, strategies)
        } else {
            Rgb::BLACK
        }
    }
}

/// The light subpath of a sample: on the stack up to 8 vertices (depth 8;
/// nothing is allocated per sample below that).
type LightPath<'a> = SmallVec<[LightVertex<'a>; 8]>;

/// Sample dimensions: camera vertex d draws from bounce 2d, the light's
/// emission from bounce 1 and light vertex d from bounce 2d + 3 (disjoint).
fn camera_dim(depth: u32, slot: Slot) -> u32 {
    bounce(2 * depth, slot)
}
fn light_dim(depth: u32, slot: Slot) -> u32 {
    bounce(2 * depth + 3, slot)
}
const EMISSION: u32 = 1;

/// A surface point as both subpaths see it, with its BxDF: made once per
/// vertex, as every connection to the vertex evaluates it (remade per
/// evaluation, texture lookups were 6% of bdpt's time on cornell-box-cg21;
/// made once, 2.5%).
#[derive(Clone, Copy, Debug)]
struct Surface<'a> {
    p: Vec3,
    p_err: Vec3,
    /// Geometric normal; for an opaque surface on the side of the
    /// direction the vertex was reached from (as the path tracer has it).
    ng: Vec3,
    frame: Frame,
    bxdf: Bxdf<'a>,
    flags: BxdfFlags,
}

/// A BSDF evaluated between two world directions.
struct Eval {
    f: Rgb,
    /// pdf of sampling `wi` given `wo`.
    fwd: f32,
    /// pdf of sampling `wo` given `wi`.
    rev: f32,
}

impl<'a> Surface<'a> {
    /// `wo` points back along the ray that reached `hit`.
    #[inline]
    fn new(scene: &'a Scene, hit: &SurfaceHit, wo: Vec3) -> Surface<'a> {
        let sh = scene.shade(hit, wo);
        Surface { p: hit.p, p_err: hit.p_err, ng: sh.ng, frame: sh.frame, bxdf: sh.bxdf, flags: sh.flags }
    }

    /// Connections and light samples can end here (a lobe that is not a delta).
    fn connectible(&self) -> bool {
        !self.flags.specular_only
    }

    /// |cos| of world direction `w` with the geometric normal.
    fn cos_g(&self, w: Vec3) -> f32 {
        self.ng.dot(w).abs()
    }

    /// |cos| with the shading normal.
    fn cos_s(&self, w: Vec3) -> f32 {
        self.frame.z.dot(w).abs()
    }

    /// A ray's origin leaving toward `w`.
    fn origin(&self, w: Vec3) -> Vec3 {
        offset_ray_origin(self.p, self.p_err, if self.ng.dot(w) > 0.0 { self.ng } else { -self.ng })
    }

    /// The BSDF between world directions `wo` (the way the subpath came)
    /// and `wi`, in `mode`; in importance mode with the shading-normal
    /// correction (pbrt-v3 `CorrectShadingNormal`).
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Eval {
        let none = Eval { f: Rgb::BLACK, fwd: 0.0, rev: 0.0 };
        let (co, ci) = (self.ng.dot(wo), self.ng.dot(wi));
        if co == 0.0 || ci == 0.0 {
            return none;
        }
        let allowed = if co * ci > 0.0 { self.flags.reflection } else { self.flags.transmission };
        if !allowed {
            return none;
        }
        let bxdf = &self.bxdf;
        let (lo, li) = (self.frame.to_local(wo), self.frame.to_local(wi));
        let mut f = bxdf.f(lo, li, mode);
        if mode == TransportMode::Importance {
            f *= self.shading_correction(wo, wi);
        }
        Eval { f, fwd: bxdf.pdf(lo, li, mode), rev: bxdf.pdf(li, lo, other(mode)) }
    }

    fn shading_correction(&self, wo: Vec3, wi: Vec3) -> f32 {
        let den = self.cos_g(wo) * self.cos_s(wi);
        if den == 0.0 {
            0.0
        } else {
            self.cos_s(wo) * self.cos_g(wi) / den
        }
    }
}

fn other(mode: TransportMode) -> TransportMode {
    match mode {
        TransportMode::Radiance => TransportMode::Importance,
        TransportMode::Importance => TransportMode::Radiance,
    }
}

/// A stored vertex of the light subpath.
#[derive(Clone, Copy, Debug)]
struct LightVertex<'a> {
    surf: Surface<'a>,
    /// Toward the previous vertex (the way light came).
    wo: Vec3,
    beta: Rgb,
    mis: MisState,
    /// Segments from the light: s = len + 1.
    len: u32,
}

/// What both subpaths carry between vertices.
struct Walk {
    ray: Ray,
    beta: Rgb,
    mis: MisState,
    /// Segments traced so far.
    len: u32,
    /// The emitter a light walk started on is at infinity (no distance
    /// in its first conversion).
    from_infinity: bool,
    eta_scale: f32,
    /// The probability that the sample has a light subpath, as the MIS
    /// weights take it.
    light_paths: f32,
    /// A camera walk's last vertex and shading normal, where a light
    /// sample for what the walk hits next would have been drawn.
    from_p: Vec3,
    from_n: Vec3,
}

impl Bdpt {
    /// The probability that a sample of `strategies` has a light subpath:
    /// a sample of one strategy has the one it needs.
    fn light_paths_for(&self, strategies: Strategies) -> f32 {
        match strategies {
            Strategies::All => self.light_paths,
            Strategies::One(..) => 1.0,
        }
    }

    fn wanted(&self, strategies: Strategies, s: u32, t: u32) -> bool {
        match strategies {
            Strategies::All => self.only.as_ref().is_none_or(|v| v.contains(&(s, t))),
            Strategies::One(a, b) => (a, b) == (s, t),
        }
    }

    /// 1 / (1 + others), or 1 when debugging a strategy unweighted.
    #[inline]
    fn weight(&self, others: f32) -> f32 {
        if self.unweighted {
            1.0
        } else {
            weight(others)
        }
    }

    /// A walk reached `surf` over `dist`.
    fn arrive(&self, w: &mut Walk, surf: &Surface, dist: f32) {
        self.mis.arrive(&mut w.mis, surf.cos_g(w.ray.d), dist, w.len == 1 && w.from_infinity);
    }

    /// Samples the BSDF at `surf` to continue a walk (drawing from the
    /// dimensions `dims` gives); updates the MIS quantities and the
    /// throughput. Russian roulette is [`Self::survive`].
    fn scatter(
        &self,
        w: &mut Walk,
        surf: &Surface,
        mode: TransportMode,
        dims: impl Fn(Slot) -> u32,
        sampler: &mut Sampler,
    ) -> bool {
        let wo = -w.ray.d;
        let bxdf = &surf.bxdf;
        let lo = surf.frame.to_local(wo);
        sampler.set_dimension(dims(Slot::Lobe));
        let uc = sampler.next_1d();
        let u = sampler.next_2d();
        let Some(bs) = bxdf.sample_f(lo, uc, u, mode) else { return false };
        let wi = surf.frame.to_world(bs.wi);
        let (co, ci) = (surf.ng.dot(wo), surf.ng.dot(wi));
        if (bs.wi.z * lo.z > 0.0) != (co * ci > 0.0) || ci == 0.0 || !(bs.pdf > 0.0) {
            return false;
        }
        let rev = if bs.delta { bs.pdf } else { bxdf.pdf(bs.wi, lo, other(mode)) };
        self.mis.scatter(&mut w.mis, surf.cos_g(wi), bs.pdf, rev, bs.delta);
        let mut f = bs.f * (bs.wi.z.abs() / bs.pdf);
        if mode == TransportMode::Importance {
            f *= surf.shading_correction(wo, wi);
        }
        w.beta *= f;
        if !(w.beta.max_component() > 0.0) {
            return false;
        }
        if bs.wi.z * lo.z < 0.0 {
            w.eta_scale *= bs.eta * bs.eta;
        }
        w.ray = Ray::new(surf.origin(wi), wi);
        true
    }

    /// Russian roulette after a vertex's scattering; `rr` the throughput
    /// relative to the walk's start.
    fn survive(&self, depth: u32, rr: f32, beta: &mut Rgb, sampler: &mut Sampler, dim: u32) -> bool {
        if depth + 1 < self.rr_depth || rr >= 1.0 {
            return true;
        }
        let q = (1.0 - rr).max(0.0);
        sampler.set_dimension(dim);
        if sampler.next_1d() < q {
            return false;
        }
        *beta = *beta / (1.0 - q);
        true
    }

    fn light_subpath<'a>(
        &self,
        scene: &'a Scene,
        sampler: &mut Sampler,
        rays: &mut u64,
        splats: &mut Splats,
        path: &mut LightPath<'a>,
        strategies: Strategies,
    ) {
        let light_paths = self.light_paths_for(strategies);
        // Segments the walk may take: its last vertex is light vertex s - 1.
        let max_len = match strategies {
            Strategies::All => self.max_depth,
            Strategies::One(s, _) => (s - 1).min(self.max_depth),
        };
        sampler.set_dimension(bounce(EMISSION, Slot::LightChoice));
        // The light's number also decides whether there is a light
        // subpath: below `light_paths`, rescaled to choose the light.
        let mut u_light = sampler.next_1d();
        if light_paths < 1.0 {
            if u_light >= light_paths {
                return;
            }
            u_light = (u_light / light_paths).min(ONE_MINUS_EPSILON);
        }
        let Some((li, pmf)) = scene.emission_sampler.sample(u_light) else { return };
        let u_pos = sampler.next_2d();
        sampler.set_dimension(bounce(EMISSION, Slot::Bsdf));
        let u_dir = sampler.next_2d();
        let light = &scene.lights[li];
        let Some(e) = light.sample_le(u_pos, u_dir, &scene.sphere) else { return };
        let flags = light.flags();
        let emission_pdf = light_paths * pmf * e.pdf_pos * e.pdf_dir;
        if !(emission_pdf > 0.0) || e.radiance.is_black() {
            return;
        }
        // The emission's cosine (a point light's and a light at infinity's is 1).
        let cos_light = if e.n == Vec3::ZERO || flags.infinite { 1.0 } else { e.n.dot(e.w).abs() };
        let beta0 = e.radiance * (cos_light / emission_pdf);
        let mis = self.mis.light_start(
            &Emission {
                pmf,
                pdf_pos: e.pdf_pos,
                pdf_dir: e.pdf_dir,
                cos: cos_light,
                delta: flags.delta,
                infinite: flags.infinite,
            },
            light_paths,
        );
        let origin = if e.n == Vec3::ZERO || flags.infinite { e.p } else { offset_ray_origin(e.p, e.p_err, e.n) };
        let mut w = Walk {
            ray: Ray::new(origin, e.w),
            beta: beta0,
            mis,
            len: 0,
            from_infinity: flags.infinite,
            eta_scale: 1.0,
            light_paths,
            from_p: Vec3::ZERO,
            from_n: Vec3::ZERO,
        };
        let scale0 = beta0.max_component();
        for depth in 0..self.max_depth {
            *rays += 1;
            let Some(hit) = scene.intersect(&w.ray) else { return };
            w.len += 1;
            let surf = Surface::new(scene, &hit, -w.ray.d);
            let dist = hit.t * w.ray.d.length();
            self.arrive(&mut w, &surf, dist);
            if w.len == 1 {
                // A light sample at this vertex would choose the light with
                // the light sampler; the walk chose it by power.
                let direct = scene.light_sampler.pmf(surf.p, surf.frame.z, li);
                self.mis.light_choice(&mut w.mis, direct / pmf);
            }
            if surf.connectible() {
                let v = LightVertex { surf, wo: -w.ray.d, beta: w.beta, mis: w.mis, len: w.len };
                if self.light_tracing && self.wanted(strategies, w.len + 1, 1) {
                    sampler.set_dimension(light_dim(depth, Slot::Light));
                    self.connect_to_camera(scene, &v, sampler.next_2d(), rays, splats);
                }
                path.push(v);
            }
            if w.len >= max_len {
                return;
            }
            if !self.scatter(&mut w, &surf, TransportMode::Importance, |s| light_dim(depth, s), sampler) {
                return;
            }
            let rr = w.beta.max_component() / scale0;
            if !self.survive(depth, rr, &mut w.beta, sampler, light_dim(depth, Slot::Roulette)) {
                return;
            }
        }
    }

    /// t = 1: light vertex `v` seen by the camera, splatted where it lands.
    fn connect_to_camera(&self, scene: &Scene, v: &LightVertex, u: [f32; 2], rays: &mut u64, splats: &mut Splats) {
        let cam = &scene.camera;
        let Some(cs) = cam.sample_wi(v.surf.p, u) else { return };
        let e = v.surf.eval(v.wo, cs.wi, TransportMode::Importance);
        if e.f.is_black() {
            return;
        }
        // The camera's pdf of making this vertex, per unit area there.
        let camera_pdf_a = cs.pdf_dir * v.surf.cos_g(cs.wi) / (cs.dist * cs.dist);
        let others = self.mis.to_camera(&v.mis, camera_pdf_a, e.rev);
        let l = v.beta * e.f * (v.surf.cos_s(cs.wi) * cs.we / cs.pdf) * self.weight(others);
        if l.is_black() {
            return;
        }
        let o = v.surf.origin(cs.wi);
        let to = cs.p - o;
        let len = to.length();
        *rays += 1;
        if len > 0.0 && !scene.occluded(&Ray { o, d: to / len, t_max: len }) {
            splats.add(cs.raster, l);
        }
    }

    fn camera_subpath(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut u64,
        path: &[LightVertex],
        strategies: Strategies,
    ) -> Rgb {
        // Segments the walk may take: its last vertex is camera vertex t - 1.
        let max_len = match strategies {
            Strategies::All => u32::MAX,
            Strategies::One(_, t) => t - 1,
        };
        let (_, cam_pdf) = scene.camera.pdf_we(ray.o, ray.d);
        // The t = 1 strategies against this camera sample (none off the film,
        // where light tracing cannot land, or without light tracing).
        let mis = self.mis.camera_start(cam_pdf, self.light_tracing);
        let light_paths = self.light_paths_for(strategies);
        let mut w = Walk {
            ray,
            beta: Rgb::WHITE,
            mis,
            len: 0,
            from_infinity: false,
            eta_scale: 1.0,
            light_paths,
            from_p: Vec3::ZERO,
            from_n: Vec3::ZERO,
        };
        let mut l = Rgb::BLACK;
        for depth in 0.. {
            *rays += 1;
            let Some(hit) = scene.intersect(&w.ray) else {
                l += w.beta * self.escaped(scene, &w, strategies);
                break;
            };
            w.len += 1;
            let surf = Surface::new(scene, &hit, -w.ray.d);
            let dist = hit.t * w.ray.d.length();
            self.arrive(&mut w, &surf, dist);
            if hit.light != NONE && self.wanted(strategies, 0, w.len + 1) {
                l += w.beta * self.emitted(scene, &w, &hit);
            }
            if w.len > self.max_depth {
                break;
            }
            if surf.connectible() {
                if self.wanted(strategies, 1, w.len + 1) {
                    l += w.beta * self.light_sample(scene, &w, &surf, depth, sampler, rays);
                }
                for v in path {
                    if w.len + v.len <= self.max_depth && self.wanted(strategies, v.len + 1, w.len + 1) {
                        l += self.connect(scene, &w, &surf, v, rays);
                    }
                }
            }
            if w.len >= max_len {
                break;
            }
            (w.from_p, w.from_n) = (surf.p, surf.frame.z);
            if !self.scatter(&mut w, &surf, TransportMode::Radiance, |s| camera_dim(depth, s), sampler) {
                break;
            }
            let rr = w.beta.max_component() * w.eta_scale;
            if !self.survive(depth, rr, &mut w.beta, sampler, camera_dim(depth, Slot::Roulette)) {
                break;
            }
        }
        l
    }

    /// s = 0 at an emitting surface.
    fn emitted(&self, scene: &Scene, w: &Walk, hit: &SurfaceHit) -> Rgb {
        let light = &scene.lights[hit.light as usize];
        let at = LightHit::Surface { p: hit.p };
        let le = light.radiance(&at, -w.ray.d);
        if le.is_black() || w.len == 1 {
            return le;
        }
        let pmf = scene.emission_sampler.pmf(hit.light as usize);
        let direct = scene.light_sampler.pmf(w.from_p, w.from_n, hit.light as usize);
        let (pdf_pos, pdf_dir) = light.pdf_le(&at, hit.ng, -w.ray.d, &scene.sphere);
        le * self.weight(self.mis.emitted(&w.mis, direct * pdf_pos, w.light_paths * pmf * pdf_pos * pdf_dir))
    }

    /// s = 0 for a walk that left the scene: the lights at infinity.
    fn escaped(&self, scene: &Scene, w: &Walk, strategies: Strategies) -> Rgb {
        let mut l = Rgb::BLACK;
        // The walk's segment that escaped would be segment len + 1.
        let len = w.len + 1;
        if len > self.max_depth + 1 || !self.wanted(strategies, 0, len + 1) {
            return l;
        }
        for &i in &scene.infinite_lights {
            let light = &scene.lights[i as usize];
            let at = LightHit::Infinite { dir: w.ray.d };
            let le = light.radiance(&at, -w.ray.d);
            if le.is_black() {
                continue;
            }
            if len == 1 {
                l += le;
                continue;
            }
            let pmf = scene.emission_sampler.pmf(i as usize);
            let direct = scene.light_sampler.pmf(w.from_p, w.from_n, i as usize) * light.pdf_li(w.ray.o, &at);
            let (pdf_pos, pdf_dir) = light.pdf_le(&at, Vec3::ZERO, -w.ray.d, &scene.sphere);
            l += le * self.weight(self.mis.emitted(&w.mis, direct, w.light_paths * pmf * pdf_pos * pdf_dir));
        }
        l
    }

    /// s = 1: a light sample at the camera vertex `surf`.
    fn light_sample(
        &self,
        scene: &Scene,
        w: &Walk,
        surf: &Surface,
        depth: u32,
        sampler: &mut Sampler,
        rays: &mut u64,
    ) -> Rgb {
        sampler.set_dimension(camera_dim(depth, Slot::LightChoice));
        let Some((li, pmf)) = scene.light_sampler.sample(surf.p, surf.frame.z, sampler.next_1d()) else {
            return Rgb::BLACK;
        };
        let u = sampler.next_2d();
        let light = &scene.lights[li];
        let Some(ls) = light.sample_li(surf.p, u, &scene.sphere) else { return Rgb::BLACK };
        let wo = -w.ray.d;
        let e = surf.eval(wo, ls.wi, TransportMode::Radiance);
        if e.f.is_black() || !(ls.pdf > 0.0) {
            return Rgb::BLACK;
        }
        let flags = light.flags();
        let direct = pmf * ls.pdf;
        // BSDF sampling (s = 0) could have found it unless it is a delta.
        let bsdf = if flags.delta { 0.0 } else { e.fwd };
        // The light's emission making this vertex (s = 2 and beyond).
        let emit_dir = |w: Vec3| {
            let at = if ls.infinite { LightHit::Infinite { dir: ls.wi } } else { LightHit::Surface { p: ls.p } };
            let (pos, dir) = light.pdf_le(&at, ls.n, w, &scene.sphere);
            (pos, if flags.delta && dir == 0.0 { 1.0 } else { dir })
        };
        let cos_here = surf.cos_g(ls.wi);
        let ratio = if ls.infinite {
            let (pdf_pos, pdf_dir) = emit_dir(-ls.wi);
            // Emission needs its direction pdf to make the path at all.
            if pdf_dir > 0.0 {
                pdf_pos * cos_here
            } else {
                0.0
            }
        } else {
            let (_, pdf_dir) = emit_dir(-ls.wi);
            pdf_dir * cos_here / (ls.dist * ls.dist)
        };
        // The emission would have chosen the light by power.
        let choice = scene.emission_sampler.pmf(li) / pmf;
        let others = self.mis.light_sample(&w.mis, bsdf, direct, w.light_paths * choice * ratio, e.rev);
        let contrib = e.f * ls.radiance * (surf.cos_s(ls.wi) / direct) * self.weight(others);
        if contrib.is_black() {
            return Rgb::BLACK;
        }
        let origin = surf.origin(ls.wi);
        let Some(shadow) = ls.shadow_ray(origin) else { return Rgb::BLACK };
        *rays += 1;
        if scene.occluded_toward(&shadow, light) {
            return Rgb::BLACK;
        }
        contrib
    }

    /// s >= 2, t >= 2: camera vertex `surf` joined to light vertex `v`.
    fn connect(&self, scene: &Scene, w: &Walk, surf: &Surface, v: &LightVertex, rays: &mut u64) -> Rgb {
        let d = v.surf.p - surf.p;
        let dist2 = d.length_squared();
        if !(dist2 > 0.0) {
            return Rgb::BLACK;
        }
        let dist = dist2.sqrt();
        let dir = d / dist;
        let ec = surf.eval(-w.ray.d, dir, TransportMode::Radiance);
        if ec.f.is_black() {
            return Rgb::BLACK;
        }
        let el = v.surf.eval(v.wo, -dir, TransportMode::Importance);
        if el.f.is_black() {
            return Rgb::BLACK;
        }
        let g = surf.cos_s(dir) * v.surf.cos_s(dir) / dist2;
        let camera_pdf_a = ec.fwd * v.surf.cos_g(dir) / dist2;
        let light_pdf_a = el.fwd * surf.cos_g(dir) / dist2;
        let others = self.mis.connect(&w.mis, &v.mis, camera_pdf_a, light_pdf_a, ec.rev, el.rev);
        let contrib = w.beta * ec.f * el.f * v.beta * (g * self.weight(others));
        if contrib.is_black() {
            return Rgb::BLACK;
        }
        let o = surf.origin(dir);
        let to = v.surf.origin(-dir) - o;
        let len = to.length();
        *rays += 1;
        if !(len > 0.0) || scene.occluded(&Ray { o, d: to / len, t_max: len }) {
            return Rgb::BLACK;
        }
        contrib
    }
}
