//! The independent reference set (../shared/references, MIT licence),
//! read from its own Mitsuba files unchanged (NAME.xml for Mitsuba 0.5,
//! NAME.mi3.xml for Mitsuba 3) and checked against both of its renders
//! (Mitsuba 0.5 and pbrt-v3, 800x800, 256 spp).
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
use caustic::registries::Registries;
use caustic::scene::{build_integrator, build_scene, read_desc, SceneDesc};
use common::*;
use std::path::Path;

const SIZE: u32 = 200;
/// Reference pixels per block (16) and per pixel of ours (4).
const BLOCK: u32 = 16;
const OURS_PER_REF: u32 = 800 / SIZE;

/// Mitsuba's banner, 5..10 px above and 5..113 px left of the bottom-right
/// corner of an 800x800 image, as blocks of `BLOCK` reference pixels.
fn banner_blocks() -> Mask {
    Mask { x0: (800 - 113) / BLOCK, y0: (800 - 10) / BLOCK, x1: 800 / BLOCK, y1: 800 / BLOCK }
}

/// A scene of the set from its Mitsuba 0.5 file (or its Mitsuba 3 one), at
/// our size.
fn scene_desc(dir: &Path, name: &str, mi3: bool) -> SceneDesc {
    let file = dir.join(if mi3 { format!("{name}.mi3.xml") } else { format!("{name}.xml") });
    let mut d = read_desc(&file).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((d.camera.width, d.camera.height), (800, 800), "{name}: the file's film");
    d.camera.width = SIZE;
    d.camera.height = SIZE;
    // The files ask for Mitsuba's independent sampler, which we have too;
    // our default (sobol, unbiased as well: tests/reference.rs) has less
    // noise, and noise is what hides bias here.
    assert_eq!(d.render.sampler.as_ref().map(|s| s.kind.as_str()), Some("independent"));
    d.render.sampler = None;
    d
}

/// Renders a description with its own integrator (the file's `path`).
fn render_desc(desc: &SceneDesc, spp: u32, seed: u64) -> RgbImage {
    let (scene, _) = build_scene(desc).unwrap_or_else(|e| panic!("{e}"));
    let integrator = build_integrator(desc, &Registries::with_builtins()).unwrap();
    render_with(&scene, integrator.as_ref(), spp, seed).image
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
    // Per pixel of ours (4x4 of theirs), for the record: noise-dominated.
    let banner = Mask { x0: (800 - 113) / 4, y0: (800 - 10) / 4, x1: 200, y1: 200 };
    let px = |r: &RgbImage| compare(ours, &block_average(r, OURS_PER_REF), Some(banner)).unwrap().rel_mse;
    eprintln!(
        "{name}: 16x16-block relMSE ours vs Mitsuba {:.2e}, ours vs pbrt {:.2e}, pbrt vs Mitsuba {:.2e}; per pixel ours vs Mitsuba {:.2e}, vs pbrt {:.2e}",
        measured.ours_vs_mitsuba, measured.ours_vs_pbrt, measured.pbrt_vs_mitsuba, px(&mitsuba), px(&pbrt)
    );
    measured
}

fn mean(img: &RgbImage) -> f64 {
    img.pixels.iter().map(|c| c.0.iter().map(|&v| v as f64).sum::<f64>() / 3.0).sum::<f64>() / img.pixels.len() as f64
}

#[test]
fn furnace_light_sampling_is_half_everywhere() {
    let Some(dir) = shared("references/furnace-light-sampling") else { return };
    let mut desc = scene_desc(&dir, "furnace-light-sampling", false);
    // The file's rough plastic is Mitsuba 0.5's, whose coating loses
    // single scattering's 0.9%: it renders as Mitsuba 0.5 does.
    let img = render_desc(&desc, 64, 2);
    let e = measure(&img, &dir, "furnace-light-sampling");
    assert!(e.ours_vs_mitsuba < e.pbrt_vs_mitsuba, "{:.2e} against Mitsuba", e.ours_vs_mitsuba);

    // An energy-conserving coating over the same white base loses nothing:
    // the object is 0.5 within noise. Blocks on its silhouette (background
    // pixels, exactly 0.5, beside object pixels) keep a small loss where the
    // coarse mesh's interpolated normals disagree with its faces (a sampled
    // direction on the wrong side of either is dropped); Mitsuba 0.5's
    // reference loses up to 6% there.
    let object = desc.materials.iter_mut().find(|m| m.kind == "roughplastic").expect("the object's rough plastic");
    object.params.set("coating", caustic::registry::ParamValue::String("energy_conserving".into()), None);
    let img = render_desc(&desc, 64, 1);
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
}

/// Renders a scene of the set from its 0.5 file and checks it against both
/// references: closer to one of them than they are to each other, and to
/// the other within twice that.
fn agrees_with_both(name: &str, spp: u32, seed: u64) -> Measured {
    let Some(dir) = shared(&format!("references/{name}")) else {
        return Measured { ours_vs_mitsuba: 0.0, ours_vs_pbrt: 0.0, pbrt_vs_mitsuba: 0.0 };
    };
    let img = render_desc(&scene_desc(&dir, name, false), spp, seed);
    let e = measure(&img, &dir, name);
    let (near, far) = (e.ours_vs_mitsuba.min(e.ours_vs_pbrt), e.ours_vs_mitsuba.max(e.ours_vs_pbrt));
    assert!(near < e.pbrt_vs_mitsuba, "{name}: {near:.2e} against the closer reference");
    assert!(far < 2.0 * e.pbrt_vs_mitsuba, "{name}: {far:.2e} against the farther reference");
    e
}

#[test]
fn cornellbox_agrees_with_both_references() {
    // All diffuse: the references agree to 2.5e-5, so this one needs the
    // samples to see that far.
    agrees_with_both("cornellbox", 1024, 5);
}

#[test]
fn cornellbox_mixed_agrees_with_both_references() {
    let e = agrees_with_both("cornellbox-mixed", 256, 3);
    // The file's microfacet models are Mitsuba 0.5's, which we match.
    assert!(e.ours_vs_mitsuba < e.pbrt_vs_mitsuba / 4.0, "{:.2e} against Mitsuba", e.ours_vs_mitsuba);
}

#[test]
fn cornellbox_water_agrees_with_both_references() {
    agrees_with_both("cornellbox-water", 256, 6);
}

#[test]
fn cornellbox_spectral_agrees_with_both_references() {
    // The Mitsuba render's colours differ from pbrt's by 2e-2; ours are
    // pbrt's (spectra projected to RGB as Mitsuba 0.5's RGB build does).
    let e = agrees_with_both("cornellbox-spectral", 64, 7);
    assert!(e.ours_vs_pbrt < e.pbrt_vs_mitsuba / 20.0, "{:.2e} against pbrt", e.ours_vs_pbrt);
}

#[test]
fn veach_mis_agrees_with_both_references() {
    agrees_with_both("veach-mis", 256, 4);
}

/// The Mitsuba 3 edition of each scene reads as the same description as
/// its Mitsuba 0.5 original, so it renders the same image, bit for bit.
/// (The editions keep `version="0.5.0"`, so both are read as 0.5 files, as
/// Mitsuba 3 reads them, spectra included.)
#[test]
fn both_dialects_of_each_scene_read_the_same() {
    let Some(root) = shared("references") else { return };
    for name in ["cornellbox-mixed", "cornellbox-water", "furnace-light-sampling", "veach-mis", "cornellbox-spectral"] {
        let dir = root.join(name);
        let (old, new) = (scene_desc(&dir, name, false), scene_desc(&dir, name, true));
        assert_eq!(old.camera, new.camera, "{name}");
        assert_eq!(old.shapes, new.shapes, "{name}");
        assert_eq!(old.integrator, new.integrator, "{name}");
        assert_eq!(old.render, new.render, "{name}");
        assert_eq!(old.lights, new.lights, "{name}");
        assert_eq!(old.materials, new.materials, "{name}");
    }
}
