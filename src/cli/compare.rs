//! `caustic compare`: an image against a reference (relMSE, RMSE, MAE,
//! mean FLIP), block averages, masks, error images.

use anyhow::Result;
use std::path::Path;

pub(crate) fn parse_rect(s: &str) -> Result<caustic::bench::metrics::Mask, String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|t| t.trim().parse().map_err(|_| format!("'{t}' is not a pixel coordinate")))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => {
            Ok(caustic::bench::metrics::Mask { x0: *x0, y0: *y0, x1: *x1, y1: *y1 })
        }
        _ => Err(format!("'{s}': expected X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1")),
    }
}

/// `--exact`: the same size and the same f32 bits in every pixel.
pub fn exact(test: &Path, reference: &Path) -> Result<i32> {
    let t = caustic::image_io::read_image(test)?;
    let r = caustic::image_io::read_image(reference)?;
    if (t.width, t.height) != (r.width, r.height) {
        println!("different sizes: {}x{} and {}x{}", t.width, t.height, r.width, r.height);
        return Ok(1);
    }
    let bits = |c: &caustic::math::Rgb| c.0.map(f32::to_bits);
    let differ: Vec<usize> = (0..t.pixels.len()).filter(|&i| bits(&t.pixels[i]) != bits(&r.pixels[i])).collect();
    match differ.first() {
        None => {
            println!("identical: {}x{}, every pixel the same bit for bit", t.width, t.height);
            Ok(0)
        }
        Some(&i) => {
            let (x, y) = (i as u32 % t.width, i as u32 / t.width);
            println!(
                "{} of {} pixels differ; the first at ({x}, {y}): {:?} and {:?}",
                differ.len(),
                t.pixels.len(),
                t.pixels[i].0,
                r.pixels[i].0
            );
            Ok(1)
        }
    }
}

pub fn run(
    test: &Path,
    reference: &Path,
    blocks: Option<u32>,
    error_image: Option<&Path>,
    metric: &str,
    mask: Option<caustic::bench::metrics::Mask>,
    mitsuba_banner: bool,
) -> Result<i32> {
    use caustic::bench::metrics::{block_average, compare, Mask};
    let t = caustic::image_io::read_image(test)?;
    let r = caustic::image_io::read_image(reference)?;
    // The banner: 5 to 10 pixels above and 5 to 113 left of the bottom-right corner.
    let mask = if mitsuba_banner {
        Some(Mask {
            x0: r.width.saturating_sub(113),
            y0: r.height.saturating_sub(10),
            x1: r.width.saturating_sub(5),
            y1: r.height.saturating_sub(5),
        })
    } else {
        mask
    };
    let c = caustic::bench::compare::compare_images(&t, &r, mask)
        .map_err(|m| anyhow::anyhow!("{}: {m}", test.display()))?;
    println!("{c}");
    if let Some(k) = blocks.filter(|&k| k > 1) {
        let same = caustic::bench::size::match_sizes(&t, &r).map_err(|m| anyhow::anyhow!(m))?;
        let (t2, mut r2) = (same.test.into_owned(), same.reference.into_owned());
        // Masked pixels take the test's value, so they add no error to their block.
        if let Some(m) = mask.map(|m| caustic::bench::size::scale_mask(m, same.reference_scale)) {
            for y in m.y0..m.y1.min(r2.height) {
                for x in m.x0..m.x1.min(r2.width) {
                    let i = (y * r2.width + x) as usize;
                    r2.pixels[i] = t2.pixels[i];
                }
            }
        }
        let e = compare(&block_average(&t2, k), &block_average(&r2, k), None).map_err(|m| anyhow::anyhow!(m))?;
        println!("{k}x{k} blocks: relMSE {:.6e}  RMSE {:.6e}  MAE {:.6e}", e.rel_mse, e.rmse, e.mae);
    }
    if let Some(path) = error_image {
        let m: caustic::bench::error_image::ErrorMetric = metric.parse().map_err(|e: String| anyhow::anyhow!(e))?;
        caustic::bench::error_image::write_error_image(path, &t, &r, m)?;
        println!("error image -> {}", path.display());
    }
    Ok(0)
}
