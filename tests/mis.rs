//! Veach's MIS figure on the course's veach-mis: light sampling alone,
//! BSDF sampling alone and MIS, each against a long MIS render, per plate.

mod common;

use caustic::bench::metrics::rel_mse_where;
use caustic::integrator::{PathIntegrator, Strategy};
use common::*;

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
        let (el, eb, em) = (
            rel_mse_where(&light, &reference, |i| mats[i] == m),
            rel_mse_where(&bsdf, &reference, |i| mats[i] == m),
            rel_mse_where(&mis, &reference, |i| mats[i] == m),
        );
        eprintln!("{plate}: light {el:.4e}  bsdf {eb:.4e}  mis {em:.4e}");
        // The long reference has its own noise (1/32 of the 16-spp MIS
        // render's), so allow that much slack.
        assert!(em <= el.min(eb) * 1.05, "{plate}: MIS {em} is worse than the better strategy ({el}, {eb})");
    }
}
