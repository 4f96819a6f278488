//! A light BVH: choosing a light by its importance for the shading point
//! (Conty Estevez & Kulla 2018, "Importance Sampling of Many Lights with
//! Adaptive Tree Splitting"; the form is pbrt-v4's `BVHLightSampler`,
//! Pharr et al. 4th ed. §12.6.3).
//!
//! Every finite light is a leaf with [`LightBounds`]: a box, a cone
//! bounding its emission normals (axis `w`, half-angle θo), the spread of
//! emission about a normal (θe: π/2 for a diffuse emitter) and a measure of
//! its output `phi`. Interior nodes bound their children. The importance
//! of a node for a point `p` with normal `n` is `phi · cos θ' / d²` times
//! `cos θ'ᵢ`, where θ' is the smallest angle any point of the node's
//! bounding sphere could emit toward `p` at (0 past θo + θe: nothing of the
//! node reaches `p`), `d` the distance to the box's centre (no less than
//! its bounding radius) and θ'ᵢ the smallest angle between `n` and a
//! direction into the bounding sphere. Sampling descends from the root,
//! choosing a child in proportion to its importance; the pmf of a light is
//! the product of those choices along its path, which [`BvhLightSampler::pmf`]
//! recomputes from a bit trail with the same operations. Where neither
//! child of a node the descent reached can reach the point (their bounds
//! are tighter than the node's), it chooses by power, so that every
//! descent ends at a light and the pmf sums to 1 wherever the root's
//! children can reach the point.
//!
//! Lights at infinity (and a plugin's light with no bounds) are chosen
//! beside the tree, as pbrt does: each with probability 1/(k + 1) for k of
//! them, the tree with the rest. Lights that emit nothing are never chosen.
//!
//! Where this differs from pbrt-v4, on purpose:
//! - `phi` is the peak intensity (W/sr, luminance) for every kind: L·A for
//!   an area light, I for point and spot lights, Φ/4π for a plugin's. pbrt
//!   mixes π·L·A with 4π·I, which favours point lights fourfold.
//! - `d²` is clamped to the squared bounding radius; pbrt clamps it to half
//!   the diagonal, a length, which changes the choice with the scene's
//!   scale.
//! - The choice arithmetic (child probabilities, the pmf product and the
//!   remapped random number) is in f64, so that deep trees keep their
//!   precision and the sampled and recomputed pmfs agree bit for bit.
//! - Below depth 32 the build splits by SAH-like cost; deeper, at the
//!   median, which bounds the depth by 32 + log2(lights): within the
//!   63 levels a light's trail holds (a wide level is at least one binary
//!   one).

use crate::geometry::Aabb;
use crate::light::{Light, LightModel, SceneSphere};
use crate::math::{Vec3, INV_4PI, PI};
use glam::Vec4;
use std::ops::{Add, Div, Mul, Sub};

/// Bounds of a light's (or a node's) position, emission directions and
/// output.
#[derive(Clone, Copy, Debug)]
pub struct LightBounds {
    pub bounds: Aabb,
    /// Axis of the cone that bounds the emission normals.
    pub w: Vec3,
    /// Peak intensity (luminance W/sr), the importance's scale.
    pub phi: f32,
    /// cos θo, the normals' cone half-angle (-1: any direction).
    pub cos_o: f32,
    /// cos θe, how far beyond a normal light leaves (0: a hemisphere).
    pub cos_e: f32,
    /// Emits on both sides of its normals.
    pub two_sided: bool,
}

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

#[inline]
fn safe_acos(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).acos()
}

/// The angle between unit vectors, accurate near 0 and π.
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() * 0.5).min(1.0).asin()
    } else {
        2.0 * ((b - a).length() * 0.5).min(1.0).asin()
    }
}

/// The smallest cone (axis, cos half-angle) holding both.
fn cone_union((wa, ca): (Vec3, f32), (wb, cb): (Vec3, f32)) -> (Vec3, f32) {
    let (ta, tb) = (safe_acos(ca), safe_acos(cb));
    let td = angle_between(wa, wb);
    if (td + tb).min(PI) <= ta {
        return (wa, ca);
    }
    if (td + ta).min(PI) <= tb {
        return (wb, cb);
    }
    let t_o = 0.5 * (ta + td + tb);
    let axis = wa.cross(wb);
    if t_o >= PI || axis.length_squared() == 0.0 {
        return (wa, -1.0);
    }
    // Rotate wa toward wb by t_o - ta, about their common normal.
    let tr = t_o - ta;
    let k = axis.normalize();
    let w = (wa * tr.cos() + k.cross(wa) * tr.sin()).normalize();
    (w, t_o.cos())
}

impl LightBounds {
    /// The bounds of a light, or `None` for one at infinity, one without
    /// bounds, or one that emits nothing.
    pub fn of(light: &Light, sphere: &SceneSphere) -> Option<LightBounds> {
        if light.flags().infinite {
            return None;
        }
        let lb = match light {
            Light::Area(a) => LightBounds {
                bounds: Aabb::from_points(&a.v),
                w: a.n,
                phi: a.radiance.luminance() * a.area,
                cos_o: 1.0,
                cos_e: 0.0,
                two_sided: a.two_sided,
            },
            Light::Point(l) => LightBounds {
                bounds: Aabb::from_points(&[l.p]),
                w: Vec3::Z,
                phi: l.intensity.luminance(),
                cos_o: -1.0,
                cos_e: 0.0,
                two_sided: false,
            },
            Light::Spot(s) => LightBounds {
                bounds: Aabb::from_points(&[s.p]),
                w: s.axis,
                phi: s.intensity.luminance(),
                cos_o: s.cos_start,
                cos_e: (safe_acos(s.cos_cutoff) - safe_acos(s.cos_start)).cos(),
                two_sided: false,
            },
            // Any other finite light: isotropic from its box.
            _ => LightBounds {
                bounds: light.bounds()?,
                w: Vec3::Z,
                phi: light.power(sphere) * INV_4PI,
                cos_o: -1.0,
                cos_e: 0.0,
                two_sided: false,
            },
        };
        (lb.phi > 0.0 && lb.phi.is_finite() && !lb.bounds.is_empty()).then_some(lb)
    }

    fn union(a: &LightBounds, b: &LightBounds) -> LightBounds {
        let (w, cos_o) = cone_union((a.w, a.cos_o), (b.w, b.cos_o));
        LightBounds {
            bounds: a.bounds.union(b.bounds),
            w,
            phi: a.phi + b.phi,
            cos_o,
            cos_e: a.cos_e.min(b.cos_e),
            two_sided: a.two_sided || b.two_sided,
        }
    }

    fn centroid(&self) -> Vec3 {
        self.bounds.center()
    }

    /// pbrt-v4's split cost: power times the orientation measure M_Ω times
    /// the surface area, with Kr penalising thin splits along `dim`.
    fn cost(&self, parent: &Aabb, dim: usize) -> f32 {
        let t_o = safe_acos(self.cos_o);
        let t_e = safe_acos(self.cos_e);
        let t_w = (t_o + t_e).min(PI);
        let sin_o = safe_sqrt(1.0 - self.cos_o * self.cos_o);
        let m_omega = 2.0 * PI * (1.0 - self.cos_o)
            + 0.5 * PI * (2.0 * t_w * sin_o - (t_o - 2.0 * t_w).cos() - 2.0 * t_o * sin_o + self.cos_o);
        let e = parent.extent();
        let kr = e.max_element() / e[dim].max(f32::MIN_POSITIVE);
        let area = self.bounds.half_area() * 2.0;
        self.phi * m_omega * kr * area
    }
}

/// Lanes of a node: children tested together.
const W: usize = 8;
/// Trail bits per level (W = 2^LANE_BITS).
const LANE_BITS: u32 = 3;
/// Levels a word of [`Trail`] holds.
const PER_WORD: u32 = 64 / LANE_BITS;
/// Levels a trail holds.
const TRAIL_LEVELS: u32 = 3 * PER_WORD;

type Lanes = [f32; W];

/// Eight children's bounds side by side (structure of arrays, so that one
/// SIMD evaluation of the importance serves all eight: one AVX vector, or
/// two SSE ones), with the sines and centres precomputed. Unused lanes
/// have `phi` 0 and importance 0.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node {
    cx: Lanes,
    cy: Lanes,
    cz: Lanes,
    /// Radius of each bounding sphere, and its square.
    r: Lanes,
    r2: Lanes,
    /// The importance inside the bounding sphere: phi / r².
    inside: Lanes,
    wx: Lanes,
    wy: Lanes,
    wz: Lanes,
    phi: Lanes,
    cos_o: Lanes,
    sin_o: Lanes,
    cos_e: Lanes,
    /// 1 where two-sided, else 0.
    two_sided: Lanes,
    /// A lane's light (`LEAF` set) or node.
    child: [u32; W],
}

/// In `Node::child`: the lane is a light.
const LEAF: u32 = 1 << 31;

const EMPTY_NODE: Node = Node {
    cx: [0.0; W],
    cy: [0.0; W],
    cz: [0.0; W],
    r: [0.0; W],
    r2: [0.0; W],
    inside: [0.0; W],
    wx: [0.0; W],
    wy: [0.0; W],
    wz: [1.0; W],
    phi: [0.0; W],
    cos_o: [1.0; W],
    sin_o: [0.0; W],
    cos_e: [1.0; W],
    two_sided: [0.0; W],
    child: [LEAF; W],
};

/// What [`Node::importance`] computes with: one lane (`f32`, in a loop
/// over the lanes that LLVM vectorizes where AVX is enabled) or four
/// (`Vec4`: SSE on x86-64, NEON on aarch64). Every operation is the same
/// IEEE operation per lane in both, so both give the same bits.
trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> {
    /// Lanes per value.
    const N: usize;
    fn load(a: &Lanes, at: usize) -> Self;
    fn store(self, out: &mut Lanes, at: usize);
    fn splat(x: f32) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// The value where above 0, else 0 (NaN to 0).
    fn pos(self) -> Self;
    /// The value where below `f32::MAX`, else `f32::MAX`.
    fn cap(self) -> Self;
    /// `x` where `a > b`, else `y`.
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self;
    /// `x` where `a <= b`, else `y`.
    fn if_le(a: Self, b: Self, x: Self, y: Self) -> Self;
}

impl Lane for f32 {
    const N: usize = 1;
    #[inline(always)]
    fn load(a: &Lanes, at: usize) -> f32 {
        a[at]
    }
    #[inline(always)]
    fn store(self, out: &mut Lanes, at: usize) {
        out[at] = self;
    }
    #[inline(always)]
    fn splat(x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    #[inline(always)]
    fn pos(self) -> f32 {
        if self > 0.0 {
            self
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn cap(self) -> f32 {
        if self < f32::MAX {
            self
        } else {
            f32::MAX
        }
    }
    #[inline(always)]
    fn if_gt(a: f32, b: f32, x: f32, y: f32) -> f32 {
        if a > b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn if_le(a: f32, b: f32, x: f32, y: f32) -> f32 {
        if a <= b {
            x
        } else {
            y
        }
    }
}

impl Lane for Vec4 {
    const N: usize = 4;
    #[inline(always)]
    fn load(a: &Lanes, at: usize) -> Vec4 {
        Vec4::from_slice(&a[at..at + 4])
    }
    #[inline(always)]
    fn store(self, out: &mut Lanes, at: usize) {
        self.write_to_slice(&mut out[at..at + 4]);
    }
    #[inline(always)]
    fn splat(x: f32) -> Vec4 {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Vec4 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of the x86-64 baseline.
        unsafe {
            Vec4::from(std::arch::x86_64::_mm_sqrt_ps(self.into()))
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Vec4::new(self.x.sqrt(), self.y.sqrt(), self.z.sqrt(), self.w.sqrt())
        }
    }
    #[inline(always)]
    fn abs(self) -> Vec4 {
        Vec4::abs(self)
    }
    #[inline(always)]
    fn pos(self) -> Vec4 {
        Vec4::select(self.cmpgt(Vec4::ZERO), self, Vec4::ZERO)
    }
    #[inline(always)]
    fn cap(self) -> Vec4 {
        Vec4::select(self.cmplt(Vec4::splat(f32::MAX)), self, Vec4::splat(f32::MAX))
    }
    #[inline(always)]
    fn if_gt(a: Vec4, b: Vec4, x: Vec4, y: Vec4) -> Vec4 {
        Vec4::select(a.cmpgt(b), x, y)
    }
    #[inline(always)]
    fn if_le(a: Vec4, b: Vec4, x: Vec4, y: Vec4) -> Vec4 {
        Vec4::select(a.cmple(b), x, y)
    }
}

impl Node {
    fn set(&mut self, lane: usize, lb: &LightBounds, child: u32) {
        let c = lb.bounds.center();
        (self.cx[lane], self.cy[lane], self.cz[lane]) = (c.x, c.y, c.z);
        let r2 = 0.25 * lb.bounds.extent().length_squared();
        (self.r[lane], self.r2[lane]) = (r2.sqrt(), r2);
        self.inside[lane] = (lb.phi / r2.max(f32::MIN_POSITIVE)).min(f32::MAX);
        (self.wx[lane], self.wy[lane], self.wz[lane]) = (lb.w.x, lb.w.y, lb.w.z);
        self.phi[lane] = lb.phi;
        self.cos_o[lane] = lb.cos_o;
        self.sin_o[lane] = safe_sqrt(1.0 - lb.cos_o * lb.cos_o);
        self.cos_e[lane] = lb.cos_e;
        self.two_sided[lane] = if lb.two_sided { 1.0 } else { 0.0 };
        self.child[lane] = child;
    }

    /// How much of each lane's light can reach `p` (normal `n`, zero for
    /// none), up to a common factor; 0 when none can (module doc). θ − φ
    /// clamped at 0 is formed from cosines and sines, as pbrt does.
    ///
    /// The operations have no branches, and each lane gets the same ones in
    /// the same order whatever `V` is, so the same bits: the AVX entry
    /// points use `f32` lanes, which LLVM makes one AVX vector of, and the
    /// others `Vec4` (on baseline x86-64 LLVM leaves the `f32` loop scalar).
    #[inline(always)]
    fn importance<V: Lane>(&self, p: Vec3, n: Vec3) -> Lanes {
        let has_n = n != Vec3::ZERO;
        let (zero, one) = (V::splat(0.0), V::splat(1.0));
        let mut out = [0.0; W];
        for at in (0..W).step_by(V::N) {
            let l = |a: &Lanes| V::load(a, at);
            let (dx, dy, dz) = (V::splat(p.x) - l(&self.cx), V::splat(p.y) - l(&self.cy), V::splat(p.z) - l(&self.cz));
            let d2 = dx * dx + dy * dy + dz * dz;
            // Sines from d² and the projections rather than from the
            // cosines, so that no square root waits for another.
            let wd = l(&self.wx) * dx + l(&self.wy) * dy + l(&self.wz) * dz;
            let nd = dx * V::splat(n.x) + dy * V::splat(n.y) + dz * V::splat(n.z);
            let inv_d2 = one / d2;
            let inv_d = d2.sqrt() * inv_d2;
            let cos_w = wd * inv_d;
            let cos_w = V::if_gt(l(&self.two_sided), zero, cos_w.abs(), cos_w);
            let sin_w = (d2 - wd * wd).pos().sqrt() * inv_d;
            // The cone from p that holds the bounding sphere.
            let sin_b = l(&self.r) * inv_d;
            let cos_b = (one - l(&self.r2) * inv_d2).pos().sqrt();
            // θx = θw − θo, then θ' = θx − θb.
            let (cos_o, sin_o) = (l(&self.cos_o), l(&self.sin_o));
            let cos_x = V::if_gt(cos_w, cos_o, one, cos_w * cos_o + sin_w * sin_o);
            let sin_x = V::if_gt(cos_w, cos_o, zero, sin_w * cos_o - cos_w * sin_o);
            let cos_p = V::if_gt(cos_x, cos_b, one, cos_x * cos_b + sin_x * sin_b);
            // θ'ᵢ likewise against the normal (a factor of 1 without one).
            let cos_i = (nd * inv_d).abs();
            let sin_i = (d2 - nd * nd).pos().sqrt() * inv_d;
            let facing = if has_n { V::if_gt(cos_i, cos_b, one, cos_i * cos_b + sin_i * sin_b) } else { one };
            let outside = (l(&self.phi) * inv_d2) * (cos_p * facing);
            let outside = V::if_le(cos_p, l(&self.cos_e), zero, outside);
            // Inside the bounding sphere every direction is possible.
            let v = V::if_le(d2, l(&self.r2), l(&self.inside), outside);
            // NaN (a NaN point) and negative zero to 0, infinity to the largest float.
            v.pos().cap().store(&mut out, at);
        }
        out
    }

    /// The probability weights of descending into each lane from this
    /// node, and their sum; `None` at the root when no lane can reach the
    /// point. Below the root, a node whose bounds could reach the point may
    /// have children none of which can (the union's bounds are looser): the
    /// choice falls back to their power there, so that the descent never
    /// stops halfway and the pmf sums to 1.
    #[inline(always)]
    fn choice<V: Lane>(&self, p: Vec3, n: Vec3, root: bool) -> Option<([f64; W], f64)> {
        let imp = self.importance::<V>(p, n).map(f64::from);
        let sum = lane_sum(&imp);
        if sum > 0.0 {
            return Some((imp, sum));
        }
        if root {
            return None;
        }
        let phi = self.phi.map(f64::from);
        Some((phi, lane_sum(&phi)))
    }
}

/// The sum of the lanes' weights in a tree of additions (three deep
/// rather than a chain of seven: the descent waits on it at every node).
#[inline(always)]
fn lane_sum(w: &[f64; W]) -> f64 {
    const { assert!(W == 8) };
    ((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7]))
}

/// The lanes taken from the root to a light, `LANE_BITS` per level.
#[derive(Clone, Copy, Debug, Default)]
struct Trail([u64; 3]);

impl Trail {
    fn with(mut self, depth: u32, lane: usize) -> Trail {
        debug_assert!(depth < TRAIL_LEVELS, "a trail holds {TRAIL_LEVELS} levels");
        self.0[(depth / PER_WORD) as usize] |= (lane as u64) << (LANE_BITS * (depth % PER_WORD));
        self
    }

    #[inline]
    fn lane(&self, depth: u32) -> usize {
        ((self.0[(depth / PER_WORD) as usize] >> (LANE_BITS * (depth % PER_WORD))) & (W as u64 - 1)) as usize
    }
}

/// Where a light is for the sampler.
#[derive(Clone, Copy, Debug)]
enum Place {
    /// Never chosen (emits nothing).
    Absent,
    /// Chosen beside the tree.
    Infinite,
    /// In the tree, by the lanes taken at each level.
    Tree(Trail),
}

#[derive(Clone, Debug, Default)]
pub struct BvhLightSampler {
    /// The root first; empty without finite lights.
    nodes: Vec<Node>,
    infinite: Vec<u32>,
    places: Vec<Place>,
    /// The descent runs in the `avx2` entry points (the CPU has AVX2).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx: bool,
}

const BUCKETS: usize = 12;
/// Below it the build splits by cost; from it, at the median.
const COST_DEPTH: u32 = 32;
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;
/// `sample_many` sorts this many numbers on the stack; more in a `Vec`.
const MANY_ON_STACK: usize = 32;

/// The binary tree the build makes, before it is collapsed to wide nodes.
struct Binary {
    lb: LightBounds,
    /// A leaf's light, or an interior node's children.
    kind: BinaryKind,
}

enum BinaryKind {
    Leaf(u32),
    Inner(usize, usize),
}

/// What a `sample_many` descent answers for: the shading point and normal,
/// and one output per number.
struct Many<'a> {
    p: Vec3,
    n: Vec3,
    out: &'a mut [Option<(usize, f32)>],
}

/// The descent's entry points, each compiled twice: for baseline x86-64
/// and with AVX2 enabled (the same operations, so the same bits: see
/// [`Node::importance`]), chosen by `BvhLightSampler::avx`. It returns
/// from the function it is in, so it goes in tail position.
macro_rules! dispatch {
    ($self:ident . $base:ident / $avx:ident ( $($arg:expr),* )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if $self.avx {
                // SAFETY: `avx` is only set where the CPU has AVX2.
                return unsafe { $self.$avx($($arg),*) };
            }
        }
        $self.$base($($arg),*)
    }};
}

impl BvhLightSampler {
    pub fn new(lights: &[Light], sphere: &SceneSphere) -> BvhLightSampler {
        #[cfg(target_arch = "x86_64")]
        let avx = matches!(crate::geometry::Isa::detect(), crate::geometry::Isa::Avx512 | crate::geometry::Isa::Avx2);
        #[cfg(not(target_arch = "x86_64"))]
        let avx = false;
        let mut s = BvhLightSampler { places: vec![Place::Absent; lights.len()], avx, ..Default::default() };
        let mut leaves = Vec::new();
        for (i, l) in lights.iter().enumerate() {
            if let Some(lb) = LightBounds::of(l, sphere) {
                leaves.push((i as u32, lb));
            } else if l.power(sphere) > 0.0 && (l.flags().infinite || l.bounds().is_none()) {
                s.places[i] = Place::Infinite;
                s.infinite.push(i as u32);
            }
        }
        if !leaves.is_empty() {
            let mut binary = Vec::with_capacity(2 * leaves.len() - 1);
            let root = build_binary(&mut binary, &mut leaves, 0);
            // A single light makes a root with one lane.
            s.collapse(&binary, vec![root], Trail::default(), 0);
        }
        s
    }

    /// The same sampler with the descent in its baseline x86-64 entry
    /// points whatever the CPU has: the same answers bit for bit (a test
    /// checks), for comparing the two.
    pub fn without_avx(mut self) -> BvhLightSampler {
        self.avx = false;
        self
    }

    /// Makes the wide node over `lanes` (binary nodes) and everything
    /// below, at the end of `nodes`; returns its index. Interior lanes are
    /// opened, the largest first, until there are `W`.
    fn collapse(&mut self, binary: &[Binary], mut lanes: Vec<usize>, trail: Trail, depth: u32) -> u32 {
        while lanes.len() < W {
            let open = lanes
                .iter()
                .enumerate()
                .filter(|(_, &b)| matches!(binary[b].kind, BinaryKind::Inner(..)))
                .max_by(|a, b| binary[*a.1].lb.bounds.half_area().total_cmp(&binary[*b.1].lb.bounds.half_area()))
                .map(|(i, _)| i);
            let Some(i) = open else { break };
            let BinaryKind::Inner(c0, c1) = binary[lanes[i]].kind else { unreachable!() };
            lanes[i] = c0;
            lanes.insert(i + 1, c1);
        }
        let at = self.nodes.len();
        self.nodes.push(EMPTY_NODE);
        for (lane, &b) in lanes.iter().enumerate() {
            let t = trail.with(depth, lane);
            let child = match binary[b].kind {
                BinaryKind::Leaf(light) => {
                    self.places[light as usize] = Place::Tree(t);
                    LEAF | light
                }
                BinaryKind::Inner(c0, c1) => self.collapse(binary, vec![c0, c1], t, depth + 1),
            };
            self.nodes[at].set(lane, &binary[b].lb, child);
        }
        at as u32
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty() && self.infinite.is_empty()
    }

    /// Wide nodes in the tree.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Nodes on the longest root-to-light path (0 without a tree).
    pub fn depth(&self) -> u32 {
        fn walk(nodes: &[Node], i: usize) -> u32 {
            1 + nodes[i].child.iter().filter(|&&c| c & LEAF == 0).map(|&c| walk(nodes, c as usize)).max().unwrap_or(0)
        }
        if self.nodes.is_empty() {
            0
        } else {
            walk(&self.nodes, 0)
        }
    }

    /// Probability of each light at infinity, and of the tree.
    #[inline]
    fn shares(&self) -> (f32, f32) {
        let tree = !self.nodes.is_empty() as usize;
        let one = 1.0 / (self.infinite.len() + tree) as f32;
        (one, if tree == 1 { one } else { 0.0 })
    }

    #[inline]
    pub fn sample(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32)> {
        self.choose(p, n, u).map(|(light, pmf, _)| (light, pmf))
    }

    /// [`Self::sample`] with `u` remapped ([`super::LightSampler::choose`]).
    #[inline]
    pub fn choose(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32, f32)> {
        dispatch!(self.choose_base / choose_avx(p, n, u))
    }

    fn choose_base(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32, f32)> {
        self.choose_in::<Vec4>(p, n, u)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn choose_avx(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32, f32)> {
        self.choose_in::<f32>(p, n, u)
    }

    #[inline(always)]
    fn choose_in<V: Lane>(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32, f32)> {
        if self.is_empty() {
            return None;
        }
        let (one, tree) = self.shares();
        let mut u = u as f64;
        let p_inf = 1.0 - tree as f64;
        let rest = |u: f64| (u as f32).min(crate::math::ONE_MINUS_EPSILON);
        if u < p_inf {
            let k = self.infinite.len();
            let scaled = u / p_inf * k as f64;
            let i = (scaled as usize).min(k - 1);
            return Some((self.infinite[i] as usize, one, rest((scaled - i as f64).clamp(0.0, ONE_MINUS_EPSILON))));
        }
        if self.nodes.is_empty() {
            return None;
        }
        u = ((u - p_inf) / tree as f64).min(ONE_MINUS_EPSILON);
        let mut pmf = tree as f64;
        let mut i = 0;
        loop {
            let node = &self.nodes[i];
            let (weights, sum) = node.choice::<V>(p, n, i == 0)?;
            let lane;
            (lane, u) = pick(&weights, sum, u);
            let pk = weights[lane] / sum;
            pmf *= pk;
            let child = node.child[lane];
            if child & LEAF != 0 {
                return Some(((child & !LEAF) as usize, pmf as f32, rest(u)));
            }
            i = child as usize;
        }
    }

    /// `sample(p, n, us[j])` into `out[j]` for every j, bit for bit, in
    /// one descent: the numbers are sorted and go down the tree together,
    /// so a node's importance is computed once for all that pass it (many
    /// candidates per point, as ReSTIR draws, cost a fraction of as many
    /// descents).
    pub fn sample_many(&self, p: Vec3, n: Vec3, us: &[f32], out: &mut [Option<(usize, f32)>]) {
        assert_eq!(us.len(), out.len(), "one output per number");
        out.fill(None);
        if self.is_empty() {
            return;
        }
        let (one, tree) = self.shares();
        let p_inf = 1.0 - tree as f64;
        let mut stack = [(0.0, 0); MANY_ON_STACK];
        let mut heap = Vec::new();
        let work: &mut [(f64, u32)] = if us.len() <= MANY_ON_STACK {
            &mut stack
        } else {
            heap.resize(us.len(), (0.0, 0));
            &mut heap
        };
        let mut len = 0;
        for (j, &u) in us.iter().enumerate() {
            let u = u as f64;
            if u < p_inf {
                let k = self.infinite.len();
                let i = ((u / p_inf * k as f64) as usize).min(k - 1);
                out[j] = Some((self.infinite[i] as usize, one));
            } else if !self.nodes.is_empty() {
                work[len] = (((u - p_inf) / tree as f64).min(ONE_MINUS_EPSILON), j as u32);
                len += 1;
            }
        }
        let work = &mut work[..len];
        work.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        if !work.is_empty() {
            let q = &mut Many { p, n, out };
            dispatch!(self.descend_base / descend_avx(0, tree as f64, work, q))
        }
    }

    fn descend_base(&self, i: usize, pmf: f64, work: &mut [(f64, u32)], q: &mut Many) {
        self.descend_in::<false>(i, pmf, work, q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn descend_avx(&self, i: usize, pmf: f64, work: &mut [(f64, u32)], q: &mut Many) {
        self.descend_in::<true>(i, pmf, work, q)
    }

    /// The numbers of `work` (sorted) below node `i`, reached with
    /// probability `pmf`; recursing through the AVX entry point or not.
    #[inline(always)]
    fn descend_in<const AVX: bool>(&self, i: usize, pmf: f64, work: &mut [(f64, u32)], q: &mut Many) {
        let (p, n) = (q.p, q.n);
        let node = &self.nodes[i];
        let choice = if AVX { node.choice::<f32>(p, n, i == 0) } else { node.choice::<Vec4>(p, n, i == 0) };
        let Some((weights, sum)) = choice else { return };
        // The lane is non-decreasing along sorted numbers and the rescaled
        // numbers stay sorted within a lane, so each lane's numbers are one
        // run that goes down together.
        let mut counts = [0usize; W];
        for w in work.iter_mut() {
            let lane;
            (lane, w.0) = pick(&weights, sum, w.0);
            counts[lane] += 1;
        }
        let mut rest = work;
        for (lane, &count) in counts.iter().enumerate() {
            let (run, tail) = std::mem::take(&mut rest).split_at_mut(count);
            rest = tail;
            if run.is_empty() {
                continue;
            }
            let pmf = pmf * (weights[lane] / sum);
            let child = node.child[lane];
            if child & LEAF != 0 {
                for &(_, j) in run.iter() {
                    q.out[j as usize] = Some(((child & !LEAF) as usize, pmf as f32));
                }
            } else {
                #[cfg(target_arch = "x86_64")]
                if AVX {
                    // SAFETY: `AVX` is only true below `descend_avx`, which
                    // runs where the CPU has AVX2.
                    unsafe { self.descend_avx(child as usize, pmf, run, q) };
                    continue;
                }
                self.descend_base(child as usize, pmf, run, q);
            }
        }
    }

    #[inline]
    pub fn pmf(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        dispatch!(self.pmf_base / pmf_avx(p, n, light))
    }

    fn pmf_base(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        self.pmf_in::<Vec4>(p, n, light)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn pmf_avx(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        self.pmf_in::<f32>(p, n, light)
    }

    #[inline(always)]
    fn pmf_in<V: Lane>(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        let trail = match self.places.get(light) {
            None | Some(Place::Absent) => return 0.0,
            Some(Place::Infinite) => return self.shares().0,
            Some(Place::Tree(t)) => *t,
        };
        let mut pmf = self.shares().1 as f64;
        let mut i = 0;
        let mut depth = 0;
        loop {
            let node = &self.nodes[i];
            let Some((weights, sum)) = node.choice::<V>(p, n, i == 0) else { return 0.0 };
            let lane = trail.lane(depth);
            depth += 1;
            let pk = weights[lane] / sum;
            if !(pk > 0.0) {
                return 0.0;
            }
            pmf *= pk;
            let child = node.child[lane];
            if child & LEAF != 0 {
                return pmf as f32;
            }
            i = child as usize;
        }
    }
}

/// The lane a number in [0, 1) falls in by `weights` (summing to `sum`),
/// and the number rescaled to [0, 1) within it; the last lane that can be
/// chosen should rounding leave the number past the end.
///
/// A scan with a branch per lane, on purpose: the descent is one chain of
/// dependent loads and arithmetic, and a predicted branch lets the next
/// node's work start before this node's importance is known.
#[inline(always)]
fn pick(weights: &[f64; W], sum: f64, u: f64) -> (usize, f64) {
    let target = u * sum;
    let (mut lane, mut start, mut acc) = (0, 0.0, 0.0);
    for (k, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            (lane, start) = (k, acc);
            acc += w;
            if target < acc {
                break;
            }
        }
    }
    (lane, ((target - start) / weights[lane]).clamp(0.0, ONE_MINUS_EPSILON))
}

/// Builds the binary tree over `leaves` at the end of `nodes`; returns its
/// root's index.
fn build_binary(nodes: &mut Vec<Binary>, leaves: &mut [(u32, LightBounds)], depth: u32) -> usize {
    if let [(light, lb)] = leaves {
        nodes.push(Binary { lb: *lb, kind: BinaryKind::Leaf(*light) });
        return nodes.len() - 1;
    }
    let mid = split(leaves, depth);
    let (first, second) = leaves.split_at_mut(mid);
    let a = build_binary(nodes, first, depth + 1);
    let b = build_binary(nodes, second, depth + 1);
    nodes.push(Binary { lb: LightBounds::union(&nodes[a].lb, &nodes[b].lb), kind: BinaryKind::Inner(a, b) });
    nodes.len() - 1
}

/// Reorders `leaves` (at least two) and returns where the second child
/// starts: the cheapest of `BUCKETS` - 1 planes per axis by
/// [`LightBounds::cost`], or the median along the widest axis of the
/// centroids below [`COST_DEPTH`] or when no plane separates them.
fn split(leaves: &mut [(u32, LightBounds)], depth: u32) -> usize {
    let bounds = leaves.iter().fold(Aabb::EMPTY, |b, (_, lb)| b.union(lb.bounds));
    let centroids = leaves.iter().fold(Aabb::EMPTY, |b, (_, lb)| b.grow(lb.centroid()));
    let extent = centroids.extent();
    let median = |leaves: &mut [(u32, LightBounds)]| {
        let dim = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = leaves.len() / 2;
        leaves.select_nth_unstable_by(mid, |a, b| a.1.centroid()[dim].total_cmp(&b.1.centroid()[dim]));
        mid
    };
    if depth >= COST_DEPTH {
        return median(leaves);
    }
    let bucket_of = |lb: &LightBounds, dim: usize| {
        let t = (lb.centroid()[dim] - centroids.min[dim]) / extent[dim];
        ((t * BUCKETS as f32) as usize).min(BUCKETS - 1)
    };
    let mut best: Option<(f32, usize, usize)> = None;
    for dim in 0..3 {
        if !(extent[dim] > 0.0) {
            continue;
        }
        let mut buckets: [Option<LightBounds>; BUCKETS] = [None; BUCKETS];
        for (_, lb) in leaves.iter() {
            let b = &mut buckets[bucket_of(lb, dim)];
            *b = Some(b.map_or(*lb, |acc| LightBounds::union(&acc, lb)));
        }
        let merge = |acc: Option<LightBounds>, b: &Option<LightBounds>| match (acc, b) {
            (Some(a), Some(b)) => Some(LightBounds::union(&a, b)),
            (a, b) => a.or(*b),
        };
        for plane in 1..BUCKETS {
            let below = buckets[..plane].iter().fold(None, merge);
            let above = buckets[plane..].iter().fold(None, merge);
            let (Some(below), Some(above)) = (below, above) else { continue };
            let cost = below.cost(&bounds, dim) + above.cost(&bounds, dim);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, dim, plane));
            }
        }
    }
    let Some((_, dim, plane)) = best else { return median(leaves) };
    // Partition: buckets below the plane first.
    let mut mid = 0;
    for i in 0..leaves.len() {
        if bucket_of(&leaves[i].1, dim) < plane {
            leaves.swap(i, mid);
            mid += 1;
        }
    }
    if mid == 0 || mid == leaves.len() {
        median(leaves)
    } else {
        mid
    }
}
