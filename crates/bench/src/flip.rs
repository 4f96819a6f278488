//! Mean LDR-FLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for
//! Alternating Images"), computed by NVIDIA's reference C++ implementation
//! through the `nv-flip` crate, at the default 67 pixels per degree (a
//! 0.7 m wide 4K monitor seen from 0.7 m).
//!
//! FLIP is a perceptual metric of displayed images: per pixel, in [0, 1],
//! 0 where the two images look the same. It is defined on sRGB images in
//! [0, 1], so our linear HDR renders are first put through the same
//! display transform as the PNGs we write ([`caustic_scene::image_io::to_srgb8`]
//! with exposure 0: clamp to [0, 1], sRGB encode, 8 bits). FLIP therefore
//! measures the difference one sees between the two PNGs; it is blind to
//! differences above 1 (HDR-FLIP, which sweeps exposures, is not used).
//!
//! A non-finite test pixel is replaced by the colour opposite to the
//! reference's (255 - r per channel) so that a NaN can never look like a
//! match (the display transform alone would turn it into black).
//!
//! The implementation was checked against NVIDIA's current release
//! (`flip-evaluator` 1.7): see the tests, whose expected values come from it.

use super::metrics::Mask;
use caustic_scene::image_io::{to_srgb8, RgbImage};

/// The reference implementation's default viewing condition.
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// Per-pixel FLIP values in [0, 1], rows from the top.
#[derive(Clone, Debug)]
pub struct FlipMap {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
}

impl FlipMap {
    /// Mean over the pixels outside `mask` (f64 sum: the reference's own
    /// pooling sums in f32 and differs in the 6th digit on large images).
    pub fn mean(&self, mask: Option<Mask>) -> f64 {
        let (mut sum, mut n) = (0.0f64, 0u64);
        for y in 0..self.height {
            for x in 0..self.width {
                if mask.is_some_and(|m| m.contains(x, y)) {
                    continue;
                }
                sum += self.values[(y * self.width + x) as usize] as f64;
                n += 1;
            }
        }
        sum / n.max(1) as f64
    }
}

/// LDR-FLIP of two linear images of the same size, after the display
/// transform described in the module docs.
pub fn flip_map(test: &RgbImage, reference: &RgbImage) -> Result<FlipMap, String> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(format!(
            "FLIP needs images of one size: {}x{} against a {}x{} reference",
            test.width, test.height, reference.width, reference.height
        ));
    }
    let r = to_srgb8(reference, 0.0);
    let mut t = to_srgb8(test, 0.0);
    for (i, p) in test.pixels.iter().enumerate() {
        if !p.is_finite() {
            for c in 0..3 {
                t[3 * i + c] = 255 - r[3 * i + c];
            }
        }
    }
    flip_map_srgb8(test.width, test.height, &t, &r)
}

/// LDR-FLIP of two 8-bit sRGB images (RGB, rows from the top, tightly
/// packed), exactly as the reference implementation reads a PNG pair.
pub fn flip_map_srgb8(width: u32, height: u32, test: &[u8], reference: &[u8]) -> Result<FlipMap, String> {
    let n = width as usize * height as usize * 3;
    if width == 0 || height == 0 {
        return Err("FLIP of an empty image".into());
    }
    if test.len() != n || reference.len() != n {
        return Err(format!("FLIP: {width}x{height} RGB needs {n} bytes, got {} and {}", test.len(), reference.len()));
    }
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test);
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference);
    let values = nv_flip::flip(r, t, PIXELS_PER_DEGREE).to_vec();
    Ok(FlipMap { width, height, values })
}

/// Mean LDR-FLIP of `test` against `reference` over the pixels outside `mask`.
pub fn mean_flip(test: &RgbImage, reference: &RgbImage, mask: Option<Mask>) -> Result<f64, String> {
    Ok(flip_map(test, reference)?.mean(mask))
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::math::Rgb;

    // Test pairs built from integers only, so that the same bytes were fed
    // to NVIDIA's flip-evaluator 1.7 (Python, LDR, 67 ppd) to get the
    // expected values below.
    struct Srgb8 {
        w: u32,
        h: u32,
        px: Vec<u8>,
    }

    fn make(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Srgb8 {
        let px = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| f(x, y)).collect();
        Srgb8 { w, h, px }
    }

    fn hash(x: u32, y: u32, s: u32) -> u32 {
        let mut v = x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ s.wrapping_mul(83_492_791);
        v ^= v >> 13;
        v = v.wrapping_mul(0x5bd1_e995);
        v ^ (v >> 15)
    }

    fn gradient(w: u32, h: u32) -> Srgb8 {
        make(w, h, |x, y| [(x * 255 / (w - 1)) as u8, (y * 255 / (h - 1)) as u8, ((x + y) * 255 / (w + h - 2)) as u8])
    }

    /// `a` plus uniform integer noise in [-amp, amp] per channel, clamped.
    fn noisy(a: &Srgb8, amp: i64, seed: u32) -> Srgb8 {
        make(a.w, a.h, |x, y| {
            std::array::from_fn(|c| {
                let v = a.px[((y * a.w + x) * 3) as usize + c] as i64;
                let n = hash(x, y, seed * 3 + c as u32) as i64 % (2 * amp + 1) - amp;
                (v + n).clamp(0, 255) as u8
            })
        })
    }

    fn checker(w: u32, h: u32, k: u32, shift: u32) -> Srgb8 {
        make(w, h, |x, y| if ((x + shift) / k + y / k).is_multiple_of(2) { [255; 3] } else { [0; 3] })
    }

    fn uniform(w: u32, h: u32, c: [u8; 3]) -> Srgb8 {
        make(w, h, |_, _| c)
    }

    fn flip8(test: &Srgb8, reference: &Srgb8) -> FlipMap {
        flip_map_srgb8(test.w, test.h, &test.px, &reference.px).unwrap()
    }

    #[test]
    fn flip_matches_nvidias_reference_implementation() {
        // (reference, test, mean FLIP from flip-evaluator 1.7). nv-flip
        // embeds FLIP 1.2; the two agree to 3e-5 on these pairs.
        let g = gradient(64, 48);
        let cases = [
            ("gradient + noise 20", &g, noisy(&g, 20, 1), 0.108553),
            ("gradient + noise 60", &g, noisy(&g, 60, 2), 0.253185),
            ("checker shifted by a pixel", &checker(64, 64, 8, 0), checker(64, 64, 8, 1), 0.325764),
        ];
        for (name, r, t, want) in cases {
            let got = flip8(&t, r).mean(None);
            assert!((got - want).abs() < 1e-4, "{name}: mean FLIP {got}, reference implementation {want}");
        }
    }

    #[test]
    fn uniform_colour_pairs_have_the_reference_colour_error() {
        // On flat images FLIP is its colour term alone, the same at every
        // pixel: black against white is 0.967388 (not 1: FLIP's maximum is
        // the green-blue distance), red (200,30,30) against blue 0.952013.
        let e = flip8(&uniform(32, 32, [255; 3]), &uniform(32, 32, [0; 3]));
        assert!(e.values.iter().all(|&v| (v - 0.967388).abs() < 1e-4), "{:?}", &e.values[..4]);
        let e = flip8(&uniform(32, 32, [30, 30, 200]), &uniform(32, 32, [200, 30, 30]));
        assert!(e.values.iter().all(|&v| (v - 0.952013).abs() < 1e-4), "{:?}", &e.values[..4]);
    }

    #[test]
    fn flip_is_zero_on_identical_images_and_symmetric() {
        let g = gradient(40, 30);
        assert!(flip8(&g, &g).values.iter().all(|&v| v == 0.0));
        let n = noisy(&g, 40, 3);
        let (a, b) = (flip8(&n, &g), flip8(&g, &n));
        let diff = a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
        assert!(diff < 1e-5, "FLIP(a, b) and FLIP(b, a) differ by up to {diff}");
        assert!(a.mean(None) > 0.1);
    }

    #[test]
    fn hdr_inputs_are_compared_as_displayed() {
        let img = |v: f32| RgbImage { width: 16, height: 16, pixels: vec![Rgb::splat(v); 256] };
        // Above 1 everything displays as white: no visible difference.
        assert_eq!(mean_flip(&img(2.0), &img(50.0), None).unwrap(), 0.0);
        // Black against anything displayed white is the black-white value.
        assert!((mean_flip(&img(0.0), &img(7.0), None).unwrap() - 0.967388).abs() < 1e-4);
        // NaN never matches, even where the reference is black.
        let mut nan = img(0.0);
        nan.pixels[0] = Rgb::splat(f32::NAN);
        let m = flip_map(&nan, &img(0.0)).unwrap();
        assert!(m.values[0] > 0.5, "NaN pixel scored {}", m.values[0]);
        assert!(flip_map(&img(0.0), &RgbImage { width: 8, height: 32, pixels: vec![Rgb::BLACK; 256] }).is_err());
    }

    #[test]
    fn masked_pixels_are_left_out_of_the_mean() {
        let m = FlipMap { width: 2, height: 1, values: vec![1.0, 0.25] };
        assert_eq!(m.mean(None), 0.625);
        assert_eq!(m.mean(Some(Mask { x0: 0, y0: 0, x1: 1, y1: 1 })), 0.25);
    }
}
