//! The volumetric path tracer: `path` with participating media between
//! the surfaces (pbrt-v4's `VolPathIntegrator`, Mitsuba 3's `volpath`).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `max_depth` | -1 | scattering events, at surfaces and in media alike (the same meaning as `path`'s); -1 takes the scene's render setting (else 5) |
//! | `rr_depth` | 5 | scattering events before Russian roulette may end a path ([`RR_DEPTH`](super::RR_DEPTH)) |
//!
//! **Free flight.** In a medium the ray's next collision is drawn by delta
//! tracking over the medium's majorant ([`Medium::sample_t_maj`]); at a
//! collision the hero channel's coefficients choose a real collision (a
//! scattering vertex weighted by the albedo: light sampling and a
//! phase-function sample; Russian roulette ends paths) or a null collision
//! (the walk goes on). A homogeneous medium's
//! majorant is its extinction, so it never makes a null collision.
//!
//! **Chromatic media** are sampled with one hero channel per camera path
//! (uniformly chosen), and every channel's estimate is weighted by the
//! balance heuristic over the three channels' sampling densities: the
//! spectral MIS of Wilkie et al. 2014 / Miller et al. 2019 in pbrt-v4's
//! form, with `r_u` / `r_l` the ratios of the unidirectional and
//! light-sampling densities of each channel to the hero's. A medium that
//! is dense in red only is then no noisier in green and blue than vacuum.
//!
//! **Light sampling** at surface and medium vertices, combined with BSDF /
//! phase sampling by the balance heuristic (in the same ratios). Shadow
//! rays pass `null` surfaces, changing media there, and carry the
//! transmittance of each medium they cross: the closed form where the
//! medium has one (homogeneous: Beer–Lambert, no variance), else ratio
//! tracking. The light-sampling density of a path found by BSDF sampling
//! matches what the shadow ray would have done: for closed-form segments it
//! has no distance sampling in it, for tracked ones it has pbrt's factors.
//!
//! **Emissive media** (a medium's `radiance`) add their emission at every
//! tentative collision of free flight, as pbrt-v4 does; light sampling
//! does not aim at them, so they are found by the paths that pass through
//! them.
//!
//! **Interfaces.** A surface whose shape names media changes the ray's
//! medium to the side the ray leaves to (exterior along the geometric
//! normal); a `null` surface does only that and is no scattering event
//! (it does not count toward `max_depth`); other surfaces keep the medium
//! the ray was in. The camera's medium starts the path.
//!
//! On a scene without media `volpath` is `path` (the same estimator,
//! image and speed; tested bit for bit). Its own estimator there would be
//! `path`'s with the balance heuristic in place of the power heuristic:
//! measured 1.08-1.10x `path`'s relMSE at equal spp on the Cornell box and
//! 0.96x its speed on `scenes/microfacet.ron`.

use super::{max_depth, max_depth_param, render_pixel_pass, BuiltinIntegrator, Integrator, IntegratorContext, PassContext, PassStats, PathIntegrator, PixelIntegrator};
use crate::bxdf::{BxdfModel, TransportMode};
use crate::film::Film;
use crate::light::{Light, LightHit, LightModel};
use crate::math::{offset_ray_origin, Frame, Pcg32, Ray, Rgb, Vec3};
use crate::medium::Medium;
use crate::registry::{param, Case, CheckedParams, Conformance, ParamKind, ParamSpec, ParamValue};
use crate::sampler::layout::{bounce, Slot, MEDIUM_STREAM};
use crate::sampler::Sampler;
use crate::scene::{Scene, SurfaceHit, NONE};
use crate::shading::Shading;
use crate::Result;

#[derive(Clone, Debug)]
pub struct VolPathIntegrator {
    pub max_depth: u32,
    pub rr_depth: u32,
}

impl Default for VolPathIntegrator {
    fn default() -> Self {
        VolPathIntegrator { max_depth: 5, rr_depth: super::RR_DEPTH }
    }
}

impl Integrator for VolPathIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        render_pixel_pass(self, scene, film, ctx)
    }

    fn handles_media(&self) -> bool {
        true
    }

    fn independent_samples(&self) -> bool {
        true
    }
}

impl BuiltinIntegrator for VolPathIntegrator {
    const NAME: &'static str = "volpath";
    const DOC: &'static str =
        "volumetric path tracer: delta tracking in media, spectral MIS over RGB, light sampling through media and null boundaries";

    fn params() -> Vec<ParamSpec> {
        vec![
            max_depth_param(),
            param("rr_depth", ParamKind::Int, ParamValue::Int(super::RR_DEPTH as i64), "scattering events before Russian roulette may end a path").range(0.0, 1e4),
        ]
    }

    fn conformance() -> Conformance {
        Conformance::Cases(vec![Case::new("defaults", Default::default())])
    }

    fn build(p: &CheckedParams, ctx: &IntegratorContext) -> Result<VolPathIntegrator> {
        Ok(VolPathIntegrator { max_depth: max_depth(p, ctx), rr_depth: p.int("rr_depth").max(0) as u32 })
    }
}

/// The mean over the three channels: the balance heuristic's denominator
/// over the hero choices.
#[inline]
fn avg(c: Rgb) -> f32 {
    c.average()
}

/// Per channel `a / b`, 0 where `b` is 0.
#[inline]
fn ratio(a: Rgb, b: f32) -> Rgb {
    if b > 0.0 {
        a / b
    } else {
        Rgb::BLACK
    }
}

/// What a path carries between vertices.
struct PathState {
    beta: Rgb,
    /// Unidirectional density of each channel over the hero's.
    r_u: Rgb,
    /// Light-sampling density of each channel over the hero's (up to the
    /// light's own pdf, multiplied in where a light is reached).
    r_l: Rgb,
    hero: usize,
}

/// Where a vertex scatters: a surface's BxDF, or a medium's phase.
enum Vertex<'a> {
    Surface { bxdf: &'a crate::bxdf::Bxdf<'a>, frame: Frame, ng: Vec3, cos_go: f32, wo: Vec3, hit: &'a SurfaceHit },
    Medium { phase: crate::medium::Phase, wo: Vec3, p: Vec3 },
}

impl PixelIntegrator for VolPathIntegrator {
    fn li(&self, scene: &Scene, mut ray: Ray, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        if !scene.has_media() {
            // Nothing for the media machinery to do: the path tracer's
            // estimator (power heuristic) is the same path for path, bit
            // for bit, at its speed.
            let path = PathIntegrator { max_depth: self.max_depth, rr_depth: self.rr_depth, ..Default::default() };
            return path.li(scene, ray, sampler, rays);
        }
        sampler.set_dimension(MEDIUM_STREAM);
        let [a, b] = sampler.next_2d();
        let mut rng = Pcg32::new(((a.to_bits() as u64) << 32) | b.to_bits() as u64, 0x766f_6c70);
        let hero = (rng.next_u32() % 3) as usize;
        let mut st = PathState { beta: Rgb::WHITE, r_u: Rgb::WHITE, r_l: Rgb::WHITE, hero };
        let mut medium = scene.camera_medium;
        let mut l = Rgb::BLACK;
        let mut depth = 0u32;
        let mut specular = true;
        let (mut prev_p, mut prev_n) = (ray.o, Vec3::ZERO);
        let mut eta_scale = 1.0f32;
        loop {
            *rays += 1;
            let hit = scene.intersect(&ray);
            if medium != NONE {
                let m = &scene.media[medium as usize];
                let t_max = hit.map_or(f32::INFINITY, |h| h.t);
                match self.fly(scene, m, medium, &ray, t_max, &mut st, &mut depth, &mut rng, sampler, rays, &mut l) {
                    Flight::Ended => return l,
                    Flight::Scattered(p, wi) => {
                        specular = false;
                        (prev_p, prev_n) = (p, Vec3::ZERO);
                        ray = Ray::new(p, wi);
                        if !self.roulette(&mut st, depth, eta_scale, sampler) {
                            return l;
                        }
                        continue;
                    }
                    Flight::Through => {}
                }
            }
            let emitted = |light: u32, at: &LightHit, st: &PathState| -> Rgb {
                let lt = &scene.lights[light as usize];
                let le = lt.radiance(at, -ray.d);
                if le.is_black() {
                    return Rgb::BLACK;
                }
                if depth == 0 || specular {
                    return st.beta * le / avg(st.r_u);
                }
                let light_pdf = scene.light_sampler.pmf(prev_p, prev_n, light as usize) * lt.pdf_li(prev_p, at);
                st.beta * le / avg(st.r_u + st.r_l * light_pdf)
            };
            let Some(hit) = hit else {
                for &i in &scene.infinite_lights {
                    l += emitted(i, &LightHit::Infinite { dir: ray.d }, &st);
                }
                break;
            };
            if hit.light != NONE {
                l += emitted(hit.light, &LightHit::Surface { p: hit.p }, &st);
            }
            if scene.null_surfaces && scene.is_null(&hit) {
                medium = scene.medium_after(&hit, medium, ray.d);
                match scene.continue_ray(&ray, &hit) {
                    Some(r) => {
                        ray = r;
                        continue;
                    }
                    None => break,
                }
            }
            if depth >= self.max_depth {
                break;
            }
            let wo_w = -ray.d;
            // `ref`: the BxDF stays where `shade` made it (Scene::shade).
            let Shading { ref bxdf, flags, ng, frame } = scene.shade(&hit, wo_w);
            let ns = frame.z;
            let wo = frame.to_local(wo_w);
            let cos_go = ng.dot(wo_w);
            if !flags.specular_only {
                let v = Vertex::Surface { bxdf, frame, ng, cos_go, wo, hit: &hit };
                l += self.sample_light(scene, &v, ns, medium, &st, depth, &mut rng, sampler, rays);
            }
            let Some(bs) = super::sample_bsdf(bxdf, wo, sampler, depth, TransportMode::Radiance) else { break };
            let wi_w = frame.to_world(bs.wi);
            let cos_gi = ng.dot(wi_w);
            if (bs.wi.z * wo.z > 0.0) != (cos_gi * cos_go > 0.0) || cos_gi == 0.0 {
                break;
            }
            st.beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
            st.r_l = st.r_u / bs.pdf;
            if !(st.beta.max_component() > 0.0) {
                break;
            }
            if bs.wi.z * wo.z < 0.0 {
                eta_scale *= bs.eta * bs.eta;
            }
            specular = bs.delta;
            (prev_p, prev_n) = (hit.p, ns);
            medium = scene.medium_after(&hit, medium, wi_w);
            ray = Ray::new(offset_ray_origin(hit.p, hit.p_err, if cos_gi > 0.0 { ng } else { -ng }), wi_w);
            depth += 1;
            if !self.roulette(&mut st, depth, eta_scale, sampler) {
                break;
            }
        }
        l
    }
}

/// How a ray's flight through a medium ended.
enum Flight {
    /// Absorbed, or out of depth: the path is done.
    Ended,
    /// Scattered at the point, toward the direction.
    Scattered(Vec3, Vec3),
    /// Reached the end of the segment (a surface, or nothing).
    Through,
}

impl VolPathIntegrator {
    /// Russian roulette after the vertex that made `depth` events, on the
    /// path's effective throughput (pbrt-v4: `beta * eta_scale / avg(r_u)`).
    /// Whether the path goes on.
    #[inline]
    fn roulette(&self, st: &mut PathState, depth: u32, eta_scale: f32, sampler: &mut Sampler) -> bool {
        if depth < self.rr_depth {
            return true;
        }
        let rr = (st.beta * eta_scale / avg(st.r_u)).max_component();
        if rr < 1.0 {
            let q = (1.0 - rr).max(0.0);
            sampler.set_dimension(bounce(depth - 1, Slot::Roulette));
            if sampler.next_1d() < q {
                return false;
            }
            st.beta = st.beta / (1.0 - q);
        }
        true
    }

    /// The ray's flight through medium `m` (index `index`) up to `t_max`:
    /// delta tracking, with light sampling and a phase sample at a real
    /// scattering collision.
    #[allow(clippy::too_many_arguments)]
    fn fly(
        &self,
        scene: &Scene,
        m: &Medium,
        index: u32,
        ray: &Ray,
        t_max: f32,
        st: &mut PathState,
        depth: &mut u32,
        rng: &mut Pcg32,
        sampler: &mut Sampler,
        rays: &mut u64,
        l: &mut Rgb,
    ) -> Flight {
        let h = st.hero;
        let mut outcome = Flight::Through;
        let u = rng.next_f32();
        let closed_form = m.transmittance(ray, 0.0).is_some();
        let emissive = m.is_emissive();
        let t_maj = m.sample_t_maj(ray, t_max, h, u, rng, |p, mp, sigma_maj, t_maj, rng| {
            let sigma_t = mp.sigma_a + mp.sigma_s;
            if emissive {
                // Emission at every tentative collision (pbrt-v4): the
                // collisions are a Poisson process of rate sigma_maj, so
                // T_maj sigma_a Le / (T_maj sigma_maj) in the hero's density
                // sums to the emission integral; its density per channel
                // goes into the balance heuristic like r_u's.
                let pdf = t_maj.0[h] * sigma_maj.0[h];
                let r_e = st.r_u * ratio(sigma_maj * t_maj, pdf);
                let emitted = st.beta * ratio(t_maj * mp.sigma_a * mp.le, pdf);
                if r_e.max_component() > 0.0 && !emitted.is_black() {
                    *l += emitted / avg(r_e);
                }
            }
            let p_real = sigma_t.0[h] / sigma_maj.0[h];
            if rng.next_f32() < p_real {
                // A real collision scatters, weighted by the albedo (as
                // Mitsuba 3's volpath; ending the path on absorption, as
                // pbrt-v4 does, is noisier for bright media), and Russian
                // roulette decides the path's length.
                if *depth >= self.max_depth {
                    outcome = Flight::Ended;
                    return false;
                }
                let pdf = t_maj.0[h] * sigma_t.0[h];
                st.beta *= ratio(t_maj * mp.sigma_s, pdf);
                st.r_u *= ratio(t_maj * sigma_t, pdf);
                if !(st.beta.max_component() > 0.0 && st.r_u.max_component() > 0.0) {
                    outcome = Flight::Ended;
                    return false;
                }
                let wo = -ray.d;
                let phase = m.phase();
                let v = Vertex::Medium { phase, wo, p };
                *l += self.sample_light(scene, &v, Vec3::ZERO, index, st, *depth, rng, sampler, rays);
                sampler.set_dimension(bounce(*depth, Slot::Bsdf));
                let ps = phase.sample(wo, sampler.next_2d());
                st.r_l = st.r_u / ps.p;
                *depth += 1;
                outcome = Flight::Scattered(p, ps.wi);
                return false;
            }
            // A null collision.
            let sigma_n = (sigma_maj - mp.sigma_a - mp.sigma_s).map(|x| x.max(0.0));
            let pdf = t_maj.0[h] * sigma_n.0[h];
            st.beta *= ratio(t_maj * sigma_n, pdf);
            st.r_u *= ratio(t_maj * sigma_n, pdf);
            st.r_l *= ratio(t_maj * sigma_maj, pdf);
            let alive = st.beta.max_component() > 0.0 && st.r_u.max_component() > 0.0;
            if !alive {
                outcome = Flight::Ended;
            }
            alive
        });
        if let Flight::Through = outcome {
            let th = t_maj.0[h];
            if !(th > 0.0) {
                return Flight::Ended;
            }
            st.beta *= t_maj / th;
            st.r_u *= t_maj / th;
            // Light sampling through a closed-form medium samples no
            // distance: its density has no transmittance in it.
            st.r_l *= if closed_form { Rgb::splat(1.0 / th) } else { t_maj / th };
        }
        outcome
    }

    /// Light sampling at a vertex (medium `medium` around it), weighted by
    /// the balance heuristic against BSDF / phase sampling.
    #[allow(clippy::too_many_arguments)]
    fn sample_light(
        &self,
        scene: &Scene,
        v: &Vertex,
        n: Vec3,
        medium: u32,
        st: &PathState,
        depth: u32,
        rng: &mut Pcg32,
        sampler: &mut Sampler,
        rays: &mut u64,
    ) -> Rgb {
        if !scene.has_lights() {
            return Rgb::BLACK;
        }
        let p = match v {
            Vertex::Surface { hit, .. } => hit.p,
            Vertex::Medium { p, .. } => *p,
        };
        let Some((li, pmf, u)) = super::choose_light(scene, sampler, depth, p, n) else { return Rgb::BLACK };
        let light = &scene.lights[li];
        let Some(ls) = light.sample_li(p, u, &scene.sphere) else { return Rgb::BLACK };
        let (f_hat, scatter_pdf, origin, medium) = match v {
            Vertex::Surface { bxdf, frame, ng, cos_go, wo, hit } => {
                let cos_gi = ng.dot(ls.wi);
                let wi = frame.to_local(ls.wi);
                let flags = bxdf.flags();
                let allowed = if cos_gi * cos_go > 0.0 { flags.reflection } else { flags.transmission };
                if !allowed || cos_gi == 0.0 {
                    return Rgb::BLACK;
                }
                let f = bxdf.f(*wo, wi, TransportMode::Radiance) * wi.z.abs();
                let origin = offset_ray_origin(hit.p, hit.p_err, if cos_gi > 0.0 { *ng } else { -*ng });
                (f, bxdf.pdf(*wo, wi, TransportMode::Radiance), origin, scene.medium_after(hit, medium, ls.wi))
            }
            Vertex::Medium { phase, wo, p } => {
                let f = phase.p(*wo, ls.wi);
                (Rgb::splat(f), f, *p, medium)
            }
        };
        if f_hat.is_black() {
            return Rgb::BLACK;
        }
        let Some(shadow) = ls.shadow_ray(origin) else { return Rgb::BLACK };
        let Some((tr, ru, rl)) = self.transmittance(scene, shadow, medium, light, st.hero, rng, rays) else {
            return Rgb::BLACK;
        };
        let light_pdf = pmf * ls.pdf;
        let r_l = st.r_u * rl * light_pdf;
        let contribution = st.beta * f_hat * tr * ls.radiance;
        if light.flags().delta {
            contribution / avg(r_l)
        } else {
            let r_u = st.r_u * ru * scatter_pdf;
            contribution / avg(r_l + r_u)
        }
    }

    /// The transmittance along a shadow ray toward `light`, through null
    /// surfaces and the media between them, with the factors it puts on
    /// the unidirectional and light densities (`r_u`, `r_l`); `None` when
    /// something opaque blocks it.
    #[allow(clippy::too_many_arguments)]
    fn transmittance(
        &self,
        scene: &Scene,
        mut ray: Ray,
        mut medium: u32,
        light: &Light,
        hero: usize,
        rng: &mut Pcg32,
        rays: &mut u64,
    ) -> Option<(Rgb, Rgb, Rgb)> {
        *rays += 1;
        if medium == NONE && !scene.has_media() {
            return (!scene.occluded_toward(&ray, light)).then_some((Rgb::WHITE, Rgb::WHITE, Rgb::WHITE));
        }
        let own = match light {
            Light::Area(a) => a.prim.unwrap_or(NONE),
            _ => NONE,
        };
        let (mut tr, mut ru, mut rl) = (Rgb::WHITE, Rgb::WHITE, Rgb::WHITE);
        for _ in 0..256 {
            let hit = scene.intersect(&ray).filter(|h| h.prim != own);
            if let Some(h) = &hit {
                if !scene.is_null(h) {
                    return None;
                }
            }
            if medium != NONE {
                let m = &scene.media[medium as usize];
                let t = hit.map_or(ray.t_max, |h| h.t);
                match m.transmittance(&ray, t) {
                    Some(t) => {
                        tr *= t;
                        ru *= t;
                    }
                    None => self.ratio_track(m, &ray, t, hero, rng, &mut tr, &mut ru, &mut rl),
                }
                if !(tr.max_component() > 0.0) {
                    return None;
                }
            }
            let Some(h) = hit else { return Some((tr, ru, rl)) };
            medium = scene.medium_after(&h, medium, ray.d);
            ray = scene.continue_ray(&ray, &h)?;
            *rays += 1;
        }
        None
    }

    /// Ratio tracking over one segment with pbrt-v4's density factors and
    /// its roulette on small transmittance.
    #[allow(clippy::too_many_arguments)]
    fn ratio_track(&self, m: &Medium, ray: &Ray, t: f32, h: usize, rng: &mut Pcg32, tr: &mut Rgb, ru: &mut Rgb, rl: &mut Rgb) {
        let u = rng.next_f32();
        let t_maj = m.sample_t_maj(ray, t, h, u, rng, |_, mp, sigma_maj, t_maj, rng| {
            let sigma_n = (sigma_maj - mp.sigma_a - mp.sigma_s).map(|x| x.max(0.0));
            let pdf = t_maj.0[h] * sigma_maj.0[h];
            *tr *= ratio(t_maj * sigma_n, pdf);
            *rl *= ratio(t_maj * sigma_maj, pdf);
            *ru *= ratio(t_maj * sigma_n, pdf);
            let est = (*tr / avg(*rl + *ru)).max_component();
            if est < 0.05 {
                if rng.next_f32() < 0.75 {
                    *tr = Rgb::BLACK;
                } else {
                    *tr = *tr / 0.25;
                }
            }
            tr.max_component() > 0.0
        });
        let th = t_maj.0[h];
        if th > 0.0 {
            *tr *= t_maj / th;
            *ru *= t_maj / th;
            *rl *= t_maj / th;
        } else {
            *tr = Rgb::BLACK;
        }
    }
}
