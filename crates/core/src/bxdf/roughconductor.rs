//! Rough conductor (Mitsuba `roughconductor`): a metal whose surface is a
//! microfacet distribution of mirrors, single scattering (Cook–Torrance
//! with Walter et al.'s conventions), plus an optional Kulla–Conty
//! multiple-scattering term.
//!
//! | field | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `distribution.kind` | `distribution` | `distribution` | `beckmann`, `ggx` | `beckmann` | microfacet D |
//! | `distribution.alpha_x`, `alpha_y` | `alpha` or `alphaU`, `alphaV` | `alpha` or `alpha_u`, `alpha_v` | float or texture | 0.1 | roughness |
//! | `fresnel` | `material`, `eta`, `k`, `extEta` | `material`, `eta`, `k` | preset or rgb pair | `Cu` (0.5), `none` (3) | [`ConductorFresnel`] |
//! | `specular_reflectance` | `specularReflectance` | `specular_reflectance` | rgb or texture | 1 | multiplies the lobe |
//! | `masking` | — (separable) | — (separable) | [`Masking`] | height-correlated | Smith G2 (microfacet.rs) |
//! | `multiple_scattering` | — | — | bool | false | Kulla–Conty energy compensation (energy_compensation.rs) |
//! | — | `sampleVisible` | `sample_visible` | bool | true | always true here |
//!
//! f(wo, wi) = F(wo·wm) D(wm) G2(wo, wi) R / (4 cos θo cos θi),
//! wm = normalize(wo + wi); sampled by visible normals from wo, so
//! pdf = D_wo(wm) / (4 wo·wm). One-sided: nothing for wo or wi below.
//! An [effectively smooth](MicrofacetDistribution::is_effectively_smooth)
//! distribution (α < 1e-3) makes this the smooth [`ConductorBxdf`] (the
//! same expected value; see microfacet.rs).
//!
//! Differences from Mitsuba: G2 is height-correlated unless `masking` says
//! separable (Mitsuba's); Beckmann's Λ is exact rather than Walter's fit.

use super::conductor::{specular_reflectance_param, ConductorBxdf};
use super::energy_compensation::MultipleScattering;
use super::fresnel::{conductor_fresnel, conductor_params, ConductorFresnel};
use super::microfacet::{masking, masking_param, reflect, roughness_params, Masking, MicrofacetDistribution, Roughness};
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Rgb, Vec2, Vec3};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct RoughConductorBxdf {
    pub distribution: MicrofacetDistribution,
    pub fresnel: ConductorFresnel,
    pub specular_reflectance: Rgb,
    pub masking: Masking,
    pub multiple_scattering: Option<MultipleScattering>,
}

impl RoughConductorBxdf {
    pub fn new(distribution: MicrofacetDistribution, fresnel: ConductorFresnel, specular_reflectance: Rgb) -> Self {
        RoughConductorBxdf { distribution, fresnel, specular_reflectance, masking: Masking::default(), multiple_scattering: None }
    }

    /// Adds the Kulla–Conty term for this distribution, masking and
    /// Fresnel (it computes the Fresnel average: call it once per hit, or
    /// cache per material when eta and k are constant).
    pub fn with_multiple_scattering(mut self) -> Self {
        let f_avg = self.fresnel.average() * self.specular_reflectance;
        self.multiple_scattering = Some(MultipleScattering::new(&self.distribution, self.masking, f_avg));
        self
    }

    fn smooth(&self) -> Option<ConductorBxdf> {
        self.distribution
            .is_effectively_smooth()
            .then_some(ConductorBxdf { fresnel: self.fresnel, specular_reflectance: self.specular_reflectance })
    }

    /// Probability of sampling the multiple-scattering lobe.
    #[inline]
    fn ms_probability(&self, wo: Vec3) -> f32 {
        self.multiple_scattering.map_or(0.0, |ms| ms.missing_energy(wo.z))
    }

    /// f (when `F`) and the pdf of sampling wi from wo (when `PDF`): the
    /// pdf needs neither the Fresnel term nor Λ(wi).
    #[inline]
    fn eval<const F: bool, const PDF: bool>(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return (Rgb::BLACK, 0.0);
        }
        let sum = wo + wi;
        let wm = sum.normalize_or_zero();
        // wo·wm = |wo + wi| / 2: symmetric in (wo, wi), and free of the
        // cancellation in 1 + wo·wi near retro-reflection.
        let cos_om = 0.5 * sum.length();
        let (mut f, mut pdf) = (Rgb::BLACK, 0.0);
        if cos_om > 0.0 {
            let d = &self.distribution;
            let dm = d.d(wm);
            let lambda_o = d.lambda(wo);
            if F {
                let lambda_i = d.lambda(wi);
                let g = match self.masking {
                    Masking::HeightCorrelated => 1.0 / (1.0 + lambda_o + lambda_i),
                    Masking::Separable => 1.0 / ((1.0 + lambda_o) * (1.0 + lambda_i)),
                };
                f = self.fresnel.eval(cos_om) * self.specular_reflectance * (dm * g / (4.0 * wo.z * wi.z));
            }
            if PDF {
                pdf = dm / (4.0 * wo.z * (1.0 + lambda_o));
            }
        }
        if let Some(ms) = self.multiple_scattering {
            if F {
                f += ms.f(wo.z, wi.z);
            }
            if PDF {
                let p = ms.missing_energy(wo.z);
                pdf = (1.0 - p) * pdf + p * warp::cosine_hemisphere_pdf(wi.z);
            }
        }
        (f, pdf)
    }
}

impl BxdfModel for RoughConductorBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if let Some(s) = self.smooth() {
            return s.f(wo, wi, mode);
        }
        self.eval::<true, false>(wo, wi).0
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if let Some(s) = self.smooth() {
            return s.sample_f(wo, uc, u, mode);
        }
        if !(wo.z > 0.0) {
            return None;
        }
        let wi = if uc < self.ms_probability(wo) {
            warp::cosine_hemisphere(u[0], u[1])
        } else {
            reflect(wo, self.distribution.sample_visible(wo, u))
        };
        if !(wi.z > 0.0) {
            return None;
        }
        let (f, pdf) = self.eval::<true, true>(wo, wi);
        (pdf > 0.0 && pdf.is_finite()).then_some(BsdfSample { wi, f, pdf, delta: false, eta: 1.0 })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        if let Some(s) = self.smooth() {
            return s.pdf(wo, wi, mode);
        }
        self.eval::<false, true>(wo, wi).1
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: self.distribution.is_effectively_smooth() }
    }
}

/// What a scene gives a `roughconductor`: the table above, each α and the
/// reflectance a constant or a texture.
#[derive(Clone, Debug)]
pub struct RoughConductorMaterial {
    pub roughness: Roughness,
    pub fresnel: ConductorFresnel,
    pub specular_reflectance: TexParam,
    pub masking: Masking,
    pub multiple_scattering: bool,
    /// The compensation lobe when nothing it depends on is textured
    /// (it averages the Fresnel term: once per material, not per hit).
    constant_ms: Option<MultipleScattering>,
}

impl BuiltinMaterial for RoughConductorMaterial {
    const NAME: &'static str = "roughconductor";
    const DOC: &'static str = "rough metal: GGX or Beckmann microfacets over a complex IOR, optional energy compensation";
    type Bxdf<'a> = RoughConductorBxdf;

    fn params() -> Vec<ParamSpec> {
        let mut specs = roughness_params(true);
        specs.push(masking_param());
        specs.extend(conductor_params());
        specs.push(specular_reflectance_param());
        specs.push(param(
            "multiple_scattering",
            ParamKind::Bool,
            ParamValue::Bool(false),
            "Kulla-Conty energy compensation (off: Mitsuba's single scattering)",
        ));
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let v = |x: f64| ParamValue::Float(x);
        let s = |x: &str| ParamValue::String(x.into());
        // α 0 is effectively smooth: a perfect mirror under `none`.
        cases.iter_mut().filter(|c| c.label == "alpha=0").for_each(|c| c.lossless = true);
        for kind in ["ggx", "beckmann"] {
            for alpha in [0.01, 0.5] {
                cases.push(Case::with(format!("{kind} alpha={alpha}"), &[("distribution", s(kind)), ("alpha", v(alpha))]));
            }
            cases.push(Case::with(format!("{kind} anisotropic 0.05/0.5"), &[("distribution", s(kind)), ("alpha_u", v(0.05)), ("alpha_v", v(0.5))]));
            // Compensated white conductors lose nothing.
            cases.push(
                Case::with(
                    format!("{kind} alpha=1 compensated"),
                    &[("distribution", s(kind)), ("alpha", v(1.0)), ("multiple_scattering", ParamValue::Bool(true))],
                )
                .lossless(),
            );
        }
        cases.push(Case::with(
            "ggx alpha=0.7 Au compensated",
            &[("distribution", s("ggx")), ("alpha", v(0.7)), ("material", s("Au")), ("multiple_scattering", ParamValue::Bool(true))],
        ));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<RoughConductorMaterial> {
        let roughness = Roughness::build(p, ctx)?;
        let fresnel = conductor_fresnel(p)?;
        let specular_reflectance = ctx.tex_param(p, "specular_reflectance")?;
        let masking = masking(p);
        let multiple_scattering = p.bool("multiple_scattering");
        let constant_ms = match (multiple_scattering, roughness.as_const(), specular_reflectance.as_const()) {
            (true, Some(d), Some(r)) => Some(MultipleScattering::new(&d, masking, fresnel.average() * r)),
            _ => None,
        };
        Ok(RoughConductorMaterial { roughness, fresnel, specular_reflectance, masking, multiple_scattering, constant_ms })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> RoughConductorBxdf {
        let b = RoughConductorBxdf {
            distribution: self.roughness.at(uv),
            fresnel: self.fresnel,
            specular_reflectance: self.specular_reflectance.eval(uv),
            masking: self.masking,
            multiple_scattering: self.constant_ms,
        };
        if self.multiple_scattering && self.constant_ms.is_none() {
            b.with_multiple_scattering()
        } else {
            b
        }
    }

    fn uses_uv(&self) -> bool {
        self.roughness.uses_uv() || !self.specular_reflectance.is_const()
    }

    fn anisotropic(&self) -> bool {
        self.roughness.is_anisotropic()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::energy_compensation::albedo_table;
    use crate::bxdf::microfacet::MicrofacetKind;
    use crate::math::Pcg32;

    /// The white furnace of `b`: its albedo averaged over cosine-weighted
    /// incident directions (what a sphere of it renders in a uniform
    /// environment of radiance 1), with its standard error.
    fn furnace(b: &RoughConductorBxdf, n: usize, rng: &mut Pcg32) -> (f64, f64) {
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let [a, c] = rng.next_2d();
            let wo = warp::cosine_hemisphere(a, c);
            let [u0, u1] = rng.next_2d();
            let w = b.sample_f(wo, rng.next_f32(), [u0, u1], TransportMode::Importance).map_or(0.0, |s| {
                (s.f.0[1] * s.wi.z.abs() / s.pdf) as f64
            });
            sum += w;
            sum2 += w * w;
        }
        let mean = sum / n as f64;
        (mean, ((sum2 / n as f64 - mean * mean) / n as f64).sqrt())
    }

    /// Kulla–Conty compensation makes a white rough conductor lossless;
    /// without it the furnace loses 1 - E_avg(α), the table's own value.
    /// `cargo test --release -p caustic-core energy -- --nocapture` prints
    /// the table.
    #[test]
    fn energy_compensation_restores_the_furnace() {
        let mut rng = Pcg32::new(12, 34);
        println!("| distribution | alpha | furnace, single scattering | E_avg (table) | furnace, compensated |");
        println!("|---|---|---|---|---|");
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            let table = albedo_table(kind, Masking::HeightCorrelated);
            for alpha in [0.1f32, 0.5, 1.0] {
                let single = RoughConductorBxdf::new(
                    MicrofacetDistribution::isotropic(kind, alpha),
                    ConductorFresnel::Perfect,
                    Rgb::WHITE,
                );
                let compensated = single.with_multiple_scattering();
                let (s, s_se) = furnace(&single, 400_000, &mut rng);
                let (c, c_se) = furnace(&compensated, 400_000, &mut rng);
                let e_avg = table.e_avg(alpha) as f64;
                println!("| {kind:?} | {alpha} | {s:.4} ± {s_se:.4} | {e_avg:.4} | {c:.4} ± {c_se:.4} |");
                assert!((s - e_avg).abs() < 4.0 * s_se + 2e-3, "{kind:?} α {alpha}: single scattering {s} vs E_avg {e_avg}");
                assert!((c - 1.0).abs() < 4.0 * c_se + 2e-3, "{kind:?} α {alpha}: compensated furnace {c} ± {c_se}");
            }
        }
    }
}
