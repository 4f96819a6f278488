//! Packed triangle groups and the M-triangles-at-once watertight test.
//!
//! | field | layout | meaning |
//! |---|---|---|
//! | `v[k][a]` | `[f32; M]` | coordinate `a` (x, y, z) of vertex `k` (0, 1, 2), one lane per triangle |
//! | `prim[i]` | `u32` | index of lane i's triangle in the build input; `NO_PRIM` for padding |
//!
//! These are the only copy of the vertices (original vertex order, so
//! barycentrics mean what they meant in the input). Padding lanes hold NaN
//! vertices, which the test rejects (their determinant is not finite).
//! M = 4: 160 bytes a group, M = 8: 320 bytes.
//!
//! The lane test is the scalar one of `triangle.rs`, operation for
//! operation, so t, b1 and b2 agree bit for bit:
//! - the sheared x and y coordinates are the same three-term dot products
//!   as glam's `Vec3A::dot`, summed in the same order, `(x*m.x + y*m.y) +
//!   z*m.z`, never fused;
//! - the sheared z is `p[kz] * sz` alone: the other two terms of its dot
//!   product are zeros, which can only change the sign of a zero z, and a
//!   zero z only matters when the scaled t is zero, which both reject;
//! - a lane whose edge function is exactly 0 redoes all three in f64
//!   (SIMD doubles: the same IEEE products and difference);
//! - det, the sign tests against `t_max * det`, the true division by det.

use super::super::triangle::RayPrecomp;
use glam::Vec3;

pub(super) const NO_PRIM: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(super) struct TriGroup<const M: usize> {
    pub v: [[[f32; M]; 3]; 3],
    pub prim: [u32; M],
}

impl<const M: usize> TriGroup<M> {
    pub fn empty() -> TriGroup<M> {
        TriGroup { v: [[[f32::NAN; M]; 3]; 3], prim: [NO_PRIM; M] }
    }

    pub fn set(&mut self, lane: usize, prim: u32, tri: &[Vec3; 3]) {
        for (k, p) in tri.iter().enumerate() {
            for a in 0..3 {
                self.v[k][a][lane] = p[a];
            }
        }
        self.prim[lane] = prim;
    }

    pub fn triangle(&self, lane: usize) -> [Vec3; 3] {
        let v = |k: usize| Vec3::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane]);
        [v(0), v(1), v(2)]
    }
}

/// Per-ray data of the triangle test: the shear of [`RayPrecomp`], set
/// up with the same operations (so the same bits) but without its
/// indexing, which the compiler left as a call with branches.
#[derive(Clone, Copy, Debug)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(super) struct TriRay {
    pub o: [f32; 3],
    pub d: [f32; 3],
    /// Rows x and y of the shear (1 at kx or ky, the shear factor at kz, 0
    /// at the third axis).
    pub mx: [f32; 3],
    pub my: [f32; 3],
    /// The dominant axis and 1 / d[kz]: the only non-zero of the z row.
    pub kz: usize,
    pub sz: f32,
}

impl TriRay {
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> TriRay {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let d3: [f32; 3] = d.into();
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if d3[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d3[kz];
        let (sx, sy) = (-d3[kx] * sz, -d3[ky] * sz);
        let mut mx = [0.0f32; 3];
        let mut my = [0.0f32; 3];
        mx[kx] = 1.0;
        mx[kz] = sx;
        my[ky] = 1.0;
        my[kz] = sy;
        TriRay { o: o.into(), d: d3, mx, my, kz, sz }
    }
}

/// Results of one group test, per lane (valid where the mask bit is set).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(super) struct LaneHits<const M: usize> {
    pub t: [f32; M],
    pub b1: [f32; M],
    pub b2: [f32; M],
}

impl<const M: usize> LaneHits<M> {
    pub fn new() -> LaneHits<M> {
        LaneHits { t: [0.0; M], b1: [0.0; M], b2: [0.0; M] }
    }
}

/// Portable group test: the scalar test of `triangle.rs` on each lane
/// (the reference the SIMD kernels are tested against).
#[inline(always)]
pub(super) fn tris_portable<const M: usize>(g: &TriGroup<M>, r: &TriRay, t_max: f32, out: &mut LaneHits<M>) -> u32 {
    let pre = RayPrecomp::new(Vec3::from(r.o), Vec3::from(r.d));
    let mut mask = 0;
    for i in 0..M {
        let tri = g.triangle(i).map(glam::Vec3A::from);
        if let Some(h) = super::super::triangle::intersect_triangle_a(&pre, &tri, t_max) {
            out.t[i] = h.t;
            out.b1[i] = h.b1;
            out.b2[i] = h.b2;
            mask |= 1 << i;
        }
    }
    mask
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use super::{LaneHits, TriGroup, TriRay};
    use std::arch::x86_64::*;

    /// SSE group test, four lanes per step: bit i set when lane i is hit
    /// with t in (0, t_max); its t, b1, b2 are written to `out`.
    #[inline(always)]
    pub fn tris_sse<const M: usize>(g: &TriGroup<M>, r: &TriRay, t_max: f32, out: &mut LaneHits<M>) -> u32 {
        debug_assert!(M.is_multiple_of(4));
        let mut mask = 0;
        for c in 0..M / 4 {
            // SAFETY: SSE2 is part of x86_64; loads and stores stay inside
            // rows of M floats, at 16-byte aligned offsets.
            mask |= unsafe { tris_sse_chunk(g, r, t_max, out, 4 * c) } << (4 * c);
        }
        mask
    }

    /// Vertex k of lanes l..l + 4, sheared: (x, y) as glam's dot products,
    /// z as p[kz] * sz.
    #[inline(always)]
    unsafe fn shear_sse<const M: usize>(g: &TriGroup<M>, r: &TriRay, l: usize, k: usize) -> (__m128, __m128, __m128) {
        let o = [_mm_set1_ps(r.o[0]), _mm_set1_ps(r.o[1]), _mm_set1_ps(r.o[2])];
        let p0 = _mm_sub_ps(_mm_load_ps(g.v[k][0].as_ptr().add(l)), o[0]);
        let p1 = _mm_sub_ps(_mm_load_ps(g.v[k][1].as_ptr().add(l)), o[1]);
        let p2 = _mm_sub_ps(_mm_load_ps(g.v[k][2].as_ptr().add(l)), o[2]);
        let x = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(p0, _mm_set1_ps(r.mx[0])), _mm_mul_ps(p1, _mm_set1_ps(r.mx[1]))),
            _mm_mul_ps(p2, _mm_set1_ps(r.mx[2])),
        );
        let y = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(p0, _mm_set1_ps(r.my[0])), _mm_mul_ps(p1, _mm_set1_ps(r.my[1]))),
            _mm_mul_ps(p2, _mm_set1_ps(r.my[2])),
        );
        let z = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(g.v[k][r.kz].as_ptr().add(l)), o[r.kz]), _mm_set1_ps(r.sz));
        (x, y, z)
    }

    /// u, v, w of the two low lanes, in f64 as the scalar test computes them.
    #[inline(always)]
    unsafe fn edges_f64_sse(c: [__m128; 6]) -> (__m128, __m128, __m128) {
        let [ax, ay, bx, by, cx, cy] = [
            _mm_cvtps_pd(c[0]),
            _mm_cvtps_pd(c[1]),
            _mm_cvtps_pd(c[2]),
            _mm_cvtps_pd(c[3]),
            _mm_cvtps_pd(c[4]),
            _mm_cvtps_pd(c[5]),
        ];
        let u = _mm_sub_pd(_mm_mul_pd(cx, by), _mm_mul_pd(cy, bx));
        let v = _mm_sub_pd(_mm_mul_pd(ax, cy), _mm_mul_pd(ay, cx));
        let w = _mm_sub_pd(_mm_mul_pd(bx, ay), _mm_mul_pd(by, ax));
        (_mm_cvtpd_ps(u), _mm_cvtpd_ps(v), _mm_cvtpd_ps(w))
    }

    /// `new` where `mask`, else `old`.
    #[inline(always)]
    unsafe fn pick(mask: __m128, old: __m128, new: __m128) -> __m128 {
        _mm_or_ps(_mm_and_ps(mask, new), _mm_andnot_ps(mask, old))
    }

    #[inline(always)]
    unsafe fn tris_sse_chunk<const M: usize>(
        g: &TriGroup<M>,
        r: &TriRay,
        t_max: f32,
        out: &mut LaneHits<M>,
        l: usize,
    ) -> u32 {
        let zero = _mm_setzero_ps();
        let (ax, ay, az) = shear_sse(g, r, l, 0);
        let (bx, by, bz) = shear_sse(g, r, l, 1);
        let (cx, cy, cz) = shear_sse(g, r, l, 2);
        let mut u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
        let mut v = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
        let mut w = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
        let is_zero = _mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(v, zero)), _mm_cmpeq_ps(w, zero));
        if _mm_movemask_ps(is_zero) != 0 {
            // Exactly the scalar f64 products, two lanes at a time.
            let (u0, v0, w0) = edges_f64_sse([ax, ay, bx, by, cx, cy]);
            let (u1, v1, w1) = edges_f64_sse([
                _mm_movehl_ps(ax, ax),
                _mm_movehl_ps(ay, ay),
                _mm_movehl_ps(bx, bx),
                _mm_movehl_ps(by, by),
                _mm_movehl_ps(cx, cx),
                _mm_movehl_ps(cy, cy),
            ]);
            u = pick(is_zero, u, _mm_movelh_ps(u0, u1));
            v = pick(is_zero, v, _mm_movelh_ps(v0, v1));
            w = pick(is_zero, w, _mm_movelh_ps(w0, w1));
        }
        let any_neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)), _mm_cmplt_ps(w, zero));
        let any_pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)), _mm_cmpgt_ps(w, zero));
        let det = _mm_add_ps(_mm_add_ps(u, v), w);
        let abs_det = _mm_andnot_ps(_mm_set1_ps(-0.0), det);
        // 0 < |det| < inf: rejects det == 0, infinities and NaN.
        let det_ok = _mm_and_ps(_mm_cmpgt_ps(abs_det, zero), _mm_cmplt_ps(abs_det, _mm_set1_ps(f32::INFINITY)));
        let t_scaled = _mm_add_ps(_mm_add_ps(_mm_mul_ps(u, az), _mm_mul_ps(v, bz)), _mm_mul_ps(w, cz));
        let tmax = _mm_set1_ps(t_max);
        let limit = _mm_mul_ps(tmax, det);
        let neg_det = _mm_cmplt_ps(det, zero);
        let pos_det = _mm_cmpgt_ps(det, zero);
        let rej_neg = _mm_and_ps(neg_det, _mm_or_ps(_mm_cmpge_ps(t_scaled, zero), _mm_cmplt_ps(t_scaled, limit)));
        let rej_pos = _mm_and_ps(pos_det, _mm_or_ps(_mm_cmple_ps(t_scaled, zero), _mm_cmpgt_ps(t_scaled, limit)));
        let inv = _mm_div_ps(_mm_set1_ps(1.0), det);
        let t = _mm_mul_ps(t_scaled, inv);
        let t_ok = _mm_and_ps(_mm_cmpgt_ps(t, zero), _mm_cmplt_ps(t, tmax));
        let reject = _mm_or_ps(_mm_or_ps(_mm_and_ps(any_neg, any_pos), rej_neg), rej_pos);
        let hit = _mm_andnot_ps(reject, _mm_and_ps(det_ok, t_ok));
        let m = _mm_movemask_ps(hit) as u32;
        if m != 0 {
            _mm_store_ps(out.t.as_mut_ptr().add(l), t);
            _mm_store_ps(out.b1.as_mut_ptr().add(l), _mm_mul_ps(v, inv));
            _mm_store_ps(out.b2.as_mut_ptr().add(l), _mm_mul_ps(w, inv));
        }
        m
    }

    /// AVX group test, eight lanes per step (same operations as the SSE one).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn tris_avx<const M: usize>(g: &TriGroup<M>, r: &TriRay, t_max: f32, out: &mut LaneHits<M>) -> u32 {
        debug_assert!(M.is_multiple_of(8));
        let mut mask = 0;
        for c in 0..M / 8 {
            mask |= tris_avx_chunk(g, r, t_max, out, 8 * c) << (8 * c);
        }
        mask
    }

    #[inline(always)]
    unsafe fn shear_avx<const M: usize>(g: &TriGroup<M>, r: &TriRay, l: usize, k: usize) -> (__m256, __m256, __m256) {
        let o = [_mm256_set1_ps(r.o[0]), _mm256_set1_ps(r.o[1]), _mm256_set1_ps(r.o[2])];
        let p0 = _mm256_sub_ps(_mm256_load_ps(g.v[k][0].as_ptr().add(l)), o[0]);
        let p1 = _mm256_sub_ps(_mm256_load_ps(g.v[k][1].as_ptr().add(l)), o[1]);
        let p2 = _mm256_sub_ps(_mm256_load_ps(g.v[k][2].as_ptr().add(l)), o[2]);
        let x = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(p0, _mm256_set1_ps(r.mx[0])), _mm256_mul_ps(p1, _mm256_set1_ps(r.mx[1]))),
            _mm256_mul_ps(p2, _mm256_set1_ps(r.mx[2])),
        );
        let y = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(p0, _mm256_set1_ps(r.my[0])), _mm256_mul_ps(p1, _mm256_set1_ps(r.my[1]))),
            _mm256_mul_ps(p2, _mm256_set1_ps(r.my[2])),
        );
        let z =
            _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(g.v[k][r.kz].as_ptr().add(l)), o[r.kz]), _mm256_set1_ps(r.sz));
        (x, y, z)
    }

    #[inline(always)]
    unsafe fn tris_avx_chunk<const M: usize>(
        g: &TriGroup<M>,
        r: &TriRay,
        t_max: f32,
        out: &mut LaneHits<M>,
        l: usize,
    ) -> u32 {
        let a = shear_avx(g, r, l, 0);
        let b = shear_avx(g, r, l, 1);
        let c = shear_avx(g, r, l, 2);
        let h = sheared_avx(a, b, c, _mm256_set1_ps(t_max));
        if h.mask != 0 {
            _mm256_store_ps(out.t.as_mut_ptr().add(l), h.t);
            _mm256_store_ps(out.b1.as_mut_ptr().add(l), h.b1);
            _mm256_store_ps(out.b2.as_mut_ptr().add(l), h.b2);
        }
        h.mask
    }

    /// u, v, w of four lanes from (ax, ay, bx, by, cx, cy), in f64 as the
    /// scalar test computes them.
    #[inline(always)]
    unsafe fn edges_f64_avx(c: [__m128; 6]) -> (__m128, __m128, __m128) {
        let [ax, ay, bx, by, cx, cy] = [
            _mm256_cvtps_pd(c[0]),
            _mm256_cvtps_pd(c[1]),
            _mm256_cvtps_pd(c[2]),
            _mm256_cvtps_pd(c[3]),
            _mm256_cvtps_pd(c[4]),
            _mm256_cvtps_pd(c[5]),
        ];
        let u = _mm256_sub_pd(_mm256_mul_pd(cx, by), _mm256_mul_pd(cy, bx));
        let v = _mm256_sub_pd(_mm256_mul_pd(ax, cy), _mm256_mul_pd(ay, cx));
        let w = _mm256_sub_pd(_mm256_mul_pd(bx, ay), _mm256_mul_pd(by, ax));
        (_mm256_cvtpd_ps(u), _mm256_cvtpd_ps(v), _mm256_cvtpd_ps(w))
    }

    #[inline(always)]
    unsafe fn join(a: __m128, b: __m128) -> __m256 {
        _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(a), b)
    }

    /// Eight lanes of the test after the shear (also used by the packet
    /// kernel, where lanes are rays instead of triangles).
    pub struct LaneHit8 {
        pub mask: u32,
        pub hit: __m256,
        pub t: __m256,
        pub b1: __m256,
        pub b2: __m256,
    }

    /// Edge functions, f64 redo where one is 0, sign and distance tests,
    /// for sheared vertices a, b, c (x, y, z) and per-lane t_max.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn sheared_avx(
        (ax, ay, az): (__m256, __m256, __m256),
        (bx, by, bz): (__m256, __m256, __m256),
        (cx, cy, cz): (__m256, __m256, __m256),
        tmax: __m256,
    ) -> LaneHit8 {
        let zero = _mm256_setzero_ps();
        let mut u = _mm256_sub_ps(_mm256_mul_ps(cx, by), _mm256_mul_ps(cy, bx));
        let mut v = _mm256_sub_ps(_mm256_mul_ps(ax, cy), _mm256_mul_ps(ay, cx));
        let mut w = _mm256_sub_ps(_mm256_mul_ps(bx, ay), _mm256_mul_ps(by, ax));
        let is_zero = _mm256_or_ps(
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(u, zero), _mm256_cmp_ps::<_CMP_EQ_OQ>(v, zero)),
            _mm256_cmp_ps::<_CMP_EQ_OQ>(w, zero),
        );
        if _mm256_movemask_ps(is_zero) != 0 {
            // Exactly the scalar f64 products, four lanes at a time.
            let (u0, v0, w0) = edges_f64_avx([
                _mm256_castps256_ps128(ax),
                _mm256_castps256_ps128(ay),
                _mm256_castps256_ps128(bx),
                _mm256_castps256_ps128(by),
                _mm256_castps256_ps128(cx),
                _mm256_castps256_ps128(cy),
            ]);
            let (u1, v1, w1) = edges_f64_avx([
                _mm256_extractf128_ps::<1>(ax),
                _mm256_extractf128_ps::<1>(ay),
                _mm256_extractf128_ps::<1>(bx),
                _mm256_extractf128_ps::<1>(by),
                _mm256_extractf128_ps::<1>(cx),
                _mm256_extractf128_ps::<1>(cy),
            ]);
            u = _mm256_blendv_ps(u, join(u0, u1), is_zero);
            v = _mm256_blendv_ps(v, join(v0, v1), is_zero);
            w = _mm256_blendv_ps(w, join(w0, w1), is_zero);
        }
        let any_neg = _mm256_or_ps(
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(u, zero), _mm256_cmp_ps::<_CMP_LT_OQ>(v, zero)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(w, zero),
        );
        let any_pos = _mm256_or_ps(
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(u, zero), _mm256_cmp_ps::<_CMP_GT_OQ>(v, zero)),
            _mm256_cmp_ps::<_CMP_GT_OQ>(w, zero),
        );
        let det = _mm256_add_ps(_mm256_add_ps(u, v), w);
        let abs_det = _mm256_andnot_ps(_mm256_set1_ps(-0.0), det);
        // 0 < |det| < inf: rejects det == 0, infinities and NaN.
        let det_ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(abs_det, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs_det, _mm256_set1_ps(f32::INFINITY)),
        );
        let t_scaled = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(u, az), _mm256_mul_ps(v, bz)), _mm256_mul_ps(w, cz));
        let limit = _mm256_mul_ps(tmax, det);
        let rej_neg = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(det, zero),
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(t_scaled, zero), _mm256_cmp_ps::<_CMP_LT_OQ>(t_scaled, limit)),
        );
        let rej_pos = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(det, zero),
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_scaled, zero), _mm256_cmp_ps::<_CMP_GT_OQ>(t_scaled, limit)),
        );
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), det);
        let t = _mm256_mul_ps(t_scaled, inv);
        let t_ok = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(t, zero), _mm256_cmp_ps::<_CMP_LT_OQ>(t, tmax));
        let reject = _mm256_or_ps(_mm256_or_ps(_mm256_and_ps(any_neg, any_pos), rej_neg), rej_pos);
        let hit = _mm256_andnot_ps(reject, _mm256_and_ps(det_ok, t_ok));
        LaneHit8 { mask: _mm256_movemask_ps(hit) as u32, hit, t, b1: _mm256_mul_ps(v, inv), b2: _mm256_mul_ps(w, inv) }
    }
}
