//! Fresnel reflectance: exact dielectric, Schlick's approximation,
//! conductors with a complex IOR per RGB channel, and the named conductor
//! presets of Mitsuba's `material` parameter.
//!
//! | parameter | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | conductor preset | `material` | `material` | string | `Cu` (0.5), `none` (3) | named complex IOR, table below |
//! | `eta` | `eta` | `eta` | rgb | from `material` | real part of the conductor's IOR, over the exterior's |
//! | `k` | `k` | `k` | rgb | from `material` | imaginary part (absorption) |
//! | exterior | `extEta` | — | float or IOR name | `air` = 1.000277 (0.5); 1 (3) | Mitsuba 0.5 divides eta and k by it |
//!
//! Conventions: `cos_i` is the cosine between the incident direction and
//! the (micro)normal; dielectric `eta` is IOR inside / outside and `cos_i < 0`
//! means incidence from inside. Conductors are one-sided (`cos_i` ≥ 0).
//!
//! **Presets.** RGB values of Mitsuba 3's RGB variants: its `data/ior/`
//! spectra (Luxpop database, after Palik, *Handbook of Optical Constants
//! of Solids*, 1985–1998, merged with CXRO/LLNL data; the same files ship
//! with Mitsuba 0.5 and, per Mitsuba 3's documentation, with pbrt-v3),
//! integrated against the CIE 1931 2° observer with no illuminant and
//! converted to linear sRGB, eta and k separately. `examples/gen_conductor_rgb.rs`
//! computes them from Mitsuba 0.5's `data/ior/*.spd` files (its doc block
//! says how to run it). `none`
//! is Mitsuba's "no material profile": a perfect mirror (eta = 0, k = 1 gives
//! F = 1 exactly; here it is [`ConductorFresnel::Perfect`], which skips the
//! arithmetic).
//!
//! References: Born & Wolf, *Principles of Optics*, §1.5 and §13.2
//! (dielectric and conducting interfaces); Schlick 1994, "An Inexpensive
//! BRDF Model for Physically-based Rendering"; Burley 2012, "Physically
//! Based Shading at Disney" (the `specular` ↔ F0 mapping).

pub use super::dielectric::fresnel_dielectric;
use super::gauss_legendre::gauss_legendre01;
use crate::error::{Error, ErrorKind};
use crate::math::Rgb;
use crate::registry::{param, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

/// (name, eta, k) as Mitsuba 3's RGB variants see its presets.
pub const CONDUCTOR_PRESETS: [(&str, Rgb, Rgb); 5] = [
    ("Au", Rgb::new(0.143036, 0.375307, 1.442045), Rgb::new(3.982997, 2.385556, 1.603359)),
    ("Ag", Rgb::new(0.155276, 0.116728, 0.138388), Rgb::new(4.828355, 3.122222, 2.146901)),
    ("Cu", Rgb::new(0.201006, 0.923749, 1.102215), Rgb::new(3.913262, 2.453045, 2.14209)),
    ("Al", Rgb::new(1.657501, 0.880405, 0.521244), Rgb::new(9.223811, 6.269502, 4.837004)),
    ("Cr", Rgb::new(4.369668, 2.916505, 1.654905), Rgb::new(5.206547, 4.231306, 3.754699)),
];

/// Mitsuba 0.5's default exterior IOR for conductors (`extEta` = air).
pub const AIR_IOR: f32 = 1.000277;

/// The Fresnel reflectance of a conductor interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConductorFresnel {
    /// F = 1: Mitsuba's `material = none`.
    Perfect,
    /// Complex IOR eta + i k per channel, relative to the exterior.
    Complex { eta: Rgb, k: Rgb },
    /// Schlick's approximation with normal-incidence reflectance `f0`, as
    /// the principled BSDF's metal uses it (Mitsuba's `calc_schlick`: for
    /// eta < 1 the cosine is taken on the transmitted side).
    Schlick { f0: Rgb, eta: f32 },
}

impl ConductorFresnel {
    /// A named preset (`none`, `Au`, `Ag`, `Cu`, `Al`, `Cr`), case-sensitive
    /// like Mitsuba's file names; `exterior_ior` divides eta and k (pass
    /// [`AIR_IOR`] for Mitsuba 0.5's default, 1 for Mitsuba 3).
    pub fn preset(name: &str, exterior_ior: f32) -> Option<ConductorFresnel> {
        if name == "none" {
            return Some(ConductorFresnel::Perfect);
        }
        let (_, eta, k) = CONDUCTOR_PRESETS.iter().find(|p| p.0 == name)?;
        Some(ConductorFresnel::Complex { eta: *eta / exterior_ior, k: *k / exterior_ior })
    }

    #[inline]
    pub fn eval(&self, cos_i: f32) -> Rgb {
        match *self {
            ConductorFresnel::Perfect => Rgb::WHITE,
            ConductorFresnel::Complex { eta, k } => {
                Rgb(std::array::from_fn(|c| fresnel_conductor(cos_i, eta.0[c], k.0[c])))
            }
            ConductorFresnel::Schlick { f0, eta } => {
                let cos = if eta > 1.0 { cos_i } else { (1.0 - (1.0 - cos_i * cos_i) / (eta * eta)).max(0.0).sqrt() };
                let w = schlick_weight(cos);
                f0.map(|f| w + f * (1.0 - w))
            }
        }
    }

    /// Hemispherical average 2∫ F(μ) μ dμ (Kulla & Conty's F_avg).
    pub fn average(&self) -> Rgb {
        match *self {
            ConductorFresnel::Perfect => Rgb::WHITE,
            ConductorFresnel::Complex { .. } | ConductorFresnel::Schlick { .. } => {
                let (x, w) = gauss_legendre01(24);
                let mut sum = Rgb::BLACK;
                for (mu, w) in x.iter().zip(&w) {
                    sum += self.eval(*mu as f32) * (2.0 * mu * w) as f32;
                }
                sum
            }
        }
    }
}

/// The names `material` takes.
pub const CONDUCTOR_MATERIALS: [&str; 6] = ["none", "Au", "Ag", "Cu", "Al", "Cr"];

/// The conductor parameters of `conductor` and `roughconductor`: a named
/// `material`, or its complex IOR `eta` + i `k` (relative to the exterior).
pub fn conductor_params() -> Vec<ParamSpec> {
    vec![
        param("material", ParamKind::String, ParamValue::String("none".into()), "a named metal (none: F = 1)")
            .choices(&CONDUCTOR_MATERIALS),
        param("eta", ParamKind::Rgb, ParamValue::Float(0.0), "real part of the IOR (instead of material)")
            .range(0.0, 1e3),
        param("k", ParamKind::Rgb, ParamValue::Float(1.0), "imaginary part of the IOR (instead of material)")
            .range(0.0, 1e3),
    ]
}

/// The Fresnel term [`conductor_params`] describe. Giving `material` and
/// `eta`/`k` together is an error; a missing one of `eta`, `k` is `none`'s
/// (eta 0, k 1, for which the term is exactly 1).
pub fn conductor_fresnel(p: &CheckedParams) -> Result<ConductorFresnel> {
    let custom = p.is_given("eta") || p.is_given("k");
    if custom && p.is_given("material") {
        return Err(Error::new(ErrorKind::BadValue, "give material or eta/k, not both"));
    }
    if custom {
        return Ok(ConductorFresnel::Complex { eta: p.rgb("eta"), k: p.rgb("k") });
    }
    Ok(ConductorFresnel::preset(p.string("material"), 1.0).expect("a declared choice"))
}

/// Unpolarised reflectance of a conductor with complex IOR `eta + i k`
/// (relative to the exterior), light arriving from outside at `cos_i`.
///
/// With a² - b² = eta² - k² - sin²θ and a² + b² = |(eta + ik)² - sin²θ|
/// (Born & Wolf §13.2): Rs = ((a² + b²) + cos² - 2a cos) / (… + 2a cos),
/// Rp = Rs ((a² + b²) cos² + sin⁴ - 2a cos sin²) / (… + 2a cos sin²).
#[inline]
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    let c = cos_i.clamp(0.0, 1.0);
    let (c2, s2) = (c * c, 1.0 - c * c);
    let t0 = eta * eta - k * k - s2;
    let a2_plus_b2 = (t0 * t0 + 4.0 * eta * eta * k * k).sqrt();
    let a = (0.5 * (a2_plus_b2 + t0)).max(0.0).sqrt();
    let t1 = a2_plus_b2 + c2;
    let t2 = 2.0 * a * c;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = a2_plus_b2 * c2 + s2 * s2;
    let t4 = t2 * s2;
    // t3 + t4 = 0 only for eta = k = 0 at normal incidence (no interface).
    let rp = if t3 + t4 > 0.0 { rs * (t3 - t4) / (t3 + t4) } else { rs };
    let r = 0.5 * (rs + rp);
    if r.is_finite() {
        r.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// (1 - cos)⁵ on [0, 1], the weight of Schlick's approximation.
#[inline]
pub fn schlick_weight(cos: f32) -> f32 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// Schlick's approximation F0 + (1 - F0)(1 - cos)⁵, per channel.
#[inline]
pub fn fresnel_schlick(f0: Rgb, cos: f32) -> Rgb {
    let w = schlick_weight(cos);
    f0.map(|f| f + (1.0 - f) * w)
}

/// Normal-incidence reflectance ((eta - 1) / (eta + 1))² of a dielectric.
#[inline]
pub fn schlick_f0(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// The relative IOR whose F0 is 0.08 × `specular` (Burley 2012's mapping,
/// and Mitsuba 3's principled `specular`): inverts
/// F0 = ((eta - 1)/(eta + 1))².
#[inline]
pub fn eta_from_specular(specular: f32) -> f32 {
    2.0 / (1.0 - (0.08 * specular).sqrt()) - 1.0
}

/// Diffuse (cosine-weighted hemispherical) Fresnel reflectance
/// 2∫₀¹ F(μ, eta) μ dμ of a dielectric interface seen from the side where
/// the relative IOR is `eta` (eta < 1: from inside, total internal
/// reflection included). Mitsuba's `fresnelDiffuseReflectance(eta)`; here
/// by Gauss–Legendre quadrature split at the critical angle, where F has
/// a square-root kink (accurate to ~1e-9).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let eta = eta as f64;
    // F(μ) in f64, from the side where the relative IOR is eta.
    let fresnel = |mu: f64| -> f64 {
        let sin2_t = (1.0 - mu * mu) / (eta * eta);
        if sin2_t >= 1.0 {
            return 1.0;
        }
        let ct = (1.0 - sin2_t).sqrt();
        let rs = (mu - eta * ct) / (mu + eta * ct);
        let rp = (eta * mu - ct) / (eta * mu + ct);
        0.5 * (rs * rs + rp * rp)
    };
    let (x, w) = gauss_legendre01(48);
    // Below the critical cosine mu_c everything reflects; above it the
    // substitution mu = mu_c + (1 - mu_c) v² removes the kink at mu_c.
    let mu_c = if eta < 1.0 { (1.0 - eta * eta).sqrt() } else { 0.0 };
    let mut sum = mu_c * mu_c;
    for (v, w) in x.iter().zip(&w) {
        let mu = mu_c + (1.0 - mu_c) * v * v;
        sum += w * 2.0 * mu * fresnel(mu) * 2.0 * (1.0 - mu_c) * v;
    }
    sum as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conductor_matches_dielectric_when_k_is_zero() {
        for cos in [1.0, 0.8, 0.5, 0.2, 0.01] {
            let (a, b) = (fresnel_conductor(cos, 1.5, 0.0), fresnel_dielectric(cos, 1.5));
            assert!((a - b).abs() < 1e-5, "cos {cos}: {a} vs {b}");
        }
    }

    #[test]
    fn conductor_at_normal_incidence_is_the_textbook_value() {
        // ((n-1)² + k²) / ((n+1)² + k²) for gold's green channel.
        let (n, k) = (0.375307f32, 2.385556f32);
        let want = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
        assert!((fresnel_conductor(1.0, n, k) - want).abs() < 1e-6);
        // Grazing incidence reflects everything; eta = 0, k = 1 is a mirror.
        assert!((fresnel_conductor(0.0, n, k) - 1.0).abs() < 1e-6);
        for cos in [1.0, 0.5, 0.1] {
            assert!((fresnel_conductor(cos, 0.0, 1.0) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn presets_have_their_known_colours() {
        // Gold reflects red more than blue, silver is nearly neutral and
        // bright; all are well below 1 at normal incidence except none.
        let au = ConductorFresnel::preset("Au", 1.0).unwrap().eval(1.0);
        assert!(au.r() > 0.9 && au.b() < 0.45, "{au:?}");
        let ag = ConductorFresnel::preset("Ag", 1.0).unwrap().eval(1.0);
        assert!(ag.0.iter().all(|&c| c > 0.9), "{ag:?}");
        let cu = ConductorFresnel::preset("Cu", 1.0).unwrap().eval(1.0);
        assert!(cu.r() > cu.g() && cu.g() > cu.b(), "{cu:?}");
        assert_eq!(ConductorFresnel::preset("none", 1.0), Some(ConductorFresnel::Perfect));
        assert_eq!(ConductorFresnel::preset("Unobtainium", 1.0), None);
    }

    #[test]
    fn diffuse_reflectance_obeys_the_smooth_interface_identity() {
        // Energy through a smooth interface: 1 - Fdr(1/eta) = (1 - Fdr(eta)) / eta².
        for eta in [1.0001f32, 1.33, 1.5, 2.4] {
            let (ext, int) = (fresnel_diffuse_reflectance(eta), fresnel_diffuse_reflectance(1.0 / eta));
            assert!(((1.0 - int) - (1.0 - ext) / (eta * eta)).abs() < 2e-6, "eta {eta}: {ext} {int}");
        }
        // Known value: Fdr(1.5) = 0.0918 (e.g. d'Eon & Irving 2011).
        assert!((fresnel_diffuse_reflectance(1.5) - 0.0918).abs() < 2e-4);
    }

    #[test]
    fn principled_specular_maps_to_f0() {
        for s in [0.1f32, 0.5, 1.0] {
            assert!((schlick_f0(eta_from_specular(s)) - 0.08 * s).abs() < 1e-6);
        }
        assert!((eta_from_specular(0.5) - 1.5).abs() < 1e-5);
    }
}
