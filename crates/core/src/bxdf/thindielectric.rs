//! Thin dielectric (Mitsuba `thindielectric`): a slab so thin that light
//! leaves it undeflected, e.g. a window pane modelled as one sheet. It
//! reflects in the mirror direction or passes straight through, both delta
//! lobes, with the slab's internal reflections summed in closed form:
//! with R = F(|cos θo|, eta) for one interface, the slab reflects
//! R' = R + T²R / (1 - R²) = 2R / (1 + R) (paths R, TRT, TR³T, …) and
//! transmits T' = 1 - R' (TT, TR²T, …); absorption inside is ignored.
//!
//! | field | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `eta` | `intIOR` / `extIOR` | `int_ior` / `ext_ior` | float or IOR name | bk7 1.5046 / air 1.000277 | relative IOR of the slab |
//! | `specular_reflectance` | `specularReflectance` | `specular_reflectance` | rgb or texture | 1 | multiplies reflection |
//! | `specular_transmittance` | `specularTransmittance` | `specular_transmittance` | rgb or texture | 1 | multiplies transmission |
//!
//! Two-sided and symmetric: the same from either side, no radiance scaling
//! (the ray ends where it started, in the outer medium, so `eta` = 1 in the
//! sample). Reflection is picked with probability R', as Mitsuba does, so
//! a white slab has throughput exactly 1. Mitsuba models transmission as a
//! "null" lobe (the ray continues); here it is a delta transmission with
//! wi = -wo, which a path tracer treats the same.

use super::fresnel::fresnel_dielectric;
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct ThinDielectricBxdf {
    pub eta: f32,
    pub specular_reflectance: Rgb,
    pub specular_transmittance: Rgb,
}

impl ThinDielectricBxdf {
    /// The slab's total reflectance 2R / (1 + R) at |cos θ|.
    #[inline]
    pub fn reflectance(&self, cos: f32) -> f32 {
        let r = fresnel_dielectric(cos.abs(), self.eta);
        2.0 * r / (1.0 + r)
    }
}

impl BxdfModel for ThinDielectricBxdf {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    fn sample_f(&self, wo: Vec3, uc: f32, _u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let r = self.reflectance(wo.z);
        let cos = wo.z.abs();
        if uc < r {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            Some(BsdfSample { wi, f: self.specular_reflectance * (r / cos), pdf: r, delta: true, eta: 1.0 })
        } else {
            let t = 1.0 - r;
            Some(BsdfSample { wi: -wo, f: self.specular_transmittance * (t / cos), pdf: t, delta: true, eta: 1.0 })
        }
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: true, specular_only: true }
    }
}

/// The `eta` of the dielectric models: IOR inside / outside (Mitsuba's
/// `int_ior` / `ext_ior`), below 1 for a bubble.
pub(super) fn eta_param() -> ParamSpec {
    param("eta", ParamKind::Float, ParamValue::Float(1.5), "relative IOR, inside / outside").range(0.25, 4.0)
}

/// `specular_reflectance` and `specular_transmittance` of the dielectrics.
pub(super) fn tint_params() -> [ParamSpec; 2] {
    [
        param("specular_reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "multiplies reflection").range(0.0, 1.0),
        param("specular_transmittance", ParamKind::Spectrum, ParamValue::Float(1.0), "multiplies transmission")
            .range(0.0, 1.0),
    ]
}

/// What a scene gives a `thindielectric` (the table above).
#[derive(Clone, Debug)]
pub struct ThinDielectricMaterial {
    pub eta: f32,
    pub specular_reflectance: TexParam,
    pub specular_transmittance: TexParam,
}

impl BuiltinMaterial for ThinDielectricMaterial {
    const NAME: &'static str = "thindielectric";
    const DOC: &'static str = "a thin glass sheet: reflects or passes straight through, internal reflections summed";
    type Bxdf<'a> = ThinDielectricBxdf;

    fn params() -> Vec<ParamSpec> {
        let mut specs = vec![eta_param()];
        specs.extend(tint_params());
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // White sheets lose nothing.
        cases.iter_mut().filter(|c| c.label.starts_with("eta") || c.label == "defaults").for_each(|c| c.lossless = true);
        for eta in [1.0001, 2.4] {
            cases.push(Case::with(format!("eta={eta} white"), &[("eta", ParamValue::Float(eta))]).lossless());
        }
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<ThinDielectricMaterial> {
        Ok(ThinDielectricMaterial {
            eta: p.float("eta") as f32,
            specular_reflectance: ctx.tex_param(p, "specular_reflectance")?,
            specular_transmittance: ctx.tex_param(p, "specular_transmittance")?,
        })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> ThinDielectricBxdf {
        ThinDielectricBxdf {
            eta: self.eta,
            specular_reflectance: self.specular_reflectance.eval(uv),
            specular_transmittance: self.specular_transmittance.eval(uv),
        }
    }

    fn uses_uv(&self) -> bool {
        !self.specular_reflectance.is_const() || !self.specular_transmittance.is_const()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_reflectance_sums_the_internal_bounces() {
        let b = ThinDielectricBxdf { eta: 1.5, specular_reflectance: Rgb::WHITE, specular_transmittance: Rgb::WHITE };
        // Normal incidence: R = 0.04, R' = 0.08 / 1.04.
        assert!((b.reflectance(1.0) - 0.08 / 1.04).abs() < 1e-6);
        // The explicit series R + T² R Σ R^(2k) agrees at 60°.
        let r = fresnel_dielectric(0.5, 1.5);
        let series: f32 = r + (1.0 - r).powi(2) * (0..50).map(|k| r.powi(2 * k + 1)).sum::<f32>();
        assert!((b.reflectance(-0.5) - series).abs() < 1e-6);
    }
}
