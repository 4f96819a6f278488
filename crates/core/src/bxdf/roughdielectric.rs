//! Rough dielectric (Mitsuba `roughdielectric`): a rough interface between
//! two dielectrics, microfacet reflection and refraction after Walter et
//! al. 2007, single scattering.
//!
//! | field | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `distribution.kind` | `distribution` | `distribution` | `beckmann`, `ggx` | `beckmann` | microfacet D |
//! | `distribution.alpha_x`, `alpha_y` | `alpha` or `alphaU`, `alphaV` | `alpha` or `alpha_u`, `alpha_v` | float or texture | 0.1 | roughness |
//! | `eta` | `intIOR` / `extIOR` | `int_ior` / `ext_ior` | float or IOR name | bk7 1.5046 / air 1.000277 | relative IOR inside / outside |
//! | `specular_reflectance` | `specularReflectance` | `specular_reflectance` | rgb or texture | 1 | multiplies reflection |
//! | `specular_transmittance` | `specularTransmittance` | `specular_transmittance` | rgb or texture | 1 | multiplies transmission |
//! | `masking` | — (separable) | — (separable) | [`Masking`] | height-correlated | Smith G2 |
//!
//! Conventions: z (the normal) points outside; wo.z < 0 means the ray
//! arrives from inside, where the relative IOR is 1/eta. With
//! `etap` = eta if wo.z > 0 else 1/eta and the generalised half vector
//! wm = ±normalize(wo + etap wi) (wm.z > 0; `wo + wi` for reflection):
//!
//! - reflection: f = Rs F D G2 / (4 |cos θo cos θi|);
//! - transmission: f = Ts (1 - F) D G2 |wi·wm| |wo·wm| / (|cos θo cos θi| (wi·wm + wo·wm/etap)²),
//!   divided by etap² in `TransportMode::Radiance` (radiance is compressed
//!   into a smaller solid angle entering the denser side) and not in
//!   `Importance` — the existing `DielectricBxdf`'s convention, and
//!   Mitsuba 3's (its "missing term in the original paper");
//!
//! with F = F(wo·wm) the exact dielectric Fresnel term. Microfacets facing
//! away from wo or wi contribute nothing. Sampling: a visible normal from
//! wo (from -wo when wo is inside), then reflection with probability F or
//! refraction with probability 1 - F (tints do not steer it, as in
//! Mitsuba), so pdf = F D_wo(wm) / (4 |wo·wm|) for reflection and
//! (1 - F) D_wo(wm) |wi·wm| / (wi·wm + wo·wm/etap)² for transmission.
//!
//! Reciprocity: reflection is symmetric; transmission obeys
//! f(wo, wi) / etap(wi)² = f(wi, wo) / etap(wo)² (importance mode), the
//! generalised reciprocity of refraction; the suite checks reflection pairs.
//!
//! Effectively smooth: when the distribution is (α < 1e-3) or the
//! interface is nearly index-matched (|eta - 1| < 1e-3: reflectance
//! < 2.5e-7, and refraction bends rays by less than 1e-3 tan θm, a lobe no
//! f32 half vector resolves), this is a smooth dielectric with both tints:
//! delta reflection with probability F(cos θo), delta refraction otherwise.

use super::fresnel::fresnel_dielectric;
use super::microfacet::{masking, masking_param, reflect, refract_about, roughness_params, Masking, MicrofacetDistribution, Roughness};
use super::thindielectric::{eta_param, tint_params};
use super::{refract, BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{Case, CheckedParams, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

/// |eta - 1| below which the interface counts as smooth.
pub const INDEX_MATCHED: f32 = 1e-3;

#[derive(Clone, Copy, Debug)]
pub struct RoughDielectricBxdf {
    pub distribution: MicrofacetDistribution,
    pub eta: f32,
    pub specular_reflectance: Rgb,
    pub specular_transmittance: Rgb,
    pub masking: Masking,
}

impl RoughDielectricBxdf {
    pub fn new(distribution: MicrofacetDistribution, eta: f32) -> Self {
        RoughDielectricBxdf {
            distribution,
            eta,
            specular_reflectance: Rgb::WHITE,
            specular_transmittance: Rgb::WHITE,
            masking: Masking::default(),
        }
    }

    pub fn is_effectively_smooth(&self) -> bool {
        self.distribution.is_effectively_smooth() || (self.eta - 1.0).abs() < INDEX_MATCHED
    }

    /// f and pdf of the rough interface for the pair (wo, wi).
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        let (cos_o, cos_i) = (wo.z, wi.z);
        if cos_o == 0.0 || cos_i == 0.0 || !(wo.is_finite() && wi.is_finite()) {
            return (Rgb::BLACK, 0.0);
        }
        let reflection = cos_o * cos_i > 0.0;
        let etap = if reflection {
            1.0
        } else if cos_o > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let sum = wi * etap + wo;
        let length = sum.length();
        if !(length > 0.0) {
            return (Rgb::BLACK, 0.0);
        }
        let wm = sum / length;
        let (wm, sign) = if wm.z < 0.0 { (-wm, -1.0) } else { (wm, 1.0) };
        let (dot_o, dot_i) = if reflection {
            // wo·wm = wi·wm = ±|wo + wi| / 2: symmetric in (wo, wi) and free
            // of the cancellation in 1 + wo·wi, where the Fresnel term of
            // internal reflection is steep (near the critical angle).
            let c = sign * 0.5 * length;
            (c, c)
        } else {
            (wo.dot(wm), wi.dot(wm))
        };
        // Facets seen from the back by either direction take no part.
        if dot_o * cos_o <= 0.0 || dot_i * cos_i <= 0.0 {
            return (Rgb::BLACK, 0.0);
        }
        let d = &self.distribution;
        let fresnel = fresnel_dielectric(dot_o, self.eta);
        let dm = d.d(wm);
        let g = d.g2(wo, wi, self.masking);
        let visible = d.d_visible(wo, wm);
        if reflection {
            let f = self.specular_reflectance * (fresnel * dm * g / (4.0 * (cos_o * cos_i).abs()));
            let pdf = fresnel * visible / (4.0 * dot_o.abs());
            (f, pdf)
        } else {
            let t = 1.0 - fresnel;
            let denom = {
                let x = dot_i + dot_o / etap;
                x * x
            };
            if !(denom > 0.0) {
                return (Rgb::BLACK, 0.0);
            }
            let mut ft = t * dm * g * (dot_i * dot_o).abs() / ((cos_o * cos_i).abs() * denom);
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            let pdf = t * visible * dot_i.abs() / denom;
            (self.specular_transmittance * ft, pdf)
        }
    }

    /// The smooth interface with both tints (see the module doc).
    fn sample_smooth(&self, wo: Vec3, uc: f32, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let r = fresnel_dielectric(wo.z, self.eta);
        if uc < r || r >= 1.0 {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample { wi, f: self.specular_reflectance * (r / wi.z.abs()), pdf: r, delta: true, eta: 1.0 });
        }
        let (wi, etap) = refract(wo, self.eta)?;
        if wi.z == 0.0 {
            return None;
        }
        let t = 1.0 - r;
        let mut ft = t / wi.z.abs();
        if mode == TransportMode::Radiance {
            ft /= etap * etap;
        }
        Some(BsdfSample { wi, f: self.specular_transmittance * ft, pdf: t, delta: true, eta: etap })
    }
}

impl BxdfModel for RoughDielectricBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if self.is_effectively_smooth() {
            return Rgb::BLACK;
        }
        self.eval(wo, wi, mode).0
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if self.is_effectively_smooth() {
            return self.sample_smooth(wo, uc, mode);
        }
        if wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let wm = self.distribution.sample_visible(wo, u);
        let fresnel = fresnel_dielectric(wo.dot(wm), self.eta);
        let (wi, eta) = if uc < fresnel {
            let wi = reflect(wo, wm);
            if wi.z * wo.z <= 0.0 {
                return None;
            }
            (wi, 1.0)
        } else {
            let (wi, etap) = refract_about(wo, wm, self.eta)?;
            if wi.z * wo.z >= 0.0 {
                return None;
            }
            (wi, etap)
        };
        let (f, pdf) = self.eval(wo, wi, mode);
        (pdf > 0.0 && pdf.is_finite()).then_some(BsdfSample { wi, f, pdf, delta: false, eta })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        if self.is_effectively_smooth() {
            return 0.0;
        }
        self.eval(wo, wi, mode).1
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: true, specular_only: self.is_effectively_smooth() }
    }
}

/// What a scene gives a `roughdielectric` (the table above).
#[derive(Clone, Debug)]
pub struct RoughDielectricMaterial {
    pub roughness: Roughness,
    pub eta: f32,
    pub masking: Masking,
    pub specular_reflectance: TexParam,
    pub specular_transmittance: TexParam,
}

impl BuiltinMaterial for RoughDielectricMaterial {
    const NAME: &'static str = "roughdielectric";
    const DOC: &'static str = "rough glass: GGX or Beckmann microfacets, reflection and refraction (Walter et al. 2007)";
    type Bxdf<'a> = RoughDielectricBxdf;

    fn params() -> Vec<ParamSpec> {
        let mut specs = roughness_params(true);
        specs.push(masking_param());
        specs.push(eta_param());
        specs.extend(tint_params());
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let v = |x: f64| ParamValue::Float(x);
        let s = |x: &str| ParamValue::String(x.into());
        // α 0 is a smooth interface, which loses nothing.
        cases.iter_mut().filter(|c| c.label == "alpha=0").for_each(|c| c.lossless = true);
        for (kind, settings) in [
            ("ggx", &[(0.01, 1.5), (0.5, 1.5), (0.3, 1.0001), (0.3, 2.4)][..]),
            ("beckmann", &[(0.5, 1.5), (0.3, 1.01), (0.3, 1.33)][..]),
        ] {
            for &(alpha, eta) in settings {
                cases.push(Case::with(
                    format!("{kind} alpha={alpha} eta={eta}"),
                    &[("distribution", s(kind)), ("alpha", v(alpha)), ("eta", v(eta))],
                ));
            }
            cases.push(Case::with(format!("{kind} anisotropic 0.05/0.5"), &[("distribution", s(kind)), ("alpha_u", v(0.05)), ("alpha_v", v(0.5))]));
        }
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<RoughDielectricMaterial> {
        Ok(RoughDielectricMaterial {
            roughness: Roughness::build(p, ctx)?,
            eta: p.float("eta") as f32,
            masking: masking(p),
            specular_reflectance: ctx.tex_param(p, "specular_reflectance")?,
            specular_transmittance: ctx.tex_param(p, "specular_transmittance")?,
        })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> RoughDielectricBxdf {
        RoughDielectricBxdf {
            distribution: self.roughness.at(uv),
            eta: self.eta,
            specular_reflectance: self.specular_reflectance.eval(uv),
            specular_transmittance: self.specular_transmittance.eval(uv),
            masking: self.masking,
        }
    }

    fn uses_uv(&self) -> bool {
        self.roughness.uses_uv() || !self.specular_reflectance.is_const() || !self.specular_transmittance.is_const()
    }

    fn anisotropic(&self) -> bool {
        self.roughness.is_anisotropic()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;
    use crate::bxdf::microfacet::MicrofacetKind;

    #[test]
    fn transmission_obeys_generalised_reciprocity() {
        // In importance mode f(wo, wi) etap(wo)^-2 ... : with etap the ratio
        // along each direction, f(wo,wi) / eta_i² = f(wi,wo) / eta_o² where
        // eta_x is the IOR on x's side.
        let b = RoughDielectricBxdf::new(MicrofacetDistribution::isotropic(MicrofacetKind::Ggx, 0.4), 1.5);
        let mut rng = Pcg32::new(9, 9);
        let mut checked = 0;
        for _ in 0..2000 {
            let wo = crate::math::warp::uniform_sphere(rng.next_f32(), rng.next_f32());
            let Some(s) = b.sample_f(wo, rng.next_f32(), rng.next_2d(), TransportMode::Importance) else { continue };
            if s.wi.z * wo.z >= 0.0 {
                continue;
            }
            let ior = |w: Vec3| if w.z > 0.0 { 1.0 } else { 1.5f32 };
            let a = b.f(wo, s.wi, TransportMode::Importance).r() / (ior(s.wi) * ior(s.wi));
            let c = b.f(s.wi, wo, TransportMode::Importance).r() / (ior(wo) * ior(wo));
            assert!((a - c).abs() <= 1e-3 * a.max(c), "{a} vs {c}");
            checked += 1;
        }
        assert!(checked > 500);
    }

    #[test]
    fn radiance_and_importance_differ_by_etap_squared_on_transmission() {
        let b = RoughDielectricBxdf::new(MicrofacetDistribution::isotropic(MicrofacetKind::Beckmann, 0.3), 1.5);
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let wi = Vec3::new(-0.2, 0.0, -0.95).normalize();
        let (r, i) = (b.f(wo, wi, TransportMode::Radiance).r(), b.f(wo, wi, TransportMode::Importance).r());
        assert!(r > 0.0 && (i / r - 2.25).abs() < 1e-4, "{r} {i}");
        // From inside the ratio along the path is 1/1.5: radiance grows.
        let (r, i) = (b.f(wi, wo, TransportMode::Radiance).r(), b.f(wi, wo, TransportMode::Importance).r());
        assert!(r > 0.0 && (r / i - 2.25).abs() < 1e-4, "{r} {i}");
    }
}
