//! The independent reference set (../shared/references, MIT licence): the
//! scenes that need the microfacet materials, written in the DSL over the
//! set's own OBJ files with the materials of its Mitsuba 0.5 XML, checked
//! against both of its renders (Mitsuba 0.5 and pbrt-v3, 800x800, 256 spp).
//!
//! We render at 200x200, so one of our pixels is a 4x4 box of theirs (both
//! use a box filter), and compare 16x16-pixel blocks of theirs (4x4 of
//! ours): the noise averages away and bias stays. The bound on each scene
//! is the two mature renderers' own disagreement at that block size
//! (../shared/references/README.md); a renderer that agrees with either
//! reference that closely is as right as they are.

mod common;

use caustic::bench::metrics::{block_average, compare, Mask};
use caustic::image_io::{read_exr, RgbImage};
use common::*;
use std::path::{Path, PathBuf};

const SIZE: u32 = 200;
/// Reference pixels per block (16) and per pixel of ours (4).
const BLOCK: u32 = 16;
const OURS_PER_REF: u32 = 800 / SIZE;

/// Mitsuba's banner, 5..10 px above and 5..113 px left of the bottom-right
/// corner of an 800x800 image, as blocks of `BLOCK` reference pixels.
fn banner_blocks() -> Mask {
    Mask { x0: (800 - 113) / BLOCK, y0: (800 - 10) / BLOCK, x1: 800 / BLOCK, y1: 800 / BLOCK }
}

fn write_scene(name: &str, ron: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-refset-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(format!("{name}.ron"));
    std::fs::write(&p, ron).unwrap();
    p
}

/// The camera of the set's scenes: `fov` along x, square films.
fn camera(eye: [f32; 3], target: [f32; 3], up: [f32; 3], fov: f32) -> String {
    format!(
        "(eye: ({}, {}, {}), look_at: ({}, {}, {}), up: ({}, {}, {}), fovy: {fov}, width: {SIZE}, height: {SIZE})",
        eye[0], eye[1], eye[2], target[0], target[1], target[2], up[0], up[1], up[2]
    )
}

struct Measured {
    ours_vs_mitsuba: f64,
    ours_vs_pbrt: f64,
    pbrt_vs_mitsuba: f64,
}

/// Block relMSE of `ours` against both references and theirs against each
/// other, banner masked.
fn measure(ours: &RgbImage, dir: &Path, name: &str) -> Measured {
    let mitsuba = read_exr(&dir.join(format!("{name}.mitsuba.exr"))).unwrap();
    let pbrt = read_exr(&dir.join(format!("{name}.pbrt.exr"))).unwrap();
    let (m, p) = (block_average(&mitsuba, BLOCK), block_average(&pbrt, BLOCK));
    let o = block_average(ours, BLOCK / OURS_PER_REF);
    let e = |a: &RgbImage, b: &RgbImage| compare(a, b, Some(banner_blocks())).unwrap().rel_mse;
    let measured = Measured { ours_vs_mitsuba: e(&o, &m), ours_vs_pbrt: e(&o, &p), pbrt_vs_mitsuba: e(&p, &m) };
    eprintln!(
        "{name}: 16x16-block relMSE ours vs Mitsuba {:.2e}, ours vs pbrt {:.2e}, pbrt vs Mitsuba {:.2e}",
        measured.ours_vs_mitsuba, measured.ours_vs_pbrt, measured.pbrt_vs_mitsuba
    );
    measured
}

fn mean(img: &RgbImage) -> f64 {
    img.pixels.iter().map(|c| c.0.iter().map(|&v| v as f64).sum::<f64>() / 3.0).sum::<f64>() / img.pixels.len() as f64
}

#[test]
fn furnace_light_sampling_is_half_everywhere() {
    let Some(dir) = shared("references/furnace-light-sampling") else { return };
    let obj = dir.join("furnace-light-sampling.obj");
    // Mitsuba 0.5: intIOR 1.5 over air (1.000277). The enclosure emits 0.5
    // from its MTL's Ke.
    let scene = |coating: &str| {
        format!(
            "(camera: {}, render: (max_depth: 100),\n materials: [(name: \"object\", type: \"roughplastic\", params: {{\"distribution\": \"ggx\", \"alpha\": 0.1, \"eta\": 1.49958, \"diffuse_reflectance\": 1.0, \"coating\": \"{coating}\"}})],\n shapes: [Obj(path: {:?}, materials: {{\"object\": \"object\"}})])",
            camera([0.0, 0.0, 75.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 35.0),
            obj.display().to_string()
        )
    };
    // An energy-conserving coating over a white base loses nothing: the
    // object is 0.5 within noise. Blocks on its silhouette (background
    // pixels, exactly 0.5, beside object pixels) keep a small loss where the
    // coarse mesh's interpolated normals disagree with its faces (a sampled
    // direction on the wrong side of either is dropped); Mitsuba 0.5's
    // reference loses up to 6% there, we up to 1.3% at 256 spp.
    let lossless = load(&write_scene("furnace-lossless", &scene("energy_conserving")), None);
    let img = render_path(&lossless, 64, 1).image;
    let m = mean(&img);
    let (mut interior, mut silhouette) = (0.0f64, 0.0f64);
    for by in 0..SIZE / 4 {
        for bx in 0..SIZE / 4 {
            let px: Vec<f32> = (0..16).map(|i| img.get(bx * 4 + i % 4, by * 4 + i / 4).0[1]).collect();
            let background = px.iter().filter(|&&v| v == 0.5).count();
            let off = (px.iter().map(|&v| v as f64).sum::<f64>() / 16.0 - 0.5).abs();
            match background {
                16 => {}
                0 => interior = interior.max(off),
                _ => silhouette = silhouette.max(off),
            }
        }
    }
    eprintln!("furnace, energy-conserving coating: mean {m:.5}; worst 4x4 block off 0.5: {interior:.4} inside the object, {silhouette:.4} on its silhouette");
    assert!((m - 0.5).abs() < 1e-3, "mean {m}");
    // Object blocks have a standard deviation of 0.0023 at 64 spp.
    assert!(interior < 0.0115, "an object block is {interior} from 0.5");
    assert!(silhouette < 0.025, "a silhouette block is {silhouette} from 0.5");

    // Mitsuba 0.5's coating loses single scattering's 0.9%: it renders as
    // Mitsuba 0.5 does.
    let mitsuba = load(&write_scene("furnace-mitsuba", &scene("single_scattering")), None);
    let img = render_path(&mitsuba, 64, 2).image;
    let e = measure(&img, &dir, "furnace-light-sampling");
    assert!(e.ours_vs_mitsuba < e.pbrt_vs_mitsuba, "{:.2e} against Mitsuba", e.ours_vs_mitsuba);
}

#[test]
fn cornellbox_mixed_agrees_with_both_references() {
    let Some(dir) = shared("references/cornellbox-mixed") else { return };
    let obj = dir.join("cornellbox-mixed.obj");
    // Mitsuba 0.5's materials (cornellbox-mixed.xml); its microfacet models
    // use separable masking. The light is the MTL's Ke.
    let ron = format!(
        "(camera: {}, render: (max_depth: 100),
 materials: [
  (name: \"left\", type: \"diffuse\", params: {{\"reflectance\": (1.0, 0.0, 0.0)}}),
  (name: \"right\", type: \"diffuse\", params: {{\"reflectance\": (0.0, 1.0, 0.0)}}),
  (name: \"floor\", type: \"diffuse\", params: {{\"reflectance\": 1.0}}),
  (name: \"ceiling\", type: \"roughconductor\", params: {{\"distribution\": \"ggx\", \"alpha\": 0.05, \"masking\": \"separable\"}}),
  (name: \"front\", type: \"roughconductor\", params: {{\"distribution\": \"ggx\", \"alpha\": 0.1, \"masking\": \"separable\"}}),
  (name: \"short\", type: \"roughdielectric\", params: {{\"distribution\": \"ggx\", \"alpha\": 0.25, \"eta\": 1.5, \"masking\": \"separable\", \"specular_transmittance\": (0.5, 0.75, 1.0)}}),
  (name: \"tall\", type: \"roughplastic\", params: {{\"distribution\": \"ggx\", \"alpha\": 0.01, \"eta\": 1.5, \"diffuse_reflectance\": 1.0}}),
 ],
 shapes: [Obj(path: {:?}, materials: {{\"leftWall\": \"left\", \"rightWall\": \"right\", \"floor\": \"floor\", \"ceiling\": \"ceiling\", \"frontWall\": \"front\", \"shortBox\": \"short\", \"tallBox\": \"tall\"}})])",
        camera([0.0, 1.0, 2.35], [0.0, 1.0, 1.35], [0.0, 1.0, 0.0], 90.0),
        obj.display().to_string()
    );
    let scene = load(&write_scene("cornellbox-mixed", &ron), None);
    let img = render_path(&scene, 256, 3).image;
    let e = measure(&img, &dir, "cornellbox-mixed");
    assert!(e.ours_vs_mitsuba < e.pbrt_vs_mitsuba, "{:.2e} against Mitsuba", e.ours_vs_mitsuba);
    assert!(e.ours_vs_pbrt < 2.0 * e.pbrt_vs_mitsuba, "{:.2e} against pbrt", e.ours_vs_pbrt);
}

#[test]
fn veach_mis_agrees_with_both_references() {
    let Some(dir) = shared("references/veach-mis") else { return };
    let obj = dir.join("veach-mis.obj");
    // Mitsuba 0.5's plates: rough plastic, default IOR (polypropylene over
    // air); the lights are the MTL's Ke.
    let plate = |alpha: f64| {
        format!(
            "{{\"distribution\": \"ggx\", \"alpha\": {alpha}, \"eta\": 1.48959, \"diffuse_reflectance\": (0.25, 0.25, 0.5)}}"
        )
    };
    let ron = format!(
        "(camera: {}, render: (max_depth: 100),
 materials: [
  (name: \"floor\", type: \"diffuse\", params: {{\"reflectance\": (0.4, 0.04, 0.04)}}),
  (name: \"p1\", type: \"roughplastic\", params: {}),
  (name: \"p2\", type: \"roughplastic\", params: {}),
  (name: \"p3\", type: \"roughplastic\", params: {}),
  (name: \"p4\", type: \"roughplastic\", params: {}),
 ],
 shapes: [Obj(path: {:?}, materials: {{\"floor\": \"floor\", \"plate_01\": \"p1\", \"plate_02\": \"p2\", \"plate_03\": \"p3\", \"plate_04\": \"p4\"}})])",
        camera([0.0, 2.0, 15.0], [0.0, 1.6952, 14.0476], [0.0, 0.952415, -0.304805], 36.7774),
        plate(0.005),
        plate(0.01),
        plate(0.05),
        plate(0.1),
        obj.display().to_string()
    );
    let scene = load(&write_scene("veach-mis", &ron), None);
    let img = render_path(&scene, 256, 4).image;
    let e = measure(&img, &dir, "veach-mis");
    assert!(e.ours_vs_mitsuba < e.pbrt_vs_mitsuba, "{:.2e} against Mitsuba", e.ours_vs_mitsuba);
    assert!(e.ours_vs_pbrt < 2.0 * e.pbrt_vs_mitsuba, "{:.2e} against pbrt", e.ours_vs_pbrt);
}
