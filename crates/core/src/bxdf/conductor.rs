//! A smooth conductor: one delta reflection lobe weighted by the Fresnel
//! reflectance of a complex index of refraction `eta + i k` per RGB
//! channel (Mitsuba's `conductor`).
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `material` | string | `none` | a named metal (table below); `none` reflects everything |
//! | `eta` | rgb in [0, 1000] | from `material` | real part of the IOR, over the exterior's |
//! | `k` | rgb in [0, 1000] | from `material` | imaginary part (absorption) |
//! | `reflectance` | rgb or texture in [0, 1] | 1 | multiplies the reflection |
//!
//! Give `material` or `eta`/`k`, not both (a missing one of `eta`, `k` is
//! `none`'s: eta 0, k 1, for which the Fresnel term is exactly 1).
//! One-sided: seen from below it reflects nothing.
//!
//! The presets are Mitsuba 3's `data/ior/` spectra (Luxpop, after Palik's
//! *Handbook of Optical Constants of Solids*) integrated against the CIE
//! 1931 2° observer and converted to linear sRGB, eta and k separately.

use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::error::{Error, ErrorKind};
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

/// (name, eta, k) of the named metals.
pub const CONDUCTOR_PRESETS: [(&str, Rgb, Rgb); 5] = [
    ("Au", Rgb::new(0.143036, 0.375307, 1.442045), Rgb::new(3.982997, 2.385556, 1.603359)),
    ("Ag", Rgb::new(0.155276, 0.116728, 0.138388), Rgb::new(4.828355, 3.122222, 2.146901)),
    ("Cu", Rgb::new(0.201006, 0.923749, 1.102215), Rgb::new(3.913262, 2.453045, 2.14209)),
    ("Al", Rgb::new(1.657501, 0.880405, 0.521244), Rgb::new(9.223811, 6.269502, 4.837004)),
    ("Cr", Rgb::new(4.369668, 2.916505, 1.654905), Rgb::new(5.206547, 4.231306, 3.754699)),
];

const MATERIALS: [&str; 6] = ["none", "Au", "Ag", "Cu", "Al", "Cr"];

/// The complex IOR of `none`: F = 1 at every angle.
const PERFECT: (Rgb, Rgb) = (Rgb::BLACK, Rgb::WHITE);

/// Unpolarised reflectance of a conductor with complex IOR `eta + i k`
/// (relative to the exterior) for light arriving from outside at `cos_i`
/// (Born & Wolf, *Principles of Optics*, §13.2).
#[inline]
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    let c = cos_i.clamp(0.0, 1.0);
    let (c2, s2) = (c * c, 1.0 - c * c);
    // a² - b² = eta² - k² - sin²θ, a² + b² = |(eta + ik)² - sin²θ|.
    let t0 = eta * eta - k * k - s2;
    let a2_plus_b2 = (t0 * t0 + 4.0 * eta * eta * k * k).sqrt();
    let a = (0.5 * (a2_plus_b2 + t0)).max(0.0).sqrt();
    let (t1, t2) = (a2_plus_b2 + c2, 2.0 * a * c);
    let rs = (t1 - t2) / (t1 + t2);
    let (t3, t4) = (a2_plus_b2 * c2 + s2 * s2, t2 * s2);
    // t3 + t4 = 0 only at normal incidence on eta = k = 0, where rp = rs.
    let rp = if t3 + t4 > 0.0 { rs * (t3 - t4) / (t3 + t4) } else { rs };
    let r = 0.5 * (rs + rp);
    if r.is_finite() {
        r.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

#[derive(Clone, Debug)]
pub struct ConductorMaterial {
    pub eta: Rgb,
    pub k: Rgb,
    pub reflectance: TexParam,
}

#[derive(Clone, Copy, Debug)]
pub struct ConductorBxdf {
    pub eta: Rgb,
    pub k: Rgb,
    pub r: Rgb,
}

impl ConductorBxdf {
    /// The Fresnel reflectance per channel at `cos_i`.
    #[inline]
    pub fn fresnel(&self, cos_i: f32) -> Rgb {
        Rgb(std::array::from_fn(|c| fresnel_conductor(cos_i, self.eta.0[c], self.k.0[c])))
    }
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
        Some(BsdfSample { wi, f: self.fresnel(wo.z) * self.r / wi.z, pdf: 1.0, delta: true, eta: 1.0 })
    }

    fn pdf(&self, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        0.0
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: true }
    }
}

impl BuiltinMaterial for ConductorMaterial {
    const NAME: &'static str = "conductor";
    const DOC: &'static str = "smooth metal: a complex IOR per channel, or a named metal";
    type Bxdf = ConductorBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![
            param("material", ParamKind::String, ParamValue::String("none".into()), "a named metal (none: F = 1)")
                .choices(&MATERIALS),
            param("eta", ParamKind::Rgb, ParamValue::Float(PERFECT.0.0[0] as f64), "real part of the IOR (instead of material)")
                .range(0.0, 1e3),
            param("k", ParamKind::Rgb, ParamValue::Float(PERFECT.1.0[0] as f64), "imaginary part of the IOR (instead of material)")
                .range(0.0, 1e3),
            param("reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "multiplies the reflection").range(0.0, 1.0),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // `none` at full reflectance loses nothing.
        cases.iter_mut().filter(|c| c.label == "defaults" || c.label == "material=none").for_each(|c| c.lossless = true);
        cases.push(Case::with("gold, tinted", &[("material", ParamValue::String("Au".into())), ("reflectance", ParamValue::Rgb([0.9, 0.8, 0.7]))]));
        cases.push(Case::with("eta 1.5, k 0 (a dielectric's reflection)", &[("eta", ParamValue::Float(1.5)), ("k", ParamValue::Float(0.0))]));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<ConductorMaterial> {
        let custom = p.is_given("eta") || p.is_given("k");
        let (eta, k) = match p.string("material") {
            _ if custom && p.is_given("material") => {
                return Err(Error::new(ErrorKind::BadValue, "conductor: give material or eta/k, not both"));
            }
            _ if custom => (p.rgb("eta"), p.rgb("k")),
            "none" => PERFECT,
            name => CONDUCTOR_PRESETS.iter().find(|m| m.0 == name).map(|m| (m.1, m.2)).expect("a declared choice"),
        };
        Ok(ConductorMaterial { eta, k, reflectance: ctx.tex_param(p, "reflectance")? })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> ConductorBxdf {
        ConductorBxdf { eta: self.eta, k: self.k, r: self.reflectance.eval(uv) }
    }

    fn uses_uv(&self) -> bool {
        !self.reflectance.is_const()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::fresnel_dielectric;

    #[test]
    fn fresnel_matches_closed_forms() {
        // Normal incidence: ((n - 1)² + k²) / ((n + 1)² + k²).
        for (n, k) in [(0.2f32, 3.9f32), (1.66, 9.2), (4.4, 5.2), (1.5, 0.0)] {
            let want = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
            assert!((fresnel_conductor(1.0, n, k) - want).abs() < 1e-6, "n {n} k {k}");
        }
        // k = 0 is a dielectric seen from outside, at every angle.
        for i in 0..=20 {
            let c = i as f32 / 20.0;
            assert!((fresnel_conductor(c, 1.5, 0.0) - fresnel_dielectric(c, 1.5)).abs() < 1e-5, "cos {c}");
        }
        // `none` reflects everything, and grazing light is reflected whole.
        for i in 0..=20 {
            assert_eq!(fresnel_conductor(i as f32 / 20.0, 0.0, 1.0), 1.0);
        }
        assert!((fresnel_conductor(0.0, 0.2, 3.9) - 1.0).abs() < 1e-6);
    }
}
