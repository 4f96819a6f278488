//! Perfect specular reflection tinted by a reflectance: a single delta lobe
//! (light sampling skips it).
//!
//! | parameter | type | meaning |
//! |---|---|---|
//! | `reflectance` | rgb or texture | mirror colour (MTL `Ks`) |

use super::{BsdfSample, BxdfFlags, BxdfModel, Material, TransportMode};
use crate::registry::{builtin, param, BuildContext, Entry, ParamKind, ParamValue};
use crate::math::{Rgb, Vec3};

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
}

pub(super) fn entry() -> Entry<Material, BuildContext> {
    builtin(
        "perfect specular reflection",
        vec![param("reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "mirror colour")],
        |p, ctx: &BuildContext| Ok(Material::Mirror { reflectance: ctx.tex_param(p, "reflectance")? }),
    )
}
