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
    let settings: [(&str, u32, Setting); 9] = [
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
        ("GI: 4 iterations of 5 within 30 pixels", 256, |r| {
            r.gi_iterations = 4;
            r.spatial_neighbors = 5;
            r.radius = 30.0;
        }),
        ("no GI", 256, |r| r.gi = false),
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

/// A diffuse floor lit by a glossy wall (Phong, exponent 10) that a spot
/// light shines on: the light the floor gets from the wall depends on
/// where on the floor it arrives, so a GI sample on the wall moved to
/// another pixel keeps its radiance only if the wall were Lambertian.
const GLOSSY_BOUNCE: &str = r#"(
    camera: (eye: (0.0, 1.2, 3.0), look_at: (0.0, 0.2, -0.5), fovy: 50.0, width: 32, height: 24),
    render: (max_depth: 3),
    materials: [
        (name: "floor", type: "diffuse", params: {"reflectance": 0.7}),
        (name: "wall", type: "phong", params: {"kd": 0.0, "ks": 0.9, "exponent": 10.0}),
    ],
    shapes: [
        Quad(material: "floor", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: -90.0), Scale((3.0, 1.0, 3.0))]),
        Quad(material: "wall", transform: [Scale((3.0, 1.5, 1.0)), Translate((0.0, 1.5, -1.0))]),
    ],
    lights: [
        Named((type: "spot", params: {"position": (0.0, 2.5, 1.5), "look_at": (0.0, 0.8, -1.0), "intensity": (30.0, 30.0, 30.0), "cutoff": 25.0, "falloff_start": 20.0})),
    ],
)"#;

/// GI reuse across a whole image of glossy second surfaces agrees with
/// path: the shift refuses them. (Letting it move them anyway fails this
/// test: checked by hand, block relMSE 3.9e-5 against a bound of 1.6e-5,
/// where the plugin as it is gets 1.9e-6 against 8.2e-6.)
#[test]
fn gi_reuse_leaves_glossy_second_surfaces_alone() {
    let dir = std::env::temp_dir().join(format!("caustic-restir-glossy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("glossy.ron");
    std::fs::write(&file, GLOSSY_BOUNCE).unwrap();
    let scene = load(&file, None);
    let mut r = restir_for(&scene);
    r.gi_iterations = 4;
    r.spatial_neighbors = 5;
    r.radius = 30.0;
    let (e, allowed) = agreement(&scene, &r, 4096, 1024);
    println!("glossy bounce: block relMSE {e:.2e} (allowed {allowed:.2e})");
    assert!(e < allowed, "restir's block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains");
}
