//! Linear-RGB images in memory, sampled bilinearly with wrapping UVs,
//! and the loader trait through which textures get them (the scene layer
//! decodes files and caches them).

use crate::error::Result;
use crate::math::{Rgb, Vec2};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Reads image files for textures: the scene layer's cache, which decodes
/// each file once and keeps it across reloads. Textures (built-in or a
/// plugin's) load images only through it.
pub trait ImageLoader: Send + Sync {
    fn load(&self, path: &Path, encoding: Encoding) -> Result<Arc<ImageTexture>>;
}

/// How an 8-bit file's texels become values (float files, EXR, are linear
/// either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// Colour: sRGB-decoded to linear.
    #[default]
    Srgb,
    /// Data (roughness, metallic, masks): the stored value / 255.
    Raw,
}

/// A linear-RGB image. 8-bit files are sRGB-decoded when loaded; lookups
/// are bilinear with repeat wrapping. UVs follow the OBJ convention: v = 0
/// is the bottom row of the image.
#[derive(Debug)]
pub struct ImageTexture {
    pub width: u32,
    pub height: u32,
    texels: Vec<Rgb>,
    max: Rgb,
    pub path: PathBuf,
}

impl ImageTexture {
    pub fn from_texels(width: u32, height: u32, texels: Vec<Rgb>, path: PathBuf) -> ImageTexture {
        assert_eq!(texels.len(), (width * height) as usize);
        let max = texels.iter().fold(Rgb::BLACK, |m, t| Rgb::new(m.r().max(t.r()), m.g().max(t.g()), m.b().max(t.b())));
        ImageTexture { width, height, texels, max, path }
    }

    pub fn max_value(&self) -> Rgb {
        self.max
    }

    #[inline]
    fn texel(&self, x: i64, y: i64) -> Rgb {
        let x = x.rem_euclid(self.width as i64) as usize;
        let y = y.rem_euclid(self.height as i64) as usize;
        self.texels[y * self.width as usize + x]
    }

    /// Bilinear lookup; texel centres at half-integers; wraps in u and v.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Rgb {
        if !uv.is_finite() {
            return self.texel(0, 0);
        }
        // Wrap first: huge UVs would otherwise lose all fractional bits in
        // the texel arithmetic.
        let (u, v) = (uv.x.rem_euclid(1.0), uv.y.rem_euclid(1.0));
        let x = u * self.width as f32 - 0.5;
        let y = (1.0 - v) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (xi, yi) = (x0 as i64, y0 as i64);
        let a = self.texel(xi, yi) * ((1.0 - fx) * (1.0 - fy));
        let b = self.texel(xi + 1, yi) * (fx * (1.0 - fy));
        let c = self.texel(xi, yi + 1) * ((1.0 - fx) * fy);
        let d = self.texel(xi + 1, yi + 1) * (fx * fy);
        a + b + c + d
    }
}

/// The sRGB electro-optical transfer function for every 8-bit code.
pub fn srgb_lut() -> [f32; 256] {
    let mut lut = [0.0; 256];
    for (i, v) in lut.iter_mut().enumerate() {
        *v = srgb_to_linear(i as f32 / 255.0);
    }
    lut
}

pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_lookup_wraps_and_flips_v() {
        // 2x2: top row red, green; bottom row blue, white (image rows go down).
        let t = ImageTexture::from_texels(
            2,
            2,
            vec![Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 1.0, 0.0), Rgb::new(0.0, 0.0, 1.0), Rgb::WHITE],
            PathBuf::new(),
        );
        // Texel centres: v = 0.75 is the top row, v = 0.25 the bottom.
        assert_eq!(t.lookup(Vec2::new(0.25, 0.75)), Rgb::new(1.0, 0.0, 0.0));
        assert_eq!(t.lookup(Vec2::new(0.25, 0.25)), Rgb::new(0.0, 0.0, 1.0));
        assert_eq!(t.lookup(Vec2::new(1.25, -0.75)), Rgb::new(0.0, 0.0, 1.0));
        // Halfway between the two top texels, and across the wrap seam.
        let m = t.lookup(Vec2::new(0.5, 0.75));
        assert!((m.r() - 0.5).abs() < 1e-6 && (m.g() - 0.5).abs() < 1e-6);
        let s = t.lookup(Vec2::new(0.0, 0.75));
        assert!((s.r() - 0.5).abs() < 1e-6 && (s.g() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn srgb_decoding_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }
}
