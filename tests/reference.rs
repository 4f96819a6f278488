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
    let mut scene = load(&scene_dir.join("cornell-box.xml"), Some((256, 256)));
    // Independent samples: relMSE is a variance and must fall as 1/spp.
    let sobol = std::mem::replace(&mut scene.sampler, caustic::sampler::Sampler::independent(0));
    let lo = render_path(&scene, 8, 1).image;
    let hi = render_path(&scene, 32, 2).image;
    let e_lo = compare(&lo, &reference, None).unwrap().rel_mse;
    let e_hi = compare(&hi, &reference, None).unwrap().rel_mse;
    // The reference's own noise (2.2e-5 per its README) is far below ours,
    // so relMSE is our variance: it must fall as 1/spp (ratio 4 for 4x the
    // samples). A bias b adds b^2 to both and pulls the ratio toward 1.
    let ratio = e_lo / e_hi;
    eprintln!("independent: relMSE 8 spp {e_lo:.4e}, 32 spp {e_hi:.4e}, ratio {ratio:.3}");
    assert!((3.4..4.7).contains(&ratio), "relMSE does not fall as 1/spp: {e_lo} -> {e_hi} (ratio {ratio})");
    assert!(e_hi < 5e-3, "relMSE at 32 spp {e_hi}");
    // 16x16 block means average the noise away (256 pixels each) and leave
    // bias: a 1% brightness error gives ~5e-5 here; the two-sided-light
    // mistake gives > 1.
    let b = compare(&block_average(&hi, 16), &block_average(&reference, 16), None).unwrap().rel_mse;
    eprintln!("independent: 16x16 block relMSE at 32 spp {b:.3e}");
    assert!(b < 3e-5, "block relMSE {b}: the image is biased against Mitsuba");

    // The default low-discrepancy sampler converges to the same image
    // (unbiased), with less error at equal spp; stratification makes it
    // fall faster than 1/spp.
    scene.sampler = sobol;
    let lo_s = render_path(&scene, 8, 1).image;
    let hi_s = render_path(&scene, 32, 2).image;
    let (s_lo, s_hi) =
        (compare(&lo_s, &reference, None).unwrap().rel_mse, compare(&hi_s, &reference, None).unwrap().rel_mse);
    let bs = compare(&block_average(&hi_s, 16), &block_average(&reference, 16), None).unwrap().rel_mse;
    eprintln!("sobol: relMSE 8 spp {s_lo:.4e}, 32 spp {s_hi:.4e}, ratio {:.3}; block {bs:.3e}", s_lo / s_hi);
    // At 8 spp the two are within 1% (one 2D stratum per lobe); at 32 spp
    // sobol measures 1.9x lower.
    assert!(s_hi < 0.8 * e_hi, "sobol {s_hi:.3e} against independent {e_hi:.3e} at 32 spp");
    assert!(s_lo / s_hi > 3.4, "sobol's error falls slower than 1/spp: {s_lo} -> {s_hi}");
    assert!(bs < 3e-5, "block relMSE {bs}: sobol is biased against Mitsuba");
}
