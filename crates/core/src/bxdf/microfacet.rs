//! Microfacet normal distributions: GGX (Trowbridge–Reitz) and Beckmann,
//! isotropic or anisotropic, with Smith masking and visible-normal
//! sampling. Shared by every rough BxDF of this crate.
//!
//! | parameter | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `kind` | `distribution` | `distribution` | `ggx` or `beckmann` | `beckmann` (both) | the normal distribution D |
//! | `alpha_x` | `alpha` / `alphaU` | `alpha` / `alpha_u` | float or texture | 0.1 | roughness along the tangent x (RMS slope for Beckmann) |
//! | `alpha_y` | `alpha` / `alphaV` | `alpha` / `alpha_v` | float or texture | 0.1 | roughness along the bitangent y |
//! | (masking) | — | — | [`Masking`] | see each BxDF | Smith G2: height-correlated or separable |
//!
//! Mitsuba's `sampleVisible` / `sample_visible` (default true) is implied:
//! every model here samples visible normals. Mitsuba 0.5's third
//! distribution, `phong`, is not provided.
//!
//! Conventions: local frame, z = macro normal; microfacet normals `wm` have
//! wm.z > 0; `D` is normalised so that ∫ D(wm) cos θm dωm = 1.
//!
//! - **D.** GGX: `1 / (π αx αy (x²/αx² + y²/αy² + z²)²)`; Beckmann:
//!   `exp(-(x²/αx² + y²/αy²)/z²) / (π αx αy z⁴)`.
//! - **Λ.** With `a² = (αx² x² + αy² y²) / z²` (α² tan² θ along w):
//!   GGX `(√(1 + a²) - 1) / 2`; Beckmann, with `s = 1/a`,
//!   `(exp(-s²)/(s √π) - erfc(s)) / 2` (exact; Mitsuba uses Walter's
//!   rational fit of G1, within 0.35 %, which would make the visible-normal
//!   pdf integrate to 1 ± 0.3 % instead of 1).
//! - **G1** = 1 / (1 + Λ(w)).
//! - **G2.** [`Masking::HeightCorrelated`] `1 / (1 + Λ(wo) + Λ(wi))`
//!   (Heitz 2014, pbrt-v4), the default of the conductor and dielectric;
//!   [`Masking::Separable`] `G1(wo) G1(wi)`, what both Mitsuba 0.5 and
//!   Mitsuba 3 use in every microfacet plugin (and what this crate's
//!   `roughplastic` and `principled` use, to match them). The separable form
//!   ignores the correlation between masking and shadowing by the same
//!   heights, so it shadows more. They agree at normal incidence (Λ(wo)
//!   = 0) and part with obliquity; in a white furnace a white GGX
//!   conductor sphere renders E_avg = 0.409 (height-correlated) vs 0.377
//!   (separable) at α = 1, 0.700 vs 0.689 at α = 0.5, 0.9721 vs 0.9716 at
//!   α = 0.1 (measured when the models were written; the test
//!   `energy_compensation_restores_the_furnace` in roughconductor.rs
//!   prints the height-correlated furnace).
//! - **Visible normals.** `D_w(wm) = G1(w) max(0, w·wm) D(wm) / |cos θ|`,
//!   sampled exactly: GGX by the spherical-cap method of Dupuy & Benyoub
//!   (2023), Beckmann by Heitz & d'Eon (2014)'s stretch–sample-slopes–
//!   unstretch, the slope sampled by a safeguarded Newton inversion of its
//!   CDF (as Jakob's improved routine, which Mitsuba uses, does). For
//!   directions below the surface (dielectrics) the flipped direction -w
//!   is used: the visible normals from either side are the same facets.
//! - **Small α.** α is clamped to [`MIN_ALPHA`] = 1e-4 (pbrt-v4 and Mitsuba
//!   both do) so that D, Λ and the sampling stay finite. A distribution
//!   with max(αx, αy) < [`SMOOTH_ALPHA`] = 1e-3 is
//!   [`MicrofacetDistribution::is_effectively_smooth`] (pbrt-v4's rule): its
//!   lobe is narrower than 0.06°, which no image resolves, while its peak
//!   (3·10⁵ per sr) turns every light-sampled path into a firefly. The
//!   BxDFs then switch to their smooth (delta) counterpart, which has the
//!   same expected value without the noise; Mitsuba keeps the 1e-4 lobe.
//!
//! References: Walter et al. 2007, "Microfacet Models for Refraction through
//! Rough Surfaces"; Heitz 2014, "Understanding the Masking-Shadowing Function
//! in Microfacet-Based BRDFs"; Heitz & d'Eon 2014, "Importance Sampling
//! Microfacet-Based BSDFs using the Distribution of Visible Normals";
//! Heitz 2018, "Sampling the GGX Distribution of Visible Normals"; Dupuy &
//! Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps";
//! Jakob 2014, "An Improved Visible Normal Sampling Routine for the Beckmann
//! Distribution".

use super::special::{erf, erfc, erfinv};
use crate::context::BuildContext;
use crate::error::{Error, ErrorKind};
use crate::math::{Vec2, Vec3, PI};
use crate::registry::{param, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

/// Roughness below which α is clamped.
pub const MIN_ALPHA: f32 = 1e-4;
/// Roughness below which a distribution counts as a perfectly smooth surface.
pub const SMOOTH_ALPHA: f32 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MicrofacetKind {
    Ggx,
    Beckmann,
}

/// Which Smith shadowing–masking function G2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Masking {
    /// `1 / (1 + Λ(wo) + Λ(wi))`.
    #[default]
    HeightCorrelated,
    /// `G1(wo) G1(wi)`, Mitsuba's.
    Separable,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicrofacetDistribution {
    pub kind: MicrofacetKind,
    pub alpha_x: f32,
    pub alpha_y: f32,
}

impl MicrofacetDistribution {
    /// Clamps both roughnesses to [MIN_ALPHA, ∞); a NaN becomes MIN_ALPHA.
    pub fn new(kind: MicrofacetKind, alpha_x: f32, alpha_y: f32) -> Self {
        let clamp = |a: f32| if a >= MIN_ALPHA { a.min(1e4) } else { MIN_ALPHA };
        MicrofacetDistribution { kind, alpha_x: clamp(alpha_x), alpha_y: clamp(alpha_y) }
    }

    pub fn isotropic(kind: MicrofacetKind, alpha: f32) -> Self {
        Self::new(kind, alpha, alpha)
    }

    pub fn is_effectively_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < SMOOTH_ALPHA
    }

    pub fn is_isotropic(&self) -> bool {
        self.alpha_x == self.alpha_y
    }

    /// Normal distribution D(wm) for unit `wm`; 0 below the surface.
    #[inline]
    pub fn d(&self, wm: Vec3) -> f32 {
        if !(wm.z > 0.0) {
            return 0.0;
        }
        let (sx, sy) = (wm.x / self.alpha_x, wm.y / self.alpha_y);
        let norm = PI * self.alpha_x * self.alpha_y;
        match self.kind {
            MicrofacetKind::Ggx => {
                let e = sx * sx + sy * sy + wm.z * wm.z;
                1.0 / (norm * e * e)
            }
            MicrofacetKind::Beckmann => {
                let z2 = wm.z * wm.z;
                let exponent = (sx * sx + sy * sy) / z2;
                // exp(-80) = 2e-35: zero in every product the BxDFs form,
                // and it keeps z2² from underflowing into 0/0.
                if !(exponent < 80.0) {
                    return 0.0;
                }
                (-exponent).exp() / (norm * z2 * z2)
            }
        }
    }

    /// α² tan² θ of `w` along its azimuth; +inf at the horizon.
    #[inline]
    fn alpha2_tan2(&self, w: Vec3) -> f32 {
        let (ax, ay) = (self.alpha_x * w.x, self.alpha_y * w.y);
        (ax * ax + ay * ay) / (w.z * w.z)
    }

    /// Smith's Λ(w): the projected area of masked microfacets per unit
    /// projected area of the surface, for a direction w (either side).
    #[inline]
    pub fn lambda(&self, w: Vec3) -> f32 {
        let a2 = self.alpha2_tan2(w);
        if !(a2 > 0.0) {
            return 0.0; // normal incidence
        }
        if !a2.is_finite() {
            return f32::INFINITY;
        }
        match self.kind {
            // (√(1 + a²) - 1) / 2 without the cancellation at small a².
            MicrofacetKind::Ggx => a2 / (2.0 * (1.0 + (1.0 + a2).sqrt())),
            MicrofacetKind::Beckmann => {
                let s = 1.0 / (a2 as f64).sqrt();
                if s > 6.0 {
                    return 0.0; // Λ < 1e-17
                }
                let l = 0.5 * ((-s * s).exp() / (s * std::f64::consts::PI.sqrt()) - erfc(s));
                l.max(0.0) as f32
            }
        }
    }

    #[inline]
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Smith G2 for the pair (wo, wi).
    #[inline]
    pub fn g2(&self, wo: Vec3, wi: Vec3, masking: Masking) -> f32 {
        match masking {
            Masking::HeightCorrelated => 1.0 / (1.0 + self.lambda(wo) + self.lambda(wi)),
            Masking::Separable => self.g1(wo) * self.g1(wi),
        }
    }

    /// Density of visible normals seen from `w` (either side; see the
    /// module doc), per unit solid angle of `wm`.
    #[inline]
    pub fn d_visible(&self, w: Vec3, wm: Vec3) -> f32 {
        let w = if w.z < 0.0 { -w } else { w };
        let cos = w.dot(wm);
        if !(cos > 0.0 && w.z > 0.0) {
            return 0.0;
        }
        self.g1(w) * cos * self.d(wm) / w.z
    }

    /// A visible normal seen from `w` (either side), for `u` in [0, 1)².
    #[inline]
    pub fn sample_visible(&self, w: Vec3, u: [f32; 2]) -> Vec3 {
        let w = if w.z < 0.0 { -w } else { w };
        // Stretch to the configuration α = 1, where both distributions are
        // isotropic, sample there, and unstretch the normal.
        let ws = Vec3::new(self.alpha_x * w.x, self.alpha_y * w.y, w.z).normalize_or(Vec3::Z);
        let wm = match self.kind {
            MicrofacetKind::Ggx => {
                let h = spherical_cap_normal(ws, u);
                Vec3::new(self.alpha_x * h.x, self.alpha_y * h.y, h.z.max(0.0))
            }
            MicrofacetKind::Beckmann => {
                let [sx, sy] = beckmann_visible_slope(ws, u);
                // A slope (sx, sy) belongs to the normal (-sx, -sy, 1); the
                // stretch scales slopes by α.
                Vec3::new(-self.alpha_x * sx, -self.alpha_y * sy, 1.0)
            }
        };
        wm.normalize_or(Vec3::Z)
    }
}

/// GGX with α = 1 is the uniform distribution of the normals of a
/// hemisphere; its visible normals from `w` are h = c + w with c uniform
/// on the spherical cap z ≥ -w.z (Dupuy & Benyoub 2023). Returns h
/// unnormalised.
#[inline]
fn spherical_cap_normal(w: Vec3, u: [f32; 2]) -> Vec3 {
    let phi = 2.0 * PI * u[0];
    let z = (1.0 - u[1]) * (1.0 + w.z) - w.z;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = phi.sin_cos();
    Vec3::new(r * c, r * s, z) + w
}

/// Slopes of a visible normal of the α = 1 Beckmann surface seen from the
/// unit direction `w`, rotated into w's azimuth.
///
/// In w's azimuthal frame the visible slope density is
/// `max(0, cos θ - x sin θ) exp(-x² - y²) / π` (normalised by the
/// projected area), so y is an independent Gaussian of variance 1/2 and x
/// has the CDF `C(x) = cot θ √π/2 (1 + erf x) + exp(-x²)/2` on x < cot θ.
fn beckmann_visible_slope(w: Vec3, u: [f32; 2]) -> [f32; 2] {
    let (ux, uy) = ((u[0] as f64).clamp(1e-7, 1.0 - 1e-7), (u[1] as f64).clamp(1e-7, 1.0 - 1e-7));
    let sin_t = ((w.x * w.x + w.y * w.y) as f64).sqrt();
    let cos_t = (w.z as f64).max(0.0);
    if sin_t < 1e-4 {
        // Normal incidence: the slope density is the radial Gaussian.
        let r = (-(1.0 - ux).ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * uy).sin_cos();
        return [(r * c) as f32, (r * s) as f32];
    }
    let y = erfinv(2.0 * uy - 1.0);
    let x = if cos_t <= 0.0 {
        // Horizon: C(x) = exp(-x²)/2 on x < 0.
        -(-ux.ln()).sqrt()
    } else {
        let cot = cos_t / sin_t;
        let half_sqrt_pi = 0.5 * std::f64::consts::PI.sqrt();
        let cdf = |x: f64| cot * half_sqrt_pi * (1.0 + erf(x)) + 0.5 * (-x * x).exp();
        let target = ux * cdf(cot);
        // Bracket [lo, cot]: below -7 the density is < e^-49.
        let (mut lo, mut hi) = (-7.0f64, cot);
        // First guess from the pure-Gaussian limit (θ → 0).
        let mut x = erfinv(ux * (1.0 + erf(cot)) - 1.0).clamp(lo, hi);
        for _ in 0..40 {
            let residual = cdf(x) - target;
            if residual.abs() <= 1e-12 * target.max(1e-300) {
                break;
            }
            if residual > 0.0 {
                hi = x;
            } else {
                lo = x;
            }
            let slope = (cot - x) * (-x * x).exp();
            let newton = x - residual / slope;
            x = if slope > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            if hi - lo < 1e-12 {
                break;
            }
        }
        x
    };
    let (cp, sp) = (w.x as f64 / sin_t, w.y as f64 / sin_t);
    [(cp * x - sp * y) as f32, (sp * x + cp * y) as f32]
}

/// Mirror reflection of `wo` about the unit normal `n`.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * wo.dot(n) * n - wo
}

/// Refraction of `wo` through an interface with unit normal `n` and IOR
/// ratio `eta` (the side n points to over the other): `(wi, etap)` with
/// `etap` the ratio along the path (eta if wo is on n's side, else 1/eta),
/// or None under total internal reflection.
#[inline]
pub fn refract_about(wo: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let (mut cos_i, mut etap, mut n) = (wo.dot(n), eta, n);
    if cos_i < 0.0 {
        etap = 1.0 / etap;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (etap * etap);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(((-wo / etap + n * (cos_i / etap - cos_t)).normalize(), etap))
}

// ---------------------------------------------------------------------------
// The material side: roughness as a scene gives it

/// The names `distribution` takes.
pub const DISTRIBUTIONS: [&str; 2] = ["beckmann", "ggx"];
/// The names `masking` takes.
pub const MASKINGS: [&str; 2] = ["height_correlated", "separable"];

/// The roughness parameters of the Mitsuba-style models: `distribution`,
/// `alpha` (Mitsuba's convention: the distribution's α itself, not the
/// perceptual roughness, whose square it would be), and with `anisotropic`
/// also `alpha_u` / `alpha_v`, which replace `alpha` when given. Each α is
/// a float or a texture (its first channel, read linear).
pub fn roughness_params(anisotropic: bool) -> Vec<ParamSpec> {
    let mut specs = vec![
        param("distribution", ParamKind::String, ParamValue::String("beckmann".into()), "microfacet distribution")
            .choices(&DISTRIBUTIONS),
        param("alpha", ParamKind::FloatTexture, ParamValue::Float(0.1), "roughness α (not squared); below 1e-3 smooth")
            .range(0.0, 1.0),
    ];
    // No declared range for the anisotropic pair: its ends would make the
    // suites test α 1e-4 against 0.1, a lobe a thousand times narrower one
    // way than the other, which no quadrature of the sphere resolves. Values
    // are clamped to [1e-4, 1e4] as `alpha` is.
    if anisotropic {
        specs.push(param(
            "alpha_u",
            ParamKind::FloatTexture,
            ParamValue::Float(0.1),
            "α along the tangent (instead of alpha)",
        ));
        specs.push(param(
            "alpha_v",
            ParamKind::FloatTexture,
            ParamValue::Float(0.1),
            "α along the bitangent (instead of alpha)",
        ));
    }
    specs
}

/// The `masking` parameter: Smith's G2 height-correlated (default, the
/// more accurate) or separable (Mitsuba's, for renders that match it).
pub fn masking_param() -> ParamSpec {
    param("masking", ParamKind::String, ParamValue::String("height_correlated".into()), "Smith shadowing-masking G2")
        .choices(&MASKINGS)
}

/// The masking a checked `masking` parameter names.
pub fn masking(p: &CheckedParams) -> Masking {
    if p.string("masking") == "separable" {
        Masking::Separable
    } else {
        Masking::HeightCorrelated
    }
}

/// Roughness as a material holds it: constants or textures, resolved into
/// a [`MicrofacetDistribution`] per hit.
#[derive(Clone, Debug)]
pub struct Roughness {
    pub kind: MicrofacetKind,
    alpha_u: TexParam,
    /// None: isotropic (`alpha_u` for both).
    alpha_v: Option<TexParam>,
}

impl Roughness {
    /// Reads [`roughness_params`]: anisotropic when `alpha_u` or `alpha_v`
    /// is given (the other at its default, as Mitsuba 3), which is an
    /// error beside `alpha`.
    pub fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<Roughness> {
        let kind = if p.string("distribution") == "ggx" { MicrofacetKind::Ggx } else { MicrofacetKind::Beckmann };
        let anisotropic = p.is_given("alpha_u") || p.is_given("alpha_v");
        if anisotropic && p.is_given("alpha") {
            return Err(Error::new(ErrorKind::BadValue, "give alpha or alpha_u/alpha_v, not both"));
        }
        Ok(if anisotropic {
            Roughness { kind, alpha_u: ctx.tex_param(p, "alpha_u")?, alpha_v: Some(ctx.tex_param(p, "alpha_v")?) }
        } else {
            Roughness { kind, alpha_u: ctx.tex_param(p, "alpha")?, alpha_v: None }
        })
    }

    /// The distribution at texture coordinate `uv`.
    #[inline]
    pub fn at(&self, uv: Vec2) -> MicrofacetDistribution {
        let au = self.alpha_u.eval_scalar(uv);
        let av = self.alpha_v.as_ref().map_or(au, |t| t.eval_scalar(uv));
        MicrofacetDistribution::new(self.kind, au, av)
    }

    /// The constant distribution, when no α is a texture.
    pub fn as_const(&self) -> Option<MicrofacetDistribution> {
        let au = self.alpha_u.as_const()?.0[0];
        let av = match &self.alpha_v {
            Some(t) => t.as_const()?.0[0],
            None => au,
        };
        Some(MicrofacetDistribution::new(self.kind, au, av))
    }

    /// The largest α anywhere (a texture's maximum).
    pub fn max_alpha(&self) -> f32 {
        let v = self.alpha_v.as_ref().map_or(0.0, |t| t.max_value().0[0]);
        self.alpha_u.max_value().0[0].max(v)
    }

    /// Whether α differs between u and v somewhere.
    pub fn is_anisotropic(&self) -> bool {
        match (&self.alpha_v, self.alpha_u.as_const()) {
            (None, _) => false,
            (Some(v), Some(u)) => v.as_const() != Some(u),
            (Some(_), None) => true,
        }
    }

    pub fn uses_uv(&self) -> bool {
        !self.alpha_u.is_const() || self.alpha_v.as_ref().is_some_and(|t| !t.is_const())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::gauss_legendre::composite01;
    use crate::math::Pcg32;

    fn kinds() -> [MicrofacetKind; 2] {
        [MicrofacetKind::Ggx, MicrofacetKind::Beckmann]
    }

    fn spherical(cos_t: f64, phi: f64) -> Vec3 {
        let s = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, cos_t as f32)
    }

    /// ∫ over the upper hemisphere in (cos θ, φ), Gauss–Legendre, with the
    /// cos θ nodes refined towards 1 where narrow lobes live.
    fn integrate(f: impl Fn(Vec3) -> f64) -> f64 {
        let (x, wx) = composite01(64, 12);
        let (p, wp) = composite01(16, 12);
        let mut sum = 0.0;
        for (t, wt) in x.iter().zip(&wx) {
            // z = 1 - (1 - t)^4 concentrates nodes at the pole.
            let z = 1.0 - (1.0 - t).powi(4);
            let dz = 4.0 * (1.0 - t).powi(3);
            for (q, wq) in p.iter().zip(&wp) {
                sum += wt * wq * dz * 2.0 * std::f64::consts::PI * f(spherical(z, 2.0 * std::f64::consts::PI * q));
            }
        }
        sum
    }

    #[test]
    fn d_is_normalised_over_projected_area() {
        for kind in kinds() {
            for (ax, ay) in [(0.05, 0.05), (0.3, 0.3), (1.0, 1.0), (0.05, 0.5), (0.7, 0.2)] {
                let d = MicrofacetDistribution::new(kind, ax, ay);
                let s = integrate(|wm| d.d(wm) as f64 * wm.z as f64);
                assert!((s - 1.0).abs() < 1e-4, "{kind:?} ({ax}, {ay}): ∫D cos = {s}");
            }
        }
    }

    #[test]
    fn visible_normals_are_normalised() {
        // ∫ D_w(wm) dwm = 1 holds only if Λ is exactly Smith's for D.
        for kind in kinds() {
            for (ax, ay) in [(0.1, 0.1), (0.6, 0.6), (1.0, 1.0), (0.05, 0.5)] {
                let d = MicrofacetDistribution::new(kind, ax, ay);
                for cos in [1.0, 0.7, 0.2, 0.02] {
                    let w = spherical(cos, 0.9);
                    let s = integrate(|wm| d.d_visible(w, wm) as f64);
                    assert!((s - 1.0).abs() < 2e-4, "{kind:?} ({ax}, {ay}) cos {cos}: ∫D_w = {s}");
                }
            }
        }
    }

    #[test]
    fn ggx_lambda_matches_closed_form_and_g1_at_known_angle() {
        // α tan θ = 1: Λ = (√2 - 1)/2, G1 = 2 / (1 + √2).
        let d = MicrofacetDistribution::isotropic(MicrofacetKind::Ggx, 0.5);
        let w = spherical((1.0f64 / (1.0 + 4.0)).sqrt(), 0.3); // tan θ = 2
        assert!((d.lambda(w) - (2f32.sqrt() - 1.0) / 2.0).abs() < 1e-6);
        assert!((d.g1(w) - 2.0 / (1.0 + 2f32.sqrt())).abs() < 1e-6);
        // Beckmann at a = 1: Λ = (e^-1/√π - erfc 1)/2 = 0.0804.
        let b = MicrofacetDistribution::isotropic(MicrofacetKind::Beckmann, 0.5);
        let want = 0.5 * ((-1.0f64).exp() / std::f64::consts::PI.sqrt() - 0.157_299_207);
        assert!((b.lambda(w) as f64 - want).abs() < 1e-6, "{}", b.lambda(w));
    }

    #[test]
    fn tiny_alpha_stays_finite() {
        let mut rng = Pcg32::new(3, 4);
        for kind in kinds() {
            for (ax, ay) in [(0.0, 0.0), (1e-4, 1e-4), (1e-4, 1.0), (f32::NAN, 0.3)] {
                let d = MicrofacetDistribution::new(kind, ax, ay);
                for i in 0..2000 {
                    let w = if i == 0 {
                        Vec3::new(1.0, 0.0, 0.0)
                    } else {
                        spherical(rng.next_f32() as f64, 6.0 * rng.next_f32() as f64)
                    };
                    let wm = d.sample_visible(w, rng.next_2d());
                    assert!(wm.is_finite() && wm.z >= 0.0 && (wm.length() - 1.0).abs() < 1e-4, "{kind:?} {w} -> {wm}");
                    for v in [d.d(wm), d.lambda(w), d.g1(w), d.d_visible(w, wm), d.g2(w, wm, Masking::Separable)] {
                        assert!(!v.is_nan() && v >= 0.0, "{kind:?} ({ax}, {ay}): {v} at {w}, {wm}");
                    }
                }
            }
        }
    }

    #[test]
    fn height_correlated_g2_is_at_least_separable() {
        let d = MicrofacetDistribution::isotropic(MicrofacetKind::Ggx, 0.8);
        let (wo, wi) = (spherical(0.3, 0.0), spherical(0.5, 2.0));
        let (hc, sep) = (d.g2(wo, wi, Masking::HeightCorrelated), d.g2(wo, wi, Masking::Separable));
        // 1/(1+a+b) >= 1/((1+a)(1+b)) with equality only if a b = 0.
        assert!(hc > sep * 1.05, "{hc} vs {sep}");
    }

    #[test]
    fn refraction_about_a_tilted_normal_obeys_snell() {
        let n = Vec3::new(0.3, -0.2, 0.9).normalize();
        let wo = Vec3::new(-0.5, 0.4, 0.7).normalize();
        let (wi, etap) = refract_about(wo, n, 1.5).unwrap();
        assert_eq!(etap, 1.5);
        let (sin_o, sin_i) = (wo.cross(n).length(), wi.cross(n).length());
        assert!((sin_o - 1.5 * sin_i).abs() < 1e-5 && wi.dot(n) < 0.0);
        let (back, _) = refract_about(wi, n, 1.5).unwrap();
        assert!((back - wo).length() < 1e-5);
    }
}
