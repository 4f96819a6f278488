//! Textures: what makes any material parameter a constant or a lookup.
//! [`TexParam`] is a constant (no lookup at shading time), a built-in
//! texture, or a plugin's; colours use all three channels, scalar
//! parameters the first.
//!
//! A built-in is one file implementing [`BuiltinTexture`] and one line in
//! the list below (docs/extending.md).

#[macro_use]
mod builtin;
pub mod conformance;
mod image_data;
mod plugin;

pub use builtin::BuiltinTexture;
pub use image_data::{srgb_lut, srgb_to_linear, Encoding, ImageLoader, ImageTexture};
pub use plugin::{texture_entry, PluginTexture};

use crate::math::{Rgb, Vec2};
use crate::registry::Registry;
use std::path::PathBuf;
use std::sync::Arc;

builtin_textures! {
    constant::ConstantTexture => Const,
    image::ImageMap => Image,
    checkerboard::Checkerboard => Checker,
}

/// Context of texture factories: where relative file names are resolved,
/// and the scene layer's image cache (it loads each file once).
pub struct TextureContext {
    pub base_dir: PathBuf,
    pub images: Arc<dyn ImageLoader>,
}

pub type TextureRegistry = Registry<TexParam, TextureContext>;

impl TexParam {
    /// A constant.
    pub fn constant(c: Rgb) -> TexParam {
        TexParam::Const(ConstantTexture(c))
    }

    /// The value, when it is a constant.
    pub fn as_const(&self) -> Option<Rgb> {
        match self {
            TexParam::Const(c) => Some(c.0),
            _ => None,
        }
    }

    pub fn is_const(&self) -> bool {
        matches!(self, TexParam::Const(_))
    }

    /// Width and height of the image behind an image texture.
    pub fn resolution(&self) -> Option<(u32, u32)> {
        match self {
            TexParam::Image(m) => Some((m.image.width, m.image.height)),
            _ => None,
        }
    }

    /// The mean over the unit uv square (exact for a constant; a texture is
    /// averaged at the centres of a 32x32 grid): what a material needs once
    /// at build time, e.g. Mitsuba's sampling weights from average albedos.
    pub fn average(&self) -> Rgb {
        if let Some(c) = self.as_const() {
            return c;
        }
        const N: usize = 32;
        let mut sum = Rgb::BLACK;
        for i in 0..N {
            for j in 0..N {
                sum += self.eval(Vec2::new((i as f32 + 0.5) / N as f32, (j as f32 + 0.5) / N as f32));
            }
        }
        sum / (N * N) as f32
    }

    /// The first channel at `uv`: how a scalar parameter reads a texture.
    #[inline]
    pub fn eval_scalar(&self, uv: Vec2) -> f32 {
        self.eval(uv).0[0]
    }
}
