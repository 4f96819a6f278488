//! Watertight ray-triangle intersection (Woop, Benthin & Wald 2013, "Watertight
//! Ray/Triangle Intersection", as in pbrt-v4): the ray is sheared so that it
//! points along +z, the 2D edge functions are evaluated exactly once per edge
//! (and in double precision when one is exactly zero), so a ray through a
//! shared edge or vertex hits at least one of the triangles meeting there.

use crate::math::gamma;
use glam::{Vec3, Vec3A};

/// Per-ray data shared by every triangle test of one traversal. The shear
/// that maps the ray to +z is stored as three row vectors, so transforming a
/// vertex is three dot products (no data-dependent indexing). The unused
/// row entries are exactly zero, so each dot product rounds exactly like
/// pbrt's `p[kx] + Sx * p[kz]`.
#[derive(Clone, Copy, Debug)]
pub struct RayPrecomp {
    pub o: Vec3A,
    mx: Vec3A,
    my: Vec3A,
    mz: Vec3A,
}

impl RayPrecomp {
    pub fn new(o: Vec3, d: Vec3) -> RayPrecomp {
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
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding: swap when the dominant component is negative.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        let (sx, sy) = (-d[kx] * sz, -d[ky] * sz);
        let row = |k: usize, v: f32, z: f32| {
            let mut r = [0.0f32; 3];
            r[k] = v;
            r[kz] = z;
            Vec3A::from(r)
        };
        let mut mz = [0.0f32; 3];
        mz[kz] = sz;
        RayPrecomp { o: o.into(), mx: row(kx, 1.0, sx), my: row(ky, 1.0, sy), mz: Vec3A::from(mz) }
    }
}

/// t along the ray, and barycentrics of vertices 1 and 2 (b0 = 1 - b1 - b2).
#[derive(Clone, Copy, Debug)]
pub struct TriHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

#[inline(always)]
pub fn intersect_triangle(r: &RayPrecomp, v: &[Vec3; 3], t_max: f32) -> Option<TriHit> {
    intersect_triangle_a(r, &v.map(Vec3A::from), t_max)
}

/// The same test on SIMD-aligned vertices (the BVH's leaf storage).
#[inline(always)]
pub fn intersect_triangle_a(r: &RayPrecomp, v: &[Vec3A; 3], t_max: f32) -> Option<TriHit> {
    let a = v[0] - r.o;
    let b = v[1] - r.o;
    let c = v[2] - r.o;
    let (ax, ay) = (a.dot(r.mx), a.dot(r.my));
    let (bx, by) = (b.dot(r.mx), b.dot(r.my));
    let (cx, cy) = (c.dot(r.mx), c.dot(r.my));

    let mut u = cx * by - cy * bx;
    let mut vv = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || vv == 0.0 || w == 0.0 {
        u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
        vv = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
        w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
    }
    if (u < 0.0 || vv < 0.0 || w < 0.0) && (u > 0.0 || vv > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + vv + w;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let t_scaled = u * a.dot(r.mz) + vv * b.dot(r.mz) + w * c.dot(r.mz);
    // Reject t <= 0 and t >= t_max without dividing (sign of det decides).
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    // u weights vertex 0 (edge b-c), vv vertex 1, w vertex 2.
    Some(TriHit { t, b1: vv * inv, b2: w * inv })
}

/// The point with barycentrics (1 - b1 - b2, b1, b2) on triangle `v`, and a
/// conservative bound on its absolute error per axis.
///
/// pbrt-v4's bound is `gamma(7) * sum |b_i p_i|` per axis (it also covers
/// the rounding of b0 and of barycentrics that do not sum to exactly 1).
/// Here every axis gets the largest of the three: the point's own error
/// along an axis can be zero (a floor in y = 0 has exact y), but the next
/// ray's triangle tests mix the axes (the shear adds `slope * z` to x and
/// y), so an origin offset by an exact zero would sit inside the test's
/// rounding of its own plane and hit it again at grazing angles
/// (tests/geometry.rs, the grid in y = 0). With the largest component
/// on every axis the offset is at least the rounding of the point's
/// largest coordinate, which the tests' errors near that point are not.
#[inline]
pub fn barycentric_point(v: &[Vec3; 3], b1: f32, b2: f32) -> (Vec3, Vec3) {
    let b0 = 1.0 - b1 - b2;
    let p = v[0] * b0 + v[1] * b1 + v[2] * b2;
    let err = ((v[0] * b0).abs() + (v[1] * b1).abs() + (v[2] * b2).abs()) * gamma(7);
    (p, Vec3::splat(err.max_element()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_centre_and_reports_barycentrics() {
        let tri = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let o = Vec3::new(0.25, 0.5, 2.0);
        let h = intersect_triangle(&RayPrecomp::new(o, -Vec3::Z), &tri, f32::INFINITY).unwrap();
        assert!((h.t - 2.0).abs() < 1e-6);
        assert!((h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.5).abs() < 1e-6);
        // Back side is hit too (no culling) and t_max is honoured.
        let back = intersect_triangle(&RayPrecomp::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z), &tri, 10.0);
        assert!(back.is_some());
        assert!(intersect_triangle(&RayPrecomp::new(o, -Vec3::Z), &tri, 1.9).is_none());
        // Misses outside and behind.
        assert!(intersect_triangle(&RayPrecomp::new(Vec3::new(0.8, 0.8, 2.0), -Vec3::Z), &tri, 10.0).is_none());
        assert!(intersect_triangle(&RayPrecomp::new(o, Vec3::Z), &tri, 10.0).is_none());
    }
}
