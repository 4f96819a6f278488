//! Perfect specular reflection tinted by a reflectance: a single delta lobe
//! (light sampling skips it).
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `reflectance` | rgb or texture in [0, 1] | 1 | mirror colour (MTL `Ks`) |

use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Debug)]
pub struct MirrorMaterial {
    pub reflectance: TexParam,
}

#[derive(Clone, Copy, Debug)]
pub struct MirrorBxdf {
    pub r: Rgb,
}

impl BxdfModel for MirrorBxdf {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, _uc: f32, _u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        Some(BsdfSample { wi, f: self.r / wi.z, pdf: 1.0, delta: true, eta: 1.0 })
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: true }
    }

    fn chooses_lobe(&self) -> bool {
        false
    }
}

impl BuiltinMaterial for MirrorMaterial {
    const NAME: &'static str = "mirror";
    const DOC: &'static str = "perfect specular reflection";
    type Bxdf<'a> = MirrorBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![param("reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "mirror colour").range(0.0, 1.0)]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.iter_mut().filter(|c| c.label == "defaults" || c.label == "reflectance=1").for_each(|c| c.lossless = true);
        cases.push(Case::with("tinted", &[("reflectance", ParamValue::Rgb([0.9, 0.6, 0.2]))]));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<MirrorMaterial> {
        Ok(MirrorMaterial { reflectance: ctx.tex_param(p, "reflectance")? })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> MirrorBxdf {
        MirrorBxdf { r: self.reflectance.eval(uv) }
    }

    fn uses_uv(&self) -> bool {
        !self.reflectance.is_const()
    }
}
