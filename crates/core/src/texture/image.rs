//! An image file as a texture: bilinear, wrapping, times a scale. 8-bit
//! files are sRGB-decoded unless `raw`, EXR is linear (the scene layer's
//! loader decodes).
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `filename` | string | required | path, relative to the scene file |
//! | `scale` | rgb | 1 | multiplies every texel |
//! | `raw` | bool | false | 8-bit texels as stored (/255), not sRGB-decoded: for data such as roughness or metallic (Mitsuba's `raw`) |

use super::{BuiltinTexture, Encoding, ImageTexture, TextureContext};
use crate::math::{Rgb, Vec2};
use crate::registry::{param, required, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct ImageMap {
    pub image: Arc<ImageTexture>,
    pub scale: Rgb,
}

impl BuiltinTexture for ImageMap {
    const NAME: &'static str = "image";
    const DOC: &'static str = "an image file (PNG, JPEG: sRGB-decoded; EXR: linear), bilinear, wrapping";

    fn params() -> Vec<ParamSpec> {
        vec![
            required("filename", ParamKind::String, "path, relative to the scene file"),
            param("scale", ParamKind::Rgb, ParamValue::Float(1.0), "multiplies every texel"),
            param("raw", ParamKind::Bool, ParamValue::Bool(false), "8-bit texels as stored, not sRGB-decoded (data, not colour)"),
        ]
    }

    /// The suite makes no files: it runs this texture on the in-memory
    /// image of the case's `filename` that its loader provides.
    fn cases() -> Vec<Case> {
        vec![Case::with("checker image, scale 0.5", &[
            ("filename", ParamValue::String("conformance.png".into())),
            ("scale", ParamValue::Float(0.5)),
        ])]
    }

    fn build(p: &CheckedParams, ctx: &TextureContext) -> Result<ImageMap> {
        let path = ctx.base_dir.join(p.string("filename"));
        let encoding = if p.bool("raw") { Encoding::Raw } else { Encoding::Srgb };
        Ok(ImageMap { image: ctx.images.load(&path, encoding)?, scale: p.rgb("scale") })
    }

    #[inline]
    fn eval(&self, uv: Vec2) -> Rgb {
        self.image.lookup(uv) * self.scale
    }

    fn max_value(&self) -> Rgb {
        self.image.max_value() * self.scale
    }

    /// The exact derivative of the bilinear interpolation (as Mitsuba 3's
    /// bitmap gives it to `bumpmap`).
    fn scalar_gradient(&self, uv: Vec2) -> Vec2 {
        self.image.gradient(uv) * self.scale.0[0]
    }
}
