//! The BDPT plugin (linked in; tests/plugins.rs loads the same crate from
//! its shared library): unbiased against the path tracer on every scene we
//! ship and every course dataset, under delta lights and a thin lens, and
//! deterministic on any thread count with its splats.

mod common;

use caustic::integrator::{Integrator, PathIntegrator};
use caustic::scene::Scene;
use common::*;

const W: u32 = 32;
const H: u32 = 24;

fn bdpt_for(scene: &Scene) -> bidir::Bdpt {
    bidir::Bdpt { max_depth: scene.max_depth, ..Default::default() }
}

/// Block relMSE of a bdpt render against a path reference, and its bound.
fn agreement(scene: &Scene, path_spp: u32, bdpt_spp: u32) -> (f64, f64) {
    let path = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
    converges_to((scene, &path, path_spp), (scene, &bdpt_for(scene), bdpt_spp))
}

#[test]
fn bdpt_converges_to_path_on_every_shipped_scene_and_dataset() {
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 7, "{scenes:?}");
    let mut failures = Vec::new();
    for path in &scenes {
        let scene = load(path, Some((W, H)));
        let (e, allowed) = agreement(&scene, 1024, 256);
        println!("{}: block relMSE {e:.2e} (allowed {allowed:.2e})", path.display());
        if !(e < allowed) {
            failures.push(format!(
                "{}: bdpt's block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains",
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn bdpt_agrees_with_path_under_delta_lights_through_a_thin_lens() {
    let scene = delta_light_scene();
    let (e, allowed) = agreement(&scene, 2048, 512);
    println!("delta lights: block relMSE {e:.2e} (allowed {allowed:.2e})");
    assert!(e < allowed, "bdpt's block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains");
}

#[test]
fn splats_make_the_same_image_on_one_thread_and_many() {
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((W, H)));
    let bdpt = bdpt_for(&scene);
    let render = || render_with(&scene, &bdpt as &dyn Integrator, 8, 5);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(render);
    let many = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(render);
    assert_eq!(one.film.light_paths(), (W * H * 8) as u64);
    assert_eq!(one.image.pixels, many.image.pixels);
}

#[test]
fn the_live_session_renders_bdpt_progressively_to_the_image_a_render_makes() {
    live_session_matches_render(&bidir::BdptPlugin, "bdpt", &|scene| Box::new(bdpt_for(scene)));
}

#[test]
fn mlt_makes_the_same_image_on_one_thread_and_many_and_counts_every_step() {
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((W, H)));
    let mlt = bidir::Mlt::new(bdpt_for(&scene), 1.0, 0.3, 0.01, 4000, 5);
    let render = || render_with(&scene, &mlt as &dyn Integrator, 8, 5);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(render);
    let many = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(render);
    // Every pass's steps (8 spp x 1 step per pixel) are counted.
    assert_eq!(one.film.light_paths(), (W * H * 8) as u64);
    assert!(one.image.pixels.iter().any(|p| p.luminance() > 0.0));
    assert_eq!(one.image.pixels, many.image.pixels);
}

/// Multiplexed MLT (one strategy per state, chains per path length) and
/// the whole-sample form converge to the path tracer's image: on the
/// caustic scene (light through glass and off a mirror, where light tracing
/// and connections carry most of it) and the Cornell box.
#[test]
fn mlt_converges_to_path() {
    let mut failures = Vec::new();
    for scene in ["scenes/caustics.ron", "datasets/cornell-box/cornell-box.xml"] {
        let scene_path = repo(scene);
        let scene = load(&scene_path, Some((W, H)));
        let path = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
        for multiplex in [true, false] {
            let make = if multiplex { bidir::Mlt::new } else { bidir::Mlt::whole_samples };
            let mlt = make(bdpt_for(&scene), 1.0, 0.3, 0.01, 200_000, 64);
            let (e, allowed) = converges_to((&scene, &path, 2048), (&scene, &mlt, 1024));
            println!("{scene_path:?}, multiplex {multiplex}: block relMSE {e:.2e} (allowed {allowed:.2e})");
            if !(e < allowed) {
                failures.push(format!("{scene_path:?}, multiplex {multiplex}: block relMSE against path {e:.2e}, above the {allowed:.2e} noise explains"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// BDPT's samples are independent (its light paths are seeded by pixel and
/// sample index), so its renders shard: the films of two sample ranges,
/// splats included, add up to the film of the whole render bit for bit.
#[test]
fn bdpt_sample_ranges_with_splats_add_up_to_the_whole_render() {
    use caustic::film::Film;
    use caustic::render::{render_range, RenderSettings};
    let scene = load(&repo("scenes/caustics.ron"), Some((24, 18)));
    let bdpt = bdpt_for(&scene);
    assert!(bdpt.independent_samples());
    let settings = RenderSettings { spp: 5, seed: 2, pass_spp: 2 };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let range = |r: std::ops::Range<u32>| {
        render_range(&scene, &bdpt, &settings, r, Film::new(24, 18), &cancel, &|_| {}, &mut |_, _| {}).film
    };
    let whole = range(0..5);
    assert!(!whole.splat_sums().is_empty(), "the scene must exercise the splats");
    let mut sum = range(2..5);
    sum.add(&range(0..2));
    assert_eq!(sum.sums(), whole.sums());
    assert_eq!(sum.splat_sums(), whole.splat_sums());
    assert_eq!(sum.light_paths(), whole.light_paths());
    assert_eq!(sum.image(), whole.image());
}
