//! Modified Phong (Lafortune & Willems 1994): an energy-conserving mix of
//! Lambert and a normalised cosine-power lobe around the mirror direction,
//!
//!   f = kd / pi + ks (n + 2) / (2 pi) cos^n(alpha),
//!
//! alpha the angle between wi and the mirror reflection of wo (symmetric in
//! wo and wi, so f is reciprocal). With kd + ks <= 1 per channel the albedo
//! is at most 1 (the lobe's normalisation makes it exactly ks at normal
//! incidence). Sampling picks the diffuse or the specular lobe in proportion
//! to their albedos (mean of kd and ks), then samples cos^n around the mirror
//! direction; lobe directions below the surface are no sample.
//!
//! | parameter | type | meaning |
//! |---|---|---|
//! | `kd` | rgb or texture in [0, 1], default 0.5 | diffuse albedo (MTL `Kd`, `map_Kd`) |
//! | `ks` | rgb or texture in [0, 1], default 0.2 | specular albedo (MTL `Ks`, `map_Ks`) |
//! | `exponent` | float in [0, 1e5] or texture, default 20 | Phong exponent n (MTL `Ns`; a texture's first channel) |
//!
//! Where kd + ks exceeds 1 in some channel, both are scaled by the same
//! factor so that the largest sum is 1 (and the build warns once).

use super::{same_hemisphere, BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Frame, Rgb, Vec2, Vec3, INV_2PI, INV_PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

/// `scale` keeps kd + ks <= 1 per channel (1 when already so); the
/// exponent is read from the first channel of its parameter.
#[derive(Clone, Debug)]
pub struct PhongMaterial {
    pub kd: TexParam,
    pub ks: TexParam,
    pub exponent: TexParam,
    pub scale: f32,
}

#[derive(Clone, Copy, Debug)]
pub struct PhongBxdf {
    pub kd: Rgb,
    pub ks: Rgb,
    pub n: f32,
}

impl PhongBxdf {
    /// Probability of sampling the specular lobe.
    #[inline]
    fn p_spec(&self) -> f32 {
        let (d, s) = (self.kd.average(), self.ks.average());
        if d + s <= 0.0 {
            0.0
        } else {
            s / (d + s)
        }
    }

    /// cos^n(alpha), zero past 90 degrees from the mirror direction (where
    /// n = 0 would otherwise give 0^0 = 1 outside the sampled hemisphere).
    #[inline]
    fn lobe(c: f32, n: f32) -> f32 {
        if c > 0.0 {
            c.powf(n)
        } else {
            0.0
        }
    }

    #[inline]
    fn cos_alpha(wo: Vec3, wi: Vec3) -> f32 {
        let r = Vec3::new(-wo.x, -wo.y, wo.z);
        r.dot(wi).clamp(0.0, 1.0)
    }
}

impl BxdfModel for PhongBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> Rgb {
        if wo.z <= 0.0 || !same_hemisphere(wo, wi) {
            return Rgb::BLACK;
        }
        let c = Self::cos_alpha(wo, wi);
        let spec = (self.n + 2.0) * INV_2PI * Self::lobe(c, self.n);
        self.kd * INV_PI + self.ks * spec
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let ps = self.p_spec();
        let wi = if uc < ps {
            // cos(alpha) = u^(1 / (n + 1)) has density (n + 1)/(2 pi) cos^n.
            let cos_a = u[0].powf(1.0 / (self.n + 1.0));
            let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
            let phi = 2.0 * crate::math::PI * u[1];
            let r = Vec3::new(-wo.x, -wo.y, wo.z);
            Frame::from_z(r).to_world(Vec3::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a))
        } else {
            warp::cosine_hemisphere(u[0], u[1])
        };
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(wo, wi, mode);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample { wi, f: self.f(wo, wi, mode), pdf, delta: false, eta: 1.0 })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        if wo.z <= 0.0 || !same_hemisphere(wo, wi) {
            return 0.0;
        }
        let ps = self.p_spec();
        let c = Self::cos_alpha(wo, wi);
        let spec = (self.n + 1.0) * INV_2PI * Self::lobe(c, self.n);
        ps * spec + (1.0 - ps) * warp::cosine_hemisphere_pdf(wi.z)
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: false }
    }
}

impl BuiltinMaterial for PhongMaterial {
    const NAME: &'static str = "phong";
    const DOC: &'static str = "modified Phong: Lambert plus a normalised cosine-power lobe (Lafortune & Willems)";
    type Bxdf<'a> = PhongBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![
            param("kd", ParamKind::Spectrum, ParamValue::Float(0.5), "diffuse albedo").range(0.0, 1.0),
            param("ks", ParamKind::Spectrum, ParamValue::Float(0.2), "specular albedo").range(0.0, 1.0),
            param("exponent", ParamKind::FloatTexture, ParamValue::Float(20.0), "Phong exponent (MTL Ns); a texture's first channel")
                .range(0.0, 1e5),
        ]
    }

    fn cases() -> Vec<Case> {
        let phong = |kd: f64, ks: f64, n: f64| {
            let v = [("kd", ParamValue::Float(kd)), ("ks", ParamValue::Float(ks)), ("exponent", ParamValue::Float(n))];
            Case::with(format!("kd={kd} ks={ks} n={n}"), &v)
        };
        let mut cases = Case::standard(&Self::params());
        cases.extend([phong(0.5, 0.5, 1.0), phong(0.3, 0.7, 20.0), phong(0.1, 0.8, 500.0), phong(0.0, 1.0, 10_000.0), phong(0.8, 0.1, 100.0)]);
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<PhongMaterial> {
        let (kd, ks, exponent) = (ctx.tex_param(p, "kd")?, ctx.tex_param(p, "ks")?, ctx.tex_param(p, "exponent")?);
        let m = (kd.max_value() + ks.max_value()).max_component();
        let scale = if m > 1.0 {
            ctx.warn(format!("Kd + Ks reaches {m:.3} > 1; both scaled by {:.3} to conserve energy", 1.0 / m));
            1.0 / m
        } else {
            1.0
        };
        Ok(PhongMaterial { kd, ks, exponent, scale })
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> PhongBxdf {
        PhongBxdf { kd: self.kd.eval(uv) * self.scale, ks: self.ks.eval(uv) * self.scale, n: self.exponent.eval(uv).r().max(0.0) }
    }

    fn uses_uv(&self) -> bool {
        !self.kd.is_const() || !self.ks.is_const() || !self.exponent.is_const()
    }
}
