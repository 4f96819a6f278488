//! Participating media through `volpath`, against closed forms:
//!
//! - Beer–Lambert: a slab of absorbing medium between the camera and a
//!   uniform sky shows `exp(-sigma_t d / cos θ)` per pixel;
//! - the white furnace for volumes: a sphere of albedo-1 medium in a sky of
//!   radiance 1 shows 1 everywhere, grey or chromatic;
//! - pure absorption: an albedo-0 sphere shows `exp(-sigma_t chord)`;
//! - emission: an emitting slab shows `exp(-τ) + Le (1 - exp(-τ))`, and a
//!   sphere emitting the sky's radiance shows 1 whatever its albedo;
//!
//! each over optical scales from 1e-3 to 1e3 per scene unit; and `volpath`
//! renders a scene without media as `path` does, bit for bit. Bounds are 5 standard
//! errors of the pixel means plus the tessellated sphere's chord error.

mod common;

use caustic::integrator::{PathIntegrator, VolPathIntegrator};
use caustic::scene::ron::parse_ron;
use caustic::scene::{build_scene, Scene};
use common::{converges_to, render_with};
use std::path::Path;

fn scene(text: &str) -> Scene {
    let desc = parse_ron(text, Path::new("media-test.ron"))
        .and_then(|f| f.into_scene(Path::new("media-test.ron")))
        .unwrap_or_else(|e| panic!("{e}"));
    build_scene(&desc).unwrap_or_else(|e| panic!("{e}")).0
}

fn volpath(depth: u32) -> VolPathIntegrator {
    VolPathIntegrator { max_depth: depth, rr_depth: depth }
}

/// A sphere of radius `r` at the origin bounded by a null surface, filled
/// with `medium` (RON params), seen from 4 r in a sky of radiance 1.
fn sphere_scene(r: f32, medium: &str, size: u32) -> Scene {
    scene(&format!(
        r#"(
        camera: (eye: (0.0, 0.0, {eye}), look_at: (0.0, 0.0, 0.0), fovy: 32.0, width: {size}, height: {size}),
        materials: [(name: "boundary", type: "null", params: {{}})],
        media: [(name: "m", type: "homogeneous", params: {medium})],
        shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: {r}, material: "boundary", medium: (interior: "m"))],
        lights: [Named((type: "environment", params: {{"radiance": 1.0}}))],
    )"#,
        eye = 4.0 * r
    ))
}

/// Per channel, the mean and standard error of the pixels `inside` picks.
fn region_stats(img: &[caustic::math::Rgb], w: usize, inside: impl Fn(usize, usize) -> bool) -> [(f64, f64); 3] {
    std::array::from_fn(|c| {
        let v: Vec<f64> =
            img.iter().enumerate().filter(|(i, _)| inside(i % w, i / w)).map(|(_, p)| p.0[c] as f64).collect();
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
    })
}

/// Pixels whose footprint is well inside the sphere's image (4 r away,
/// fovy 32°: the sphere spans 0.87 of the half-height).
fn on_sphere(size: usize) -> impl Fn(usize, usize) -> bool {
    move |x, y| {
        let (dx, dy) = (x as f64 + 0.5 - size as f64 / 2.0, y as f64 + 0.5 - size as f64 / 2.0);
        (dx * dx + dy * dy).sqrt() < 0.35 * size as f64
    }
}

#[test]
fn albedo_one_spheres_are_white_furnaces_from_thin_to_dense() {
    // (sigma_t per unit, radius): optical radii 1e-3, 1, 10 and 3 (the
    // last at 1e3 per unit on a sphere of radius 3e-3).
    for (sigma, r, spp) in [(1e-3f32, 1.0f32, 16), (1.0, 1.0, 32), (10.0, 1.0, 16), (1e3, 3e-3, 32)] {
        for (label, coeffs) in [
            ("grey", format!(r#"{{"sigma_t": {sigma}, "albedo": 1.0}}"#)),
            ("red only", format!(r#"{{"sigma_a": 0.0, "sigma_s": ({sigma}, 0.0, 0.0)}}"#)),
            ("chromatic", format!(r#"{{"sigma_a": 0.0, "sigma_s": ({}, {sigma}, {})}}"#, 0.1 * sigma, 3.0 * sigma)),
        ] {
            let s = sphere_scene(r, &coeffs, 32);
            let out = render_with(&s, &volpath(100_000), spp, 7);
            assert_eq!(out.nonfinite, 0);
            for (c, (m, se)) in region_stats(&out.image.pixels, 32, on_sphere(32)).into_iter().enumerate() {
                assert!(
                    (m - 1.0).abs() <= 5.0 * se + 2e-3,
                    "{label} sigma_t {sigma}, r {r}: channel {c} is {m:.4} ± {se:.4}, expected 1"
                );
            }
        }
    }
}

/// The mean of `f(ray)` over each pixel's footprint (16x16 points), the
/// closed form an image of a box-filtered render converges to.
fn pixel_means(s: &Scene, f: impl Fn(&caustic::math::Ray) -> f64) -> Vec<f64> {
    let (w, h) = (s.camera.width, s.camera.height);
    let n = 16;
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut sum = 0.0;
            for j in 0..n {
                for i in 0..n {
                    let ray = s
                        .camera
                        .generate_ray(x as f32 + (i as f32 + 0.5) / n as f32, y as f32 + (j as f32 + 0.5) / n as f32);
                    sum += f(&ray);
                }
            }
            sum / (n * n) as f64
        })
        .collect()
}

#[test]
fn albedo_zero_spheres_are_pure_absorption() {
    for (sigma, r) in [(1e-3f32, 1.0f32), (0.7, 1.0), (1e3, 1e-3)] {
        let s = sphere_scene(r, &format!(r#"{{"sigma_t": {sigma}, "albedo": 0.0}}"#), 24);
        let out = render_with(&s, &volpath(5), 64, 11);
        // The chord of the (analytic) sphere along each ray.
        let expected = pixel_means(&s, |ray| {
            let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3().normalize());
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - (r as f64).powi(2));
            let chord = if disc > 0.0 { 2.0 * disc.sqrt() } else { 0.0 };
            (-(sigma as f64) * chord).exp()
        });
        let w = 24;
        let inside = on_sphere(w);
        let (mut diff, mut var, mut n) = (0.0, 0.0, 0.0);
        for (i, p) in out.image.pixels.iter().enumerate() {
            if inside(i % w, i / w) {
                let e = expected[i];
                diff += p.average() as f64 - e;
                // A Bernoulli(e) per sample: variance e (1 - e) / spp.
                var += e * (1.0 - e) / 64.0;
                n += 1.0;
            }
        }
        let (mean_diff, se) = (diff / n, var.sqrt() / n);
        // The tessellated sphere's chords are shorter than the analytic
        // one's by up to ~1e-3 of r.
        let tess = 2.0 * sigma as f64 * r as f64 * 2e-3;
        assert!(
            mean_diff.abs() <= 5.0 * se + tess + 1e-4,
            "sigma_t {sigma}: mean difference {mean_diff:.5} (se {se:.5})"
        );
    }
}

#[test]
fn a_slab_transmits_by_beer_lambert() {
    for sigma in [1e-3f32, 1.0, 3.0, 1e3] {
        slab(sigma, [0.0; 3]);
    }
}

/// An emissive slab in a sky of radiance 1 shows
/// `exp(-τ) + Le (1 - exp(-τ))` per channel (the emission integral along
/// the ray in closed form), thin to dense.
#[test]
fn an_emissive_slab_glows_by_its_closed_form() {
    for sigma in [1e-3f32, 1.0, 1e3] {
        slab(sigma, [3.0, 0.5, 0.0]);
    }
}

/// A slab of absorbing medium (`sigma_a` (1, 0.5, 2) x `sigma`, emitting
/// radiance `le`) between the camera and a sky of radiance 1, against
/// its closed form per pixel and channel.
fn slab(sigma: f32, le: [f64; 3]) {
    // Thickness so that sigma d spans thin to opaque-ish: 1 unit, or 2e-3
    // at 1e3 per unit.
    let d = if sigma > 10.0 { 2e-3f32 } else { 1.0 };
    let s = scene(&format!(
        r#"(
        camera: (eye: (0.0, 0.0, 3.0), look_at: (0.0, 0.0, 0.0), fovy: 20.0, width: 32, height: 32),
        materials: [(name: "boundary", type: "null", params: {{}})],
        media: [(name: "slab", type: "homogeneous", params: {{"sigma_a": ({sigma}, {half}, {twice}), "sigma_s": 0.0, "radiance": ({}, {}, {})}})],
        shapes: [
            Quad(material: "boundary", transform: [Scale((20.0, 20.0, 1.0)), Translate((0.0, 0.0, {z}))], medium: (interior: "slab")),
            Quad(material: "boundary", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: 180.0), Scale((20.0, 20.0, 1.0)), Translate((0.0, 0.0, -{z}))], medium: (interior: "slab")),
        ],
        lights: [Named((type: "environment", params: {{"radiance": 1.0}}))],
    )"#,
        le[0],
        le[1],
        le[2],
        half = 0.5 * sigma,
        twice = 2.0 * sigma,
        z = 0.5 * d
    ));
    let out = render_with(&s, &volpath(5), 16, 5);
    assert_eq!(out.nonfinite, 0);
    for c in 0..3 {
        let k = [1.0, 0.5, 2.0][c] * sigma as f64 * d as f64;
        let expected = pixel_means(&s, |ray| {
            let t = (-k / ray.d.normalize().z.abs() as f64).exp();
            t + le[c] * (1.0 - t)
        });
        // Free flight is stochastic (an absorbed path is 0): compare the
        // mean difference with its standard error.
        let diffs: Vec<f64> = out.image.pixels.iter().zip(&expected).map(|(p, e)| p.0[c] as f64 - e).collect();
        let n = diffs.len() as f64;
        let m = diffs.iter().sum::<f64>() / n;
        let se = (diffs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        assert!(m.abs() <= 5.0 * se + 1e-4, "sigma {sigma}, Le {le:?}, channel {c}: mean difference {m:.5} ± {se:.5}");
    }
}

/// Emission that balances absorption: a sphere of medium of any albedo
/// emitting radiance 1 in a sky of radiance 1 shows exactly 1, grey and
/// chromatic, thin to dense.
#[test]
fn emission_equal_to_the_sky_is_a_white_furnace() {
    for (sigma, r) in [(1e-2f32, 1.0f32), (1.0, 1.0), (1e3, 3e-3)] {
        for (label, coeffs) in [
            ("grey", format!(r#"{{"sigma_t": {sigma}, "albedo": 0.4, "radiance": 1.0}}"#)),
            (
                "chromatic",
                format!(
                    r#"{{"sigma_a": ({}, {}, {}), "sigma_s": ({}, {sigma}, 0.0), "radiance": 1.0}}"#,
                    0.5 * sigma,
                    0.1 * sigma,
                    2.0 * sigma,
                    0.5 * sigma
                ),
            ),
        ] {
            let s = sphere_scene(r, &coeffs, 24);
            let out = render_with(&s, &volpath(100_000), 32, 3);
            assert_eq!(out.nonfinite, 0);
            for (c, (m, se)) in region_stats(&out.image.pixels, 24, on_sphere(24)).into_iter().enumerate() {
                assert!(
                    (m - 1.0).abs() <= 5.0 * se + 2e-3,
                    "{label} sigma {sigma}, r {r}: channel {c} is {m:.4} ± {se:.4}, expected 1"
                );
            }
        }
    }
}

#[test]
fn volpath_renders_scenes_without_media_as_path_bit_for_bit() {
    for f in ["scenes/cornell-box.ron", "scenes/microfacet.ron", "scenes/caustics.ron"] {
        let s = common::load(&common::repo(f), Some((24, 24)));
        let path = PathIntegrator { max_depth: 5, rr_depth: 3, ..Default::default() };
        let (a, b) =
            (render_with(&s, &path, 8, 3), render_with(&s, &VolPathIntegrator { max_depth: 5, rr_depth: 3 }, 8, 3));
        assert!(a.image.pixels.iter().zip(&b.image.pixels).all(|(x, y)| x.0 == y.0), "{f}");
    }
}

/// With a medium declared (and used nowhere) volpath runs its own
/// estimator on the surfaces: it converges to path's image.
#[test]
fn volpaths_own_estimator_agrees_with_path_on_surfaces() {
    for f in ["scenes/cornell-box.ron", "scenes/microfacet.ron"] {
        let mut desc = caustic::scene::read_desc(&common::repo(f)).unwrap();
        desc.camera.width = 32;
        desc.camera.height = 32;
        let plain = build_scene(&desc).unwrap().0;
        desc.media.push(caustic::scene::desc::ItemDesc {
            name: "unused".into(),
            kind: "homogeneous".into(),
            params: Default::default(),
            origin: Default::default(),
        });
        let with = build_scene(&desc).unwrap().0;
        assert!(with.has_media() && !plain.has_media());
        let path = PathIntegrator { max_depth: 5, ..Default::default() };
        let (e, bound) = converges_to((&plain, &path, 64), (&with, &volpath(5), 64));
        assert!(e <= bound, "{f}: block relMSE {e:.3e} > bound {bound:.3e}");
    }
}

#[test]
fn integrators_that_do_not_render_media_refuse_them() {
    let text = r#"(
        camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 30.0, width: 8, height: 8),
        integrator: (type: "path"),
        materials: [(name: "boundary", type: "null", params: {})],
        media: [(name: "fog", type: "homogeneous", params: {"sigma_t": 1.0})],
        shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "boundary", medium: (interior: "fog"))],
    )"#;
    let p = Path::new("refuse.ron");
    let mut desc = parse_ron(text, p).and_then(|f| f.into_scene(p)).unwrap();
    let r = caustic::registries::Registries::with_builtins();
    let e = caustic::scene::build_integrator(&desc, &r).err().expect("path must refuse media");
    assert!(e.to_string().contains("volpath"), "{e}");
    desc.integrator = None;
    assert!(caustic::scene::build_integrator(&desc, &r).unwrap().handles_media(), "the default with media is volpath");
    // An unknown medium name is an error naming the closest one.
    let bad = text.replace(r#"interior: "fog""#, r#"interior: "fogg""#);
    let desc = parse_ron(&bad, p).and_then(|f| f.into_scene(p)).unwrap();
    let e = build_scene(&desc).err().expect("unknown medium");
    assert!(e.to_string().contains("'fog'"), "{e}");
}

#[test]
fn the_shipped_media_scene_renders() {
    let s = common::load(&common::repo("scenes/media.ron"), Some((48, 36)));
    assert!(s.has_media() && s.null_surfaces);
    let out = render_with(&s, &volpath(12), 8, 1);
    assert_eq!(out.nonfinite, 0);
    // Lit fog is in front of everything: all but a few pixels see light.
    let dark = out.image.pixels.iter().filter(|p| p.max_component() <= 0.0).count();
    assert!(dark * 20 < out.image.pixels.len(), "{dark} of {} pixels are black", out.image.pixels.len());
}

/// A `.vol` grid in a folder of its own: `f(x, y, z)` at voxel centres of
/// an n³ grid over the unit cube.
fn vol_file(tag: &str, n: usize, f: impl Fn(f32, f32, f32) -> f32) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("caustic-media-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut data = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let c = |i: usize| (i as f32 + 0.5) / n as f32;
                data.push(f(c(x), c(y), c(z)));
            }
        }
    }
    let p = dir.join("grid.vol");
    let v = caustic::math::Vec3::new;
    caustic::scene::volume::write_vol(&p, [n, n, n], &data, v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0)).unwrap();
    p
}

/// A sphere of radius 0.45 at the centre of the unit cube, its inside the
/// medium `medium` (RON), in a sky of radiance 1.
fn grid_sphere(media: &str, size: u32) -> Scene {
    scene(&format!(
        r#"(
        camera: (eye: (0.5, 0.5, 2.3), look_at: (0.5, 0.5, 0.5), fovy: 32.0, width: {size}, height: {size}),
        materials: [(name: "boundary", type: "null", params: {{}})],
        media: [{media}],
        shapes: [Sphere(center: (0.5, 0.5, 0.5), radius: 0.45, material: "boundary", medium: (interior: "m"))],
        lights: [Named((type: "environment", params: {{"radiance": 1.0}}))],
    )"#
    ))
}

#[test]
fn a_constant_grid_renders_as_the_homogeneous_medium() {
    let f = vol_file("constant", 4, |_, _, _| 1.0);
    let grid = grid_sphere(
        &format!(
            r#"(name: "m", type: "grid", params: {{"filename": "{}", "sigma_t": (3.0, 1.0, 6.0), "albedo": 0.6}})"#,
            f.display()
        ),
        24,
    );
    let homogeneous =
        grid_sphere(r#"(name: "m", type: "homogeneous", params: {"sigma_t": (3.0, 1.0, 6.0), "albedo": 0.6})"#, 24);
    let (e, bound) = converges_to((&homogeneous, &volpath(20), 64), (&grid, &volpath(20), 64));
    assert!(e <= bound, "block relMSE {e:.3e} > bound {bound:.3e}");
}

/// The white furnace for a heterogeneous medium: null collisions in
/// free flight and ratio tracking on shadow rays, with their density
/// factors in the MIS weights, must still give exactly 1 on average. The
/// chromatic case takes 2048 spp: without the light density's factor at
/// each of ratio tracking's null collisions (`r_l` in `ratio_track`) green
/// shows 0.984 ± 0.0015, which 5 standard errors must catch.
#[test]
fn an_albedo_one_grid_is_a_white_furnace() {
    let f = vol_file("bumps", 6, |x, y, z| 4.0 * (1.0 + (9.0 * x).sin() * (7.0 * y).cos() * (5.0 * z).sin()).max(0.0));
    for (sigma, spp) in [("1.0", 32), ("(0.2, 1.0, 3.0)", 2048)] {
        let s = grid_sphere(
            &format!(
                r#"(name: "m", type: "grid", params: {{"filename": "{}", "sigma_t": {sigma}, "albedo": 1.0}})"#,
                f.display()
            ),
            32,
        );
        let out = render_with(&s, &volpath(100_000), spp, 9);
        assert_eq!(out.nonfinite, 0);
        for (c, (m, se)) in region_stats(&out.image.pixels, 32, on_sphere(32)).into_iter().enumerate() {
            assert!((m - 1.0).abs() <= 5.0 * se + 2e-3, "sigma_t {sigma}: channel {c} is {m:.4} ± {se:.4}, expected 1");
        }
    }
}

/// A `.vol` file of three channels per voxel: `f(x, y, z)` at voxel
/// centres of an n³ grid.
fn vol_file_rgb(tag: &str, n: usize, f: impl Fn(f32, f32, f32) -> [f32; 3]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("caustic-media-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = |i: usize| (i as f32 + 0.5) / n as f32;
    let data: Vec<f32> = (0..n * n * n).flat_map(|i| f(c(i % n), c(i / n % n), c(i / (n * n)))).collect();
    let p = dir.join("albedo.vol");
    let v = caustic::math::Vec3::new;
    caustic::scene::volume::write_vol(&p, [n, n, n], &data, v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0)).unwrap();
    p
}

/// Albedo grids: one of a constant colour renders as that constant albedo;
/// a varying one, in an emitting grid whose emission balances the sky,
/// still shows exactly 1 (the per-point albedo goes into scattering and
/// emission alike).
#[test]
fn an_albedo_grid_renders_as_its_albedos() {
    let density = vol_file("albedo-density", 6, |x, y, z| 3.0 * (1.0 + (8.0 * x).sin() * (6.0 * y + z).cos()));
    let constant = vol_file_rgb("albedo-constant", 3, |_, _, _| [0.3, 0.6, 0.9]);
    let medium = |albedo: &str| {
        format!(
            r#"(name: "m", type: "grid", params: {{"filename": "{}", "sigma_t": (2.0, 1.0, 3.0), {albedo}}})"#,
            density.display()
        )
    };
    let by_grid = grid_sphere(&medium(&format!(r#""albedo_filename": "{}""#, constant.display())), 24);
    let by_value = grid_sphere(&medium(r#""albedo": (0.3, 0.6, 0.9)"#), 24);
    let (e, bound) = converges_to((&by_value, &volpath(20), 64), (&by_grid, &volpath(20), 64));
    assert!(e <= bound, "block relMSE {e:.3e} > bound {bound:.3e}");
    let varying = vol_file_rgb("albedo-varying", 5, |x, y, z| [x, 1.0 - y, (0.5 + 0.5 * (9.0 * z).sin()).min(1.0)]);
    let glowing = grid_sphere(&medium(&format!(r#""albedo_filename": "{}", "radiance": 1.0"#, varying.display())), 24);
    let out = render_with(&glowing, &volpath(100_000), 64, 3);
    for (c, (m, se)) in region_stats(&out.image.pixels, 24, on_sphere(24)).into_iter().enumerate() {
        assert!((m - 1.0).abs() <= 5.0 * se + 2e-3, "channel {c} is {m:.4} ± {se:.4}, expected 1");
    }
    // Both file names are relative to the scene file's folder.
    let dir = density.parent().unwrap().to_path_buf();
    std::fs::copy(&constant, dir.join("albedo.vol")).unwrap();
    let file = dir.join("relative.ron");
    std::fs::write(
        &file,
        r#"(
        camera: (eye: (0.5, 0.5, 2.3), look_at: (0.5, 0.5, 0.5), fovy: 32.0, width: 8, height: 8),
        materials: [(name: "boundary", type: "null", params: {})],
        media: [(name: "m", type: "grid", params: {"filename": "grid.vol", "albedo_filename": "albedo.vol"})],
        shapes: [Sphere(center: (0.5, 0.5, 0.5), radius: 0.45, material: "boundary", medium: (interior: "m"))],
        lights: [Named((type: "environment", params: {"radiance": 1.0}))],
    )"#,
    )
    .unwrap();
    let desc = caustic::scene::read_desc(&file).unwrap_or_else(|e| panic!("{e}"));
    let (relative, _) = build_scene(&desc).unwrap_or_else(|e| panic!("{e}"));
    match &relative.media[0] {
        caustic::medium::Medium::Grid(g) => assert!(g.albedo_grid.is_some()),
        m => panic!("{m:?}"),
    }
}

/// A grid turned a quarter about y renders as the grid of its density
/// turned by hand: `rotate_axis`/`rotate_degrees` turn the box about its
/// centre (+x goes to -z), with the density in it.
#[test]
fn a_rotated_grid_renders_as_its_rotated_density() {
    let f = |x: f32, y: f32, z: f32| 6.0 * x * x + 2.0 * y * (1.0 - z) + if x > 0.7 { 4.0 } else { 0.0 };
    let original = vol_file("turn-original", 8, f);
    let by_hand = vol_file("turn-by-hand", 8, move |x, y, z| f(1.0 - z, y, x));
    let medium = |file: &std::path::Path, turn: &str| {
        format!(
            r#"(name: "m", type: "grid", params: {{"filename": "{}", "sigma_t": (1.0, 2.0, 0.5), "albedo": 0.5{turn}}})"#,
            file.display()
        )
    };
    let turned = grid_sphere(&medium(&original, r#", "rotate_axis": (0.0, 1.0, 0.0), "rotate_degrees": 90.0"#), 24);
    let reference = grid_sphere(&medium(&by_hand, ""), 24);
    let (e, bound) = converges_to((&reference, &volpath(20), 64), (&turned, &volpath(20), 64));
    assert!(e <= bound, "block relMSE {e:.3e} > bound {bound:.3e}");
}

fn subsurface_sphere(material: &str, media: &str, medium: &str) -> Scene {
    scene(&format!(
        r#"(
        camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 32.0, width: 24, height: 24),
        materials: [(name: "skin", {material})],
        media: [{media}],
        shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "skin"{medium})],
        lights: [Named((type: "environment", params: {{"radiance": 1.0}}))],
    )"#
    ))
}

/// `subsurface` is exactly a dielectric over the medium its albedo
/// inversion gives, and brighter for a brighter colour.
#[test]
fn subsurface_builds_a_dielectric_over_the_inverted_medium() {
    use caustic::bxdf::{subsurface_albedo, subsurface_extinction};
    let (a, d) = ([0.8f32, 0.5, 0.2], [0.5f32, 0.25, 0.1]);
    let ss = subsurface_sphere(
        &format!(
            r#"type: "subsurface", params: {{"color": ({}, {}, {}), "radius": ({}, {}, {}), "eta": 1.3}}"#,
            a[0], a[1], a[2], d[0], d[1], d[2]
        ),
        "",
        "",
    );
    assert!(ss.has_media() && ss.interfaces.len() == 1);
    let sigma_t: Vec<f32> = (0..3).map(|c| subsurface_extinction(a[c], d[c])).collect();
    let alpha: Vec<f32> = (0..3).map(|c| subsurface_albedo(a[c])).collect();
    let explicit = subsurface_sphere(
        r#"type: "dielectric", params: {"eta": 1.3}"#,
        &format!(
            r#"(name: "inside", type: "homogeneous", params: {{"sigma_t": ({}, {}, {}), "albedo": ({}, {}, {})}})"#,
            sigma_t[0], sigma_t[1], sigma_t[2], alpha[0], alpha[1], alpha[2]
        ),
        r#", medium: (interior: "inside")"#,
    );
    let (e, bound) = converges_to((&explicit, &volpath(64), 64), (&ss, &volpath(64), 64));
    assert!(e <= bound, "block relMSE {e:.3e} > bound {bound:.3e}");
    // Brighter colours, brighter spheres.
    let mut last = 0.0;
    for c in [0.2, 0.5, 0.9] {
        let s = subsurface_sphere(&format!(r#"type: "subsurface", params: {{"color": {c}, "radius": 0.3}}"#), "", "");
        let out = render_with(&s, &volpath(256), 32, 2);
        let (m, _) = region_stats(&out.image.pixels, 24, on_sphere(24))[1];
        assert!(m > last, "colour {c}: {m} after {last}");
        last = m;
    }
}

/// `principled` with `subsurface` = 1 is a dielectric window over the
/// medium the albedo inversion gives (what `subsurface` builds): it
/// converges to the principled clear glass (spec_trans 1, white) with that
/// medium written out inside. A partial `subsurface` mixes the diffuse
/// base and the walk linearly, and a textured base colour needs a
/// `subsurface_color`.
#[test]
fn principled_subsurface_is_a_window_over_the_inverted_medium() {
    use caustic::bxdf::{subsurface_albedo, subsurface_extinction};
    let (a, d) = ([0.85f32, 0.6, 0.3], [0.4f32, 0.2, 0.1]);
    let walk = subsurface_sphere(
        &format!(
            r#"type: "principled", params: {{"base_color": ({}, {}, {}), "subsurface": 1.0, "subsurface_radius": ({}, {}, {}), "roughness": 0.3, "eta": 1.4}}"#,
            a[0], a[1], a[2], d[0], d[1], d[2]
        ),
        "",
        "",
    );
    assert!(walk.has_media() && walk.interfaces.len() == 1);
    let sigma_t: Vec<f32> = (0..3).map(|c| subsurface_extinction(a[c], d[c])).collect();
    let alpha: Vec<f32> = (0..3).map(|c| subsurface_albedo(a[c])).collect();
    let explicit = subsurface_sphere(
        r#"type: "principled", params: {"base_color": 1.0, "spec_trans": 1.0, "roughness": 0.3, "eta": 1.4}"#,
        &format!(
            r#"(name: "inside", type: "homogeneous", params: {{"sigma_t": ({}, {}, {}), "albedo": ({}, {}, {})}})"#,
            sigma_t[0], sigma_t[1], sigma_t[2], alpha[0], alpha[1], alpha[2]
        ),
        r#", medium: (interior: "inside")"#,
    );
    let (e, bound) = converges_to((&explicit, &volpath(64), 64), (&walk, &volpath(64), 64));
    assert!(e <= bound, "block relMSE {e:.3e} > bound {bound:.3e}");
    let half = subsurface_sphere(
        r#"type: "principled", params: {"base_color": (0.85, 0.6, 0.3), "subsurface": 0.5, "subsurface_radius": (0.4, 0.2, 0.1), "roughness": 0.3, "eta": 1.4}"#,
        "",
        "",
    );
    let none = subsurface_sphere(
        r#"type: "principled", params: {"base_color": (0.85, 0.6, 0.3), "subsurface": 0.0, "subsurface_radius": (0.4, 0.2, 0.1), "roughness": 0.3, "eta": 1.4}"#,
        "",
        "",
    );
    // On a convex object the image is linear in the share: the walk's
    // exit does not depend on it, so subsurface 0.5 is the mean of 0 and 1.
    let means: Vec<[(f64, f64); 3]> = [&none, &half, &walk]
        .iter()
        .map(|sc| {
            let out = render_with(sc, &volpath(64), 128, 5);
            assert_eq!(out.nonfinite, 0);
            region_stats(&out.image.pixels, 24, on_sphere(24))
        })
        .collect();
    for (c, ((&(m0, e0), &(mh, eh)), &(m1, e1))) in means[0].iter().zip(&means[1]).zip(&means[2]).enumerate() {
        let (mix, se) = (0.5 * (m0 + m1), (eh * eh + 0.25 * (e0 * e0 + e1 * e1)).sqrt());
        assert!(
            (mh - mix).abs() <= 5.0 * se,
            "channel {c}: subsurface 0.5 shows {mh:.4}, the mean of 0 and 1 is {mix:.4} ± {se:.4}"
        );
    }
    // A textured base colour leaves the medium's colour open.
    let desc = parse_ron(
        r#"(
        camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 32.0, width: 8, height: 8),
        textures: [(name: "checks", type: "checkerboard", params: {})],
        materials: [(name: "skin", type: "principled", params: {"base_color": (texture: "checks"), "subsurface": 1.0})],
        shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "skin")],
        lights: [Named((type: "environment", params: {"radiance": 1.0}))],
    )"#,
        Path::new("t.ron"),
    )
    .and_then(|f| f.into_scene(Path::new("t.ron")))
    .unwrap();
    let e = build_scene(&desc).err().expect("no subsurface_color");
    assert!(e.to_string().contains("subsurface_color"), "{e}");
}

/// The native XML tags take media as RON does: `<medium>` elements,
/// `interior`/`exterior` on shapes and `medium` on the camera; the two
/// spellings of one scene render the same image bit for bit.
#[test]
fn media_in_the_native_xml_tags_render_as_in_ron() {
    let ron = r#"(
        camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 30.0, width: 12, height: 10, medium: "fog"),
        materials: [(name: "boundary", type: "null", params: {}), (name: "glass", type: "dielectric", params: {"eta": 1.33})],
        media: [
            (name: "fog", type: "homogeneous", params: {"sigma_t": 0.05, "albedo": 0.9}),
            (name: "milk", type: "homogeneous", params: {"sigma_a": (0.1, 0.2, 0.4), "sigma_s": 3.0, "phase": "hg", "g": 0.5}),
        ],
        shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "glass", medium: (interior: "milk", exterior: "fog"))],
        lights: [Named((type: "point", params: {"position": (0.0, 2.0, 3.0), "intensity": (5.0, 5.0, 5.0)}))],
    )"#;
    let xml = r#"
        <camera type="perspective" width="12" height="10" fovy="30" medium="fog">
            <eye x="0" y="0" z="4"/> <lookat x="0" y="0" z="0"/> <up x="0" y="1" z="0"/>
        </camera>
        <material name="boundary" type="null"/>
        <material name="glass" type="dielectric"><float name="eta" value="1.33"/></material>
        <medium name="fog" type="homogeneous"><float name="sigma_t" value="0.05"/><float name="albedo" value="0.9"/></medium>
        <medium name="milk" type="homogeneous">
            <rgb name="sigma_a" value="0.1 0.2 0.4"/><float name="sigma_s" value="3"/>
            <string name="phase" value="hg"/><float name="g" value="0.5"/>
        </medium>
        <shape type="sphere" center="0 0 0" radius="1" material="glass" interior="milk" exterior="fog"/>
        <light type="point"><rgb name="position" value="0 2 3"/><rgb name="intensity" value="5 5 5"/></light>
    "#;
    let p = Path::new("tags.xml");
    let from_xml =
        caustic::scene::xml::parse_xml(xml, p).and_then(|f| f.into_scene(p)).unwrap_or_else(|e| panic!("{e}"));
    let from_xml = build_scene(&from_xml).unwrap_or_else(|e| panic!("{e}")).0;
    let from_ron = scene(ron);
    assert!(from_xml.has_media() && from_xml.camera_medium != caustic::scene::NONE);
    let a = render_with(&from_xml, &volpath(6), 8, 5);
    let b = render_with(&from_ron, &volpath(6), 8, 5);
    assert_eq!(a.film.sums(), b.film.sums(), "the XML tags and RON give different images");
    assert!(a.image.pixels.iter().any(|c| !c.is_black()));
    // A medium name that does not exist is an error naming the closest.
    let bad = xml.replace(r#"interior="milk""#, r#"interior="mlik""#);
    let desc = caustic::scene::xml::parse_xml(&bad, p).and_then(|f| f.into_scene(p)).unwrap();
    let e = build_scene(&desc).err().expect("unknown medium");
    assert!(e.to_string().contains("'milk'"), "{e}");
}
