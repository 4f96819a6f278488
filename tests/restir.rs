//! The ReSTIR DI plugin (linked in; tests/plugins.rs loads the same crate
//! from its shared library): unbiased against the path tracer on every
//! scene we ship and every course dataset, with and without reuse, under
//! delta lights and a sky; its biased mode measurably biased where the
//! unbiased one is not; the same image on any thread count.

mod common;

use caustic::integrator::{Integrator, PathIntegrator};
use caustic::scene::Scene;
use common::*;

const W: u32 = 32;
const H: u32 = 24;

fn restir_for(scene: &Scene) -> restir::Restir {
    restir::Restir::new(scene.max_depth)
}

/// Block relMSE of a restir render against a path reference, and its bound.
fn agreement(scene: &Scene, restir: &restir::Restir, path_spp: u32, restir_spp: u32) -> (f64, f64) {
    let path = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
    converges_to((scene, &path, path_spp), (scene, restir, restir_spp))
}

#[test]
fn restir_converges_to_path_on_every_shipped_scene_and_dataset() {
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 7, "{scenes:?}");
    let mut failures = Vec::new();
    for path in &scenes {
        let scene = load(path, Some((W, H)));
        let (e, allowed) = agreement(&scene, &restir_for(&scene), 1024, 256);
        println!("{}: block relMSE {e:.2e} (allowed {allowed:.2e})", path.display());
        if !(e < allowed) {
            failures.push(format!(
                "{}: restir's block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains",
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_live_session_renders_restir_progressively_to_the_image_a_render_makes() {
    live_session_matches_render(&restir::RestirPlugin, "restir", &|scene| Box::new(restir_for(scene)));
}

#[test]
fn restir_makes_the_same_image_on_one_thread_and_many() {
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((W, H)));
    let restir = restir_for(&scene);
    let render = || render_with(&scene, &restir as &dyn Integrator, 8, 5);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(render);
    let many = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(render);
    assert!(one.image.pixels.iter().any(|p| p.luminance() > 0.0));
    assert_eq!(one.image.pixels, many.image.pixels);
}

#[test]
fn restir_agrees_with_path_under_delta_lights_a_sky_and_a_thin_lens() {
    let scene = delta_light_scene();
    let (e, allowed) = agreement(&scene, &restir_for(&scene), 2048, 256);
    println!("delta lights: block relMSE {e:.2e} (allowed {allowed:.2e})");
    assert!(e < allowed, "restir's block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains");
}

/// A change to the defaults.
type Setting = fn(&mut restir::Restir);

/// Each kind of reuse alone, more of it, both with the paper's settings,
/// and each candidate technique alone: all unbiased, on the Cornell box
/// (its boxes occlude), the many-lights scene and veach-mis (glossy
/// reflections of many lights).
#[test]
fn every_reuse_setting_is_unbiased() {
    // Temporal reuse is the noisiest: a sample with a large weight stays
    // for many frames, so the settings with it but no spatial reuse to
    // dilute it get 4x the samples (temporal only, on
    // veach-mis at 256 spp its error was heavy-tailed enough to cross the
    // bound once; at 64-4096 spp against a 65536-spp path its relMSE falls
    // as 1/spp, as an unbiased one does: docs/restir.md).
    let settings: [(&str, u32, Setting); 7] = [
        ("no reuse", 256, |r| {
            r.temporal_cap = 0.0;
            r.spatial_iterations = 0;
        }),
        ("temporal only", 1024, |r| {
            r.temporal_cap = 20.0;
            r.spatial_iterations = 0;
        }),
        ("spatial only, 2 iterations of 5 within 30 pixels", 256, |r| {
            r.temporal_cap = 0.0;
            r.spatial_iterations = 2;
            r.spatial_neighbors = 5;
            r.radius = 30.0;
        }),
        ("Bitterli et al.'s: 32 candidates, temporal cap 20, radius 30", 256, |r| {
            r.candidates = 32;
            r.temporal_cap = 20.0;
            r.radius = 30.0;
        }),
        ("no visibility reuse, temporal cap 20", 1024, |r| {
            r.visibility_reuse = false;
            r.temporal_cap = 20.0;
        }),
        ("4 bsdf candidates", 256, |r| r.bsdf_candidates = 4),
        ("no bsdf candidates", 256, |r| r.bsdf_candidates = 0),
    ];
    let mut scenes = vec![repo("datasets/cornell-box/cornell-box.xml"), repo("scenes/many-lights.ron")];
    scenes.extend(shared("datasets/veach-mis/veach-mis.xml"));
    let mut failures = Vec::new();
    for path in &scenes {
        let scene = load(path, Some((W, H)));
        for (name, spp, set) in &settings {
            let mut r = restir_for(&scene);
            set(&mut r);
            let (e, allowed) = agreement(&scene, &r, 1024, *spp);
            println!("{} {name}: block relMSE {e:.2e} (allowed {allowed:.2e})", path.display());
            if !(e < allowed) {
                failures.push(format!("{} {name}: {e:.2e} above {allowed:.2e}", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The biased mode: its error against path at these samples (printed for
/// every shipped scene; docs/restir.md reports them), and the same bound
/// that passes the unbiased mode catching it on the many-lights scene,
/// where occluders separate neighbours: the agreement test has the power
/// to see a bias of this kind.
#[test]
fn the_biased_mode_is_biased_and_the_agreement_test_sees_it() {
    let mut caught = Vec::new();
    for path in shipped_scenes() {
        let scene = load(&path, Some((W, H)));
        let mut r = restir_for(&scene);
        r.biased = true;
        let (e, allowed) = agreement(&scene, &r, 1024, 256);
        println!("{} biased: block relMSE {e:.2e} (noise bound {allowed:.2e})", path.display());
        if e > allowed {
            caught.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    assert!(
        caught.iter().any(|c| c == "many-lights.ron"),
        "the biased mode passed on many-lights.ron; caught on {caught:?}"
    );
}
