//! Bounding volume hierarchy over triangles: binned SAH build (Wald 2007),
//! subtrees built in parallel with rayon, stored flat in depth-first order
//! (the left child follows its parent; the node stores the right child's
//! index), triangles copied into leaf order so a leaf reads contiguous memory.
//!
//! The renderer's BVH until the wide tree (`wide/`) replaced it; kept,
//! unchanged, for the benches and tests that compare the two
//! ([`super::BinaryBvh`]).

use super::aabb::Aabb;
use super::triangle::{intersect_triangle_a, RayPrecomp, TriHit};
use crate::math::Ray;
use glam::{Vec3, Vec3A};

const BINS: usize = 16;
const MAX_LEAF: usize = 4;
/// Cost of one node visit relative to one triangle test.
const TRAVERSAL_COST: f32 = 1.0;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_MIN: usize = 4096;
/// Depth after which splits are by count: keeps every tree under 64 levels
/// (40 + log2 of 2^24 triangles), the size of the traversal stack.
const MAX_SAH_DEPTH: usize = 40;

#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node {
    min: [f32; 3],
    /// Leaf: first primitive. Interior: index of the right child.
    offset: u32,
    max: [f32; 3],
    /// 0 for interior nodes.
    count: u16,
    /// Split axis of an interior node (for front-to-back order).
    axis: u16,
}

/// The closest hit: the triangle's index in the order the BVH was built from
/// (not leaf order), its distance and barycentrics.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub prim: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct BvhStats {
    pub nodes: usize,
    pub leaves: usize,
    pub max_depth: usize,
    pub sah_cost: f32,
}

pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangles in leaf order, 16-byte aligned for SIMD loads.
    tris: Vec<[Vec3A; 3]>,
    /// Leaf order -> original primitive index.
    prim_ids: Vec<u32>,
    bounds: Aabb,
}

struct BuildPrim {
    bounds: Aabb,
    centroid: Vec3,
}

impl Bvh {
    /// Builds over `tris`; hits report indices into this slice.
    pub fn build(tris: &[[Vec3; 3]]) -> Bvh {
        let prims: Vec<BuildPrim> = tris
            .iter()
            .map(|t| {
                let b = Aabb::from_points(t);
                BuildPrim { bounds: b, centroid: b.center() }
            })
            .collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
        let nodes = if tris.is_empty() { Vec::new() } else { build_subtree(&prims, &mut order, 0, 0) };
        let tris_sorted = order.iter().map(|&i| tris[i as usize].map(Vec3A::from)).collect();
        Bvh { nodes, tris: tris_sorted, prim_ids: order, bounds }
    }

    /// The same tree over moved triangles (`tris` in the order `build` was
    /// given, same count): leaf triangles are replaced and every box is
    /// recomputed bottom-up. For small moves (a light nudged off a wall on
    /// reload) the tree stays as good as a rebuild, at a fraction of its
    /// cost.
    pub fn refit(&self, tris: &[[Vec3; 3]]) -> Bvh {
        assert_eq!(tris.len(), self.prim_ids.len(), "refit needs the triangles the tree was built over");
        let tris_sorted: Vec<[Vec3A; 3]> = self.prim_ids.iter().map(|&i| tris[i as usize].map(Vec3A::from)).collect();
        let mut nodes = self.nodes.clone();
        // Children follow their parent in depth-first order, so a reverse
        // sweep sees both children of a node before the node.
        for i in (0..nodes.len()).rev() {
            let n = nodes[i];
            let b = if n.count > 0 {
                let leaf = &tris_sorted[n.offset as usize..n.offset as usize + n.count as usize];
                leaf.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p.into()))
            } else {
                let (l, r) = (&nodes[i + 1], &nodes[n.offset as usize]);
                Aabb { min: l.min.into(), max: l.max.into() }.union(Aabb { min: r.min.into(), max: r.max.into() })
            };
            nodes[i].min = b.min.into();
            nodes[i].max = b.max.into();
        }
        let bounds = tris.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p));
        Bvh { nodes, tris: tris_sorted, prim_ids: self.prim_ids.clone(), bounds }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn len(&self) -> usize {
        self.tris.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    pub fn stats(&self) -> BvhStats {
        let mut s = BvhStats { nodes: self.nodes.len(), ..Default::default() };
        if self.nodes.is_empty() {
            return s;
        }
        let root_area = self.bounds.half_area().max(1e-30);
        let mut stack = vec![(0usize, 1usize)];
        let mut cost = 0.0;
        while let Some((i, depth)) = stack.pop() {
            let n = &self.nodes[i];
            let area = Aabb { min: n.min.into(), max: n.max.into() }.half_area() / root_area;
            s.max_depth = s.max_depth.max(depth);
            if n.count > 0 {
                s.leaves += 1;
                cost += area * n.count as f32;
            } else {
                cost += area * TRAVERSAL_COST;
                stack.push((i + 1, depth + 1));
                stack.push((n.offset as usize, depth + 1));
            }
        }
        s.sah_cost = cost;
        s
    }

    /// Closest hit with t in (0, ray.t_max).
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let pre = RayPrecomp::new(ray.o, ray.d);
        let (o, inv_d) = (Vec3A::from(ray.o), Vec3A::from(ray.d.recip()));
        let mut t_max = ray.t_max;
        let mut best: Option<(u32, TriHit)> = None;
        // Pending subtrees with their entry distance, so a subtree behind
        // the closest hit so far is skipped without touching its node.
        let mut stack = [(0u32, 0.0f32); 64];
        let mut sp = 0usize;
        let t_root = slab(&self.nodes[0], o, inv_d, t_max)?;
        let mut cur = (0u32, t_root);
        loop {
            if cur.1 <= t_max {
                let node = &self.nodes[cur.0 as usize];
                if node.count > 0 {
                    let first = node.offset as usize;
                    for i in first..first + node.count as usize {
                        if let Some(h) = intersect_triangle_a(&pre, &self.tris[i], t_max) {
                            t_max = h.t;
                            best = Some((i as u32, h));
                        }
                    }
                } else {
                    let (l, r) = (cur.0 + 1, node.offset);
                    let tl = slab(&self.nodes[l as usize], o, inv_d, t_max);
                    let tr = slab(&self.nodes[r as usize], o, inv_d, t_max);
                    match (tl, tr) {
                        (Some(a), Some(b)) => {
                            let (near, far) = if a <= b { ((l, a), (r, b)) } else { ((r, b), (l, a)) };
                            stack[sp] = far;
                            sp += 1;
                            cur = near;
                            continue;
                        }
                        (Some(a), None) => {
                            cur = (l, a);
                            continue;
                        }
                        (None, Some(b)) => {
                            cur = (r, b);
                            continue;
                        }
                        (None, None) => {}
                    }
                }
            }
            if sp == 0 {
                break;
            }
            sp -= 1;
            cur = stack[sp];
        }
        best.map(|(i, h)| Hit { prim: self.prim_ids[i as usize], t: h.t, b1: h.b1, b2: h.b2 })
    }

    /// Any hit with t in (0, ray.t_max): shadow rays stop at the first one.
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let pre = RayPrecomp::new(ray.o, ray.d);
        let (o, inv_d) = (Vec3A::from(ray.o), Vec3A::from(ray.d.recip()));
        let t_max = ray.t_max;
        if slab(&self.nodes[0], o, inv_d, t_max).is_none() {
            return false;
        }
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut idx = 0usize;
        loop {
            let node = &self.nodes[idx];
            if node.count > 0 {
                let first = node.offset as usize;
                for i in first..first + node.count as usize {
                    if intersect_triangle_a(&pre, &self.tris[i], t_max).is_some() {
                        return true;
                    }
                }
            } else {
                let (l, r) = (idx + 1, node.offset as usize);
                let hl = slab(&self.nodes[l], o, inv_d, t_max).is_some();
                let hr = slab(&self.nodes[r], o, inv_d, t_max).is_some();
                match (hl, hr) {
                    (true, true) => {
                        stack[sp] = r as u32;
                        sp += 1;
                        idx = l;
                        continue;
                    }
                    (true, false) => {
                        idx = l;
                        continue;
                    }
                    (false, true) => {
                        idx = r;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if sp == 0 {
                return false;
            }
            sp -= 1;
            idx = stack[sp] as usize;
        }
    }
}

/// Ray-box slab test: the entry distance when the ray overlaps the box
/// within (0, t_max). The far distance is scaled by 1 + 2 gamma(3)
/// (pbrt-v4) so that rounding never culls a box the ray grazes.
#[inline(always)]
fn slab(n: &Node, o: Vec3A, inv_d: Vec3A, t_max: f32) -> Option<f32> {
    let t0 = (Vec3A::from(n.min) - o) * inv_d;
    let t1 = (Vec3A::from(n.max) - o) * inv_d;
    let t_near = t0.min(t1).max_element().max(0.0);
    let t_far = t0.max(t1).min_element().min(t_max) * (1.0 + 2.0 * gamma(3));
    // NaN (0 * inf on a slab plane) compares false: counted as overlap.
    if t_near > t_far {
        None
    } else {
        Some(t_near)
    }
}

const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5;
    (n as f32 * e) / (1.0 - n as f32 * e)
}

fn leaf(bounds: Aabb, first: usize, count: usize) -> Node {
    Node { min: bounds.min.into(), max: bounds.max.into(), offset: first as u32, count: count as u16, axis: 0 }
}

/// Builds the subtree over `order` (a window of the global order starting at
/// `base`); node offsets in the result are relative to its first node.
fn build_subtree(prims: &[BuildPrim], order: &mut [u32], base: usize, depth: usize) -> Vec<Node> {
    let n = order.len();
    let mut bounds = Aabb::EMPTY;
    let mut cbounds = Aabb::EMPTY;
    for &i in order.iter() {
        let p = &prims[i as usize];
        bounds = bounds.union(p.bounds);
        cbounds = cbounds.grow(p.centroid);
    }
    if n <= 1 {
        return vec![leaf(bounds, base, n)];
    }
    // Past MAX_SAH_DEPTH, split by count so the tree stays within the
    // traversal stack whatever the input.
    let split = if depth < MAX_SAH_DEPTH { find_split(prims, order, &cbounds, &bounds) } else { None };
    let mid = match split {
        Some((axis, bin, cost)) => {
            if n <= MAX_LEAF && cost >= n as f32 {
                return vec![leaf(bounds, base, n)];
            }
            let (lo, ext) = (cbounds.min[axis], cbounds.extent()[axis]);
            let scale = BINS as f32 / ext;
            let m = partition(order, |i| bin_of(prims[i as usize].centroid[axis], lo, scale) <= bin);
            if m == 0 || m == n {
                n / 2
            } else {
                m
            }
        }
        None => {
            // All centroids coincide (or too deep): a leaf if it fits, else split by count.
            if n <= MAX_LEAF {
                return vec![leaf(bounds, base, n)];
            }
            n / 2
        }
    };
    let axis = split.map(|s| s.0).unwrap_or(0);
    let (left_order, right_order) = order.split_at_mut(mid);
    let (left, right) = if n >= PARALLEL_MIN {
        rayon::join(
            || build_subtree(prims, left_order, base, depth + 1),
            || build_subtree(prims, right_order, base + mid, depth + 1),
        )
    } else {
        (build_subtree(prims, left_order, base, depth + 1), build_subtree(prims, right_order, base + mid, depth + 1))
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    let right_start = 1 + left.len();
    nodes.push(Node {
        min: bounds.min.into(),
        max: bounds.max.into(),
        offset: right_start as u32,
        count: 0,
        axis: axis as u16,
    });
    relocate(&mut nodes, left, 1);
    relocate(&mut nodes, right, right_start);
    nodes
}

fn relocate(out: &mut Vec<Node>, sub: Vec<Node>, shift: usize) {
    out.extend(sub.into_iter().map(|mut nd| {
        if nd.count == 0 {
            nd.offset += shift as u32;
        }
        nd
    }));
}

#[inline]
fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Best (axis, last bin of the left side, SAH cost in units of triangle
/// tests relative to the node's area) over all axes; None when the centroid
/// box is a point.
fn find_split(prims: &[BuildPrim], order: &[u32], cb: &Aabb, bounds: &Aabb) -> Option<(usize, usize, f32)> {
    let ext = cb.extent();
    let mut best: Option<(usize, usize, f32)> = None;
    let node_area = bounds.half_area().max(f32::MIN_POSITIVE);
    for axis in 0..3 {
        if !(ext[axis] > 0.0) {
            continue;
        }
        let lo = cb.min[axis];
        let scale = BINS as f32 / ext[axis];
        let mut bin_bounds = [Aabb::EMPTY; BINS];
        let mut bin_count = [0usize; BINS];
        for &i in order {
            let p = &prims[i as usize];
            let b = bin_of(p.centroid[axis], lo, scale);
            bin_bounds[b] = bin_bounds[b].union(p.bounds);
            bin_count[b] += 1;
        }
        // Sweep from the right to get suffix areas, then from the left.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        for b in (1..BINS).rev() {
            acc = acc.union(bin_bounds[b]);
            cnt += bin_count[b];
            right_area[b] = acc.half_area();
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        for b in 0..BINS - 1 {
            acc = acc.union(bin_bounds[b]);
            cnt += bin_count[b];
            if cnt == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST
                + (acc.half_area() * cnt as f32 + right_area[b + 1] * right_count[b + 1] as f32) / node_area;
            if best.is_none_or(|(_, _, c)| cost < c) {
                best = Some((axis, b, cost));
            }
        }
    }
    best
}

fn partition(order: &mut [u32], pred: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..order.len() {
        if pred(order[j]) {
            order.swap(i, j);
            i += 1;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::super::triangle::intersect_triangle;
    use super::*;
    use crate::math::Pcg32;

    fn random_soup(n: usize, seed: u64) -> Vec<[Vec3; 3]> {
        let mut r = Pcg32::new(seed, 0);
        let mut v = || Vec3::new(r.next_f32(), r.next_f32(), r.next_f32());
        (0..n)
            .map(|_| {
                let c = v() * 10.0;
                [c, c + v() - 0.5, c + v() - 0.5]
            })
            .collect()
    }

    fn brute(tris: &[[Vec3; 3]], ray: &Ray) -> Option<(u32, f32)> {
        let pre = RayPrecomp::new(ray.o, ray.d);
        let mut best: Option<(u32, f32)> = None;
        for (i, t) in tris.iter().enumerate() {
            let tm = best.map_or(ray.t_max, |b| b.1);
            if let Some(h) = intersect_triangle(&pre, t, tm) {
                best = Some((i as u32, h.t));
            }
        }
        best
    }

    #[test]
    fn closest_hit_equals_brute_force_on_random_soup() {
        let tris = random_soup(5000, 1);
        let bvh = Bvh::build(&tris);
        let mut r = Pcg32::new(2, 0);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 14.0 - 2.0;
            let d = crate::math::warp::uniform_sphere(r.next_f32(), r.next_f32());
            let ray = Ray::new(o, d);
            let a = bvh.intersect(&ray).map(|h| (h.prim, h.t));
            let b = brute(&tris, &ray);
            assert_eq!(a.map(|x| x.1), b.map(|x| x.1));
            assert_eq!(bvh.occluded(&ray), b.is_some());
            hits += a.is_some() as usize;
        }
        assert!(hits > 500, "test rays should mostly hit: {hits}");
        let s = bvh.stats();
        assert!(s.max_depth < 64 && s.leaves > 5000 / MAX_LEAF / 2);
    }

    #[test]
    fn refit_over_moved_triangles_equals_brute_force() {
        let tris = random_soup(3000, 5);
        let bvh = Bvh::build(&tris);
        // Move every third triangle, some far: the boxes must follow.
        let moved: Vec<[Vec3; 3]> = tris
            .iter()
            .enumerate()
            .map(|(i, t)| if i % 3 == 0 { t.map(|p| p + Vec3::new(0.3, -0.2, (i % 7) as f32)) } else { *t })
            .collect();
        let refit = bvh.refit(&moved);
        let mut r = Pcg32::new(9, 0);
        for _ in 0..2000 {
            let o = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 14.0 - 2.0;
            let d = crate::math::warp::uniform_sphere(r.next_f32(), r.next_f32());
            let ray = Ray::new(o, d);
            let b = brute(&moved, &ray);
            assert_eq!(refit.intersect(&ray).map(|h| h.t), b.map(|x| x.1));
            assert_eq!(refit.occluded(&ray), b.is_some());
        }
        assert_eq!(refit.bounds().max, moved.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p)).max);
    }

    #[test]
    fn empty_and_degenerate_inputs() {
        let empty = Bvh::build(&[]);
        assert!(empty.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).is_none());
        // Many triangles with identical centroids still build and hit.
        let t = [Vec3::new(-1.0, -1.0, 5.0), Vec3::new(1.0, -1.0, 5.0), Vec3::new(0.0, 1.0, 5.0)];
        let bvh = Bvh::build(&vec![t; 100]);
        assert!(bvh.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).is_some());
    }
}
