//! The boundary that is not a surface: light passes straight through it
//! unchanged. It marks where one participating medium ends and another
//! begins (a shape's `interior` / `exterior`), as Mitsuba's and pbrt's
//! `null`/interface materials do. Integrators skip it without counting a
//! scattering event (it does not use up `max_depth`), and shadow rays pass
//! through it; as a BxDF it is one delta transmission lobe `wi = -wo` of
//! weight 1, for code that treats it as any other.
//!
//! No parameters.

use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{Case, CheckedParams, ParamSpec};
use crate::Result;

#[derive(Clone, Debug)]
pub struct NullMaterial;

#[derive(Clone, Copy, Debug)]
pub struct NullBxdf;

impl BxdfModel for NullBxdf {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, _uc: f32, _u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let wi = -wo;
        Some(BsdfSample { wi, f: Rgb::splat(1.0 / wi.z.abs()), pdf: 1.0, delta: true, eta: 1.0 })
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: false, transmission: true, specular_only: true }
    }

    fn chooses_lobe(&self) -> bool {
        false
    }
}

impl BuiltinMaterial for NullMaterial {
    const NAME: &'static str = "null";
    const DOC: &'static str = "no surface: a boundary between media that light passes straight through";
    type Bxdf<'a> = NullBxdf;

    fn params() -> Vec<ParamSpec> {
        Vec::new()
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.iter_mut().for_each(|c| c.lossless = true);
        cases
    }

    fn build(_: &CheckedParams, _: &BuildContext) -> Result<NullMaterial> {
        Ok(NullMaterial)
    }

    #[inline]
    fn bxdf(&self, _: Vec2) -> NullBxdf {
        NullBxdf
    }

    fn uses_uv(&self) -> bool {
        false
    }
}
