//! Debug views: what the camera ray hits, without light transport.
//!
//! | integrator | shows |
//! |---|---|
//! | `normals` | shading normal facing the camera, mapped from [-1, 1] to [0, 1] |
//! | `albedo` | the directional albedo of the first surface (one BSDF sample per camera sample) |
//! | `depth` | distance to the first hit along the ray, in scene units (0 where the ray escapes) |

use super::{render_pixel_pass, BuiltinIntegrator, Integrator, IntegratorContext, PassContext, PassStats, PixelIntegrator};
use crate::bxdf::TransportMode;
use crate::film::Film;
use crate::math::{Ray, Rgb};
use crate::sampler::Sampler;
use crate::registry::{CheckedParams, Conformance, ParamSpec};
use crate::scene::Scene;
use crate::shading::Shading;
use crate::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebugView {
    Normals,
    Albedo,
    Depth,
}

#[derive(Clone, Debug)]
pub struct DebugIntegrator {
    pub view: DebugView,
}

impl Integrator for DebugIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        render_pixel_pass(self, scene, film, ctx)
    }

    fn independent_samples(&self) -> bool {
        true
    }
}

impl PixelIntegrator for DebugIntegrator {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
        *rays += 1;
        let Some(hit) = scene.intersect(&ray) else { return Rgb::BLACK };
        match self.view {
            DebugView::Depth => Rgb::splat(hit.t * ray.d.length()),
            DebugView::Normals => {
                // The shading normal the BxDF sees (normal and bump maps
                // applied), facing the viewer.
                let ns = scene.shade(&hit, -ray.d).frame.z;
                let n = if ns.dot(ray.d) > 0.0 { -ns } else { ns };
                Rgb::new(0.5 * (n.x + 1.0), 0.5 * (n.y + 1.0), 0.5 * (n.z + 1.0))
            }
            DebugView::Albedo => {
                let Shading { bxdf, frame, .. } = scene.shade(&hit, -ray.d);
                let wo = frame.to_local(-ray.d);
                match super::sample_bsdf(&bxdf, wo, sampler, 0, TransportMode::Radiance) {
                    Some(s) => s.f * (s.wi.z.abs() / s.pdf),
                    None => Rgb::BLACK,
                }
            }
        }
    }
}

/// One registry entry per view: a type each, as the list wants.
macro_rules! debug_views {
    ($($ty:ident => $view:ident, $name:literal, $doc:literal;)+) => {$(
        #[derive(Clone, Debug)]
        pub struct $ty(pub DebugIntegrator);

        impl Integrator for $ty {
            fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
                self.0.render_pass(scene, film, ctx)
            }
            // A view of the surfaces: media have no say in it.
            fn handles_media(&self) -> bool {
                true
            }

            fn independent_samples(&self) -> bool {
                true
            }
        }

        impl BuiltinIntegrator for $ty {
            const NAME: &'static str = $name;
            const DOC: &'static str = $doc;
            fn params() -> Vec<ParamSpec> {
                Vec::new()
            }
            fn conformance() -> Conformance {
                Conformance::Exempt("a debug view, not a radiance estimate")
            }
            fn build(_: &CheckedParams, _: &IntegratorContext) -> Result<$ty> {
                Ok($ty(DebugIntegrator { view: DebugView::$view }))
            }
        }
    )+};
}

debug_views! {
    NormalsView => Normals, "normals", "debug view: shading normals mapped to [0, 1]";
    AlbedoView => Albedo, "albedo", "debug view: directional albedo of the first surface";
    DepthView => Depth, "depth", "debug view: distance to the first hit";
}
