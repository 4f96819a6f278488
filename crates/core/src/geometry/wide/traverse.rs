//! Single-ray traversal of the wide tree.
//!
//! Closest hit: a node's W boxes are tested at once; hit children are
//! pushed with their entry distance, sorted so the nearest is popped first
//! (one hit child is descended into without touching the stack), and an
//! entry whose distance is beyond the closest hit so far is dropped when
//! popped. Leaves test M triangles at once and keep the nearest lane.
//! Any hit: same descent without sorting, and the first hit ends it.
//!
//! A stack entry is `dist_bits << 32 | child_ref`: distances are >= +0,
//! so their bits order like the floats and entries sort as integers. The
//! stack holds `STACK` entries: at most W - 1 per level over at most
//! `MAX_DEPTH` levels.

use super::build::MAX_DEPTH;
use super::kernel::Kernel;
use super::leaf::{LaneHits, TriRay, NO_PRIM};
use super::node::{BoxRay, ChildRef};
use super::{Hit, WideBvhN};
use crate::math::Ray;
use std::mem::MaybeUninit;

pub(super) const STACK: usize = 7 * MAX_DEPTH + 8;

/// A fixed-size stack that is not zeroed per ray (4 KiB would be).
struct Stack {
    items: [MaybeUninit<u64>; STACK],
    len: usize,
}

impl Stack {
    #[inline(always)]
    fn new() -> Stack {
        // SAFETY: an array of MaybeUninit needs no initialisation (the
        // array-repeat form `[MaybeUninit::uninit(); N]` compiled to a
        // 4 KiB memset per ray).
        let items = unsafe { MaybeUninit::<[MaybeUninit<u64>; STACK]>::uninit().assume_init() };
        Stack { items, len: 0 }
    }

    #[inline(always)]
    fn push(&mut self, v: u64) {
        // Panics (never overflows) if the depth bound were wrong.
        self.items[self.len] = MaybeUninit::new(v);
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u64> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every index below len was written by push.
        Some(unsafe { self.items[self.len].assume_init() })
    }

    /// Sorts the entries from `base` up in decreasing order, so the
    /// smallest (nearest) is on top.
    #[inline(always)]
    fn sort_top(&mut self, base: usize) {
        for a in base + 1..self.len {
            // SAFETY: indices below len were written by push.
            let x = unsafe { self.items[a].assume_init() };
            let mut b = a;
            while b > base && unsafe { self.items[b - 1].assume_init() } < x {
                self.items[b] = self.items[b - 1];
                b -= 1;
            }
            self.items[b] = MaybeUninit::new(x);
        }
    }
}

/// Asks for every cache line of a child that will be visited later (a
/// node, or a leaf's first group), so that the loads of several children
/// overlap instead of each waiting for memory in turn.
#[inline(always)]
pub(super) fn prefetch<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, c: ChildRef) {
    if !PREFETCH {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let (p, bytes) = if c.is_leaf() {
            (bvh.groups.as_ptr().wrapping_add(c.groups().0) as *const i8, size_of::<super::leaf::TriGroup<M>>())
        } else {
            (bvh.nodes.as_ptr().wrapping_add(c.0 as usize) as *const i8, size_of::<super::node::Node<W>>())
        };
        for off in (0..bytes).step_by(64) {
            // SAFETY: a prefetch never faults, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (bvh, c);
}

const PREFETCH: bool = true;

#[inline(always)]
fn entry(dist: f32, child: u32) -> u64 {
    ((dist.to_bits() as u64) << 32) | child as u64
}

#[inline(always)]
fn entry_dist(e: u64) -> f32 {
    f32::from_bits((e >> 32) as u32)
}

/// A ray the box test can trust. With a NaN or infinite origin or
/// direction component, every slab of an axis can be NaN (0 * inf, inf -
/// inf), and a ray whose three slabs are NaN overlaps every box, even an
/// empty slot's (min +inf, max -inf), whose child word is not a node or a
/// leaf. Such a ray cannot hit a triangle either (the watertight test
/// needs a finite determinant and t), so it is answered as a miss before
/// traversal.
#[inline(always)]
pub(super) fn traceable(ray: &Ray) -> bool {
    ray.o.is_finite() && ray.d.is_finite()
}

#[inline(always)]
pub(super) fn closest<K: Kernel, const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray, k: K) -> Option<Hit> {
    if bvh.nodes.is_empty() || !traceable(ray) {
        return None;
    }
    let (t, best) = closest_from(bvh, ray, k, ChildRef::node(0), ray.t_max, None);
    best.map(|(prim, b1, b2)| Hit { prim, t, b1, b2 })
}

/// Closest hit below `start` with t in (0, t_max); returns the new t_max
/// and (prim, b1, b2) of the hit, or `best` unchanged if nothing is closer.
/// The ray must be [`traceable`].
#[inline(always)]
pub(super) fn closest_from<K: Kernel, const W: usize, const M: usize>(
    bvh: &WideBvhN<W, M>,
    ray: &Ray,
    k: K,
    start: ChildRef,
    t_max: f32,
    best: Option<(u32, f32, f32)>,
) -> (f32, Option<(u32, f32, f32)>) {
    debug_assert!(W <= 8, "STACK is sized for W <= 8");
    let br = BoxRay::new(ray.o, ray.d);
    // The triangle shear is set up at the first leaf: most rays that miss
    // everything never reach one.
    let mut tr: Option<TriRay> = None;
    let mut t_max = t_max;
    let mut best = best;
    let mut stack = Stack::new();
    let mut dist = [0.0f32; W];
    let mut lanes = LaneHits::<M>::new();
    let mut cur = start;
    loop {
        if !cur.is_leaf() {
            let node = &bvh.nodes[cur.0 as usize];
            let mut mask = k.boxes(node, &br, t_max, &mut dist);
            if mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    cur = node.child(i);
                    continue;
                }
                let base = stack.len;
                stack.push(entry(dist[i], node.child[i]));
                prefetch(bvh, node.child(i));
                while mask != 0 {
                    let j = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    stack.push(entry(dist[j], node.child[j]));
                    prefetch(bvh, node.child(j));
                }
                stack.sort_top(base);
                cur = ChildRef(stack.pop().unwrap() as u32);
                continue;
            }
        } else {
            let (first, count) = cur.groups();
            let tr = tr.get_or_insert_with(|| TriRay::new(ray.o, ray.d));
            for g in &bvh.groups[first..first + count] {
                let mut m = k.tris(g, tr, t_max, &mut lanes);
                if m != 0 {
                    let mut bi = m.trailing_zeros() as usize;
                    m &= m - 1;
                    while m != 0 {
                        let j = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if lanes.t[j] < lanes.t[bi] {
                            bi = j;
                        }
                    }
                    t_max = lanes.t[bi];
                    best = Some((g.prim[bi], lanes.b1[bi], lanes.b2[bi]));
                }
            }
        }
        loop {
            let Some(e) = stack.pop() else {
                return (t_max, best);
            };
            if entry_dist(e) <= t_max {
                cur = ChildRef(e as u32);
                break;
            }
        }
    }
}

#[inline(always)]
pub(super) fn occluded<K: Kernel, const W: usize, const M: usize>(
    bvh: &WideBvhN<W, M>,
    ray: &Ray,
    skip: u32,
    k: K,
) -> bool {
    !bvh.nodes.is_empty() && traceable(ray) && occluded_from(bvh, ray, skip, k, ChildRef::node(0))
}

/// Any hit below `start` (of a [`traceable`] ray), other than on the
/// triangle `skip` (`NO_PRIM`: none).
#[inline(always)]
pub(super) fn occluded_from<K: Kernel, const W: usize, const M: usize>(
    bvh: &WideBvhN<W, M>,
    ray: &Ray,
    skip: u32,
    k: K,
    start: ChildRef,
) -> bool {
    let br = BoxRay::new(ray.o, ray.d);
    let mut tr: Option<TriRay> = None;
    let t_max = ray.t_max;
    let mut stack = Stack::new();
    let mut dist = [0.0f32; W];
    let mut lanes = LaneHits::<M>::new();
    let mut cur = start;
    loop {
        if !cur.is_leaf() {
            let node = &bvh.nodes[cur.0 as usize];
            let mut mask = k.boxes(node, &br, t_max, &mut dist);
            if mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                while mask != 0 {
                    let j = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    stack.push(node.child[j] as u64);
                    prefetch(bvh, node.child(j));
                }
                cur = node.child(i);
                continue;
            }
        } else {
            let (first, count) = cur.groups();
            let tr = tr.get_or_insert_with(|| TriRay::new(ray.o, ray.d));
            for g in &bvh.groups[first..first + count] {
                let mut hits = k.tris(g, tr, t_max, &mut lanes);
                if hits != 0 && skip != NO_PRIM {
                    for (i, &p) in g.prim.iter().enumerate() {
                        if p == skip {
                            hits &= !(1 << i);
                        }
                    }
                }
                if hits != 0 {
                    return true;
                }
            }
        }
        match stack.pop() {
            Some(e) => cur = ChildRef(e as u32),
            None => return false,
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use super::super::kernel::{Avx2, Sse2};
    use super::super::{Hit, WideBvhN};
    use crate::math::Ray;

    /// # Safety
    /// The CPU must support AVX2, BMI1 and POPCNT (`Isa::detect` checks).
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub unsafe fn closest_avx2<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray) -> Option<Hit> {
        super::closest(bvh, ray, Avx2::assume())
    }

    /// # Safety
    /// As [`closest_avx2`].
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub unsafe fn occluded_avx2<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray, skip: u32) -> bool {
        super::occluded(bvh, ray, skip, Avx2::assume())
    }

    /// The AVX2 kernels again, compiled with AVX-512 F/VL/BW/DQ enabled:
    /// the same operations (so the same bits), in EVEX encodings with 32
    /// vector registers and mask-register compares.
    ///
    /// # Safety
    /// The CPU must support AVX2, BMI1, POPCNT and those AVX-512 subsets
    /// (`Isa::detect` checks).
    #[target_feature(enable = "avx2,bmi1,popcnt,avx512f,avx512vl,avx512bw,avx512dq")]
    pub unsafe fn closest_avx512<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray) -> Option<Hit> {
        super::closest(bvh, ray, Avx2::assume())
    }

    /// # Safety
    /// As [`closest_avx512`].
    #[target_feature(enable = "avx2,bmi1,popcnt,avx512f,avx512vl,avx512bw,avx512dq")]
    pub unsafe fn occluded_avx512<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray, skip: u32) -> bool {
        super::occluded(bvh, ray, skip, Avx2::assume())
    }

    pub fn closest_sse2<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray) -> Option<Hit> {
        super::closest(bvh, ray, Sse2)
    }

    pub fn occluded_sse2<const W: usize, const M: usize>(bvh: &WideBvhN<W, M>, ray: &Ray, skip: u32) -> bool {
        super::occluded(bvh, ray, skip, Sse2)
    }
}
