//! The image environment light at render level: a constant map renders as
//! the constant environment, bit for bit; an EXR map with a small bright
//! sun renders the same by light sampling, BSDF sampling and MIS (each
//! unbiased, so only noise tells them apart), from RON and from a Mitsuba
//! file.

mod common;

use caustic::image_io::{write_exr, RgbImage};
use caustic::integrator::{PathIntegrator, Strategy};
use caustic::math::Rgb;
use common::*;
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-envmap-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A diffuse sphere on a diffuse floor under `light` (a RON light entry),
/// with `textures` (RON texture entries).
fn scene(name: &str, textures: &str, light: &str) -> PathBuf {
    let ron = format!(
        "(camera: (eye: (0, 1.2, 4), look_at: (0, 0.6, 0), fovy: 40, width: 48, height: 32),
 render: (max_depth: 3),
 textures: [{textures}],
 materials: [(name: \"grey\", type: \"diffuse\", params: {{\"reflectance\": 0.6}})],
 shapes: [Sphere(center: (0, 0.6, 0), radius: 0.6, material: \"grey\"),
          Quad(material: \"grey\", transform: [Rotate(axis: (1, 0, 0), degrees: -90), Scale((3, 3, 3))])],
 lights: [{light}])"
    );
    let p = dir().join(format!("{name}.ron"));
    std::fs::write(&p, ron).unwrap();
    p
}

#[test]
fn a_constant_map_renders_as_the_constant_environment() {
    let env = load(&scene("env", "", "Named((type: \"environment\", params: {\"radiance\": (0.5, 0.7, 1.0)}))"), None);
    let map = load(&scene("map", "", "Named((type: \"envmap\", params: {\"radiance\": (0.5, 0.7, 1.0)}))"), None);
    let (a, b) = (render_path(&env, 8, 3).image, render_path(&map, 8, 3).image);
    assert!(a.pixels == b.pixels, "the images differ");
}

/// A 64 x 32 lat-long map: a dim sky with a 2 x 2-texel sun of 2000.
fn sun_map() -> PathBuf {
    let (w, h) = (64u32, 32u32);
    let mut pixels = vec![Rgb::new(0.2, 0.25, 0.35); (w * h) as usize];
    for (x, y) in [(40, 8), (41, 8), (40, 9), (41, 9)] {
        pixels[(y * w + x) as usize] = Rgb::splat(2000.0);
    }
    let p = dir().join("sun.exr");
    write_exr(&p, &RgbImage { width: w, height: h, pixels }, "test map").unwrap();
    p
}

fn mean(img: &RgbImage) -> f64 {
    img.pixels.iter().map(|c| c.0.iter().map(|&v| v as f64).sum::<f64>()).sum::<f64>() / (3 * img.pixels.len()) as f64
}

#[test]
fn an_exr_map_agrees_by_light_sampling_bsdf_sampling_and_mis() {
    let map = sun_map();
    let tex = format!("(name: \"sky\", type: \"image\", params: {{\"filename\": {:?}}})", map.display().to_string());
    let light = "Named((type: \"envmap\", params: {\"radiance\": (texture: \"sky\"), \"rotate_axis\": (0, 1, 0), \"rotate_degrees\": 30}))";
    let s = load(&scene("sun", &tex, light), None);
    let run = |strategy, spp| {
        mean(&render_with(&s, &PathIntegrator { max_depth: 3, strategy, ..Default::default() }, spp, 11).image)
    };
    let (light, mis, bsdf) = (run(Strategy::Light, 64), run(Strategy::Mis, 64), run(Strategy::Bsdf, 1024));
    eprintln!("image means: light {light:.5}, mis {mis:.5}, bsdf {bsdf:.5}");
    // The sun carries most of the light: BSDF sampling alone finds it
    // rarely, so its mean is the noisy one (its own bound).
    assert!((light - mis).abs() < 0.01 * mis, "light {light} vs mis {mis}");
    assert!((bsdf - mis).abs() < 0.05 * mis, "bsdf {bsdf} vs mis {mis}");

    // The same map from a Mitsuba 3 scene: its envmap is ours.
    let xml = format!(
        r#"<scene version="3.0.0">
  <emitter type="envmap"><string name="filename" value="{}"/><transform name="to_world"><rotate y="1" angle="30"/></transform></emitter>
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.6"/></bsdf>
  <shape type="sphere"><point name="center" x="0" y="0.6" z="0"/><float name="radius" value="0.6"/><ref id="grey"/></shape>
  <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform><ref id="grey"/></shape>
  <sensor type="perspective"><float name="fov" value="40"/><string name="fov_axis" value="y"/>
    <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.6, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="32"/></film></sensor>
</scene>"#,
        map.display()
    );
    let p = dir().join("sun.xml");
    std::fs::write(&p, xml).unwrap();
    let m = load(&p, None);
    let from_mitsuba = mean(&render_with(&m, &PathIntegrator { max_depth: 3, ..Default::default() }, 64, 11).image);
    eprintln!("from the Mitsuba file: {from_mitsuba:.5}");
    assert!((from_mitsuba - mis).abs() < 0.01 * mis, "Mitsuba file {from_mitsuba} vs RON {mis}");
}
