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
pub use image_data::{srgb_lut, srgb_to_linear, ImageLoader, ImageTexture};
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
}
