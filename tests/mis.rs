//! Veach's MIS figure on the course's veach-mis: light sampling alone,
//! BSDF sampling alone and MIS, each against a long MIS render, per plate.

mod common;

use caustic::image_io::RgbImage;
use caustic::integrator::{PathIntegrator, Strategy};
use common::*;

/// relMSE over the pixels whose centre sees material `m`.
fn region_rel_mse(img: &RgbImage, reference: &RgbImage, mats: &[u32], m: u32) -> f64 {
    let (mut s, mut n) = (0.0f64, 0usize);
    for (i, _) in mats.iter().enumerate().filter(|(_, &x)| x == m) {
        for c in 0..3 {
            let (x, r) = (img.pixels[i].0[c] as f64, reference.pixels[i].0[c] as f64);
            s += (x - r).powi(2) / (r * r + 0.01);
            n += 1;
        }
    }
    s / n.max(1) as f64
}

#[test]
fn mis_is_at_least_as_good_as_the_better_strategy_on_every_plate() {
    let Some(dir) = shared("datasets/veach-mis") else { return };
    let scene = load(&dir.join("veach-mis.xml"), Some((128, 72)));
    let mats = scene.materials_at_pixel_centres();
    let reference = render_with(&scene, &PathIntegrator::default(), 512, 1000).image;
    let run = |strategy| render_with(&scene, &PathIntegrator { strategy, ..Default::default() }, 16, 7).image;
    let (light, bsdf, mis) = (run(Strategy::Light), run(Strategy::Bsdf), run(Strategy::Mis));
    for plate in ["material1", "material2", "material3", "material4"] {
        let m = scene.material_id(plate).unwrap();
        let px = mats.iter().filter(|&&x| x == m).count();
        assert!(px > 100, "{plate} covers only {px} pixels");
        let (el, eb, em) = (region_rel_mse(&light, &reference, &mats, m), region_rel_mse(&bsdf, &reference, &mats, m), region_rel_mse(&mis, &reference, &mats, m));
        eprintln!("{plate}: light {el:.4e}  bsdf {eb:.4e}  mis {em:.4e}");
        // The long reference has its own noise (1/32 of the 16-spp MIS
        // render's), so allow that much slack.
        assert!(em <= el.min(eb) * 1.05, "{plate}: MIS {em} is worse than the better strategy ({el}, {eb})");
    }
}
