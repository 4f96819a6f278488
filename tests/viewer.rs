//! The viewer's UI logic, headless (egui_kittest, no GPU): switching the
//! integrator restarts accumulation with the new one, and importing a bad
//! file shows its error while the last good image stays.
#![cfg(feature = "viewer")]

use caustic::registries::Registries;
use caustic::reload::Overrides;
use caustic::viewer::ViewerApp;
use eframe::egui;
use eframe::egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("datasets/cornell-box/cornell-box.xml")
}

fn harness(path: Option<PathBuf>) -> Harness<'static, ViewerApp> {
    let ctx = egui::Context::default();
    let overrides = Overrides { size: Some((48, 48)), spp: Some(4), ..Default::default() };
    let app = ViewerApp::new(&ctx, path, Arc::new(Registries::with_builtins()), overrides).unwrap();
    Harness::builder().with_size(egui::vec2(1100.0, 760.0)).build_ui_state(|ui, app: &mut ViewerApp| app.draw(ui), app)
}

/// Steps the UI until `f` holds (the session renders on its own threads).
fn step_until(h: &mut Harness<'static, ViewerApp>, what: &str, mut f: impl FnMut(&ViewerApp) -> bool) {
    let end = Instant::now() + Duration::from_secs(30);
    while !f(h.state()) {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn switching_the_integrator_restarts_accumulation() {
    let mut h = harness(Some(cornell()));
    step_until(&mut h, "the first render", |a| a.snapshot().is_some_and(|s| s.done));
    let first = h.state().snapshot().unwrap().clone();
    assert_eq!((first.integrator.as_str(), first.spp), ("path", 4));

    h.get_by_role_and_label(Role::ComboBox, "Integrator").click();
    h.step();
    h.get_by_label("normals").click();
    h.step();
    assert_eq!(h.state().integrator, "normals");
    // A new generation, with the new integrator, from zero samples.
    step_until(&mut h, "a render with the normals integrator", |a| {
        a.snapshot().is_some_and(|s| s.generation > first.generation && s.integrator == "normals")
    });
    let s = h.state().snapshot().unwrap().clone();
    assert!(s.spp <= 4);
    step_until(&mut h, "the normals render to finish", |a| {
        a.snapshot().is_some_and(|s| s.integrator == "normals" && s.done)
    });
    // Normals map to [0, 1]: the image differs from the path tracer's.
    let n = h.state().snapshot().unwrap().clone();
    assert_ne!(n.pixels, first.pixels);
    assert!(n.pixels.iter().all(|p| p.0.iter().all(|c| (0.0..=1.0).contains(c))));
}

#[test]
fn importing_a_bad_file_shows_its_error_and_keeps_the_image() {
    let dir = std::env::temp_dir().join(format!("caustic-viewer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.ron");
    std::fs::write(&bad, "(\n    camera: (fovy: 40.0, width: 8, height: 8),\n    shapes: [Sphere(center: (0.0, 0.0, -3.0), radius: 1.0, material: \"nope\")],\n)\n").unwrap();

    let mut h = harness(Some(cornell()));
    step_until(&mut h, "the first render", |a| a.snapshot().is_some_and(|s| s.spp > 0));
    let generation = h.state().snapshot().unwrap().generation;

    h.get_by_label("Path").focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_label("Path").type_text(&bad.display().to_string());
    h.step();
    assert_eq!(h.state().path_text, bad.display().to_string());
    h.get_by_label("Open").click();
    step_until(&mut h, "the error", |a| a.error.is_some());
    let e = h.state().error.clone().unwrap();
    assert!(e.contains("bad.ron") && e.contains("'nope'"), "{e}");
    h.step();
    // Over the image and in the log.
    assert_eq!(
        h.query_all_by_label_contains("which the scene does not define").count(),
        2,
        "the error must be on screen twice"
    );
    // The last good image is still shown.
    assert_eq!(h.state().snapshot().unwrap().generation, generation);

    // Import… opens the file dialog.
    h.get_by_label("Import…").click();
    for _ in 0..5 {
        h.step();
    }
    assert!(h.query_by_label_contains("Import scene").is_some(), "the file dialog should be open");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn one_depth_control_and_choices_as_a_dropdown() {
    let mut h = harness(Some(cornell()));
    step_until(&mut h, "the first render", |a| a.snapshot().is_some_and(|s| s.spp > 0));
    // The path tracer's own max_depth is not a second depth control.
    assert_eq!(h.query_all_by_label("max_depth").count(), 0, "the integrator's max_depth is shown beside the render's");
    assert_eq!(h.query_all_by_label("max depth").count(), 1);
    // `strategy` declares its choices: a dropdown of exactly them.
    h.get_by_role_and_label(Role::ComboBox, "strategy").click();
    h.step();
    for c in ["mis", "light", "bsdf"] {
        assert!(h.query_by_label(c).is_some(), "the dropdown lacks {c}");
    }
    let generation = h.state().snapshot().unwrap().generation;
    h.get_by_label("bsdf").click();
    h.step();
    assert_eq!(h.state().params.get("strategy"), Some(&caustic::registry::ParamValue::String("bsdf".into())));
    step_until(&mut h, "a restart with strategy=bsdf", |a| a.snapshot().is_some_and(|s| s.generation > generation));
}

#[test]
fn the_sampler_and_light_sampler_dropdowns_restart_with_the_choice() {
    let mut h = harness(Some(cornell()));
    step_until(&mut h, "the first render", |a| a.snapshot().is_some_and(|s| s.done));
    let first = h.state().snapshot().unwrap().clone();
    assert_eq!(first.sampling, "sampler sobol, light sampler power");
    h.get_by_role_and_label(Role::ComboBox, "sampler").click();
    h.step();
    h.get_by_label("independent").click();
    h.step();
    step_until(&mut h, "a render with the independent sampler", |a| {
        a.snapshot().is_some_and(|s| s.generation > first.generation && s.done)
    });
    let s = h.state().snapshot().unwrap().clone();
    assert_eq!(s.sampling, "sampler independent, light sampler power");
    assert_ne!(s.pixels, first.pixels, "the sampler changes the values");
    h.get_by_role_and_label(Role::ComboBox, "light sampler").click();
    h.step();
    h.get_by_label("bvh").click();
    h.step();
    step_until(&mut h, "a render with the light BVH", |a| {
        a.snapshot().is_some_and(|s| s.sampling == "sampler independent, light sampler bvh" && s.done)
    });
}
