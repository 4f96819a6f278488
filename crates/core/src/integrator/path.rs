//! The MIS path tracer: next-event estimation and BSDF sampling combined
//! with the power heuristic (Veach 1997), Russian roulette, and a switch to
//! use either strategy alone (for the MIS comparison figure).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `max_depth` | 5 | scattering events: 0 shows emitters seen directly, 1 adds direct light; ours N equals Mitsuba's `max_depth` N + 1 |
//! | `strategy` | `mis` | `mis`, `light` (light sampling only) or `bsdf` (BSDF sampling only) |
//! | `rr_depth` | 3 | scattering events before Russian roulette may end a path |

use super::{PixelIntegrator, PassContext, PassStats, Integrator, render_pixel_pass};
use crate::bxdf::{BxdfModel, TransportMode};
use crate::film::Film;
use crate::light::{AreaLight, EnvironmentLight, Light};
use crate::math::{offset_ray_origin, power_heuristic, Frame, Pcg32, Ray, Rgb};
use crate::scene::NONE;
use crate::scene::Scene;

/// What a ray reached that emits, for its light-sampling pdf.
enum Emitter<'a> {
    Area(&'a AreaLight, crate::math::Vec3),
    Environment(&'a EnvironmentLight),
}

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
            o => Err(format!("unknown strategy '{o}': expected mis, light or bsdf{}", crate::error::suggest(o, ["mis", "light", "bsdf"]))),
        }
    }
}

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: u32,
    pub strategy: Strategy,
    pub rr_depth: u32,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        PathIntegrator { max_depth: 5, strategy: Strategy::Mis, rr_depth: 3 }
    }
}

impl Integrator for PathIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        render_pixel_pass(self, scene, film, ctx)
    }
}

impl PixelIntegrator for PathIntegrator {
    fn li(&self, scene: &Scene, mut ray: Ray, rng: &mut Pcg32, rays: &mut u64) -> Rgb {
        let mode = TransportMode::Radiance;
        let sample_lights = scene.has_lights() && self.strategy != Strategy::Bsdf;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut depth = 0u32;
        let mut prev_delta = true;
        let mut prev_pdf = 0.0f32;
        let mut prev_p = ray.o;
        let mut eta_scale = 1.0f32;
        loop {
            *rays += 1;
            let hit = scene.intersect(&ray);
            // Emission reached by BSDF sampling (or seen directly), weighted
            // against light sampling where light sampling could have made it.
            // The light's solid-angle pdf is only needed for the MIS weight,
            // so it is computed there.
            let emitted = match &hit {
                Some(h) if h.light != NONE => match &scene.lights[h.light as usize] {
                    Light::Area(l) => Some((h.light, l.emitted(-ray.d), Emitter::Area(l, h.p))),
                    _ => None,
                },
                Some(_) => None,
                None => scene.environment().map(|(i, env)| (i, env.radiance, Emitter::Environment(env))),
            };
            if let Some((li, le, emitter)) = emitted {
                if !le.is_black() {
                    let w = if depth == 0 || prev_delta {
                        1.0
                    } else {
                        match self.strategy {
                            Strategy::Bsdf => 1.0,
                            Strategy::Light => 0.0,
                            Strategy::Mis => {
                                let pdf_dir = match emitter {
                                    Emitter::Area(l, p) => l.pdf(prev_p, p),
                                    Emitter::Environment(env) => env.pdf(),
                                };
                                power_heuristic(prev_pdf, scene.light_sampler.pmf(li as usize) * pdf_dir)
                            }
                        }
                    };
                    l += beta * le * w;
                }
            }
            let Some(hit) = hit else { break };
            let wo_w = -ray.d;
            if depth >= self.max_depth {
                break;
            }

            let bxdf = scene.materials[hit.material as usize].bxdf(hit.uv);
            let flags = bxdf.flags();
            // Opaque surfaces face the viewer (the course renderer flipped the
            // normal toward the incoming ray); refractive ones keep their
            // outside, so wo.z < 0 means the ray is inside.
            let (ng, ns) = if !flags.transmission && hit.ng.dot(wo_w) < 0.0 { (-hit.ng, -hit.ns) } else { (hit.ng, hit.ns) };
            let frame = Frame::from_z(ns);
            let wo = frame.to_local(wo_w);
            let cos_go = ng.dot(wo_w);

            if sample_lights && !flags.specular_only {
                if let Some((li, pmf)) = scene.light_sampler.sample(rng.next_f32()) {
                    let u = rng.next_2d();
                    let light = &scene.lights[li];
                    if let Some(ls) = light.sample(hit.p, u, &scene.sphere) {
                        let cos_gi = ng.dot(ls.wi);
                        let wi = frame.to_local(ls.wi);
                        // The geometric normal decides reflection versus
                        // transmission, so shading normals cannot leak light
                        // through a surface.
                        let reflect = cos_gi * cos_go > 0.0;
                        let allowed = if reflect { flags.reflection } else { flags.transmission };
                        let f = if allowed && cos_gi != 0.0 { bxdf.f(wo, wi, mode) } else { Rgb::BLACK };
                        if !f.is_black() {
                            let origin = offset_ray_origin(hit.p, if cos_gi > 0.0 { ng } else { -ng });
                            let shadow = if ls.infinite {
                                Ray { o: origin, d: ls.wi, t_max: f32::INFINITY }
                            } else {
                                let target = offset_ray_origin(ls.p, ls.n);
                                Ray { o: origin, d: target - origin, t_max: 1.0 }
                            };
                            *rays += 1;
                            if !scene.occluded(&shadow) {
                                let light_pdf = pmf * ls.pdf;
                                let w = match self.strategy {
                                    Strategy::Mis if !light.is_delta() => power_heuristic(light_pdf, bxdf.pdf(wo, wi, mode)),
                                    _ => 1.0,
                                };
                                l += beta * f * ls.radiance * (wi.z.abs() * w / light_pdf);
                            }
                        }
                    }
                }
            }

            let uc = rng.next_f32();
            let u = rng.next_2d();
            let Some(bs) = bxdf.sample_f(wo, uc, u, mode) else { break };
            let wi_w = frame.to_world(bs.wi);
            let cos_gi = ng.dot(wi_w);
            // Reject samples whose side disagrees between shading and
            // geometric normal.
            if (bs.wi.z * wo.z > 0.0) != (cos_gi * cos_go > 0.0) || cos_gi == 0.0 {
                break;
            }
            beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
            if !(beta.max_component() > 0.0) {
                break;
            }
            if bs.wi.z * wo.z < 0.0 {
                eta_scale *= bs.eta * bs.eta;
            }
            prev_delta = bs.delta;
            prev_pdf = bs.pdf;
            prev_p = hit.p;
            ray = Ray::new(offset_ray_origin(hit.p, if cos_gi > 0.0 { ng } else { -ng }), wi_w);
            depth += 1;

            // Russian roulette (pbrt-v4): unbiased, the survivors carry 1/(1-q).
            if depth >= self.rr_depth {
                let rr = beta.max_component() * eta_scale;
                if rr < 1.0 {
                    let q = (1.0 - rr).max(0.0);
                    if rng.next_f32() < q {
                        break;
                    }
                    beta = beta / (1.0 - q);
                }
            }
        }
        l
    }
}
