//! Analytic furnace scenes: inside a closed enclosure of uniform radiance 1,
//! a lossless object is invisible (radiance 1 everywhere), a diffuse sphere
//! of albedo 0.5 shows 0.5 and a mirror of reflectance 0.9 shows 0.9.

mod common;

use caustic::integrator::PathIntegrator;
use common::furnace::furnace;
use common::*;

/// Mean and standard error of the centre 12x12 pixels (all on the object).
fn centre_stats(scene: &caustic::scene::Scene, max_depth: u32, spp: u32) -> (f64, f64, Vec<f64>) {
    let img = render_with(scene, &PathIntegrator { max_depth, ..Default::default() }, spp, 5).image;
    let mut v = Vec::new();
    for y in 10..22 {
        for x in 10..22 {
            v.push(img.get(x, y).average() as f64);
        }
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt(), v)
}

#[test]
fn diffuse_sphere_in_a_furnace_is_its_albedo() {
    let scene = load(&furnace("diffuse", "Kd 0.5 0.5 0.5\nKs 0 0 0\nNs 1\nNi 1", true), None);
    let (m, se, _) = centre_stats(&scene, 5, 64);
    assert!((m - 0.5).abs() < 4.0 * se + 2e-3, "diffuse furnace: {m} +- {se}");
}

#[test]
fn mirror_sphere_in_a_furnace_is_its_reflectance() {
    let scene = load(&furnace("mirror", "Kd 0 0 0\nKs 0.9 0.9 0.9\nNs 10000\nNi 1", true), None);
    let (m, _, v) = centre_stats(&scene, 5, 4);
    // A delta reflection of a uniform enclosure has no variance at all.
    assert!((m - 0.9).abs() < 1e-4, "mirror furnace: {m}");
    assert!(v.iter().all(|x| (x - 0.9).abs() < 1e-4));
}

#[test]
fn glass_sphere_in_a_furnace_vanishes() {
    // Flat facets: a faceted glass is as lossless as a smooth one, and the
    // shading normal equals the geometric one, so no path is cut.
    let scene = load(&furnace("glass", "Kd 0 0 0\nKs 0 0 0\nTr 1 1 1\nNs 1\nNi 1.5", false), None);
    assert!(matches!(scene.materials[1], caustic::bxdf::Material::Dielectric(_)));
    let (m, se, _) = centre_stats(&scene, 64, 32);
    assert!((m - 1.0).abs() < 4.0 * se + 2e-3, "glass furnace: {m} +- {se}");
}

#[test]
fn phong_in_a_furnace_never_gains_energy() {
    // Kd + Ks = 1: white-furnace albedo is at most 1 (it loses the specular
    // lobe's mass below the horizon at grazing angles).
    for ns in [1, 50, 1000] {
        let scene = load(
            &furnace(&format!("phong{ns}"), &format!("Kd 0.5 0.5 0.5\nKs 0.5 0.5 0.5\nNs {ns}\nNi 1"), true),
            None,
        );
        let (m, se, _) = centre_stats(&scene, 5, 64);
        assert!(m < 1.0 + 4.0 * se && m > 0.8, "phong Ns {ns}: {m} +- {se}");
    }
}

/// A faceted sphere of `material` (RON params) in the furnace's enclosure.
fn furnace_with(name: &str, material: &str) -> caustic::scene::Scene {
    let xml = furnace(name, "Kd 0.5 0.5 0.5", false);
    let ron = format!(
        r#"(
    camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), fovy: 30.0, width: 32, height: 32),
    materials: [(name: "object", {material})],
    shapes: [Obj(path: "furnace.obj", materials: {{"Object": "object"}})],
    lights: [Area(material: "Enclosure", radiance: (1.0, 1.0, 1.0))],
)"#
    );
    let p = xml.with_file_name("furnace.ron");
    std::fs::write(&p, ron).unwrap();
    load(&p, None)
}

#[test]
fn a_compensated_white_rough_conductor_in_a_furnace_is_white() {
    // GGX at alpha 1: single scattering keeps about 0.4 of the light at
    // normal incidence; Kulla-Conty compensation returns the rest.
    let white = r#"type: "roughconductor", params: {"distribution": "ggx", "alpha": 1.0, "material": "none""#;
    let single = furnace_with("rough-single", &format!("{white}}}"));
    let (m1, se1, _) = centre_stats(&single, 5, 64);
    let compensated = furnace_with("rough-ms", &format!(r#"{white}, "multiple_scattering": true}}"#));
    let (m2, se2, _) = centre_stats(&compensated, 5, 64);
    eprintln!("white GGX alpha 1 in the furnace: single {m1:.4} +- {se1:.4}, compensated {m2:.4} +- {se2:.4}");
    assert!(m1 < 0.7, "single scattering at alpha 1 loses energy: {m1} +- {se1}");
    assert!((m2 - 1.0).abs() < 4.0 * se2 + 2e-3, "compensated furnace: {m2} +- {se2}");
}
