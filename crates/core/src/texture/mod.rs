//! Textures: RGB images sampled bilinearly with wrapping UVs, and the
//! `TexParam` that makes any material colour either a constant or a texture.
//! A constant costs no lookup at shading time.

mod image;

pub use self::image::{srgb_lut, srgb_to_linear, ImageLoader, ImageTexture};

use crate::math::{Rgb, Vec2};
use crate::registry::{builtin, param, required, ParamKind as K, ParamValue as V, TextureRegistry};
use std::sync::Arc;

/// A colour parameter: a constant, an image texture (optionally scaled), or
/// a procedural checkerboard.
#[derive(Clone, Debug)]
pub enum TexParam {
    Const(Rgb),
    Image { tex: Arc<ImageTexture>, scale: Rgb },
    /// Squares of `1 / scale` in UV space alternating `a` and `b`.
    Checker { a: Rgb, b: Rgb, scale: f32 },
}

impl TexParam {
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            TexParam::Const(c) => *c,
            TexParam::Image { tex, scale } => tex.lookup(uv) * *scale,
            TexParam::Checker { a, b, scale } => {
                let (i, j) = ((uv.x * scale).floor() as i64, (uv.y * scale).floor() as i64);
                if (i + j).rem_euclid(2) == 0 {
                    *a
                } else {
                    *b
                }
            }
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
            TexParam::Checker { a, b, .. } => Rgb::new(a.r().max(b.r()), a.g().max(b.g()), a.b().max(b.b())),
        }
    }
}

/// Registers the built-in textures.
pub fn register_builtins(r: &mut TextureRegistry) -> crate::Result<()> {
    r.register(
        "image",
        builtin(
            "an image file (PNG, JPEG: sRGB-decoded; EXR: linear), bilinear, wrapping",
            vec![
                required("filename", K::String, "path, relative to the scene file"),
                param("scale", K::Rgb, V::Float(1.0), "multiplies every texel"),
            ],
            |p, ctx: &crate::registry::TextureContext| {
                let path = ctx.base_dir.join(p.string("filename"));
                Ok(TexParam::Image { tex: ctx.images.load(&path)?, scale: p.rgb("scale") })
            },
        ),
    )?;
    r.register(
        "constant",
        builtin("one colour everywhere", vec![param("value", K::Rgb, V::Float(0.5), "the colour")], |p, _| {
            Ok(TexParam::Const(p.rgb("value")))
        }),
    )?;
    r.register(
        "checkerboard",
        builtin(
            "two colours in squares over UV space",
            vec![
                param("color0", K::Rgb, V::Float(0.4), "first colour"),
                param("color1", K::Rgb, V::Float(0.2), "second colour"),
                param("scale", K::Float, V::Float(10.0), "squares per unit of u and v"),
            ],
            |p, _| Ok(TexParam::Checker { a: p.rgb("color0"), b: p.rgb("color1"), scale: p.float("scale") as f32 }),
        ),
    )?;
    Ok(())
}
