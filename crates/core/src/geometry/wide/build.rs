//! Binned SAH build of the binary tree that `collapse.rs` turns into wide
//! nodes (Wald 2007; block-rounded leaf counts as in Embree).
//!
//! | parameter | value | why |
//! |---|---|---|
//! | `BINS` | 32 (8 below 64 triangles) | candidate planes per axis |
//! | `TRAVERSAL_COST` | [`Config::traversal_cost`] | one wide-node visit, in units of one triangle-group test |
//! | leaf cost | groups(n) = ceil(n / M) | a leaf is tested a group of M at a time |
//! | `max_leaf` | [`Config::max_leaf`] | largest leaf, in triangles |
//! | `PARALLEL_MIN` | 4096 | smaller subtrees are built on the calling thread |
//! | `MAX_SAH_DEPTH` | 40 | deeper nodes split by count: depth <= 40 + 32 |
//!
//! No allocation per node: primitive references are partitioned in place
//! (one array of boxes, one of indices, kept in step) and nodes are written
//! into one arena sized for the worst case (2n - 1 nodes), claimed two
//! siblings at a time with an atomic counter. The tree's shape does not
//! depend on the thread schedule (only arena indices do), and the collapse
//! walks it from the root, so the wide tree is deterministic.

use crate::geometry::Aabb;
use glam::{Vec3, Vec3A};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Bins per axis; nodes below `FEW_MIN` triangles use `FEW_BINS` (the
/// sweep and the bin arrays would cost more than the triangles).
const BINS: usize = 32;
const FEW_BINS: usize = 8;
const FEW_MIN: usize = 64;
const PARALLEL_MIN: usize = 4096;
/// Depth after which splits are by count: keeps the binary tree, and so
/// the wide one, under 72 levels for any u32 count (40 + log2 2^32).
pub(super) const MAX_SAH_DEPTH: usize = 40;
pub(super) const MAX_DEPTH: usize = MAX_SAH_DEPTH + 32;

#[derive(Clone, Copy, Debug)]
pub(super) struct Config {
    /// Triangles per group (the leaf SIMD width).
    pub group: usize,
    /// Largest leaf in triangles; at most `MAX_LEAF_GROUPS * group`.
    pub max_leaf: usize,
    pub traversal_cost: f32,
}

/// A binary node: leaf when `count > 0` (triangles `first..first + count`
/// of the build order), else interior with children `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
pub(super) struct BinNode {
    pub bounds: Aabb,
    pub first: u32,
    pub count: u32,
}

/// A primitive's box; the centroid is used doubled (`lo + hi`), which
/// orders exactly like the centroid and saves a multiply.
#[derive(Clone, Copy, Debug)]
struct PrimRef {
    lo: Vec3A,
    hi: Vec3A,
}

impl PrimRef {
    #[inline(always)]
    fn centroid2(&self) -> Vec3A {
        self.lo + self.hi
    }
}

/// A range's box and the box of its doubled centroids.
#[derive(Clone, Copy, Debug)]
struct RangeInfo {
    bounds: (Vec3A, Vec3A),
    cbounds: (Vec3A, Vec3A),
}

const EMPTY_BOX: (Vec3A, Vec3A) = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));

#[inline(always)]
fn grow(b: (Vec3A, Vec3A), lo: Vec3A, hi: Vec3A) -> (Vec3A, Vec3A) {
    (b.0.min(lo), b.1.max(hi))
}

/// Half the surface area, in f64 so that neither 1e30-sized nor
/// 1e-30-sized boxes overflow or vanish in the SAH ratios.
fn half_area(b: (Vec3A, Vec3A)) -> f64 {
    let e = (b.1 - b.0).as_dvec3();
    if e.x.is_nan() || e.x < 0.0 {
        return 0.0;
    }
    e.x * e.y + e.y * e.z + e.z * e.x
}

fn to_aabb(b: (Vec3A, Vec3A)) -> Aabb {
    Aabb { min: b.0.into(), max: b.1.into() }
}

/// The binary tree: node 0 is the root; `order[i]` is the input index of
/// the i-th triangle in leaf order.
pub(super) struct BinaryTree {
    pub nodes: Vec<BinNode>,
    pub order: Vec<u32>,
}

/// Nodes written concurrently through a raw pointer: every index is
/// claimed once through `next` and written once by the claiming thread.
struct Arena {
    ptr: *mut BinNode,
    cap: usize,
    next: AtomicUsize,
}

// SAFETY: writes go to distinct indices (claimed atomically), and the
// vector is read only after every build task has joined.
unsafe impl Sync for Arena {}

impl Arena {
    fn claim(&self, n: usize) -> usize {
        let i = self.next.fetch_add(n, Ordering::Relaxed);
        assert!(i + n <= self.cap, "BVH arena overflow");
        i
    }

    fn write(&self, i: usize, node: BinNode) {
        assert!(i < self.cap);
        // SAFETY: i < cap, and index i was claimed by this task alone.
        unsafe { self.ptr.add(i).write(node) }
    }
}

struct Ctx<'a> {
    arena: &'a Arena,
    cfg: Config,
}

pub(super) fn build_binary(tris: &[[Vec3; 3]], cfg: Config) -> BinaryTree {
    use rayon::prelude::*;
    let n = tris.len();
    assert!(n < u32::MAX as usize, "at most 2^32 - 1 triangles");
    let mut refs: Vec<PrimRef> = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(Vec3A::from);
            PrimRef { lo: a.min(b).min(c), hi: a.max(b).max(c) }
        })
        .collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    if n == 0 {
        return BinaryTree { nodes: Vec::new(), order };
    }
    let info = refs
        .par_iter()
        .fold(
            || RangeInfo { bounds: EMPTY_BOX, cbounds: EMPTY_BOX },
            |acc, p| RangeInfo {
                bounds: grow(acc.bounds, p.lo, p.hi),
                cbounds: grow(acc.cbounds, p.centroid2(), p.centroid2()),
            },
        )
        .reduce(
            || RangeInfo { bounds: EMPTY_BOX, cbounds: EMPTY_BOX },
            |a, b| RangeInfo {
                bounds: grow(a.bounds, b.bounds.0, b.bounds.1),
                cbounds: grow(a.cbounds, b.cbounds.0, b.cbounds.1),
            },
        );
    let cap = 2 * n - 1;
    let mut nodes: Vec<BinNode> = Vec::with_capacity(cap);
    let arena = Arena { ptr: nodes.as_mut_ptr(), cap, next: AtomicUsize::new(1) };
    let ctx = Ctx { arena: &arena, cfg };
    build_node(&ctx, &mut refs, &mut order, 0, info, 0, 0);
    let used = arena.next.load(Ordering::Relaxed);
    // SAFETY: indices 0..used were each claimed and written exactly once
    // (the root is index 0, children are written before their parent's
    // build_node call returns), and every task has joined.
    unsafe { nodes.set_len(used) };
    BinaryTree { nodes, order }
}

#[allow(clippy::too_many_arguments)]
fn build_node(
    ctx: &Ctx,
    refs: &mut [PrimRef],
    order: &mut [u32],
    first: usize,
    info: RangeInfo,
    index: usize,
    depth: usize,
) {
    let n = refs.len();
    let cfg = ctx.cfg;
    let leaf = |count: usize| BinNode { bounds: to_aabb(info.bounds), first: first as u32, count: count as u32 };
    if n == 1 {
        ctx.arena.write(index, leaf(1));
        return;
    }
    let split = match depth < MAX_SAH_DEPTH {
        false => None,
        true if n < FEW_MIN => find_split::<FEW_BINS>(refs, &info, cfg),
        true => find_split::<BINS>(refs, &info, cfg),
    };
    let (mid, left, right) = match split {
        Some(s) => {
            let groups = n.div_ceil(cfg.group) as f32;
            if n <= cfg.max_leaf && groups <= s.cost {
                ctx.arena.write(index, leaf(n));
                return;
            }
            partition(refs, order, s)
        }
        None if n <= cfg.max_leaf => {
            ctx.arena.write(index, leaf(n));
            return;
        }
        // All centroids coincide, or the tree is too deep: split by count.
        None => {
            let mid = n / 2;
            (mid, range_info(&refs[..mid]), range_info(&refs[mid..]))
        }
    };
    let children = ctx.arena.claim(2);
    ctx.arena.write(index, BinNode { bounds: to_aabb(info.bounds), first: children as u32, count: 0 });
    let (lr, rr) = refs.split_at_mut(mid);
    let (lo, ro) = order.split_at_mut(mid);
    if n >= PARALLEL_MIN {
        rayon::join(
            || build_node(ctx, lr, lo, first, left, children, depth + 1),
            || build_node(ctx, rr, ro, first + mid, right, children + 1, depth + 1),
        );
    } else {
        build_node(ctx, lr, lo, first, left, children, depth + 1);
        build_node(ctx, rr, ro, first + mid, right, children + 1, depth + 1);
    }
}

fn range_info(refs: &[PrimRef]) -> RangeInfo {
    refs.iter().fold(RangeInfo { bounds: EMPTY_BOX, cbounds: EMPTY_BOX }, |acc, p| RangeInfo {
        bounds: grow(acc.bounds, p.lo, p.hi),
        cbounds: grow(acc.cbounds, p.centroid2(), p.centroid2()),
    })
}

#[derive(Clone, Copy, Debug)]
struct Split {
    /// The binning it was found with (the partition must bin alike).
    binner: Binner,
    axis: usize,
    /// Last bin of the left side.
    bin: usize,
    /// SAH cost in units of one group test, relative to the node's area.
    cost: f32,
    left: (Vec3A, Vec3A),
    right: (Vec3A, Vec3A),
}

/// Maps doubled centroids to `count` bins on all three axes at once.
#[derive(Clone, Copy, Debug)]
struct Binner {
    lo: Vec3A,
    scale: Vec3A,
    last: usize,
}

impl Binner {
    fn new(cb: (Vec3A, Vec3A), count: usize) -> Binner {
        let ext = cb.1 - cb.0;
        // 0.99999 keeps the top centroid in the last bin; a flat axis gets
        // scale 0 (everything in bin 0) and is skipped by the sweep.
        let s = |e: f32| {
            if e > 0.0 {
                count as f32 * 0.99999 / e
            } else {
                0.0
            }
        };
        Binner { lo: cb.0, scale: Vec3A::new(s(ext.x), s(ext.y), s(ext.z)), last: count - 1 }
    }

    #[inline(always)]
    fn bins(&self, c: Vec3A) -> [usize; 3] {
        let f = (c - self.lo) * self.scale;
        let b = |x: f32| (x as usize).min(self.last);
        [b(f.x), b(f.y), b(f.z)]
    }

    #[inline(always)]
    fn bin(&self, c: Vec3A, axis: usize) -> usize {
        (((c[axis] - self.lo[axis]) * self.scale[axis]) as usize).min(self.last)
    }
}

fn find_split<const NB: usize>(refs: &[PrimRef], info: &RangeInfo, cfg: Config) -> Option<Split> {
    let ext = info.cbounds.1 - info.cbounds.0;
    if !(ext.x > 0.0 || ext.y > 0.0 || ext.z > 0.0) {
        return None;
    }
    let binner = Binner::new(info.cbounds, NB);
    let mut bounds = [[EMPTY_BOX; NB]; 3];
    let mut counts = [[0u32; NB]; 3];
    for p in refs {
        let b = binner.bins(p.centroid2());
        for a in 0..3 {
            bounds[a][b[a]] = grow(bounds[a][b[a]], p.lo, p.hi);
            counts[a][b[a]] += 1;
        }
    }
    let node_area = half_area(info.bounds).max(f64::MIN_POSITIVE);
    let groups = |c: u32| (c as usize).div_ceil(cfg.group) as f64;
    let mut best: Option<Split> = None;
    for a in 0..3 {
        if ext[a].is_nan() || ext[a] <= 0.0 {
            continue;
        }
        // Suffix boxes and counts from the right, then sweep from the left.
        let mut right_box = [EMPTY_BOX; NB];
        let mut right_cnt = [0u32; NB];
        let (mut acc, mut cnt) = (EMPTY_BOX, 0u32);
        for b in (1..NB).rev() {
            acc = grow(acc, bounds[a][b].0, bounds[a][b].1);
            cnt += counts[a][b];
            right_box[b] = acc;
            right_cnt[b] = cnt;
        }
        let (mut acc, mut cnt) = (EMPTY_BOX, 0u32);
        for b in 0..NB - 1 {
            acc = grow(acc, bounds[a][b].0, bounds[a][b].1);
            cnt += counts[a][b];
            if cnt == 0 || right_cnt[b + 1] == 0 {
                continue;
            }
            let cost = cfg.traversal_cost
                + ((half_area(acc) * groups(cnt) + half_area(right_box[b + 1]) * groups(right_cnt[b + 1])) / node_area)
                    as f32;
            if best.is_none_or(|s| cost < s.cost) {
                best = Some(Split { binner, axis: a, bin: b, cost, left: acc, right: right_box[b + 1] });
            }
        }
    }
    best
}

/// Hoare partition of `refs` (and `order` in step) by the split; returns
/// the left count and both sides' infos (boxes from the bins, centroid
/// boxes gathered on the way).
fn partition(refs: &mut [PrimRef], order: &mut [u32], s: Split) -> (usize, RangeInfo, RangeInfo) {
    let is_left = |p: &PrimRef| s.binner.bin(p.centroid2(), s.axis) <= s.bin;
    let (mut lc, mut rc) = (EMPTY_BOX, EMPTY_BOX);
    let (mut i, mut j) = (0usize, refs.len());
    loop {
        while i < j && is_left(&refs[i]) {
            let c = refs[i].centroid2();
            lc = grow(lc, c, c);
            i += 1;
        }
        while i < j && !is_left(&refs[j - 1]) {
            let c = refs[j - 1].centroid2();
            rc = grow(rc, c, c);
            j -= 1;
        }
        if i >= j {
            break;
        }
        refs.swap(i, j - 1);
        order.swap(i, j - 1);
    }
    (i, RangeInfo { bounds: s.left, cbounds: lc }, RangeInfo { bounds: s.right, cbounds: rc })
}
