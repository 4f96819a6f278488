//! Materials: BxDF parameters that may be textures, resolved per hit.
//! Constant parameters cost no texture lookup.

use super::{Bxdf, DielectricBxdf, DiffuseBxdf, MirrorBxdf, PhongBxdf, PluginBxdf, PluginMaterial};
use crate::math::{Rgb, Vec2};
use crate::texture::TexParam;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub enum Material {
    Diffuse { reflectance: TexParam },
    /// `scale` keeps kd + ks <= 1 per channel (1 when already so).
    /// `exponent` is read from the first channel of its parameter.
    Phong { kd: TexParam, ks: TexParam, exponent: TexParam, scale: f32 },
    Mirror { reflectance: TexParam },
    Dielectric { eta: f32, tint: Rgb },
    /// A plugin's material (see [`super::plugin`]): the only `dyn` BxDF.
    Plugin(Arc<dyn PluginMaterial>),
}

impl Material {
    /// The BxDF at texture coordinate `uv`. It borrows `self` (a plugin
    /// BxDF is a reference to its material), and never allocates.
    #[inline]
    pub fn bxdf(&self, uv: Vec2) -> Bxdf<'_> {
        match self {
            Material::Diffuse { reflectance } => Bxdf::Diffuse(DiffuseBxdf { r: reflectance.eval(uv) }),
            Material::Phong { kd, ks, exponent, scale } => {
                Bxdf::Phong(PhongBxdf { kd: kd.eval(uv) * *scale, ks: ks.eval(uv) * *scale, n: exponent.eval(uv).r().max(0.0) })
            }
            Material::Mirror { reflectance } => Bxdf::Mirror(MirrorBxdf { r: reflectance.eval(uv) }),
            Material::Dielectric { eta, tint } => Bxdf::Dielectric(DielectricBxdf { eta: *eta, tint: *tint }),
            Material::Plugin(m) => Bxdf::Plugin(PluginBxdf { material: &**m, uv }),
        }
    }

    /// Whether any parameter is a texture (then hits need UVs).
    pub fn uses_uv(&self) -> bool {
        match self {
            Material::Diffuse { reflectance } | Material::Mirror { reflectance } => !reflectance.is_const(),
            Material::Phong { kd, ks, exponent, .. } => !kd.is_const() || !ks.is_const() || !exponent.is_const(),
            Material::Dielectric { .. } => false,
            Material::Plugin(m) => m.guarded_uses_uv().unwrap_or_else(|p| {
                crate::guard::record_panic(&p);
                true
            }),
        }
    }

    /// A short name of the model, for logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Material::Diffuse { .. } => "diffuse",
            Material::Phong { .. } => "phong",
            Material::Mirror { .. } => "mirror",
            Material::Dielectric { .. } => "dielectric",
            Material::Plugin(_) => "plugin",
        }
    }
}
