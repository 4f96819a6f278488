//! Lambertian reflection: f = R / pi, cosine-weighted sampling.
//!
//! | parameter | type | meaning |
//! |---|---|---|
//! | `reflectance` | rgb or texture | albedo R in [0, 1] (MTL `Kd` / `map_Kd`) |

use super::{same_hemisphere, BsdfSample, BxdfFlags, BxdfModel, Material, TransportMode};
use crate::registry::{builtin, param, BuildContext, Entry, ParamKind, ParamValue};
use crate::math::{warp, Rgb, Vec3, INV_PI};

#[derive(Clone, Copy, Debug)]
pub struct DiffuseBxdf {
    pub r: Rgb,
}

impl BxdfModel for DiffuseBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> Rgb {
        if wo.z <= 0.0 || !same_hemisphere(wo, wi) {
            return Rgb::BLACK;
        }
        self.r * INV_PI
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, _uc: f32, u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = warp::cosine_hemisphere(u[0], u[1]);
        let pdf = warp::cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.r * INV_PI, pdf, delta: false, eta: 1.0 })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        if wo.z <= 0.0 || !same_hemisphere(wo, wi) {
            return 0.0;
        }
        warp::cosine_hemisphere_pdf(wi.z)
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: false }
    }
}

pub(super) fn entry() -> Entry<Material, BuildContext> {
    builtin(
        "Lambertian diffuse reflection",
        vec![param("reflectance", ParamKind::Spectrum, ParamValue::Float(0.5), "albedo in [0, 1]")],
        |p, ctx: &BuildContext| Ok(Material::Diffuse { reflectance: ctx.tex_param(p, "reflectance")? }),
    )
}
