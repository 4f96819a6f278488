//! Every metric of a test image against a reference, in one call: what
//! `caustic compare` prints and what the bench records per rung.

use super::flip::mean_flip;
use super::metrics::{compare, Errors, Mask};
use super::size::{match_sizes, scale_mask};
use caustic_scene::image_io::RgbImage;

#[derive(Clone, Debug)]
pub struct Comparison {
    pub errors: Errors,
    /// Mean LDR-FLIP (see [`super::flip`] for the display transform).
    pub flip: f64,
    /// The size the images were compared at.
    pub width: u32,
    pub height: u32,
    /// Set when one image was downsampled to the other's size.
    pub note: Option<String>,
}

/// relMSE, RMSE, MAE and mean FLIP of `test` against `reference`. `mask` is
/// in the reference's pixels as given (e.g. a renderer's banner) and
/// follows it when it is downsampled. Sizes that are not an integer
/// multiple of each other are an error (see [`super::size`]).
pub fn compare_images(test: &RgbImage, reference: &RgbImage, mask: Option<Mask>) -> Result<Comparison, String> {
    let same = match_sizes(test, reference)?;
    let mask = mask.map(|m| scale_mask(m, same.reference_scale));
    let errors = compare(&same.test, &same.reference, mask)?;
    let flip = mean_flip(&same.test, &same.reference, mask)?;
    Ok(Comparison { errors, flip, width: same.test.width, height: same.test.height, note: same.note })
}

impl std::fmt::Display for Comparison {
    /// One line, e.g. `relMSE 1.2e-3  RMSE 4.5e-2  MAE 3.1e-2  FLIP 0.0812`,
    /// then the note on its own line when there is one.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let e = &self.errors;
        write!(f, "relMSE {:.6e}  RMSE {:.6e}  MAE {:.6e}  FLIP {:.6}", e.rel_mse, e.rmse, e.mae, self.flip)?;
        if let Some(n) = &self.note {
            write!(f, "\nnote: {n}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::math::Rgb;

    #[test]
    fn a_double_size_reference_compares_after_downsampling() {
        let test = RgbImage { width: 8, height: 8, pixels: vec![Rgb::splat(0.5); 64] };
        // Alternating 0.25 / 0.75 columns average to exactly 0.5 per 2x2 block.
        let pixels = (0..256).map(|i| Rgb::splat(if i % 2 == 0 { 0.25 } else { 0.75 })).collect();
        let reference = RgbImage { width: 16, height: 16, pixels };
        let c = compare_images(&test, &reference, None).unwrap();
        assert_eq!((c.width, c.height), (8, 8));
        assert!(c.errors.rel_mse < 1e-12 && c.flip == 0.0, "{c}");
        assert!(c.to_string().contains("note: the reference was box-downsampled by 2"));
        // Without the downsampling the same pair is far apart.
        let direct =
            compare_images(&RgbImage { width: 16, height: 16, pixels: vec![Rgb::splat(0.5); 256] }, &reference, None)
                .unwrap();
        assert!(direct.errors.rel_mse > 0.1 && direct.flip > 0.01 && direct.note.is_none());
        assert!(
            compare_images(&test, &RgbImage { width: 12, height: 12, pixels: vec![Rgb::BLACK; 144] }, None).is_err()
        );
    }
}
