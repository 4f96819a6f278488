//! The MIS path tracer: next-event estimation and BSDF sampling combined
//! with the power heuristic (Veach 1997), Russian roulette, and a switch to
//! use either strategy alone (for the MIS comparison figure).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `max_depth` | -1 | scattering events: 0 shows emitters seen directly, 1 adds direct light; -1 takes the scene's render setting (else 5); caustic's N is Mitsuba's `max_depth` N + 1 |
//! | `strategy` | `mis` | `mis`, `light` (light sampling only) or `bsdf` (BSDF sampling only) |
//! | `rr_depth` | 5 | scattering events before Russian roulette may end a path ([`RR_DEPTH`](super::RR_DEPTH)) |
//! | `light_candidates` | 1 | light samples per next-event estimate; above 1, one is kept by resampled importance sampling on its unshadowed contribution and traced (`PathIntegrator::next_event`) |
//!
//! Emitters are handled through [`LightModel`] alone (area lights where a
//! ray hits an emitting triangle, lights at infinity where it escapes), so
//! a plugin's light is sampled and weighted like a built-in.

use super::{max_depth, max_depth_param, render_pixel_pass, BuiltinIntegrator, Integrator, IntegratorContext, PassContext, PassStats, PixelIntegrator};
use crate::bxdf::{Bxdf, BxdfFlags, BxdfModel, TransportMode};
use crate::error::{suggest, Error, ErrorKind};
use crate::film::Film;
use crate::light::{LightHit, LightModel};
use crate::math::{offset_ray_origin, power_heuristic, Frame, Ray, Rgb, Vec3, ONE_MINUS_EPSILON};
use crate::sampler::layout::{bounce, Slot};
use crate::sampler::Sampler;
use crate::registry::{param, Case, CheckedParams, Conformance, ParamKind, ParamSpec, ParamValue};
use crate::scene::{Scene, SurfaceHit, NONE};
use crate::shading::Shading;
use crate::Result;

const STRATEGIES: [&str; 3] = ["mis", "light", "bsdf"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    Mis,
    Light,
    Bsdf,
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Strategy, String> {
        match s {
            "mis" => Ok(Strategy::Mis),
            "light" => Ok(Strategy::Light),
            "bsdf" => Ok(Strategy::Bsdf),
            o => Err(format!("unknown strategy '{o}': expected mis, light or bsdf{}", suggest(o, STRATEGIES))),
        }
    }
}

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: u32,
    pub strategy: Strategy,
    pub rr_depth: u32,
    /// Whether the path counts direct light at its first surface. An
    /// integrator that estimates that light itself (ReSTIR DI) turns it
    /// off and adds the rest: emitters seen directly, light through a
    /// delta lobe of the first surface, and everything after the second
    /// vertex. Off, there is no light sampling at the first hit, and an
    /// emitter reached from it by a non-delta BSDF sample counts 0.
    pub direct_at_first_hit: bool,
    /// Light samples per next-event estimate (1..=[`MAX_LIGHT_CANDIDATES`]);
    /// above 1, one is kept by resampled importance sampling and traced
    /// (`PathIntegrator::next_event`).
    pub light_candidates: u32,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        PathIntegrator {
            max_depth: 5,
            strategy: Strategy::Mis,
            rr_depth: super::RR_DEPTH,
            direct_at_first_hit: true,
            light_candidates: 1,
        }
    }
}

impl Integrator for PathIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        render_pixel_pass(self, scene, film, ctx)
    }

    fn independent_samples(&self) -> bool {
        true
    }
}

impl BuiltinIntegrator for PathIntegrator {
    const NAME: &'static str = "path";
    const DOC: &'static str = "MIS path tracer: next-event estimation and BSDF sampling, power heuristic, Russian roulette";

    fn params() -> Vec<ParamSpec> {
        vec![
            max_depth_param(),
            param("strategy", ParamKind::String, ParamValue::String("mis".into()), "mis, light (light sampling only) or bsdf (BSDF sampling only)")
                .choices(&STRATEGIES),
            param("rr_depth", ParamKind::Int, ParamValue::Int(super::RR_DEPTH as i64), "scattering events before Russian roulette may end a path").range(0.0, 1e4),
            param(
                "light_candidates",
                ParamKind::Int,
                ParamValue::Int(1),
                "light samples per next-event estimate; above 1, one is kept by resampled importance sampling on its unshadowed contribution and traced",
            )
            .range(1.0, MAX_LIGHT_CANDIDATES as f64),
        ]
    }

    fn conformance() -> Conformance {
        let strategies = STRATEGIES.iter().map(|s| Case::with(format!("strategy={s}"), &[("strategy", ParamValue::String(s.to_string()))]));
        let ris = Case::with("light_candidates=8", &[("light_candidates", ParamValue::Int(8))]);
        Conformance::Cases(std::iter::once(Case::new("defaults", Default::default())).chain(strategies).chain([ris]).collect())
    }

    fn build(p: &CheckedParams, ctx: &IntegratorContext) -> Result<PathIntegrator> {
        let strategy = p.string("strategy").parse::<Strategy>().map_err(|e| Error::new(ErrorKind::BadValue, e))?;
        let max_depth = max_depth(p, ctx);
        Ok(PathIntegrator {
            max_depth,
            strategy,
            rr_depth: p.int("rr_depth").max(0) as u32,
            direct_at_first_hit: true,
            light_candidates: p.int("light_candidates").clamp(1, MAX_LIGHT_CANDIDATES as i64) as u32,
        })
    }
}

impl PathIntegrator {
    /// Emission reached at `at` of light `index` (seen directly, or by BSDF
    /// sampling from `prev_p`), and its MIS weight against light sampling
    /// where light sampling could have made the same path. The light's
    /// solid-angle pdf is only needed for the weight, so it is computed
    /// there.
    #[inline]
    fn emission(&self, scene: &Scene, index: u32, at: &LightHit, w: Vec3, prev: &Previous) -> Option<(Rgb, f32)> {
        let light = &scene.lights[index as usize];
        let le = light.radiance(at, w);
        if le.is_black() {
            return None;
        }
        let weight = if prev.depth == 0 || prev.delta {
            1.0
        } else if prev.depth == 1 && !self.direct_at_first_hit {
            0.0
        } else {
            match self.strategy {
                Strategy::Bsdf => 1.0,
                Strategy::Light => 0.0,
                Strategy::Mis => power_heuristic(prev.pdf, scene.light_sampler.pmf(prev.p, prev.n, index as usize) * light.pdf_li(prev.p, at)),
            }
        };
        Some((le, weight))
    }
}

/// A scattering vertex as next-event estimation sees it.
struct Vertex<'a> {
    hit: &'a SurfaceHit,
    bxdf: &'a Bxdf<'a>,
    flags: BxdfFlags,
    ng: Vec3,
    frame: Frame,
    /// Toward the last vertex, local.
    wo: Vec3,
    cos_go: f32,
}

impl Vertex<'_> {
    /// f toward the world direction `wi` (local `wl`); the geometric
    /// normal decides reflection versus transmission, so shading normals
    /// cannot leak light through a surface.
    #[inline]
    fn f(&self, wi: Vec3, wl: Vec3) -> Rgb {
        let cos_gi = self.ng.dot(wi);
        let allowed = if cos_gi * self.cos_go > 0.0 { self.flags.reflection } else { self.flags.transmission };
        if allowed && cos_gi != 0.0 {
            self.bxdf.f(self.wo, wl, TransportMode::Radiance)
        } else {
            Rgb::BLACK
        }
    }
}

/// Offsets of candidates 1, 2, ... of a resampled next-event estimate
/// from the first one's 2D number: the R2 sequence (Roberts 2018), so the
/// shifted points stay apart. A toroidal shift keeps each candidate's
/// number uniform and stratified across the pixel's samples.
const R2: [f32; 2] = [0.754_877_7, 0.569_840_3];

/// The numbers of `choices.len()` resampled light candidates at the vertex
/// after `depth` scattering events (`path`'s `light_candidates`, and
/// ReSTIR's at the first surface): choice j is (j + u) / m for the
/// bounce's first light number u, stratified within the estimate and each
/// uniform (so each candidate's pdf is the light sampler's), for one
/// descent of the light sampler ([`LightSampler::sample_many`]); point j
/// is the bounce's light-choice and second light numbers shifted by j
/// times [`R2`] on the torus.
///
/// [`LightSampler::sample_many`]: crate::light_sampler::LightSampler::sample_many
pub fn light_candidate_numbers(sampler: &mut Sampler, depth: u32, choices: &mut [f32], points: &mut [[f32; 2]]) {
    assert_eq!(choices.len(), points.len(), "a point per choice");
    sampler.set_dimension(bounce(depth, Slot::Light));
    let [uc, u1] = sampler.next_2d();
    sampler.set_dimension(bounce(depth, Slot::LightChoice));
    let u0 = sampler.next_1d();
    let m = choices.len() as f32;
    for (j, (c, p)) in choices.iter_mut().zip(points.iter_mut()).enumerate() {
        *c = ((j as f32 + uc) / m).min(ONE_MINUS_EPSILON);
        let shift = |u: f32, r: f32| {
            let x = u + (j as f32 * r).fract();
            (if x >= 1.0 { x - 1.0 } else { x }).min(ONE_MINUS_EPSILON)
        };
        *p = [shift(u0, R2[0]), shift(u1, R2[1])];
    }
}

/// Dimension of the number that picks among resampled candidates at the
/// vertex after `depth` events: far past the stratified ones (hashed
/// independent values), as `layout::MEDIUM_STREAM`.
const RIS_PICK: u32 = (1 << 30) + (1 << 20);

/// Most light candidates per next-event estimate.
pub const MAX_LIGHT_CANDIDATES: u32 = 32;

/// What emission weighting needs of the vertex the ray left.
struct Previous {
    depth: u32,
    delta: bool,
    pdf: f32,
    p: Vec3,
    /// Its shading normal, as the light sampler saw it there.
    n: Vec3,
}

/// What a path did at its first surface, for an integrator that estimates
/// that surface's direct light itself and would otherwise trace the same
/// rays again (ReSTIR: the surface, and the BSDF sample as a candidate).
#[derive(Clone, Copy, Debug, Default)]
pub struct FirstBounce {
    /// The camera ray's hit.
    pub hit: Option<SurfaceHit>,
    /// The BSDF sample the path left that hit by: world direction, pdf and
    /// whether a delta lobe made it; `None` when it drew none, or one that
    /// failed the side test (shading against geometric normal).
    pub sample: Option<(Vec3, f32, bool)>,
    /// Where that sample's ray went (`Some(None)`: it escaped); `None`
    /// when the path ended before tracing it.
    pub next: Option<Option<SurfaceHit>>,
    /// Set by the caller: also split the path's radiance at its second
    /// surface (`before`, `survival`, `suffix`), for an integrator that
    /// reuses the path's suffix at other pixels (ReSTIR GI). The suffix's
    /// Russian roulette then looks at the suffix's own throughput, so that
    /// what it finds depends on the second surface and its random numbers
    /// alone, not on the first bounce.
    pub track_suffix: bool,
    /// The radiance found before the first BSDF sample (emission of the
    /// first surface, and its next-event estimate where that is on).
    pub before: Rgb,
    /// The probability that roulette let the path past its first bounce.
    pub survival: f32,
    /// The radiance the path found from its second surface on, as seen
    /// from the first (no first-bounce throughput in it): the emission
    /// its weights count there and everything scattered from there. The
    /// path's radiance is `before` plus the first bounce's throughput
    /// (f·|cos| / (pdf · survival)) times `suffix`, up to rounding.
    pub suffix: Rgb,
}

impl PixelIntegrator for PathIntegrator {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        self.walk(scene, ray, None, sampler, rays, None)
    }

    const FIRST_HIT: bool = true;

    fn li_from(&self, scene: &Scene, ray: Ray, hit: Option<SurfaceHit>, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        self.walk(scene, ray, Some(hit), sampler, rays, None)
    }
}

impl PathIntegrator {
    /// [`PixelIntegrator::li`], recording what the path did at its first
    /// surface into `first`.
    #[inline]
    pub fn li_observed(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        rays: &mut u64,
        first: Option<&mut FirstBounce>,
    ) -> Rgb {
        self.walk(scene, ray, None, sampler, rays, first)
    }

    /// The path from `ray`; `traced` is its closest hit where the caller
    /// traced it already.
    #[inline]
    fn walk(
        &self,
        scene: &Scene,
        mut ray: Ray,
        mut traced: Option<Option<SurfaceHit>>,
        sampler: &mut Sampler,
        rays: &mut u64,
        mut first: Option<&mut FirstBounce>,
    ) -> Rgb {
        let mode = TransportMode::Radiance;
        let sample_lights = scene.has_lights() && self.strategy != Strategy::Bsdf;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut depth = 0u32;
        let mut prev_delta = true;
        let mut prev_pdf = 0.0f32;
        let mut prev_p = ray.o;
        let mut prev_n = Vec3::ZERO;
        let mut eta_scale = 1.0f32;
        // The suffix from the second surface on (FirstBounce::track_suffix).
        let track = first.as_ref().is_some_and(|f| f.track_suffix);
        let (mut beta_s, mut l_s, mut eta_s) = (Rgb::WHITE, Rgb::BLACK, 1.0f32);
        loop {
            *rays += 1;
            let hit = traced.take().unwrap_or_else(|| scene.intersect(&ray));
            if let Some(f) = first.as_deref_mut() {
                match depth {
                    0 => f.hit = hit,
                    1 => f.next = Some(hit),
                    _ => {}
                }
            }
            let prev = Previous { depth, delta: prev_delta, pdf: prev_pdf, p: prev_p, n: prev_n };
            match &hit {
                Some(h) if h.light != NONE => {
                    if let Some((le, w)) = self.emission(scene, h.light, &LightHit::Surface { p: h.p }, -ray.d, &prev) {
                        l += beta * le * w;
                        if track && depth >= 1 {
                            l_s += beta_s * le * w;
                        }
                    }
                }
                Some(_) => {}
                None => {
                    for &i in &scene.infinite_lights {
                        if let Some((le, w)) = self.emission(scene, i, &LightHit::Infinite { dir: ray.d }, -ray.d, &prev) {
                            l += beta * le * w;
                            if track && depth >= 1 {
                                l_s += beta_s * le * w;
                            }
                        }
                    }
                }
            }
            let Some(hit) = hit else { break };
            // A null surface is no scattering event: the ray goes on.
            if scene.null_surfaces && scene.is_null(&hit) {
                match scene.continue_ray(&ray, &hit) {
                    Some(r) => {
                        ray = r;
                        continue;
                    }
                    None => break,
                }
            }
            let wo_w = -ray.d;
            if depth >= self.max_depth {
                break;
            }

            // `ref`: the BxDF stays where `shade` made it (Scene::shade).
            let Shading { ref bxdf, flags, ng, frame } = scene.shade(&hit, wo_w);
            let ns = frame.z;
            let wo = frame.to_local(wo_w);
            let cos_go = ng.dot(wo_w);

            // Each draw has a fixed dimension per bounce, whether or not
            // this path made the draws before it (sampler::layout).
            if sample_lights && !flags.specular_only && (depth > 0 || self.direct_at_first_hit) {
                let v = Vertex { hit: &hit, bxdf, flags, ng, frame, wo, cos_go };
                if let Some((f, le, scale)) = self.next_event(scene, sampler, depth, &v, rays) {
                    l += beta * f * le * scale;
                    if track && depth >= 1 {
                        l_s += beta_s * f * le * scale;
                    }
                }
            }

            let Some(bs) = super::sample_bsdf(bxdf, wo, sampler, depth, mode) else { break };
            let wi_w = frame.to_world(bs.wi);
            let cos_gi = ng.dot(wi_w);
            // Reject samples whose side disagrees between shading and
            // geometric normal.
            if (bs.wi.z * wo.z > 0.0) != (cos_gi * cos_go > 0.0) || cos_gi == 0.0 {
                break;
            }
            if depth == 0 {
                if let Some(f) = first.as_deref_mut() {
                    f.sample = Some((wi_w, bs.pdf, bs.delta));
                    f.before = l;
                }
            }
            beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
            if track && depth >= 1 {
                beta_s *= bs.f * (bs.wi.z.abs() / bs.pdf);
            }
            if !(beta.max_component() > 0.0) {
                break;
            }
            if bs.wi.z * wo.z < 0.0 {
                eta_scale *= bs.eta * bs.eta;
                if track && depth >= 1 {
                    eta_s *= bs.eta * bs.eta;
                }
            }
            prev_delta = bs.delta;
            prev_pdf = bs.pdf;
            prev_p = hit.p;
            prev_n = ns;
            ray = Ray::new(offset_ray_origin(hit.p, hit.p_err, if cos_gi > 0.0 { ng } else { -ng }), wi_w);
            depth += 1;

            // Russian roulette (pbrt-v4): unbiased, the survivors carry 1/(1-q).
            let mut survival = 1.0;
            if depth >= self.rr_depth {
                let in_suffix = track && depth >= 2;
                let rr = if in_suffix { beta_s.max_component() * eta_s } else { beta.max_component() * eta_scale };
                if rr < 1.0 {
                    let q = (1.0 - rr).max(0.0);
                    // depth was just incremented: this is the vertex's roulette.
                    sampler.set_dimension(bounce(depth - 1, Slot::Roulette));
                    if sampler.next_1d() < q {
                        break;
                    }
                    beta = beta / (1.0 - q);
                    if in_suffix {
                        beta_s = beta_s / (1.0 - q);
                    }
                    survival = 1.0 - q;
                }
            }
            if depth == 1 {
                if let Some(f) = first.as_deref_mut() {
                    f.survival = survival;
                }
            }
        }
        if track {
            if let Some(f) = first {
                f.suffix = l_s;
            }
        }
        l
    }

    /// Next-event estimation at vertex `v` (after `depth` events): the
    /// light it receives through one shadow ray, MIS-weighted against BSDF
    /// sampling, without the path's throughput, as f, L and the factor
    /// their product takes; `None` where it is 0. One light sample, or with
    /// `light_candidates` M > 1, resampled importance sampling (Talbot
    /// 2005): M samples from the light sampler, one kept with probability
    /// proportional to p̂/p (p̂ the luminance of its unshadowed f·L·|cos|,
    /// p its light-sampling density), weighted (1/M)·Σ p̂/p / p̂(kept) and
    /// traced. That estimates the integral of the light side's MIS weight
    /// times f·L·|cos|·V without bias, whatever the weight, so the BSDF
    /// side's weight (`emission`) stays the power heuristic against the
    /// light sampler's density: the two still sum to one.
    #[inline]
    fn next_event(&self, scene: &Scene, sampler: &mut Sampler, depth: u32, v: &Vertex, rays: &mut u64) -> Option<(Rgb, Rgb, f32)> {
        let p = v.hit.p;
        let m = self.light_candidates.clamp(1, MAX_LIGHT_CANDIDATES) as usize;
        let (li, pmf, ls, f, weight) = if m == 1 {
            let (li, pmf, u) = super::choose_light(scene, sampler, depth, p, v.frame.z)?;
            let ls = scene.lights[li].sample_li(p, u, &scene.sphere)?;
            let f = v.f(ls.wi, v.frame.to_local(ls.wi));
            (li, pmf, ls, f, 1.0)
        } else {
            // The choices stratified by one number, answered in one
            // descent of a light BVH; the points by the 2D number shifted.
            let mut us = [0.0f32; MAX_LIGHT_CANDIDATES as usize];
            let mut points = [[0.0f32; 2]; MAX_LIGHT_CANDIDATES as usize];
            light_candidate_numbers(sampler, depth, &mut us[..m], &mut points[..m]);
            let mut picks = [None; MAX_LIGHT_CANDIDATES as usize];
            scene.light_sampler.sample_many(p, v.frame.z, &us[..m], &mut picks[..m]);
            sampler.set_dimension(RIS_PICK + depth);
            let mut u_pick = sampler.next_1d();
            let (mut kept, mut w_sum) = (None, 0.0f32);
            for (j, pick) in picks[..m].iter().enumerate() {
                let Some((li, pmf)) = *pick else { continue };
                let Some(ls) = scene.lights[li].sample_li(p, points[j], &scene.sphere) else { continue };
                let wl = v.frame.to_local(ls.wi);
                let f = v.f(ls.wi, wl);
                let p_hat = (f * ls.radiance).luminance() * wl.z.abs();
                let w = p_hat / (pmf * ls.pdf);
                if !(w > 0.0) || !w.is_finite() {
                    continue;
                }
                w_sum += w;
                // One number picks the reservoir's sample in a single
                // pass: keep the new one with probability w / Σw, and
                // rescale the number into what is left.
                let q = w / w_sum;
                if u_pick < q {
                    u_pick = (u_pick / q).min(ONE_MINUS_EPSILON);
                    kept = Some((li, pmf, ls, f, p_hat));
                } else {
                    u_pick = ((u_pick - q) / (1.0 - q)).min(ONE_MINUS_EPSILON);
                }
            }
            let (li, pmf, ls, f, p_hat) = kept?;
            // f·L·|cos| / (pmf·pdf) · weight is the RIS estimate.
            let p_hat = p_hat.max(f32::MIN_POSITIVE);
            (li, pmf, ls, f, w_sum / m as f32 * (pmf * ls.pdf) / p_hat)
        };
        if f.is_black() {
            return None;
        }
        let light = &scene.lights[li];
        let cos_gi = v.ng.dot(ls.wi);
        let origin = offset_ray_origin(p, v.hit.p_err, if cos_gi > 0.0 { v.ng } else { -v.ng });
        *rays += 1;
        if ls.shadow_ray(origin).is_none_or(|shadow| scene.occluded_toward(&shadow, light)) {
            return None;
        }
        let light_pdf = pmf * ls.pdf;
        let wl = v.frame.to_local(ls.wi);
        let mis = match self.strategy {
            Strategy::Mis if !light.flags().delta => power_heuristic(light_pdf, v.bxdf.pdf(v.wo, wl, TransportMode::Radiance)),
            _ => 1.0,
        };
        Some((f, ls.radiance, wl.z.abs() * mis * weight / light_pdf))
    }
}
