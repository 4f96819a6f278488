//! Rough plastic (Mitsuba 0.5 `roughplastic`): a diffuse base under a
//! rough dielectric coating, Mitsuba 0.5's model exactly (Weidlich–Wilkie
//! style layering with precomputed rough transmittances).
//!
//! | field | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `distribution` | `distribution`, `alpha` | `distribution`, `alpha` | `beckmann`/`ggx`, float or texture | `beckmann`, 0.1 | the coating's roughness (isotropic only, as in Mitsuba) |
//! | `eta` | `intIOR` / `extIOR` | `int_ior` / `ext_ior` | float or IOR name | polypropylene 1.49 / air 1.000277 | coating IOR, relative |
//! | `diffuse_reflectance` | `diffuseReflectance` | `diffuse_reflectance` | rgb or texture | 0.5 | base albedo ρ |
//! | `specular_reflectance` | `specularReflectance` | `specular_reflectance` | rgb or texture | 1 | multiplies the coating's reflection |
//! | `nonlinear` | `nonlinear` | `nonlinear` | bool | false | see plastic.rs |
//! | `specular_sampling_weight` | (internal) | (internal) | float | s / (s + d) | per material, as in plastic.rs |
//! | `coating` | — | — | `single_scattering`, `energy_conserving` | `single_scattering` | the coating's transmittance: Mitsuba 0.5's, or 1 - its reflectance (lossless: a white plastic reflects everything) |
//! | (tables) | (`data/microfacet/*.dat`) | (computed at load) | &[`RoughTransmittance`] | — | T(μ, α) and diffuse transmittances for (distribution, eta), computed once per (distribution, eta, α or α range, coating) in a process |
//!
//! The model (wo, wi above; wm = normalize(wo + wi); α the coating's):
//! - specular: Rs F(wo·wm) D(wm) G1(wo) G1(wi) / (4 cos θo cos θi) (Mitsuba's separable masking);
//! - diffuse: ρ' T(cos θo) T(cos θi) / (π eta²), with ρ' = ρ / (1 - Fdr)
//!   (or ρ / (1 - ρ Fdr) when `nonlinear`) and Fdr = 1 - D_int(α), the
//!   coating's diffuse reflectance from inside (D_int = D_ext/eta², see
//!   rough_transmittance.rs): light transmitted in
//!   (T(cos θo)), reflected by the base and bounced between base and
//!   coating, transmitted out (T(cos θi)).
//!
//! Sampling: the specular lobe (visible normals) with probability
//! p = q w / (q w + (1 - q)(1 - w)), q = 1 - T(cos θo), w the sampling
//! weight; cosine-weighted diffuse otherwise.
//!
//! **Energy.** A white base under a white coating reflects
//! E_spec(μo) + T(μo) D_ext / (eta² D_int) = E_spec(μo) + T(μo), because
//! D_ext = eta² D_int (reciprocity of the coating): everything but single
//! scattering's loss to masking, which is 0.9 % for the reference scene
//! `furnace-light-sampling` (GGX, α = 0.1, eta = 1.5): its object renders
//! 0.4955 (this model, sphere-averaged) and 0.4951 ± 0.0001 in the Mitsuba
//! 0.5 reference EXR (object pixels only; the frame mean with the 0.5
//! background is what rounds to 0.499). The coating variant
//! [`CoatingTransmittance::ReflectanceComplement`] (not Mitsuba's)
//! transmits what masking loses and renders 0.5000. Mitsuba 3's
//! `roughplastic` replaces D_int by its rough *reflectance* from inside,
//! 1 - R_int, and 1 - R_int > D_int (R_int + D_int = 0.966: single
//! scattering loses 3.4 % inside, mostly in grazing total internal
//! reflection), and it averages R_int by a 64-point rectangle rule that
//! misses another 0.8 %: its diffuse term is 9.4 % too dark and the
//! furnace renders 0.4526, Mitsuba 3.9's 0.453 (computed by re-implementing
//! Mitsuba 3's definition when this model was written).
//!
//! Effectively smooth (α < 1e-3): this is [`SmoothPlasticBxdf`] with the
//! smooth Fdr, the limit of the rough model.

use super::fresnel::fresnel_dielectric;
use super::microfacet::{reflect, roughness_params, MicrofacetDistribution, Roughness};
use super::plastic::{coating_params, internally_scattered, Coating, SmoothPlasticBxdf};
use super::rough_transmittance::{cached_table, AlphaRange, CoatingTransmittance, RoughTransmittance};
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Rgb, Vec2, Vec3, INV_PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;
use std::sync::Arc;

#[derive(Clone, Copy, Debug)]
pub struct RoughPlasticBxdf<'a> {
    pub distribution: MicrofacetDistribution,
    pub eta: f32,
    pub diffuse_reflectance: Rgb,
    pub specular_reflectance: Rgb,
    pub nonlinear: bool,
    pub specular_sampling_weight: f32,
    pub transmittance: &'a RoughTransmittance,
}

impl RoughPlasticBxdf<'_> {
    fn alpha(&self) -> f32 {
        self.distribution.alpha_x
    }

    fn smooth(&self) -> Option<SmoothPlasticBxdf> {
        self.distribution.is_effectively_smooth().then_some(SmoothPlasticBxdf {
            eta: self.eta,
            diffuse_reflectance: self.diffuse_reflectance,
            specular_reflectance: self.specular_reflectance,
            nonlinear: self.nonlinear,
            fdr_int: self.transmittance.smooth_fdr_int(),
            specular_sampling_weight: self.specular_sampling_weight,
        })
    }

    #[inline]
    fn specular_probability(&self, t_o: f32) -> f32 {
        let (q, w) = (1.0 - t_o, self.specular_sampling_weight);
        let (s, d) = (q * w, (1.0 - q) * (1.0 - w));
        if s + d > 0.0 {
            s / (s + d)
        } else {
            0.0
        }
    }

    /// f (when `F`) and pdf (when `PDF`); the pdf needs neither the
    /// Fresnel term, T(cos θi), Fdr nor Λ(wi).
    #[inline]
    fn eval<const F: bool, const PDF: bool>(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return (Rgb::BLACK, 0.0);
        }
        let alpha = self.alpha();
        let tr = self.transmittance;
        let t_o = tr.eval(wo.z, alpha);
        let (mut f, mut pdf) = (Rgb::BLACK, 0.0);
        if F {
            let fdr = 1.0 - tr.internal_diffuse(alpha);
            f = internally_scattered(self.diffuse_reflectance, fdr, self.nonlinear)
                * (t_o * tr.eval(wi.z, alpha) * INV_PI / (self.eta * self.eta));
        }
        let p_spec = if PDF { self.specular_probability(t_o) } else { 0.0 };
        if PDF {
            pdf = (1.0 - p_spec) * warp::cosine_hemisphere_pdf(wi.z);
        }
        let sum = wo + wi;
        let wm = sum.normalize_or_zero();
        // wo·wm = |wo + wi| / 2: symmetric in (wo, wi), and free of the
        // cancellation in 1 + wo·wi near retro-reflection.
        let cos_om = 0.5 * sum.length();
        if cos_om > 0.0 {
            let d = &self.distribution;
            let dm = d.d(wm);
            let g1o = d.g1(wo);
            if F {
                let fresnel = fresnel_dielectric(cos_om, self.eta);
                f += self.specular_reflectance * (fresnel * dm * g1o * d.g1(wi) / (4.0 * wo.z * wi.z));
            }
            if PDF {
                pdf += p_spec * g1o * dm / (4.0 * wo.z);
            }
        }
        (f, pdf)
    }
}

impl BxdfModel for RoughPlasticBxdf<'_> {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if let Some(s) = self.smooth() {
            return s.f(wo, wi, mode);
        }
        self.eval::<true, false>(wo, wi).0
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if let Some(s) = self.smooth() {
            return s.sample_f(wo, uc, u, mode);
        }
        if !(wo.z > 0.0) {
            return None;
        }
        let t_o = self.transmittance.eval(wo.z, self.alpha());
        let wi = if uc < self.specular_probability(t_o) {
            reflect(wo, self.distribution.sample_visible(wo, u))
        } else {
            warp::cosine_hemisphere(u[0], u[1])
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
        BxdfFlags { reflection: true, transmission: false, specular_only: false }
    }
}

/// The names `coating` takes.
const COATINGS: [&str; 2] = ["single_scattering", "energy_conserving"];

/// What a scene gives a `roughplastic` (the table above), with its tables.
#[derive(Clone, Debug)]
pub struct RoughPlasticMaterial {
    pub roughness: Roughness,
    pub coating: Coating,
    pub transmittance: Arc<RoughTransmittance>,
}

impl BuiltinMaterial for RoughPlasticMaterial {
    const NAME: &'static str = "roughplastic";
    const DOC: &'static str = "a diffuse base under a rough dielectric coating (Mitsuba 0.5's roughplastic)";
    type Bxdf<'a> = RoughPlasticBxdf<'a>;

    fn params() -> Vec<ParamSpec> {
        let mut specs = roughness_params(false);
        specs.extend(coating_params());
        specs.push(
            param("coating", ParamKind::String, ParamValue::String(COATINGS[0].into()), "coating transmittance model")
                .choices(&COATINGS),
        );
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let v = |x: f64| ParamValue::Float(x);
        let s = |x: &str| ParamValue::String(x.into());
        let white = ("diffuse_reflectance", v(1.0));
        // The smooth limit of a white plastic is lossless.
        cases.push(Case::with("alpha=0 white", &[("alpha", v(0.0)), white.clone()]).lossless());
        for kind in ["ggx", "beckmann"] {
            for alpha in [0.01, 0.5] {
                cases.push(Case::with(format!("{kind} alpha={alpha} white"), &[("distribution", s(kind)), ("alpha", v(alpha)), white.clone()]));
            }
            // The energy-conserving coating makes a white plastic lossless.
            cases.push(
                Case::with(
                    format!("{kind} alpha=0.3 white energy_conserving"),
                    &[("distribution", s(kind)), ("alpha", v(0.3)), white.clone(), ("coating", s("energy_conserving"))],
                )
                .lossless(),
            );
        }
        cases.push(Case::with(
            "ggx alpha=0.2 coloured nonlinear eta=2.4",
            &[("distribution", s("ggx")), ("alpha", v(0.2)), ("eta", v(2.4)), ("diffuse_reflectance", ParamValue::Rgb([0.9, 0.4, 0.05])), ("nonlinear", ParamValue::Bool(true))],
        ));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<RoughPlasticMaterial> {
        let roughness = Roughness::build(p, ctx)?;
        let coating = Coating::build(p, ctx)?;
        let model = if p.string("coating") == COATINGS[1] {
            CoatingTransmittance::ReflectanceComplement
        } else {
            CoatingTransmittance::SingleScattering
        };
        let range = match roughness.as_const() {
            Some(d) => AlphaRange::Fixed(d.alpha_x),
            None => AlphaRange::UpTo(roughness.max_alpha().max(super::microfacet::MIN_ALPHA)),
        };
        let transmittance = cached_table(roughness.kind, coating.eta, range, model);
        Ok(RoughPlasticMaterial { roughness, coating, transmittance })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> RoughPlasticBxdf<'_> {
        let c = &self.coating;
        RoughPlasticBxdf {
            distribution: self.roughness.at(uv),
            eta: c.eta,
            diffuse_reflectance: c.diffuse_reflectance.eval(uv),
            specular_reflectance: c.specular_reflectance.eval(uv),
            nonlinear: c.nonlinear,
            specular_sampling_weight: c.specular_sampling_weight,
            transmittance: &self.transmittance,
        }
    }

    fn uses_uv(&self) -> bool {
        self.roughness.uses_uv() || self.coating.uses_uv()
    }
}
