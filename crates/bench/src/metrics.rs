//! Error metrics between a test image and a reference, over pixels and
//! channels:
//!
//! | metric | formula |
//! |---|---|
//! | relMSE | mean (x - r)^2 / (r^2 + 0.01) (the form ../shared/references quotes its noise in) |
//! | RMSE | sqrt(mean (x - r)^2) |
//! | MAE | mean abs(x - r) |
//!
//! Non-finite test pixels count as an error of 1e6 per channel, so that a
//! NaN can never look like a match.

use caustic_core::math::Rgb;
use caustic_scene::image_io::RgbImage;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    pub rel_mse: f64,
    pub rmse: f64,
    pub mae: f64,
}

/// A pixel rectangle excluded from comparisons (e.g. a renderer's banner).
#[derive(Clone, Copy, Debug)]
pub struct Mask {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Mask {
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

pub fn compare(test: &RgbImage, reference: &RgbImage, mask: Option<Mask>) -> Result<Errors, String> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(format!(
            "image sizes differ: {}x{} against a {}x{} reference",
            test.width, test.height, reference.width, reference.height
        ));
    }
    let (mut rel, mut sq, mut abs, mut n) = (0.0f64, 0.0f64, 0.0f64, 0u64);
    for y in 0..test.height {
        for x in 0..test.width {
            if mask.is_some_and(|m| m.contains(x, y)) {
                continue;
            }
            let (t, r) = (test.get(x, y), reference.get(x, y));
            for c in 0..3 {
                let r = r.0[c] as f64;
                let d = if t.0[c].is_finite() { t.0[c] as f64 - r } else { 1e6 };
                rel += d * d / (r * r + 0.01);
                sq += d * d;
                abs += d.abs();
                n += 1;
            }
        }
    }
    let n = n.max(1) as f64;
    Ok(Errors { rel_mse: rel / n, rmse: (sq / n).sqrt(), mae: abs / n })
}

/// relMSE over the pixels `select` picks by index (row by row), e.g. those
/// whose centre sees one material (`Scene::materials_at_pixel_centres`).
pub fn rel_mse_where(img: &RgbImage, reference: &RgbImage, select: impl Fn(usize) -> bool) -> f64 {
    let (mut s, mut n) = (0.0f64, 0usize);
    for i in (0..img.pixels.len().min(reference.pixels.len())).filter(|&i| select(i)) {
        for c in 0..3 {
            let (x, r) = (img.pixels[i].0[c] as f64, reference.pixels[i].0[c] as f64);
            s += (x - r).powi(2) / (r * r + 0.01);
            n += 1;
        }
    }
    s / n.max(1) as f64
}

/// Averages `k` x `k` blocks (the image shrinks by k; a partial last block
/// is dropped). Comparing block averages removes most of the noise and
/// leaves bias.
pub fn block_average(img: &RgbImage, k: u32) -> RgbImage {
    let (w, h) = (img.width / k, img.height / k);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    let inv = 1.0 / (k * k) as f32;
    for by in 0..h {
        for bx in 0..w {
            let mut s = Rgb::BLACK;
            for y in 0..k {
                for x in 0..k {
                    s += img.get(bx * k + x, by * k + y);
                }
            }
            pixels.push(s * inv);
        }
    }
    RgbImage { width: w, height: h, pixels }
}

/// Mean of all pixels and channels.
pub fn mean(img: &RgbImage) -> f64 {
    img.pixels.iter().map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>()).sum::<f64>()
        / (3 * img.pixels.len().max(1)) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(v: &[f32]) -> RgbImage {
        RgbImage { width: v.len() as u32, height: 1, pixels: v.iter().map(|&x| Rgb::splat(x)).collect() }
    }

    #[test]
    fn metrics_match_hand_computed_values() {
        let e = compare(&img(&[1.1, 0.0]), &img(&[1.0, 0.1]), None).unwrap();
        // relMSE: (0.01/1.01 + 0.01/0.02) / 2.
        assert!((e.rel_mse - (0.01 / 1.01 + 0.5) / 2.0).abs() < 1e-6);
        assert!((e.rmse - 0.1).abs() < 1e-6 && (e.mae - 0.1).abs() < 1e-6);
        assert!(compare(&img(&[1.0]), &img(&[1.0, 2.0]), None).is_err());
        let nan = compare(&img(&[f32::NAN]), &img(&[1.0]), None).unwrap();
        assert!(nan.rel_mse > 1e11);
        let masked = compare(&img(&[5.0, 1.0]), &img(&[1.0, 1.0]), Some(Mask { x0: 0, y0: 0, x1: 1, y1: 1 })).unwrap();
        assert_eq!(masked.rel_mse, 0.0);
    }

    #[test]
    fn block_average_averages() {
        let b = block_average(
            &RgbImage {
                width: 2,
                height: 2,
                pixels: vec![Rgb::splat(1.0), Rgb::splat(2.0), Rgb::splat(3.0), Rgb::splat(6.0)],
            },
            2,
        );
        assert_eq!(b.pixels, vec![Rgb::splat(3.0)]);
    }
}
