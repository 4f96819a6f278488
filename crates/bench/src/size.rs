//! Bringing a test image and a reference to one size before comparing.
//!
//! Images of different sizes are refused, except when one is an exact
//! integer multiple k of the other in both dimensions (the same k): then
//! the larger is box-downsampled by k (each output pixel is the mean of a
//! k x k block), which is what a render at k times the resolution with a
//! box pixel filter would have given at the smaller size. The result says
//! so in a note, so that a comparison never hides a resampling.

use super::metrics::{block_average, Mask};
use caustic_scene::image_io::RgbImage;
use std::borrow::Cow;

/// The pair as compared, with a note when one of them was downsampled.
pub struct SameSize<'a> {
    pub test: Cow<'a, RgbImage>,
    pub reference: Cow<'a, RgbImage>,
    pub note: Option<String>,
    /// The factor the reference was divided by (1 when it was kept).
    pub reference_scale: u32,
}

/// The common integer factor `big = k * small` in both dimensions, if any.
fn integer_factor(big: (u32, u32), small: (u32, u32)) -> Option<u32> {
    if small.0 == 0 || small.1 == 0 || !big.0.is_multiple_of(small.0) || !big.1.is_multiple_of(small.1) {
        return None;
    }
    let k = big.0 / small.0;
    (k > 1 && big.1 / small.1 == k).then_some(k)
}

/// Whether [`match_sizes`] would accept images of these sizes (checked
/// before rendering anything against a given reference).
pub fn compatible_sizes(test: (u32, u32), reference: (u32, u32)) -> Result<(), String> {
    if test == reference || integer_factor(reference, test).is_some() || integer_factor(test, reference).is_some() {
        Ok(())
    } else {
        Err(size_error(test, reference))
    }
}

fn size_error(ts: (u32, u32), rs: (u32, u32)) -> String {
    format!(
        "image sizes differ: {}x{} against a {}x{} reference, and neither is an integer multiple of the other \
         (the same factor in width and height); render the test at the reference's size or a divisor of it",
        ts.0, ts.1, rs.0, rs.1
    )
}

pub fn match_sizes<'a>(test: &'a RgbImage, reference: &'a RgbImage) -> Result<SameSize<'a>, String> {
    let (ts, rs) = ((test.width, test.height), (reference.width, reference.height));
    if ts == rs {
        return Ok(SameSize {
            test: Cow::Borrowed(test),
            reference: Cow::Borrowed(reference),
            note: None,
            reference_scale: 1,
        });
    }
    let note = |which: &str, k: u32, from: (u32, u32), to: (u32, u32)| {
        format!(
            "the {which} was box-downsampled by {k} ({}x{} -> {}x{}) to the other image's size",
            from.0, from.1, to.0, to.1
        )
    };
    if let Some(k) = integer_factor(rs, ts) {
        return Ok(SameSize {
            test: Cow::Borrowed(test),
            reference: Cow::Owned(block_average(reference, k)),
            note: Some(note("reference", k, rs, ts)),
            reference_scale: k,
        });
    }
    if let Some(k) = integer_factor(ts, rs) {
        return Ok(SameSize {
            test: Cow::Owned(block_average(test, k)),
            reference: Cow::Borrowed(reference),
            note: Some(note("test image", k, ts, rs)),
            reference_scale: 1,
        });
    }
    Err(size_error(ts, rs))
}

/// A mask given in the reference's pixels, in the pixels of the reference
/// downsampled by `k`: every output pixel that a masked pixel fell into.
pub fn scale_mask(mask: Mask, k: u32) -> Mask {
    Mask { x0: mask.x0 / k, y0: mask.y0 / k, x1: mask.x1.div_ceil(k), y1: mask.y1.div_ceil(k) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::math::Rgb;

    fn ramp(w: u32, h: u32) -> RgbImage {
        RgbImage { width: w, height: h, pixels: (0..w * h).map(|i| Rgb::splat(i as f32)).collect() }
    }

    #[test]
    fn equal_sizes_pass_through_untouched() {
        let (a, b) = (ramp(4, 3), ramp(4, 3));
        let s = match_sizes(&a, &b).unwrap();
        assert!(matches!(s.test, Cow::Borrowed(_)) && matches!(s.reference, Cow::Borrowed(_)));
        assert!(s.note.is_none());
    }

    #[test]
    fn a_reference_at_twice_the_size_is_box_downsampled() {
        let test = ramp(2, 1);
        // 4x2: rows [0 1 2 3] and [4 5 6 7]: block means 2.5 and 4.5.
        let reference = ramp(4, 2);
        let s = match_sizes(&test, &reference).unwrap();
        assert_eq!((s.reference.width, s.reference.height), (2, 1));
        assert_eq!(s.reference.pixels, vec![Rgb::splat(2.5), Rgb::splat(4.5)]);
        assert_eq!(s.reference_scale, 2);
        assert!(s.note.as_deref().unwrap().contains("reference was box-downsampled by 2 (4x2 -> 2x1)"));
        // And the other way round: the test image shrinks.
        let (big, small) = (ramp(6, 3), ramp(2, 1));
        let s = match_sizes(&big, &small).unwrap();
        assert_eq!((s.test.width, s.test.height, s.reference_scale), (2, 1, 1));
        assert!(s.note.unwrap().contains("test image was box-downsampled by 3"));
        assert!(compatible_sizes((2, 1), (4, 2)).is_ok() && compatible_sizes((6, 3), (2, 1)).is_ok());
    }

    #[test]
    fn sizes_that_are_not_one_integer_multiple_are_refused() {
        for (t, r) in [((4, 4), (6, 6)), ((4, 4), (8, 12)), ((3, 2), (4, 2))] {
            let e = match_sizes(&ramp(t.0, t.1), &ramp(r.0, r.1)).err().expect("must be refused");
            assert!(e.contains(&format!("{}x{} against a {}x{} reference", t.0, t.1, r.0, r.1)), "{e}");
            assert!(compatible_sizes(t, r).is_err());
        }
    }

    #[test]
    fn masks_scale_to_cover_every_touched_pixel() {
        let m = scale_mask(Mask { x0: 5, y0: 3, x1: 9, y1: 4 }, 4);
        assert_eq!((m.x0, m.y0, m.x1, m.y1), (1, 0, 3, 1));
    }
}
