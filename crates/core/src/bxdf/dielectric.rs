//! A smooth dielectric interface: exact Fresnel reflectance for unpolarised
//! light, Snell refraction, total internal reflection. Reflection or
//! refraction is chosen with probability R or T = 1 - R, so the throughput
//! is exactly 1 (times the tint on refraction). Radiance is divided by eta^2
//! on refraction for camera paths (TransportMode::Radiance), as light is
//! compressed into a smaller solid angle entering a denser medium.
//!
//! The normal (z) points outside: wo.z < 0 means the ray arrives from
//! inside, where the relative IOR is 1 / eta.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `eta` | float in [0.25, 4] | 1.5 | IOR inside / outside (MTL `Ni`); below 1 for a bubble |
//! | `tint` | rgb in [0, 1] | 1 | transmission colour (the course's MTL `Tr`) |

use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

/// The parameters are constants, so the material is its BxDF.
#[derive(Clone, Copy, Debug)]
pub struct DielectricMaterial(pub DielectricBxdf);

#[derive(Clone, Copy, Debug)]
pub struct DielectricBxdf {
    pub eta: f32,
    pub tint: Rgb,
}

/// Fresnel reflectance of a dielectric interface; `cos_i` is signed (negative
/// from inside), `eta` = IOR inside / outside.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let (mut cos_i, mut eta) = (cos_i.clamp(-1.0, 1.0), eta);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Refracts `wo` through the interface with normal +z; returns the
/// transmitted direction and the relative IOR along the path, or None under
/// total internal reflection.
pub fn refract(wo: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let (mut cos_i, mut eta, mut n) = (wo.z, eta, Vec3::Z);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let wt = -wo / eta + n * (cos_i / eta - cos_t);
    Some((wt.normalize(), eta))
}

impl BxdfModel for DielectricBxdf {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    fn sample_f(&self, wo: Vec3, uc: f32, _u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let r = fresnel_dielectric(wo.z, self.eta);
        let t = 1.0 - r;
        if uc < r || t <= 0.0 {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample { wi, f: Rgb::splat(r / wi.z.abs()), pdf: r, delta: true, eta: 1.0 });
        }
        let (wi, etap) = refract(wo, self.eta)?;
        if wi.z == 0.0 {
            return None;
        }
        let mut ft = self.tint * (t / wi.z.abs());
        if mode == TransportMode::Radiance {
            ft = ft / (etap * etap);
        }
        Some(BsdfSample { wi, f: ft, pdf: t, delta: true, eta: etap })
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: true, specular_only: true }
    }
}

impl BuiltinMaterial for DielectricMaterial {
    const NAME: &'static str = "dielectric";
    const DOC: &'static str = "smooth dielectric interface (glass, water)";
    type Bxdf<'a> = DielectricBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![
            param("eta", ParamKind::Float, ParamValue::Float(1.5), "IOR inside / outside").range(0.25, 4.0),
            param("tint", ParamKind::Rgb, ParamValue::Float(1.0), "transmission colour").range(0.0, 1.0),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.extend([1.0001, 1.33, 2.4].map(|eta| Case::with(format!("eta={eta}"), &[("eta", ParamValue::Float(eta))])));
        // White tint: everything is reflected or transmitted.
        for c in &mut cases {
            c.lossless = c.label != "tint=0";
        }
        cases.push(Case::with("eta=1.5 tinted", &[("tint", ParamValue::Rgb([0.8, 1.0, 0.95]))]));
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<DielectricMaterial> {
        Ok(DielectricMaterial(DielectricBxdf { eta: p.float("eta") as f32, tint: p.rgb("tint") }))
    }

    #[inline]
    fn bxdf(&self, _: Vec2) -> DielectricBxdf {
        self.0
    }

    fn uses_uv(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_matches_known_values() {
        // Normal incidence: ((eta - 1) / (eta + 1))^2 = 0.04 for 1.5.
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((fresnel_dielectric(-1.0, 1.5) - 0.04).abs() < 1e-6);
        // Total internal reflection past the critical angle from inside.
        let crit = (1.0f32 / 1.5).asin();
        assert_eq!(fresnel_dielectric(-(crit + 0.01).cos(), 1.5), 1.0);
        // Brewster's angle: the parallel part vanishes, R = r_perp^2 / 2.
        let b = 1.5f32.atan();
        let (ci, ct) = (b.cos(), (b.sin() / 1.5).asin().cos());
        let r_perp = (ci - 1.5 * ct) / (ci + 1.5 * ct);
        assert!((fresnel_dielectric(ci, 1.5) - 0.5 * r_perp * r_perp).abs() < 1e-6);
    }

    #[test]
    fn radiance_is_divided_by_eta_squared_on_refraction_and_importance_is_not() {
        let b = DielectricBxdf { eta: 1.5, tint: Rgb::new(1.0, 0.5, 0.25) };
        let wo = Vec3::new(0.6, 0.0, 0.8);
        for (mode, scale) in [(TransportMode::Radiance, 1.0 / 2.25), (TransportMode::Importance, 1.0)] {
            // uc = 0.999 picks refraction (R is 0.04 here).
            let s = b.sample_f(wo, 0.999, [0.5, 0.5], mode).unwrap();
            assert!(s.delta && s.wi.z < 0.0 && s.eta == 1.5);
            let w = s.f * (s.wi.z.abs() / s.pdf);
            assert!((w.r() - scale).abs() < 1e-5 && (w.g() - 0.5 * scale).abs() < 1e-5, "{mode:?}: {w:?}");
            // From inside (wo below the surface) the relative IOR is 1/1.5,
            // so radiance grows by 2.25 on the way out.
            let s = b.sample_f(s.wi, 0.999, [0.5, 0.5], mode).unwrap();
            assert!(s.wi.z > 0.0);
            let w = s.f * (s.wi.z.abs() / s.pdf);
            assert!((w.r() - 1.0 / scale).abs() < 1e-4, "{mode:?} from inside: {w:?}");
        }
    }

    #[test]
    fn refraction_obeys_snell() {
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let (wt, etap) = refract(wo, 1.5).unwrap();
        assert_eq!(etap, 1.5);
        let (sin_i, sin_t) = (0.6f32, (wt.x * wt.x + wt.y * wt.y).sqrt());
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-6 && wt.z < 0.0 && wt.x < 0.0);
        // Reversibility: refracting the transmitted direction gives wo back.
        let (back, etap) = refract(wt, 1.5).unwrap();
        assert!((etap - 1.0 / 1.5).abs() < 1e-6);
        assert!((back - wo).length() < 1e-5);
    }
}
