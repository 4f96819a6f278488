//! The course datasets in ../shared/datasets: each loads, renders without
//! NaN, and its BVH agrees with brute force.

mod common;

use caustic::geometry::{intersect_triangle, RayPrecomp};
use caustic::math::{warp, Pcg32, Ray, Vec3};
use common::*;

#[test]
fn every_dataset_scene_loads_and_renders_without_nan() {
    let scenes = dataset_scenes();
    if scenes.is_empty() {
        return;
    }
    assert!(scenes.len() >= 6, "expected the six course scenes, found {scenes:?}");
    for path in scenes {
        let scene = load(&path, Some((48, 36)));
        assert!(scene.stats.triangles > 0, "{}", path.display());
        assert!(scene.has_lights(), "{}: no emitters found", path.display());
        let r = render_path(&scene, 4, 1);
        assert_eq!(r.nonfinite, 0, "{}", path.display());
        assert_eq!(r.samples, 48 * 36 * 4);
        assert!(r.image.pixels.iter().all(|p| p.is_finite() && p.0.iter().all(|&c| c >= 0.0)));
        let mean = caustic::bench::metrics::mean(&r.image);
        assert!(mean > 1e-3, "{}: image is black (mean {mean})", path.display());
    }
}

#[test]
fn staircase_quirks_are_handled() {
    // stairscase.obj (misspelt) is found as the folder's only OBJ; its
    // zero-area triangles are dropped and counted.
    let Some(dir) = shared("datasets/staircase") else { return };
    let (scene, warnings) = caustic::scene::load_scene(&dir.join("staircase.xml")).unwrap();
    assert_eq!(scene.stats.dropped_degenerate, 2432);
    assert_eq!(scene.stats.triangles, 31_407 - 2432);
    assert!(warnings.iter().any(|w| w.contains("dropped 2432 triangles")), "{warnings:?}");
    // All six lights, including the misspelt 'starisLight', found triangles.
    assert!(!warnings.iter().any(|w| w.contains("no OBJ defines") || w.contains("no triangle uses")), "{warnings:?}");
}

#[test]
fn bvh_closest_hit_equals_brute_force_on_the_datasets_meshes() {
    for path in dataset_scenes() {
        let scene = load(&path, Some((32, 32)));
        let tris: Vec<[Vec3; 3]> = scene.triangles().collect();
        let b = scene.bvh().bounds();
        let mut rng = Pcg32::new(11, 0);
        let n_rays = 300;
        let mut hits = 0;
        for i in 0..n_rays {
            // Half camera rays, half random rays from inside the bounds.
            let ray = if i % 2 == 0 {
                scene.camera.generate_ray(rng.next_f32() * 32.0, rng.next_f32() * 32.0)
            } else {
                let o = b.min + (b.max - b.min) * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                Ray::new(o, warp::uniform_sphere(rng.next_f32(), rng.next_f32()))
            };
            let pre = RayPrecomp::new(ray.o, ray.d);
            let mut best = f32::INFINITY;
            for t in &tris {
                if let Some(h) = intersect_triangle(&pre, t, best) {
                    best = h.t;
                }
            }
            let got = scene.bvh().intersect(&ray).map(|h| h.t).unwrap_or(f32::INFINITY);
            assert_eq!(got, best, "{}: ray {i} {ray:?}", path.display());
            assert_eq!(scene.bvh().occluded(&ray), best.is_finite());
            hits += best.is_finite() as usize;
        }
        assert!(hits > n_rays / 2, "{}: too few hits ({hits}) to test anything", path.display());
    }
}

#[test]
fn a_light_lying_in_the_ceiling_plane_wins_over_the_ceiling() {
    // cornell-box-walls: the light quad is coplanar with the ceiling. Rays
    // from the room toward any point of the light must see the light, not
    // the ceiling (else MIS loses the BSDF half of its light).
    let Some(dir) = shared("datasets/cornell-box-walls") else { return };
    let scene = load(&dir.join("cornell-box-walls_cg24.xml"), Some((16, 16)));
    let mut rng = Pcg32::new(3, 3);
    let (mut seen, mut total) = (0, 0);
    for light in scene.lights.iter().filter_map(|l| match l {
        caustic::light::Light::Area(a) => Some(a),
        _ => None,
    }) {
        for _ in 0..500 {
            let (b1, b2) = warp::uniform_triangle(rng.next_f32(), rng.next_f32());
            let p = light.v[0] * (1.0 - b1 - b2) + light.v[1] * b1 + light.v[2] * b2;
            let o = Vec3::new(278.0 + 100.0 * (rng.next_f32() - 0.5), 200.0, 280.0 + 100.0 * (rng.next_f32() - 0.5));
            let ray = Ray::new(o, (p - o).normalize());
            let hit = scene.intersect(&ray).unwrap();
            seen += (hit.light != caustic::scene::obj::NONE) as usize;
            total += 1;
        }
    }
    assert_eq!(seen, total, "{} of {total} rays toward the light hit the ceiling", total - seen);
}

#[test]
fn a_light_clear_of_every_surface_stays_where_the_file_puts_it() {
    // cornell-box-cg21: the lamp hangs 2 cm below the ceiling. Moving it
    // (as a light in the ceiling's plane is moved) shifted its edge in the
    // image and biased the pixels along it against Mitsuba's reference.
    let Some(dir) = shared("datasets/cornell-box-cg21") else { return };
    let scene = load(&dir.join("cornell-box.xml"), Some((16, 16)));
    let mut lamps = 0;
    for light in &scene.lights {
        let caustic::light::Light::Area(a) = light else { continue };
        for (k, p) in a.v.iter().enumerate() {
            assert_eq!(p.y, 1.98, "vertex {k} of the lamp: {p}");
            let prim = a.prim.expect("an emitting triangle");
            assert_eq!(scene.bvh.triangle(prim)[k], *p, "the BVH's copy of vertex {k}");
        }
        lamps += 1;
    }
    assert_eq!(lamps, 2, "the lamp is one quad");
}
