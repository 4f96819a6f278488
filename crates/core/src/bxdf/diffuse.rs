//! Lambertian reflection: f = R / pi, cosine-weighted sampling.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `reflectance` | rgb or texture in [0, 1] | 0.5 | albedo R (MTL `Kd` / `map_Kd`) |

use super::{same_hemisphere, BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Rgb, Vec2, Vec3, INV_PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Debug)]
pub struct DiffuseMaterial {
    pub reflectance: TexParam,
}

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

    fn chooses_lobe(&self) -> bool {
        false
    }
}

impl BuiltinMaterial for DiffuseMaterial {
    const NAME: &'static str = "diffuse";
    const DOC: &'static str = "Lambertian diffuse reflection";
    type Bxdf<'a> = DiffuseBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![param("reflectance", ParamKind::Spectrum, ParamValue::Float(0.5), "albedo").range(0.0, 1.0)]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // reflectance=1 loses nothing: the furnace demands exactly 1.
        cases.iter_mut().filter(|c| c.label == "reflectance=1").for_each(|c| c.lossless = true);
        cases.push(Case::with("reflectance=(0.9, 0.4, 0.05)", &[("reflectance", ParamValue::Rgb([0.9, 0.4, 0.05]))]));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<DiffuseMaterial> {
        Ok(DiffuseMaterial { reflectance: ctx.tex_param(p, "reflectance")? })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> DiffuseBxdf {
        DiffuseBxdf { r: self.reflectance.eval(uv) }
    }

    fn uses_uv(&self) -> bool {
        !self.reflectance.is_const()
    }
}
