//! Correctness against an independent renderer: Mitsuba 3's converged
//! render of the course's cornell-box-cg21 (../shared/references).

mod common;

use caustic::bench::metrics::{block_average, compare};
use common::*;

#[test]
fn cornell_box_cg21_converges_to_mitsuba() {
    let (Some(scene_dir), Some(ref_dir)) = (shared("datasets/cornell-box-cg21"), shared("references/cornell-box-cg21"))
    else {
        return;
    };
    let reference = caustic::image_io::read_exr(&ref_dir.join("cornell-box.ref.exr")).unwrap();
    assert_eq!((reference.width, reference.height), (256, 256));
    let scene = load(&scene_dir.join("cornell-box.xml"), Some((256, 256)));
    let lo = render_path(&scene, 8, 1).image;
    let hi = render_path(&scene, 32, 2).image;
    let e_lo = compare(&lo, &reference, None).unwrap().rel_mse;
    let e_hi = compare(&hi, &reference, None).unwrap().rel_mse;
    // The reference's own noise (2.2e-5 per its README) is far below ours,
    // so relMSE is our variance: it must fall as 1/spp (ratio 4 for 4x the
    // samples). A bias b adds b^2 to both and pulls the ratio toward 1.
    let ratio = e_lo / e_hi;
    eprintln!("relMSE 8 spp {e_lo:.4e}, 32 spp {e_hi:.4e}, ratio {ratio:.3}");
    assert!((3.4..4.7).contains(&ratio), "relMSE does not fall as 1/spp: {e_lo} -> {e_hi} (ratio {ratio})");
    assert!(e_hi < 5e-3, "relMSE at 32 spp {e_hi}");
    // 16x16 block means average the noise away (256 pixels each) and leave
    // bias: a 1% brightness error gives ~5e-5 here; the two-sided-light
    // mistake gives > 1.
    let b = compare(&block_average(&hi, 16), &block_average(&reference, 16), None).unwrap().rel_mse;
    eprintln!("16x16 block relMSE at 32 spp {b:.3e}");
    assert!(b < 3e-5, "block relMSE {b}: the image is biased against Mitsuba");
}
