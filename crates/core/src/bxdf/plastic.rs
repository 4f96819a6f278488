//! Smooth plastic (Mitsuba 0.5 `plastic`): a diffuse base under a smooth
//! dielectric coating, with the light trapped between them by internal
//! reflection summed in closed form. Mitsuba 0.5's model exactly.
//!
//! | field | Mitsuba 0.5 | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|---|
//! | `eta` | `intIOR` / `extIOR` | `int_ior` / `ext_ior` | float or IOR name | polypropylene 1.49 / air 1.000277 | coating IOR, relative |
//! | `diffuse_reflectance` | `diffuseReflectance` | `diffuse_reflectance` | rgb or texture | 0.5 | base albedo ρ |
//! | `specular_reflectance` | `specularReflectance` | `specular_reflectance` | rgb or texture | 1 | multiplies the coating's reflection |
//! | `nonlinear` | `nonlinear` | `nonlinear` | bool | false | account for colour shifts from internal scattering |
//! | `fdr_int` | (internal) | (internal) | float | Fdr(1/eta) | the coating's diffuse reflectance from inside, [`fresnel_diffuse_reflectance`]`(1/eta)` |
//! | `specular_sampling_weight` | (internal) | (internal) | float | s / (s + d) | s, d: luminances of the *average* specular and diffuse reflectance of the material (textures averaged), so per material, not per hit |
//!
//! `fdr_int` and `specular_sampling_weight` are per-material constants: the
//! material computes them once ([`SmoothPlasticBxdf::new`] does it for
//! constant parameters) and copies them into every hit's BxDF.
//!
//! The model (wo, wi above the surface; Fi = F(cos θo), Fo = F(cos θi)):
//! - delta reflection with weight Rs Fi (the coating);
//! - f_diffuse = ρ' (1 - Fi)(1 - Fo) / (π eta²), ρ' = ρ / (1 - Fdr_int)
//!   (linear) or ρ / (1 - ρ Fdr_int) (`nonlinear`): the refracted light is
//!   reflected by the base, bounces between base and coating (geometric
//!   series in ρ Fdr_int; `nonlinear = false` keeps ρ as the colour of the
//!   result by dropping ρ from the series, as Mitsuba does), and leaves
//!   through the coating; 1/eta² is the radiance change across it.
//!
//! The delta lobe is chosen with probability
//! p = Fi w / (Fi w + (1 - Fi)(1 - w)), w = `specular_sampling_weight`,
//! and the diffuse lobe is cosine-sampled otherwise (pdf (1 - p) cos θi / π).
//! A white base under a white coating is lossless: since
//! 1 - Fdr(1/eta) = (1 - Fdr(eta)) / eta², the diffuse albedo is exactly
//! 1 - Fi. One-sided (nothing from below), like Mitsuba's.

use super::fresnel::{fresnel_diffuse_reflectance, fresnel_dielectric};
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Rgb, Vec2, Vec3, INV_PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct SmoothPlasticBxdf {
    pub eta: f32,
    pub diffuse_reflectance: Rgb,
    pub specular_reflectance: Rgb,
    pub nonlinear: bool,
    pub fdr_int: f32,
    pub specular_sampling_weight: f32,
}

/// Mitsuba's steering weight s / (s + d) from the luminances of the
/// material's average specular and diffuse reflectances.
pub fn specular_sampling_weight(average_specular: Rgb, average_diffuse: Rgb) -> f32 {
    let (s, d) = (average_specular.luminance(), average_diffuse.luminance());
    if s + d > 0.0 {
        s / (s + d)
    } else {
        0.5
    }
}

/// ρ / (1 - Fdr) or ρ / (1 - ρ Fdr): the base albedo with internal
/// reflections summed (see the module doc).
#[inline]
pub(crate) fn internally_scattered(rho: Rgb, fdr: f32, nonlinear: bool) -> Rgb {
    if nonlinear {
        rho.map(|r| r / (1.0 - r * fdr))
    } else {
        rho / (1.0 - fdr)
    }
}

impl SmoothPlasticBxdf {
    /// For constant parameters: computes Fdr_int and the sampling weight.
    pub fn new(eta: f32, diffuse_reflectance: Rgb, specular_reflectance: Rgb, nonlinear: bool) -> Self {
        SmoothPlasticBxdf {
            eta,
            diffuse_reflectance,
            specular_reflectance,
            nonlinear,
            fdr_int: fresnel_diffuse_reflectance(1.0 / eta),
            specular_sampling_weight: specular_sampling_weight(specular_reflectance, diffuse_reflectance),
        }
    }

    #[inline]
    fn specular_probability(&self, fi: f32) -> f32 {
        let w = self.specular_sampling_weight;
        let (s, d) = (fi * w, (1.0 - fi) * (1.0 - w));
        if s + d > 0.0 {
            s / (s + d)
        } else {
            0.0
        }
    }

    #[inline]
    fn diffuse(&self, fi: f32, cos_i: f32) -> Rgb {
        let fo = fresnel_dielectric(cos_i, self.eta);
        internally_scattered(self.diffuse_reflectance, self.fdr_int, self.nonlinear)
            * ((1.0 - fi) * (1.0 - fo) * INV_PI / (self.eta * self.eta))
    }
}

impl BxdfModel for SmoothPlasticBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> Rgb {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return Rgb::BLACK;
        }
        self.diffuse(fresnel_dielectric(wo.z, self.eta), wi.z)
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        if !(wo.z > 0.0) {
            return None;
        }
        let fi = fresnel_dielectric(wo.z, self.eta);
        let p = self.specular_probability(fi);
        if uc < p {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample { wi, f: self.specular_reflectance * (fi / wi.z), pdf: p, delta: true, eta: 1.0 });
        }
        let wi = warp::cosine_hemisphere(u[0], u[1]);
        let pdf = (1.0 - p) * warp::cosine_hemisphere_pdf(wi.z);
        (pdf > 0.0).then(|| BsdfSample { wi, f: self.diffuse(fi, wi.z), pdf, delta: false, eta: 1.0 })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return 0.0;
        }
        let p = self.specular_probability(fresnel_dielectric(wo.z, self.eta));
        (1.0 - p) * warp::cosine_hemisphere_pdf(wi.z)
    }

    fn flags(&self) -> BxdfFlags {
        // A sampling weight of 1 (no diffuse reflectance) never samples the
        // diffuse lobe, and that lobe is black: only the coating is left.
        BxdfFlags { reflection: true, transmission: false, specular_only: self.specular_sampling_weight >= 1.0 }
    }
}

/// The parameters both plastics share: the coating's `eta`, the base's
/// `diffuse_reflectance`, the coating's `specular_reflectance`, `nonlinear`.
pub(super) fn coating_params() -> Vec<ParamSpec> {
    vec![
        param("eta", ParamKind::Float, ParamValue::Float(1.49), "coating IOR (polypropylene), over the exterior's")
            .range(1.0, 4.0),
        param("diffuse_reflectance", ParamKind::Spectrum, ParamValue::Float(0.5), "albedo of the base").range(0.0, 1.0),
        param("specular_reflectance", ParamKind::Spectrum, ParamValue::Float(1.0), "multiplies the coating's reflection")
            .range(0.0, 1.0),
        param("nonlinear", ParamKind::Bool, ParamValue::Bool(false), "colour shift from internal scattering (rho/(1 - rho Fdr))"),
    ]
}

/// The shared parameters as a material holds them, with the per-material
/// sampling weight (Mitsuba's: from the textures' averages).
#[derive(Clone, Debug)]
pub struct Coating {
    pub eta: f32,
    pub diffuse_reflectance: TexParam,
    pub specular_reflectance: TexParam,
    pub nonlinear: bool,
    pub specular_sampling_weight: f32,
}

impl Coating {
    pub(super) fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<Coating> {
        let (kd, ks) = (ctx.tex_param(p, "diffuse_reflectance")?, ctx.tex_param(p, "specular_reflectance")?);
        Ok(Coating {
            eta: p.float("eta") as f32,
            specular_sampling_weight: specular_sampling_weight(ks.average(), kd.average()),
            diffuse_reflectance: kd,
            specular_reflectance: ks,
            nonlinear: p.bool("nonlinear"),
        })
    }

    pub(super) fn uses_uv(&self) -> bool {
        !self.diffuse_reflectance.is_const() || !self.specular_reflectance.is_const()
    }
}

/// What a scene gives a `plastic` (the table above).
#[derive(Clone, Debug)]
pub struct PlasticMaterial {
    pub coating: Coating,
    fdr_int: f32,
}

impl BuiltinMaterial for PlasticMaterial {
    const NAME: &'static str = "plastic";
    const DOC: &'static str = "a diffuse base under a smooth dielectric coating (Mitsuba's plastic)";
    type Bxdf<'a> = SmoothPlasticBxdf;

    fn params() -> Vec<ParamSpec> {
        coating_params()
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let white = |eta: f64| {
            Case::with(
                format!("white eta={eta}"),
                &[("eta", ParamValue::Float(eta)), ("diffuse_reflectance", ParamValue::Float(1.0))],
            )
            .lossless()
        };
        cases.extend([white(1.0001), white(1.5), white(2.4)]);
        cases.push(Case::with(
            "coloured nonlinear",
            &[("diffuse_reflectance", ParamValue::Rgb([0.9, 0.4, 0.05])), ("nonlinear", ParamValue::Bool(true))],
        ));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<PlasticMaterial> {
        let coating = Coating::build(p, ctx)?;
        Ok(PlasticMaterial { fdr_int: fresnel_diffuse_reflectance(1.0 / coating.eta), coating })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> SmoothPlasticBxdf {
        let c = &self.coating;
        SmoothPlasticBxdf {
            eta: c.eta,
            diffuse_reflectance: c.diffuse_reflectance.eval(uv),
            specular_reflectance: c.specular_reflectance.eval(uv),
            nonlinear: c.nonlinear,
            fdr_int: self.fdr_int,
            specular_sampling_weight: c.specular_sampling_weight,
        }
    }

    fn uses_uv(&self) -> bool {
        self.coating.uses_uv()
    }
}
