//! Shading frames at render level: normal maps, bump maps and UV tangents
//! bend the frame the BxDF shades in, by the formulas of `shading`'s doc
//! block, for every integrator (they all shade through `Scene::shade`).

mod common;

use caustic::math::{Ray, Vec3};
use caustic::scene::Scene;
use common::{load, render_path};
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-shading-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An 8-bit RGB PNG of `w` x `h` texels, texel (x, y) (y down) from `f`.
fn png(name: &str, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> PathBuf {
    let p = dir().join(name);
    image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y))).save(&p).unwrap();
    p
}

/// A unit quad (z = 0, normal +z, u along x) seen from above, under a sun
/// 45° off the normal toward +x, with `material`'s params and `textures`.
fn scene(name: &str, textures: &str, material: &str, rotate_z: f32) -> Scene {
    let ron = format!(
        r#"(
    camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), fovy: 12.0, width: 16, height: 16),
    render: (spp: 4, max_depth: 1),
    textures: [{textures}],
    materials: [(name: "m", {material})],
    shapes: [Quad(material: "m", transform: [Rotate(axis: (0.0, 0.0, 1.0), degrees: {rotate_z})])],
    lights: [Named((type: "directional", params: {{"direction": (-0.70710678, 0.0, -0.70710678), "irradiance": 1.0}}))],
)"#
    );
    let p = dir().join(format!("{name}.ron"));
    std::fs::write(&p, ron).unwrap();
    load(&p, None)
}

/// The shading normal at the quad's point (x, y), seen from above.
fn shading_normal(s: &Scene, x: f32, y: f32) -> caustic::math::Frame {
    let ray = Ray::new(Vec3::new(x, y, 2.0), Vec3::new(0.0, 0.0, -1.0));
    let hit = s.intersect(&ray).expect("the quad");
    s.shade(&hit, -ray.d).frame
}

fn mean(s: &Scene) -> f64 {
    let img = render_path(s, 4, 1).image;
    let sum: f64 = img.pixels.iter().map(|p| p.0[0] as f64).sum();
    sum / img.pixels.len() as f64
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).length() <= tol
}

#[test]
fn a_normal_map_tilts_what_a_diffuse_surface_receives() {
    // 30° toward +x in tangent space, as 8-bit raw codes.
    let code = [191u8, 128, 238];
    let n_png = png("tilt.png", 4, 4, |_, _| code);
    let tex = format!(r#"(name: "n", type: "image", params: {{"filename": "{}", "raw": true}})"#, n_png.display());
    let mapped =
        scene("normal", &tex, r#"type: "diffuse", params: {"reflectance": 0.5, "normal_map": (texture: "n")}"#, 0.0);
    let local = Vec3::from_array(code.map(|c| 2.0 * c as f32 / 255.0 - 1.0)).normalize();
    let f = shading_normal(&mapped, 0.2, -0.1);
    assert!(close(f.z, local, 1e-5), "{:?} vs {local:?}", f.z);
    // The tangent stays along dp/du = +x, orthogonal to the new normal.
    assert!(f.x.dot(f.z).abs() < 1e-5 && f.x.x > 0.85 && f.x.y.abs() < 1e-2, "{:?}", f.x);

    // Rendered: R/pi * E * (n' . L), against R/pi * E * cos 45° unmapped.
    let sun = Vec3::new(1.0, 0.0, 1.0).normalize();
    let want = 0.5 / std::f64::consts::PI * local.dot(sun) as f64;
    let got = mean(&mapped);
    assert!((got / want - 1.0).abs() < 2e-3, "mapped {got} vs {want}");
    let flat = scene("flat", "", r#"type: "diffuse", params: {"reflectance": 0.5}"#, 0.0);
    let want_flat = 0.5 / std::f64::consts::PI * std::f64::consts::FRAC_1_SQRT_2;
    let got_flat = mean(&flat);
    assert!((got_flat / want_flat - 1.0).abs() < 2e-3, "flat {got_flat} vs {want_flat}");

    // Turning the quad about its normal turns the map's tilt with its UVs.
    let turned = scene(
        "normal-turned",
        &tex,
        r#"type: "diffuse", params: {"reflectance": 0.5, "normal_map": (texture: "n")}"#,
        90.0,
    );
    let want = Vec3::new(-local.y, local.x, local.z);
    let f = shading_normal(&turned, 0.1, 0.3);
    assert!(close(f.z, want, 1e-5), "{:?} vs {want:?}", f.z);
}

#[test]
fn a_bump_map_tilts_the_normal_down_its_slope() {
    // h = x / 255 at texel x of 256: dh/du = 256/255 between texel centres.
    let h_png = png("ramp.png", 256, 4, |x, _| [x as u8; 3]);
    let tex = format!(r#"(name: "h", type: "image", params: {{"filename": "{}", "raw": true}})"#, h_png.display());
    let s = scene(
        "bump",
        &tex,
        r#"type: "diffuse", params: {"reflectance": 0.5, "bump_map": (texture: "h"), "bump_scale": 0.5}"#,
        0.0,
    );
    // dp/du = (2, 0, 0), dp/dv = (0, 2, 0) on the quad [-1, 1]^2; the
    // displaced dp/du is (2, 0, g) with g = 0.5 * 256/255, so
    // n' ~ (2, 0, g) x (0, 2, 0) = (-2 g, 0, 4).
    let g = 0.5 * 256.0 / 255.0;
    let want = Vec3::new(-2.0 * g, 0.0, 4.0).normalize();
    for (x, y) in [(0.3, 0.2), (-0.5, -0.4)] {
        let f = shading_normal(&s, x, y);
        assert!(close(f.z, want, 1e-4), "at ({x}, {y}): {:?} vs {want:?}", f.z);
    }
    // Tilted away from the sun: less light than flat.
    let sun = Vec3::new(1.0, 0.0, 1.0).normalize();
    let expect = 0.5 / std::f64::consts::PI * want.dot(sun) as f64;
    let got = mean(&s);
    // Near the seam (u = 0 and 1) the ramp wraps: allow those columns.
    assert!((got / expect - 1.0).abs() < 0.02, "{got} vs {expect}");
}

#[test]
fn anisotropic_models_take_their_tangent_from_the_uvs() {
    let aniso = r#"type: "roughconductor", params: {"alpha_u": 0.05, "alpha_v": 0.4}"#;
    for degrees in [0.0f32, 30.0, 90.0] {
        let s = scene(&format!("aniso-{degrees}"), "", aniso, degrees);
        let f = shading_normal(&s, 0.1, 0.2);
        let (sin, cos) = degrees.to_radians().sin_cos();
        assert!(close(f.x, Vec3::new(cos, sin, 0.0), 1e-5), "{degrees}°: {:?}", f.x);
        assert!(close(f.z, Vec3::Z, 1e-6));
    }
    // Isotropic: the fixed frame, untouched by the UVs.
    let s = scene("iso", "", r#"type: "roughconductor", params: {"alpha": 0.2}"#, 30.0);
    let f = shading_normal(&s, 0.1, 0.2);
    let fixed = caustic::math::Frame::from_z(f.z);
    assert!(close(f.x, fixed.x, 0.0) && close(f.y, fixed.y, 0.0));
}

#[test]
fn bad_maps_are_errors_naming_the_material() {
    let dir = dir();
    let build = |material: &str| {
        let ron = format!(
            r#"(camera: (eye: (0.0, 0.0, 4.0), fovy: 12.0, width: 4, height: 4),
    materials: [(name: "m", {material})],
    shapes: [Quad(material: "m")])"#
        );
        let p = dir.join("bad.ron");
        std::fs::write(&p, ron).unwrap();
        let desc = caustic::scene::read_desc(&p).unwrap();
        caustic::scene::build_scene(&desc).err().map(|e| e.to_string()).unwrap_or_default()
    };
    let e = build(r#"type: "diffuse", params: {"normal_map": 0.5, "bump_map": 0.2}"#);
    assert!(e.contains("material 'm'") && e.contains("not both"), "{e}");
    let e = build(r#"type: "diffuse", params: {"bump_scale": 2.0}"#);
    assert!(e.contains("bump_scale without bump_map"), "{e}");
    let e = build(r#"type: "diffuse", params: {"normal_map": (texture: "nope")}"#);
    assert!(e.contains("'nope'") && e.contains("does not define"), "{e}");
}
