//! The wide BVH against brute force, for every node / leaf width the type
//! allows and every instruction set the CPU runs: random soups, the
//! staircase with the benchmark's ray sets, huge and tiny coordinates,
//! degenerate input, refit, and the 8-ray packet path against single rays.
//! (The SIMD kernels' bit-for-bit agreement with the scalar triangle test
//! is a unit test in `crates/core/src/geometry/wide/tests.rs`; rays
//! through shared edges are in `tests/geometry.rs`.)

mod common;

use caustic::bench::raybench::{brute_closest, mesh, sets};
use caustic::geometry::{intersect_triangle, wide, Aabb, Bvh, Isa, RayPrecomp, WideBvhN};
use caustic::math::{warp, Pcg32, Ray, Vec3};

fn random_soup(n: usize, seed: u64, scale: f32) -> Vec<[Vec3; 3]> {
    let mut r = Pcg32::new(seed, 0);
    let mut v = || Vec3::new(r.next_f32(), r.next_f32(), r.next_f32());
    (0..n)
        .map(|_| {
            let c = v() * 10.0;
            [c, c + v() - 0.5, c + v() - 0.5].map(|p| p * scale)
        })
        .collect()
}

/// Rays from around the soup's box, 30 % of them with a finite t_max.
fn random_rays(n: usize, seed: u64, scale: f32) -> Vec<Ray> {
    let mut r = Pcg32::new(seed, 0);
    (0..n)
        .map(|_| {
            let o = (Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 14.0 - 2.0) * scale;
            let d = warp::uniform_sphere(r.next_f32(), r.next_f32());
            let t_max = if r.next_f32() < 0.3 { r.next_f32() * 8.0 * scale } else { f32::INFINITY };
            Ray { o, d, t_max }
        })
        .collect()
}

fn bounds_of(tris: &[[Vec3; 3]]) -> Aabb {
    tris.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p))
}

/// The scalar test of the reported triangle gives the reported t, b1, b2
/// bit for bit.
fn assert_real_hit(tris: &[[Vec3; 3]], ray: &Ray, h: &caustic::geometry::Hit) {
    let s = intersect_triangle(&RayPrecomp::new(ray.o, ray.d), &tris[h.prim as usize], ray.t_max)
        .unwrap_or_else(|| panic!("reported triangle {} is not hit by {ray:?}", h.prim));
    assert_eq!((h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()), (s.t.to_bits(), s.b1.to_bits(), s.b2.to_bits()));
}

/// One configuration on every instruction set: the closest t equals brute
/// force, the reported triangle really is hit there, any-hit agrees.
fn check<const W: usize, const M: usize>(tris: &[[Vec3; 3]], rays: &[Ray], expect: &[Option<(u32, f32)>]) {
    let base = WideBvhN::<W, M>::build(tris);
    let s = base.stats();
    assert!(s.max_depth <= wide::MAX_DEPTH, "depth {}", s.max_depth);
    for isa in Isa::available() {
        let bvh = base.clone().with_isa(isa);
        for (ray, want) in rays.iter().zip(expect) {
            let got = bvh.intersect(ray);
            assert_eq!(got.map(|h| h.t), want.map(|w| w.1), "W{W} M{M} {isa:?} closest t, ray {ray:?}");
            if let Some(h) = got {
                assert_real_hit(tris, ray, &h);
            }
            assert_eq!(bvh.occluded(ray), want.is_some(), "W{W} M{M} {isa:?} any hit, ray {ray:?}");
        }
    }
}

/// Every width pairing; returns how many rays hit.
fn check_all_configs(tris: &[[Vec3; 3]], rays: &[Ray]) -> usize {
    let expect: Vec<_> = rays.iter().map(|r| brute_closest(tris, r)).collect();
    check::<8, 4>(tris, rays, &expect);
    check::<4, 4>(tris, rays, &expect);
    check::<8, 8>(tris, rays, &expect);
    check::<4, 8>(tris, rays, &expect);
    check::<2, 1>(tris, rays, &expect);
    expect.iter().filter(|e| e.is_some()).count()
}

#[test]
fn closest_and_any_hit_equal_brute_force_on_random_soup() {
    let tris = random_soup(5000, 1, 1.0);
    let rays = random_rays(2000, 2, 1.0);
    let hits = check_all_configs(&tris, &rays);
    assert!(hits > 500, "test rays should mostly hit: {hits}");
}

#[test]
fn huge_and_tiny_coordinates_equal_brute_force() {
    // At 1e11 and 1e-11 the scaled t (a product of three coordinate
    // differences) stays in f32 range; at 1e30 and 1e-30 it overflows or
    // vanishes and the scalar test itself finds nothing: the tree must still
    // build, stay shallow and agree.
    for (scale, min_hits) in [(1e11f32, 20), (1e-11, 20), (1e30, 0), (1e-30, 0)] {
        let tris = random_soup(800, 3, scale);
        let rays = random_rays(300, 4, scale);
        let hits = check_all_configs(&tris, &rays);
        assert!(hits >= min_hits, "scale {scale}: {hits} hits");
    }
}

#[test]
fn staircase_equals_brute_force_on_the_benchmark_rays() {
    let Some(path) = common::shared("datasets/staircase/stairscase.obj") else {
        return;
    };
    let tris = mesh::obj_triangles(&path).unwrap();
    let bounds = bounds_of(&tris);
    let inc = sets::incoherent(&tris, 400, 5);
    let mut rays = sets::any_hit(&inc, bounds, 6);
    rays.extend(inc);
    rays.extend(sets::primary(bounds).into_iter().step_by(2503));
    let hits = check_all_configs(&tris, &rays);
    assert!(hits > rays.len() / 3, "{hits} of {}", rays.len());
}

#[test]
fn refit_over_moved_triangles_equals_brute_force() {
    let tris = random_soup(3000, 5, 1.0);
    let bvh = Bvh::build(&tris);
    let moved: Vec<[Vec3; 3]> = tris
        .iter()
        .enumerate()
        .map(|(i, t)| if i % 3 == 0 { t.map(|p| p + Vec3::new(0.3, -0.2, (i % 7) as f32)) } else { *t })
        .collect();
    let refit = bvh.refit(&moved);
    assert_eq!(refit.len(), moved.len());
    assert!(refit.triangles().eq(moved.iter().copied()));
    for ray in random_rays(2000, 9, 1.0) {
        let b = brute_closest(&moved, &ray);
        assert_eq!(refit.intersect(&ray).map(|h| h.t), b.map(|x| x.1));
        assert_eq!(refit.occluded(&ray), b.is_some());
    }
    assert_eq!(refit.bounds(), bounds_of(&moved));
    // The old tree still answers for the old triangles.
    assert_eq!(bvh.triangle(0), tris[0]);
}

#[test]
fn triangle_accessor_returns_the_input() {
    let tris = random_soup(1000, 8, 1.0);
    let bvh = WideBvhN::<8, 8>::build(&tris);
    for (i, t) in tris.iter().enumerate() {
        assert_eq!(bvh.triangle(i as u32), *t);
    }
    assert_eq!((bvh.len(), bvh.is_empty(), bvh.triangles().len()), (1000, false, 1000));
}

#[test]
fn empty_and_degenerate_inputs() {
    let empty = Bvh::build(&[]);
    assert!(empty.is_empty() && empty.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).is_none());
    assert!(!empty.occluded(&Ray::new(Vec3::ZERO, Vec3::Z)));
    assert_eq!(empty.stats().nodes, 0);
    // One triangle; many with identical centroids; zero-area ones.
    let t = [Vec3::new(-1.0, -1.0, 5.0), Vec3::new(1.0, -1.0, 5.0), Vec3::new(0.0, 1.0, 5.0)];
    for n in [1, 2, 100, 5000] {
        let bvh = Bvh::build(&vec![t; n]);
        let h = bvh.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).unwrap();
        assert_eq!(h.t, 5.0);
        assert!(bvh.occluded(&Ray::new(Vec3::ZERO, Vec3::Z)));
        assert!(bvh.stats().max_depth <= wide::MAX_DEPTH);
    }
    let mut soup = random_soup(500, 12, 1.0);
    soup.extend((0..200).map(|i| [Vec3::splat(i as f32 * 0.05); 3]));
    soup.extend((0..200).map(|i| [Vec3::ZERO, Vec3::X * i as f32, Vec3::X * 2.0 * i as f32]));
    // Exponentially spaced triangles: a deep, lopsided SAH tree.
    soup.extend((0..120).map(|i| {
        let x = 1.5f32.powi(i - 60);
        [Vec3::new(x, 0.0, 0.0), Vec3::new(x, 1.0, 0.0), Vec3::new(x, 0.0, 1.0)]
    }));
    let rays = random_rays(500, 13, 1.0);
    check_all_configs(&soup, &rays);
}

/// Packets against single rays: any-hit answers equal; closest hits are
/// real hits (bit-exact scalar test on the reported triangle) at the
/// single-ray distance, up to the ulp by which two coincident triangles
/// can differ depending on test order.
fn packets_agree<const W: usize, const M: usize>(tris: &[[Vec3; 3]], rays: &[Ray]) {
    let bvh = WideBvhN::<W, M>::build(tris);
    let mut many = vec![None; rays.len()];
    bvh.intersect_many(rays, &mut many);
    let mut occ = vec![false; rays.len()];
    bvh.occluded_many(rays, &mut occ);
    let mut inexact = 0;
    for ((ray, got), occ) in rays.iter().zip(&many).zip(&occ) {
        let want = bvh.intersect(ray);
        assert_eq!(*occ, bvh.occluded(ray), "W{W} M{M} any hit {ray:?}");
        assert_eq!(got.is_some(), want.is_some(), "W{W} M{M} {ray:?}");
        if let (Some(g), Some(w)) = (got, want) {
            assert_real_hit(tris, ray, g);
            assert!((g.t.to_bits() as i64 - w.t.to_bits() as i64).abs() <= 2, "{g:?} {w:?}");
            inexact += (g.t != w.t) as usize;
        }
    }
    assert!(inexact <= rays.len() / 1000, "W{W} M{M}: {inexact} closest hits off by an ulp");
}

#[test]
fn packets_agree_with_single_rays() {
    let mut scenes = vec![random_soup(5000, 31, 1.0)];
    if let Some(stairs) = common::shared("datasets/staircase/stairscase.obj") {
        scenes.push(mesh::obj_triangles(&stairs).unwrap());
    }
    scenes.push(mesh::Mesh::displaced_sphere(20_000).soup());
    for tris in &scenes {
        let bounds = bounds_of(tris);
        let primary = sets::primary(bounds);
        // Coherent camera rays (the middle rows of the image), then
        // incoherent and bounded ones; an odd count leaves a short packet.
        let mut rays: Vec<Ray> = primary[400_000..440_003].to_vec();
        let inc = sets::incoherent(tris, 20_000, 3);
        rays.extend(sets::any_hit(&inc, bounds, 4));
        rays.extend(inc);
        packets_agree::<8, 4>(tris, &rays);
        packets_agree::<4, 4>(tris, &rays);
        packets_agree::<8, 8>(tris, &rays);
    }
}

#[test]
fn non_finite_rays_miss_without_entering_empty_slots() {
    // A ray whose three slabs are all NaN overlaps every box, empty child
    // slots included (a camera 1e30 away made such rays in the stress
    // suite); every one of these must simply miss, on every path.
    let tris = random_soup(37, 41, 1.0);
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let rays = [
        Ray::new(Vec3::splat(1.0), Vec3::splat(nan)),
        Ray::new(Vec3::splat(inf), Vec3::new(0.0, 0.0, 1.0)),
        Ray::new(Vec3::new(inf, -inf, nan), Vec3::new(0.6, 0.0, 0.8)),
        Ray::new(Vec3::splat(5.0), Vec3::new(inf, 0.0, 0.0)),
        Ray::new(Vec3::splat(nan), Vec3::splat(nan)),
    ];
    for isa in Isa::available() {
        let bvh = Bvh::build(&tris).with_isa(isa);
        let s = bvh.stats();
        // Every node but the root fills one slot of its parent.
        let empty_slots = 8 * s.nodes - s.leaves - (s.nodes - 1);
        assert!(empty_slots > 0, "{s:?}");
        for r in &rays {
            assert!(bvh.intersect(r).is_none() && !bvh.occluded(r), "{isa:?} {r:?}");
        }
        // A full packet of them, and one mixed with a ray that hits.
        let mut packet = vec![rays[0]; 8];
        packet[3] = Ray::new(Vec3::new(5.0, 5.0, -20.0), Vec3::Z);
        let mut hits = vec![None; 8];
        let mut occ = vec![false; 8];
        bvh.intersect_many(&packet, &mut hits);
        bvh.occluded_many(&packet, &mut occ);
        for i in 0..8 {
            assert_eq!(hits[i].map(|h| h.t), bvh.intersect(&packet[i]).map(|h| h.t), "{isa:?} lane {i}");
            assert_eq!(occ[i], bvh.occluded(&packet[i]), "{isa:?} lane {i}");
        }
    }
}
