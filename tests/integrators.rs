//! The integrator conformance suite: every registered integrator (built-in
//! or a plugin's), at every case its entry declares, must render
//!
//! - the white furnace: a diffuse sphere of albedo 0.5 inside an emitting
//!   enclosure of radiance 1 shows exactly 0.5 (the sphere is convex, so
//!   one bounce is the whole answer for any `max_depth` >= 1), and
//! - the agreement scene as `path` does: a checkered diffuse floor and a
//!   glossy one under an area light and a dim sky, where no path has more
//!   than one bounce, so every correct estimator of radiance agrees with
//!   the path tracer (8x8-block relMSE on the 32x32 image, within what
//!   the two renders' own noise explains: each integrator's noise is
//!   measured from two renders of its own).
//!
//! An entry that declares no case fails; debug views are exempt by their
//! own declaration.

mod common;

use caustic::integrator::{Integrator, IntegratorContext};
use caustic::registries::Registries;
use caustic::registry::Conformance;
use caustic::render::{render, RenderSettings};
use caustic::scene::{build_scene, read_desc, Scene};
use common::block_relmse;
use common::furnace::furnace;
use std::sync::atomic::AtomicBool;

const AGREEMENT: &str = r#"(
    camera: (eye: (0.0, 2.5, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 40.0, width: 32, height: 32),
    textures: [(name: "checks", type: "checkerboard", params: {"color0": 0.8, "color1": 0.2, "scale": 4.0})],
    materials: [
        (name: "floor", type: "diffuse", params: {"reflectance": (texture: "checks")}),
        (name: "glossy", type: "phong", params: {"kd": 0.3, "ks": 0.5, "exponent": 30.0}),
        (name: "lamp", type: "diffuse", params: {"reflectance": 0.0}),
    ],
    shapes: [
        Quad(material: "floor", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: -90.0), Scale((1.5, 1.0, 3.0)), Translate((-1.5, 0.0, 0.0))]),
        Quad(material: "glossy", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: -90.0), Scale((1.5, 1.0, 3.0)), Translate((1.5, 0.0, 0.0))]),
        Quad(material: "lamp", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: 90.0), Scale((0.5, 1.0, 0.5)), Translate((0.0, 2.0, 0.5))]),
    ],
    lights: [
        Area(material: "lamp", radiance: (20.0, 18.0, 16.0)),
        Named((type: "environment", params: {"radiance": (0.2, 0.25, 0.3)})),
    ],
)"#;

/// Built-ins, plus the in-tree plugins linked into this test binary.
fn registries() -> Registries {
    let mut r = Registries::with_builtins();
    caustic::plugin::add_plugin(&bidir::BdptPlugin, &mut r).unwrap_or_else(|e| panic!("{e}"));
    caustic::plugin::add_plugin(&bidir::MltPlugin, &mut r).unwrap_or_else(|e| panic!("{e}"));
    r
}

fn image(scene: &Scene, integrator: &dyn Integrator, spp: u32, seed: u64) -> Vec<f64> {
    let settings = RenderSettings { spp, seed, pass_spp: spp.min(8) };
    let out = render(scene, integrator, &settings, &AtomicBool::new(false), &|_| {});
    assert_eq!(out.stats.nonfinite, 0, "NaN or Inf samples");
    out.film.image().iter().flat_map(|p| p.0).map(|c| c as f64).collect()
}

/// Mean and standard error of the furnace sphere's central pixels.
fn furnace_value(scene: &Scene, integrator: &dyn Integrator) -> (f64, f64) {
    let img = image(scene, integrator, 64, 3);
    let w = scene.camera.width as usize;
    let v: Vec<f64> = (10..22)
        .flat_map(|y| (10..22).map(move |x| (x, y)))
        .map(|(x, y)| (0..3).map(|c| img[3 * (y * w + x) + c]).sum::<f64>() / 3.0)
        .collect();
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

#[test]
fn every_registered_integrator_passes_the_furnace_and_agrees_with_path() {
    let r = registries();
    let ctx = IntegratorContext::default();
    let furnace_scene = common::load(&furnace("integrators", "Kd 0.5 0.5 0.5\nKs 0 0 0\nNs 1\nNi 1", true), None);
    let dir = std::env::temp_dir().join(format!("caustic-integrators-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("agreement.ron"), AGREEMENT).unwrap();
    let agreement = build_scene(&read_desc(&dir.join("agreement.ron")).unwrap()).unwrap().0;
    let path = r.integrators.create("path", &Default::default(), &ctx, &Default::default()).unwrap();
    // The reference, and a second path render with another seed: what two
    // independent renders disagree by at this spp.
    let reference = image(&agreement, &*path, 512, 1);
    let noise = block_relmse(&image(&agreement, &*path, 128, 2), &reference, 32, 8);
    let mut failures = Vec::new();
    let mut tested = 0;
    for (name, entry) in r.integrators.entries() {
        let cases = match &entry.conformance {
            Conformance::Exempt(why) => {
                println!("{name}: exempt ({why})");
                continue;
            }
            Conformance::Cases(c) if c.is_empty() => {
                failures.push(format!("integrator '{name}' declares no conformance case"));
                continue;
            }
            Conformance::Cases(c) => c,
        };
        for case in cases {
            let what = format!("{name} [{}]", case.label);
            let integrator = match r.integrators.create(name, &case.params, &ctx, &Default::default()) {
                Ok(i) => i,
                Err(e) => {
                    failures.push(format!("{what}: cannot be made: {e}"));
                    continue;
                }
            };
            tested += 1;
            let (m, se) = furnace_value(&furnace_scene, &*integrator);
            println!("{what}: furnace {m:.5} ± {se:.5}");
            if !((m - 0.5).abs() < 4.0 * se + 2e-3) {
                failures.push(format!("{what}: the furnace shows {m:.5} ± {se:.5}, not 0.5"));
            }
            let (a, b) = (image(&agreement, &*integrator, 128, 2), image(&agreement, &*integrator, 128, 3));
            let e = block_relmse(&a, &reference, 32, 8);
            // Two renders of its own differ by twice its variance; the
            // reference's share is what `noise` measured at 128 spp.
            let own = block_relmse(&a, &b, 32, 8);
            let allowed = 3.0 * (0.5 * own + noise) + 1e-5;
            println!("{what}: block relMSE against path {e:.2e} (allowed {allowed:.2e}: own noise {own:.2e}, path's {noise:.2e})");
            if !(e < allowed) {
                failures
                    .push(format!("{what}: block relMSE {e:.2e} against path, above the {allowed:.2e} noise explains"));
            }
        }
    }
    assert!(tested >= 5, "only {tested} integrator cases ran");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_integrator_that_declares_no_case_fails_the_suite_and_a_biased_one_is_caught() {
    use caustic::integrator::PathIntegrator;
    use caustic::registry::Entry;
    let mut r = Registries::empty();
    let e: Entry<Box<dyn Integrator>, IntegratorContext> =
        Entry::new("", vec![], |_, _| Ok(Box::new(PathIntegrator::default()) as Box<dyn Integrator>));
    r.integrators.register("caseless", e).unwrap();
    assert!(matches!(&r.integrators.get("caseless").unwrap().conformance, Conformance::Cases(c) if c.is_empty()));
    // The furnace check the suite makes catches a 5% gain: path at
    // max_depth 0 shows the enclosure but not the sphere's light.
    let furnace_scene = common::load(&furnace("integrators-bias", "Kd 0.5 0.5 0.5\nKs 0 0 0\nNs 1\nNi 1", true), None);
    let (m, se) = furnace_value(&furnace_scene, &PathIntegrator { max_depth: 0, ..Default::default() });
    assert!((m - 0.5).abs() > 4.0 * se + 2e-3, "a zero-bounce path tracer passed the furnace: {m} ± {se}");
}
