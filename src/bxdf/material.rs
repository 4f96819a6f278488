//! Materials: BxDF parameters that may be textures, resolved per hit.

use super::{Bxdf, DiffuseBxdf};
use crate::math::Vec2;
use crate::texture::TexParam;

#[derive(Clone, Debug)]
pub enum Material {
    Diffuse { reflectance: TexParam },
}

impl Material {
    /// The BxDF at texture coordinate `uv`.
    #[inline]
    pub fn bxdf(&self, uv: Vec2) -> Bxdf {
        match self {
            Material::Diffuse { reflectance } => Bxdf::Diffuse(DiffuseBxdf { r: reflectance.eval(uv) }),
        }
    }

    /// Whether any parameter is a texture (then hits need UVs).
    pub fn uses_uv(&self) -> bool {
        match self {
            Material::Diffuse { reflectance } => !reflectance.is_const(),
        }
    }
}
