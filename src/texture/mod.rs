//! Textures: RGB images sampled bilinearly with wrapping UVs, and the
//! `TexParam` that makes any material colour either a constant or a texture.
//! A constant costs no lookup at shading time.

mod image;

pub use self::image::{ImageTexture, TextureCache};

use crate::math::{Rgb, Vec2};
use std::sync::Arc;

/// A colour parameter: a constant, or an image texture (optionally scaled).
#[derive(Clone, Debug)]
pub enum TexParam {
    Const(Rgb),
    Image { tex: Arc<ImageTexture>, scale: Rgb },
}

impl TexParam {
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            TexParam::Const(c) => *c,
            TexParam::Image { tex, scale } => tex.lookup(uv) * *scale,
        }
    }

    pub fn is_const(&self) -> bool {
        matches!(self, TexParam::Const(_))
    }

    /// The largest value per channel (a constant, or the texture's maximum).
    pub fn max_value(&self) -> Rgb {
        match self {
            TexParam::Const(c) => *c,
            TexParam::Image { tex, scale } => tex.max_value() * *scale,
        }
    }
}
