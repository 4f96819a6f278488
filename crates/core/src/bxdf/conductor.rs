//! A smooth conductor (Mitsuba's `conductor`): one delta reflection lobe
//! weighted by the Fresnel reflectance of a complex index of refraction
//! `eta + i k` per RGB channel.
//!
//! | parameter | Mitsuba 0.5 / 3 | type | default | meaning |
//! |---|---|---|---|---|
//! | `material` | `material` | string | `none` | a named metal: none, Au, Ag, Cu, Al, Cr (fresnel.rs has the table and its source); `none` reflects everything |
//! | `eta` | `eta` | rgb in [0, 1000] | from `material` | real part of the IOR, over the exterior's |
//! | `k` | `k` | rgb in [0, 1000] | from `material` | imaginary part (absorption) |
//! | `specular_reflectance` | `specularReflectance` / `specular_reflectance` | rgb or texture in [0, 1] | 1 | multiplies the reflection |
//!
//! Give `material` or `eta`/`k`, not both. One-sided, like Mitsuba's: seen
//! from below it reflects nothing. The Fresnel term is evaluated at cos θo.

use super::fresnel::{conductor_fresnel, conductor_params, ConductorFresnel};
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Debug)]
pub struct ConductorMaterial {
    pub fresnel: ConductorFresnel,
    pub specular_reflectance: TexParam,
}

#[derive(Clone, Copy, Debug)]
pub struct ConductorBxdf {
    pub fresnel: ConductorFresnel,
    pub specular_reflectance: Rgb,
}

impl BxdfModel for ConductorBxdf {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, _uc: f32, _u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if !(wo.z > 0.0) {
            return None;
        }
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        let f = self.fresnel.eval(wo.z) * self.specular_reflectance / wi.z;
        Some(BsdfSample { wi, f, pdf: 1.0, delta: true, eta: 1.0 })
    }

    // One lobe: `uc` is not read, so the integrators skip that draw
    // (the conformance suite's `consistency` check holds it to that).
    fn chooses_lobe(&self) -> bool {
        false
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: true }
    }
}

/// The `specular_reflectance` parameter of the conductors.
pub(super) fn specular_reflectance_param() -> ParamSpec {
    param("specular_reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "multiplies the reflection")
        .range(0.0, 1.0)
}

impl BuiltinMaterial for ConductorMaterial {
    const NAME: &'static str = "conductor";
    const DOC: &'static str = "smooth metal: a complex IOR per channel, or a named metal";
    type Bxdf<'a> = ConductorBxdf;

    fn params() -> Vec<ParamSpec> {
        let mut specs = conductor_params();
        specs.push(specular_reflectance_param());
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // `none` at full reflectance loses nothing.
        cases.iter_mut().filter(|c| c.label == "defaults" || c.label == "material=none").for_each(|c| c.lossless = true);
        cases.push(Case::with(
            "gold, tinted",
            &[("material", ParamValue::String("Au".into())), ("specular_reflectance", ParamValue::Rgb([0.9, 0.8, 0.7]))],
        ));
        cases.push(Case::with("eta 1.5, k 0 (a dielectric's reflection)", &[("eta", ParamValue::Float(1.5)), ("k", ParamValue::Float(0.0))]));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<ConductorMaterial> {
        Ok(ConductorMaterial { fresnel: conductor_fresnel(p)?, specular_reflectance: ctx.tex_param(p, "specular_reflectance")? })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> ConductorBxdf {
        ConductorBxdf { fresnel: self.fresnel, specular_reflectance: self.specular_reflectance.eval(uv) }
    }

    fn uses_uv(&self) -> bool {
        !self.specular_reflectance.is_const()
    }
}
