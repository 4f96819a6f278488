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
///
/// 8-bit images keep their bytes and a table of the 256 values they
/// decode to: a texel is 3 bytes instead of 12, so a lookup's four
/// texels miss the cache less (a 1280 x 1024 texture is 3.9 MB instead of
/// 15.7 MB), and the values are the ones a decoded copy would hold.
#[derive(Debug)]
pub struct ImageTexture {
    pub width: u32,
    pub height: u32,
    texels: Texels,
    max: Rgb,
    pub path: PathBuf,
}

#[derive(Debug)]
enum Texels {
    Float(Vec<Rgb>),
    /// Codes per channel and the value of each code.
    Bytes(Vec<[u8; 3]>, Box<[f32; 256]>),
}

impl ImageTexture {
    pub fn from_texels(width: u32, height: u32, texels: Vec<Rgb>, path: PathBuf) -> ImageTexture {
        assert_eq!(texels.len(), (width * height) as usize);
        let max = largest(texels.iter().copied());
        ImageTexture { width, height, texels: Texels::Float(texels), max, path }
    }

    /// An 8-bit image: `codes` per texel and channel, `values[code]` the
    /// linear value a code stands for.
    pub fn from_codes(width: u32, height: u32, codes: Vec<[u8; 3]>, values: [f32; 256], path: PathBuf) -> ImageTexture {
        assert_eq!(codes.len(), (width * height) as usize);
        let max = largest(codes.iter().map(|c| Rgb(c.map(|c| values[c as usize]))));
        ImageTexture { width, height, texels: Texels::Bytes(codes, Box::new(values)), max, path }
    }

    pub fn max_value(&self) -> Rgb {
        self.max
    }

    /// Whether every texel has three equal channels.
    pub fn is_grey(&self) -> bool {
        match &self.texels {
            Texels::Float(t) => t.iter().all(|t| t.0[0] == t.0[1] && t.0[1] == t.0[2]),
            Texels::Bytes(c, _) => c.iter().all(|c| c[0] == c[1] && c[1] == c[2]),
        }
    }

    /// The texel at column `x`, row `y` (both in range).
    #[inline]
    fn texel(&self, x: usize, y: usize) -> Rgb {
        let i = y * self.width as usize + x;
        match &self.texels {
            Texels::Float(t) => t[i],
            Texels::Bytes(c, values) => Rgb(c[i].map(|c| values[c as usize])),
        }
    }

    /// The texel cell `uv` falls in: its corners' columns and rows (the
    /// second ones wrapped past the edge) and the fractions across it
    /// (texel centres at half-integers, wrapping in u and v).
    #[inline]
    fn cell(&self, uv: Vec2) -> ([usize; 2], [usize; 2], f32, f32) {
        // Wrap first: huge UVs would otherwise lose all fractional bits in
        // the texel arithmetic.
        let (u, v) = (uv.x.rem_euclid(1.0), uv.y.rem_euclid(1.0));
        let x = u * self.width as f32 - 0.5;
        let y = (1.0 - v) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (xi, yi) = (x0 as i64, y0 as i64);
        let (w, h) = (self.width as i64, self.height as i64);
        ([wrap(xi, w), wrap(xi + 1, w)], [wrap(yi, h), wrap(yi + 1, h)], x - x0, y - y0)
    }

    /// Bilinear lookup; texel centres at half-integers; wraps in u and v.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Rgb {
        if !uv.is_finite() {
            return self.texel(0, 0);
        }
        let ([x0, x1], [y0, y1], fx, fy) = self.cell(uv);
        let a = self.texel(x0, y0) * ((1.0 - fx) * (1.0 - fy));
        let b = self.texel(x1, y0) * (fx * (1.0 - fy));
        let c = self.texel(x0, y1) * ((1.0 - fx) * fy);
        let d = self.texel(x1, y1) * (fx * fy);
        a + b + c + d
    }

    /// The derivative of [`lookup`](Self::lookup)'s first channel along u
    /// and v (v runs up the image, rows down).
    pub fn gradient(&self, uv: Vec2) -> Vec2 {
        if !uv.is_finite() {
            return Vec2::ZERO;
        }
        let ([x0, x1], [y0, y1], fx, fy) = self.cell(uv);
        let t = |x: usize, y: usize| self.texel(x, y).0[0];
        let (a, b, c, d) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
        let d_fx = (b - a) * (1.0 - fy) + (d - c) * fy;
        let d_fy = (c - a) * (1.0 - fx) + (d - b) * fx;
        Vec2::new(d_fx * self.width as f32, -d_fy * self.height as f32)
    }
}

/// The largest value per channel.
fn largest(texels: impl Iterator<Item = Rgb>) -> Rgb {
    texels.fold(Rgb::BLACK, |m, t| Rgb::new(m.r().max(t.r()), m.g().max(t.g()), m.b().max(t.b())))
}

/// Column or row `i` wrapped into `0..n`: `cell` gives `-1..=n` (one add
/// or subtract, no division), anything else takes the remainder.
#[inline]
fn wrap(i: i64, n: i64) -> usize {
    let j = if i < 0 {
        i + n
    } else if i >= n {
        i - n
    } else {
        i
    };
    if (0..n).contains(&j) {
        j as usize
    } else {
        i.rem_euclid(n) as usize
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
    fn the_gradient_is_the_bilinear_lookups_derivative() {
        let (w, h) = (7u32, 5u32);
        let texels = (0..w * h).map(|i| Rgb::splat(((i * 37) % 11) as f32 / 11.0)).collect();
        let t = ImageTexture::from_texels(w, h, texels, PathBuf::new());
        let mut rng = crate::math::Pcg32::new(3, 9);
        for _ in 0..200 {
            let uv = Vec2::new(rng.next_f32(), rng.next_f32());
            // Central differences within the texel cell (the bilinear
            // patch is smooth there): step far below a texel.
            let e = 1e-3 / w.max(h) as f32;
            let (x, y) = (uv.x * w as f32 - 0.5, (1.0 - uv.y) * h as f32 - 0.5);
            let (fx, fy) = (x - x.floor(), y - y.floor());
            if !(0.01..=0.99).contains(&fx) || !(0.01..=0.99).contains(&fy) {
                continue;
            }
            let f = |d: Vec2| t.lookup(uv + d).0[0] as f64;
            let du = (f(Vec2::new(e, 0.0)) - f(Vec2::new(-e, 0.0))) / (2.0 * e as f64);
            let dv = (f(Vec2::new(0.0, e)) - f(Vec2::new(0.0, -e))) / (2.0 * e as f64);
            let g = t.gradient(uv);
            assert!((g.x as f64 - du).abs() < 0.02 * (1.0 + du.abs()), "{uv}: {g} vs ({du}, {dv})");
            assert!((g.y as f64 - dv).abs() < 0.02 * (1.0 + dv.abs()), "{uv}: {g} vs ({du}, {dv})");
        }
    }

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
    fn wrapping_is_the_remainder() {
        for n in [1i64, 2, 7, 1280] {
            for i in -3 * n - 2..3 * n + 2 {
                assert_eq!(wrap(i, n), i.rem_euclid(n) as usize, "{i} mod {n}");
            }
        }
    }

    #[test]
    fn codes_look_up_what_their_decoded_texels_do_bit_for_bit() {
        let (w, h) = (13u32, 6u32);
        let mut rng = crate::math::Pcg32::new(5, 1);
        let codes: Vec<[u8; 3]> = (0..w * h).map(|_| [0; 3].map(|_| (rng.next_u32() >> 24) as u8)).collect();
        let lut = srgb_lut();
        let decoded = codes.iter().map(|c| Rgb(c.map(|c| lut[c as usize]))).collect();
        let (a, b) = (
            ImageTexture::from_codes(w, h, codes, lut, PathBuf::new()),
            ImageTexture::from_texels(w, h, decoded, PathBuf::new()),
        );
        assert_eq!(a.max_value(), b.max_value());
        assert_eq!(a.is_grey(), b.is_grey());
        // UVs across both seams, far outside [0, 1), and not finite.
        let special = [-1e-9, 0.0, 1.0, -3.0, 7.999_999, 1e7, f32::NAN, f32::INFINITY];
        for i in 0..4000 {
            let uv = if i < special.len() * special.len() {
                Vec2::new(special[i % special.len()], special[i / special.len()])
            } else {
                Vec2::new(rng.next_f32() * 6.0 - 3.0, rng.next_f32() * 6.0 - 3.0)
            };
            assert_eq!(a.lookup(uv).0.map(f32::to_bits), b.lookup(uv).0.map(f32::to_bits), "{uv}");
            assert_eq!(a.gradient(uv), b.gradient(uv), "{uv}");
        }
    }

    #[test]
    fn srgb_decoding_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }
}
