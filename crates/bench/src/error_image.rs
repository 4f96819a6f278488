//! False-colour error images (PNG) for `caustic compare --error-image`:
//! one error value per pixel in [0, 1], shown with the magma ramp (black
//! = no error, pale yellow = the most), as FLIP's own tool shows its maps.
//!
//! | metric | value shown |
//! |---|---|
//! | `flip` | the pixel's LDR-FLIP, linearly |
//! | `relmse` | the pixel's relative squared error, mean over channels of (x - r)^2 / (r^2 + 0.01) as in relMSE, on a log scale from 1e-4 (black) to 1 (yellow) |
//!
//! relMSE spans decades between a noisy and a converged pixel, hence the
//! log scale; its bounds are fixed so that two error images side by side
//! use the same colours. A non-finite test pixel shows as the maximum.

use super::flip::flip_map;
use super::size::match_sizes;
use caustic_core::error::{Error, Result};
use caustic_scene::image_io::{write_atomic, RgbImage};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorMetric {
    Flip,
    RelativeSquared,
}

impl std::str::FromStr for ErrorMetric {
    type Err = String;
    fn from_str(s: &str) -> Result<ErrorMetric, String> {
        match s {
            "flip" => Ok(ErrorMetric::Flip),
            "relmse" => Ok(ErrorMetric::RelativeSquared),
            o => Err(format!(
                "unknown error metric '{o}': expected flip or relmse{}",
                caustic_core::error::suggest(o, ["flip", "relmse"])
            )),
        }
    }
}

/// Matplotlib's magma (sRGB, 8 bits), every 16th of its 256 entries.
const MAGMA: [[u8; 3]; 17] = [
    [0, 0, 4],
    [10, 8, 34],
    [29, 17, 71],
    [54, 16, 107],
    [81, 18, 124],
    [106, 28, 129],
    [131, 38, 129],
    [156, 46, 127],
    [183, 55, 121],
    [207, 64, 112],
    [229, 80, 100],
    [244, 105, 92],
    [251, 135, 97],
    [254, 165, 113],
    [254, 194, 135],
    [253, 224, 161],
    [252, 253, 191],
];

/// The ramp at `t` in [0, 1] (clamped; NaN counts as 1), interpolated
/// between the table's entries.
pub fn magma(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 1.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (MAGMA.len() - 1) as f32;
    let i = (x as usize).min(MAGMA.len() - 2);
    let f = x - i as f32;
    std::array::from_fn(|c| (MAGMA[i][c] as f32 * (1.0 - f) + MAGMA[i + 1][c] as f32 * f + 0.5) as u8)
}

const LOG_REL_MIN: f32 = -4.0;

/// Per-pixel values in [0, 1] of `metric`, at the compared size (see
/// [`super::size`] for the downsampling of an integer multiple).
pub fn error_values(
    test: &RgbImage,
    reference: &RgbImage,
    metric: ErrorMetric,
) -> Result<(u32, u32, Vec<f32>), String> {
    let same = match_sizes(test, reference)?;
    let (w, h) = (same.test.width, same.test.height);
    let values = match metric {
        ErrorMetric::Flip => flip_map(&same.test, &same.reference)?.values,
        ErrorMetric::RelativeSquared => same
            .test
            .pixels
            .iter()
            .zip(&same.reference.pixels)
            .map(|(t, r)| relative_squared_display(t.0, r.0))
            .collect(),
    };
    Ok((w, h, values))
}

fn relative_squared_display(t: [f32; 3], r: [f32; 3]) -> f32 {
    if !t.iter().all(|v| v.is_finite()) {
        return 1.0;
    }
    let e = (0..3).map(|c| ((t[c] - r[c]) as f64).powi(2) / ((r[c] as f64).powi(2) + 0.01)).sum::<f64>() / 3.0;
    ((e.max(1e-30).log10() as f32 - LOG_REL_MIN) / -LOG_REL_MIN).clamp(0.0, 1.0)
}

/// Writes the false-colour PNG of `metric` between `test` and `reference`.
pub fn write_error_image(path: &Path, test: &RgbImage, reference: &RgbImage, metric: ErrorMetric) -> Result<()> {
    let (w, h, values) = error_values(test, reference, metric).map_err(Error::invalid)?;
    let bytes: Vec<u8> = values.iter().flat_map(|&v| magma(v)).collect();
    write_atomic(path, |tmp| {
        image::save_buffer_with_format(tmp, &bytes, w, h, image::ExtendedColorType::Rgb8, image::ImageFormat::Png)
            .map_err(|e| Error::image(path, e.to_string()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::math::Rgb;

    #[test]
    fn the_ramp_runs_from_black_to_pale_yellow() {
        assert_eq!(magma(0.0), [0, 0, 4]);
        assert_eq!(magma(1.0), [252, 253, 191]);
        assert_eq!(magma(0.5), [183, 55, 121]);
        assert_eq!(magma(-3.0), magma(0.0));
        assert_eq!(magma(f32::NAN), magma(1.0));
        // Brightness grows along the ramp.
        let lum = |c: [u8; 3]| c.iter().map(|&v| v as u32).sum::<u32>();
        assert!((1..=20).all(|i| lum(magma(i as f32 / 20.0)) >= lum(magma((i - 1) as f32 / 20.0))));
    }

    #[test]
    fn relative_squared_error_is_shown_on_a_log_scale() {
        // (1.1 - 1)^2 / 1.01 ~ 1e-2: halfway between 1e-4 and 1.
        assert!((relative_squared_display([1.1; 3], [1.0; 3]) - 0.5).abs() < 0.01);
        assert_eq!(relative_squared_display([1.0; 3], [1.0; 3]), 0.0);
        assert_eq!(relative_squared_display([9.0; 3], [0.0; 3]), 1.0);
        assert_eq!(relative_squared_display([f32::NAN, 0.0, 0.0], [0.0; 3]), 1.0);
    }

    #[test]
    fn error_images_are_written_at_the_compared_size() {
        let dir = std::env::temp_dir().join(format!("caustic-errimg-{}", std::process::id()));
        let r = RgbImage { width: 8, height: 8, pixels: (0..64).map(|i| Rgb::splat(i as f32 / 64.0)).collect() };
        let mut t = r.clone();
        t.pixels[9] = Rgb::splat(1.0);
        for (m, name) in [(ErrorMetric::Flip, "flip.png"), (ErrorMetric::RelativeSquared, "rel.png")] {
            let p = dir.join(name);
            write_error_image(&p, &t, &r, m).unwrap();
            let img = image::open(&p).unwrap().into_rgb8();
            assert_eq!(img.dimensions(), (8, 8));
            // The changed pixel is brighter than an unchanged one far away.
            let (hot, cold) = (img.get_pixel(1, 1).0, img.get_pixel(7, 7).0);
            assert!(
                hot.iter().map(|&v| v as u32).sum::<u32>() > cold.iter().map(|&v| v as u32).sum::<u32>() + 100,
                "{m:?}: {hot:?} vs {cold:?}"
            );
        }
        assert!(write_error_image(
            &dir.join("x.png"),
            &t,
            &RgbImage { width: 5, height: 5, pixels: vec![Rgb::BLACK; 25] },
            ErrorMetric::Flip
        )
        .is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
