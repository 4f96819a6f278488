//! Wide node layout and the ray-versus-W-boxes test.
//!
//! | field | layout | meaning |
//! |---|---|---|
//! | `b[0..3]` | `[f32; W]` each | child box minimum x, y, z (one lane per child) |
//! | `b[3..6]` | `[f32; W]` each | child box maximum x, y, z |
//! | `child[i]` | `u32` | [`ChildRef`] encoding: interior node index, leaf, or empty |
//!
//! Empty slots hold the empty box (min = +inf, max = -inf), which every
//! ray misses without a NaN, so the test needs no separate validity mask.
//! W = 8 is 224 bytes padded to 256 (four cache lines), W = 4 is 112 bytes
//! padded to 128.
//!
//! The slab test is pbrt-v4's robust one: `(plane - o) * inv_d` (no FMA,
//! whose single rounding of `o * inv_d` would void the error bound), the far
//! distance scaled by 1 + 2 gamma(3); a NaN slab (0 * inf: origin on a
//! plane, direction parallel to it) is ignored, i.e. counted as overlap.
//! The near plane of each axis is chosen per ray from the sign of `inv_d`.

use crate::geometry::Aabb;
use crate::math::gamma;
use glam::Vec3;

/// Far-distance scale that makes the slab test conservative (pbrt-v4).
pub(super) const FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct Node<const W: usize> {
    pub b: [[f32; W]; 6],
    pub child: [u32; W],
}

/// A child slot: bit 31 set = leaf, with the first triangle group in bits
/// 0..28 and the group count minus one in bits 28..31; otherwise the index
/// of an interior node. `EMPTY` marks an unused slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct ChildRef(pub u32);

pub(super) const LEAF_BIT: u32 = 1 << 31;
pub(super) const MAX_LEAF_GROUPS: usize = 8;
pub(super) const MAX_GROUP_INDEX: usize = (1 << 28) - 1;

impl ChildRef {
    pub const EMPTY: ChildRef = ChildRef(u32::MAX);

    pub fn node(i: usize) -> ChildRef {
        assert!(i < LEAF_BIT as usize);
        ChildRef(i as u32)
    }

    pub fn leaf(first_group: usize, groups: usize) -> ChildRef {
        assert!(first_group <= MAX_GROUP_INDEX, "too many triangle groups for the leaf encoding");
        debug_assert!((1..=MAX_LEAF_GROUPS).contains(&groups));
        ChildRef(LEAF_BIT | ((groups as u32 - 1) << 28) | first_group as u32)
    }

    #[inline(always)]
    pub fn is_leaf(self) -> bool {
        self.0 & LEAF_BIT != 0
    }

    /// (first group, group count) of a leaf.
    #[inline(always)]
    pub fn groups(self) -> (usize, usize) {
        ((self.0 & MAX_GROUP_INDEX as u32) as usize, ((self.0 >> 28) & 7) as usize + 1)
    }
}

impl<const W: usize> Node<W> {
    pub fn empty() -> Node<W> {
        let mut b = [[f32::INFINITY; W]; 6];
        b[3] = [f32::NEG_INFINITY; W];
        b[4] = [f32::NEG_INFINITY; W];
        b[5] = [f32::NEG_INFINITY; W];
        Node { b, child: [ChildRef::EMPTY.0; W] }
    }

    pub fn set(&mut self, slot: usize, bounds: Aabb, child: ChildRef) {
        for a in 0..3 {
            self.b[a][slot] = bounds.min[a];
            self.b[a + 3][slot] = bounds.max[a];
        }
        self.child[slot] = child.0;
    }

    pub fn bounds(&self, slot: usize) -> Aabb {
        Aabb {
            min: Vec3::new(self.b[0][slot], self.b[1][slot], self.b[2][slot]),
            max: Vec3::new(self.b[3][slot], self.b[4][slot], self.b[5][slot]),
        }
    }

    pub fn set_bounds(&mut self, slot: usize, bounds: Aabb) {
        self.set(slot, bounds, ChildRef(self.child[slot]));
    }

    #[inline(always)]
    pub fn child(&self, slot: usize) -> ChildRef {
        ChildRef(self.child[slot])
    }

    /// Union of all child boxes.
    pub fn union(&self) -> Aabb {
        (0..W).filter(|&i| self.child(i) != ChildRef::EMPTY).fold(Aabb::EMPTY, |b, i| b.union(self.bounds(i)))
    }
}

/// Per-ray data of the box test.
#[derive(Clone, Copy, Debug)]
pub(super) struct BoxRay {
    pub o: [f32; 3],
    pub inv_d: [f32; 3],
    /// Row of `Node::b` holding the near plane of each axis; the far plane
    /// is the other row of the same axis.
    pub near: [usize; 3],
    pub far: [usize; 3],
}

impl BoxRay {
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> BoxRay {
        let inv = d.recip();
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            let neg = inv[a].is_sign_negative() as usize;
            near[a] = a + 3 * neg;
            far[a] = a + 3 * (1 - neg);
        }
        BoxRay { o: o.into(), inv_d: inv.into(), near, far }
    }
}

/// Portable box test: bit i of the result is set when the ray overlaps
/// child i within [0, t_max]; `dist[i]` is its entry distance.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(super) fn boxes_portable<const W: usize>(n: &Node<W>, r: &BoxRay, t_max: f32, dist: &mut [f32; W]) -> u32 {
    let mut mask = 0;
    for i in 0..W {
        let mut t_near = 0.0f32;
        let mut t_far = t_max;
        for a in 0..3 {
            let tn = (n.b[r.near[a]][i] - r.o[a]) * r.inv_d[a];
            let tf = (n.b[r.far[a]][i] - r.o[a]) * r.inv_d[a];
            // f32::max/min return the other operand for NaN: a NaN slab is ignored.
            t_near = t_near.max(tn);
            t_far = t_far.min(tf);
        }
        dist[i] = t_near;
        mask |= ((t_near <= t_far * FAR_SCALE) as u32) << i;
    }
    mask
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use super::{BoxRay, Node, FAR_SCALE};
    use std::arch::x86_64::*;

    /// SSE box test, four children per step. `maxps(a, b)` returns `b`
    /// when either is NaN, so the accumulators sit in the second operand
    /// and a NaN slab leaves them unchanged.
    #[inline(always)]
    pub fn boxes_sse<const W: usize>(n: &Node<W>, r: &BoxRay, t_max: f32, dist: &mut [f32; W]) -> u32 {
        debug_assert!(W.is_multiple_of(4));
        // SAFETY: SSE2 is part of x86_64; every load reads 4 floats inside
        // a row of W >= 4, W.is_multiple_of(4), at 16-byte aligned offsets (rows of
        // a 64-aligned node are multiples of 16 bytes).
        unsafe {
            let o = [_mm_set1_ps(r.o[0]), _mm_set1_ps(r.o[1]), _mm_set1_ps(r.o[2])];
            let inv = [_mm_set1_ps(r.inv_d[0]), _mm_set1_ps(r.inv_d[1]), _mm_set1_ps(r.inv_d[2])];
            let tmax = _mm_set1_ps(t_max);
            let scale = _mm_set1_ps(FAR_SCALE);
            let mut mask = 0u32;
            for c in 0..W / 4 {
                let mut t_near = _mm_setzero_ps();
                let mut t_far = tmax;
                for a in 0..3 {
                    let pn = _mm_load_ps(n.b[r.near[a]].as_ptr().add(4 * c));
                    let pf = _mm_load_ps(n.b[r.far[a]].as_ptr().add(4 * c));
                    t_near = _mm_max_ps(_mm_mul_ps(_mm_sub_ps(pn, o[a]), inv[a]), t_near);
                    t_far = _mm_min_ps(_mm_mul_ps(_mm_sub_ps(pf, o[a]), inv[a]), t_far);
                }
                _mm_storeu_ps(dist.as_mut_ptr().add(4 * c), t_near);
                let hit = _mm_cmple_ps(t_near, _mm_mul_ps(t_far, scale));
                mask |= (_mm_movemask_ps(hit) as u32) << (4 * c);
            }
            mask
        }
    }

    /// AVX box test, eight children per step (same NaN convention).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn boxes_avx<const W: usize>(n: &Node<W>, r: &BoxRay, t_max: f32, dist: &mut [f32; W]) -> u32 {
        debug_assert!(W.is_multiple_of(8));
        let o = [_mm256_set1_ps(r.o[0]), _mm256_set1_ps(r.o[1]), _mm256_set1_ps(r.o[2])];
        let inv = [_mm256_set1_ps(r.inv_d[0]), _mm256_set1_ps(r.inv_d[1]), _mm256_set1_ps(r.inv_d[2])];
        let tmax = _mm256_set1_ps(t_max);
        let scale = _mm256_set1_ps(FAR_SCALE);
        let mut mask = 0u32;
        for c in 0..W / 8 {
            let mut t_near = _mm256_setzero_ps();
            let mut t_far = tmax;
            for a in 0..3 {
                let pn = _mm256_load_ps(n.b[r.near[a]].as_ptr().add(8 * c));
                let pf = _mm256_load_ps(n.b[r.far[a]].as_ptr().add(8 * c));
                t_near = _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(pn, o[a]), inv[a]), t_near);
                t_far = _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(pf, o[a]), inv[a]), t_far);
            }
            _mm256_storeu_ps(dist.as_mut_ptr().add(8 * c), t_near);
            let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(t_near, _mm256_mul_ps(t_far, scale));
            mask |= (_mm256_movemask_ps(hit) as u32) << (8 * c);
        }
        mask
    }
}
