//! Tests of the wide tree's internals: the SIMD triangle-group kernels
//! against the scalar test, bit for bit, and the leaf groups' contents.
//! The tree against brute force (random soups, the staircase, huge and
//! tiny scales, degenerate input, refit, packets) is tested through its
//! public API in the root package's `tests/bvh.rs`, which has the
//! benchmark's meshes and ray sets; watertightness in `tests/geometry.rs`.

use super::kernel::{Kernel, Portable};
use super::leaf::{LaneHits, TriGroup, TriRay};
use super::*;
use crate::geometry::{intersect_triangle, RayPrecomp};
use crate::math::{warp, Pcg32};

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

#[test]
fn simd_group_test_agrees_with_scalar_bit_for_bit() {
    group_test_agrees::<4>();
    group_test_agrees::<8>();
}

fn group_test_agrees<const M: usize>() {
    let mut r = Pcg32::new(17, 3);
    let mut f = || r.next_f32();
    let mut checked = (0usize, 0usize);
    for case in 0..4000 {
        // Half random triangles and rays; half integer-grid triangles with
        // axis-aligned rays through grid points and edge midpoints, where
        // edge functions are exactly 0 and the f64 path runs.
        let grid = case % 2 == 1;
        let lanes = 1 + case % M;
        let mut g = TriGroup::<M>::empty();
        let mut tris = Vec::new();
        for lane in 0..lanes {
            let t = if grid {
                let q = |f: &mut dyn FnMut() -> f32| (f() * 4.0).floor();
                let c = Vec3::new(q(&mut f), q(&mut f), q(&mut f) - 2.0);
                [c, c + Vec3::new(1.0, 0.0, 0.0), c + Vec3::new(0.0, 1.0, q(&mut f) * 0.5)]
            } else {
                let c = Vec3::new(f(), f(), f());
                [c, c + Vec3::new(f(), f(), f()) - 0.5, c + Vec3::new(f(), f(), f()) - 0.5]
            };
            g.set(lane, lane as u32, &t);
            tris.push(t);
        }
        let (o, d) = if grid {
            let o = Vec3::new((f() * 8.0).floor() * 0.5, (f() * 8.0).floor() * 0.5, 5.0);
            let d = match case % 6 {
                1 => -Vec3::Z,
                3 => Vec3::new(0.0, 0.0, -1.0) + Vec3::new(0.5, 0.0, 0.0),
                _ => Vec3::new(0.0, 0.5, -1.0),
            };
            (o, d)
        } else {
            (Vec3::new(f(), f(), f()) * 3.0 - 1.0, warp::uniform_sphere(f(), f()))
        };
        let t_max = if case % 5 == 0 { 2.0 + f() * 4.0 } else { f32::INFINITY };
        let ray = TriRay::new(o, d);
        let pre = RayPrecomp::new(o, d);
        type GroupTest<'a, const M: usize> = Box<dyn Fn(&mut LaneHits<M>) -> u32 + 'a>;
        let mut kernels: Vec<(&str, GroupTest<M>)> =
            vec![("portable", Box::new(|out: &mut LaneHits<M>| Portable.tris(&g, &ray, t_max, out)))];
        #[cfg(target_arch = "x86_64")]
        {
            kernels.push(("sse2", Box::new(|out: &mut LaneHits<M>| kernel::Sse2.tris(&g, &ray, t_max, out))));
            if Isa::available().contains(&Isa::Avx2) {
                // SAFETY: the CPU runs AVX2 (checked above).
                let avx = unsafe { kernel::Avx2::assume() };
                kernels.push(("avx2", Box::new(move |out: &mut LaneHits<M>| avx.tris(&g, &ray, t_max, out))));
            }
        }
        for (name, k) in &kernels {
            let mut out = LaneHits::new();
            let mask = k(&mut out);
            for lane in 0..M {
                let want = tris.get(lane).and_then(|t| intersect_triangle(&pre, t, t_max));
                assert_eq!(mask & (1 << lane) != 0, want.is_some(), "{name} M{M} case {case} lane {lane}");
                if let Some(w) = want {
                    let got = (out.t[lane].to_bits(), out.b1[lane].to_bits(), out.b2[lane].to_bits());
                    assert_eq!(
                        got,
                        (w.t.to_bits(), w.b1.to_bits(), w.b2.to_bits()),
                        "{name} M{M} case {case} lane {lane}"
                    );
                    checked.0 += 1;
                    // On an edge or vertex: some barycentric is exactly 0.
                    checked.1 += (w.b1 == 0.0 || w.b2 == 0.0 || w.b1 + w.b2 == 1.0) as usize;
                }
            }
        }
    }
    assert!(checked.0 > 500 && checked.1 > 100, "hits compared {}, on edges {}", checked.0, checked.1);
}

#[test]
fn stats_count_every_triangle_once() {
    let tris = random_soup(10_000, 21, 1.0);
    let bvh = WideBvh::build(&tris);
    let s = bvh.stats();
    assert!(s.nodes > 10_000 / 64 && s.groups >= 10_000 / 4 && s.groups <= 10_000 / 2);
    assert!((s.fill - 10_000.0 / (s.groups * 4) as f32).abs() < 1e-6);
    assert!(s.sah_cost > 1.0 && s.sah_cost < 100.0, "{}", s.sah_cost);
    let mut seen = vec![false; tris.len()];
    for g in &bvh.groups {
        for &p in g.prim.iter().filter(|&&p| p != leaf::NO_PRIM) {
            assert!(!seen[p as usize]);
            seen[p as usize] = true;
        }
    }
    assert!(seen.iter().all(|&s| s));
}
