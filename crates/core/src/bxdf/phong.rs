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
//! | `kd` | rgb or texture | diffuse albedo (MTL `Kd`, `map_Kd`) |
//! | `ks` | rgb or texture | specular albedo (MTL `Ks`, `map_Ks`) |
//! | `exponent` | float >= 0 or texture | Phong exponent n (MTL `Ns`; a texture's first channel) |

use super::{same_hemisphere, BsdfSample, BxdfFlags, BxdfModel, Material, TransportMode};
use crate::registry::{builtin, param, BuildContext, Entry, ParamKind, ParamValue};
use crate::texture::TexParam;
use crate::math::{warp, Frame, Rgb, Vec3, INV_2PI, INV_PI};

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
        let spec = (self.n + 2.0) * INV_2PI * c.powf(self.n);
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
        let spec = (self.n + 1.0) * INV_2PI * c.powf(self.n);
        ps * spec + (1.0 - ps) * warp::cosine_hemisphere_pdf(wi.z)
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: false }
    }
}

/// A Phong material with kd + ks scaled to at most 1 per channel; the
/// warning says by how much when it had to.
pub fn phong_material(kd: TexParam, ks: TexParam, exponent: TexParam) -> (Material, Option<String>) {
    let m = (kd.max_value() + ks.max_value()).max_component();
    let (scale, warning) = if m > 1.0 {
        (1.0 / m, Some(format!("Kd + Ks reaches {m:.3} > 1; both scaled by {:.3} to conserve energy", 1.0 / m)))
    } else {
        (1.0, None)
    };
    (Material::Phong { kd, ks, exponent, scale }, warning)
}

pub(super) fn entry() -> Entry<Material, BuildContext> {
    builtin(
        "modified Phong: Lambert plus a normalised cosine-power lobe (Lafortune & Willems)",
        vec![
            param("kd", ParamKind::Spectrum, ParamValue::Float(0.5), "diffuse albedo"),
            param("ks", ParamKind::Spectrum, ParamValue::Float(0.2), "specular albedo"),
            param("exponent", ParamKind::FloatTexture, ParamValue::Float(20.0), "Phong exponent (MTL Ns); a texture's first channel"),
        ],
        |p, ctx: &BuildContext| {
            let n = ctx.tex_param(p, "exponent")?;
            let lo = match &n {
                TexParam::Const(c) => c.r(),
                _ => 0.0,
            };
            if !(lo >= 0.0 && lo.is_finite()) {
                return Err(crate::Error::Invalid(format!("phong: exponent {lo} must be a non-negative number")));
            }
            let (m, warning) = phong_material(ctx.tex_param(p, "kd")?, ctx.tex_param(p, "ks")?, n);
            if let Some(w) = warning {
                log::warn!("phong: {w}");
            }
            Ok(m)
        },
    )
}
