//! The built-in shapes as triangles, and the transform that places them.

use crate::desc::TransformOp;
use caustic_core::math::{Vec2, Vec3};
use glam::{Mat3, Mat4};

/// A shape's transform: points by the matrix, normals by its inverse
/// transpose.
pub(crate) struct Xform {
    m: Mat4,
    n: Mat3,
    identity: bool,
}

impl Xform {
    pub fn new(ops: &[TransformOp]) -> Xform {
        let mut m = Mat4::IDENTITY;
        // Ops apply in order: the first is applied to the object first.
        for op in ops {
            let t = match op {
                TransformOp::Translate(v) => Mat4::from_translation(Vec3::from(*v)),
                TransformOp::Scale(v) => Mat4::from_scale(Vec3::from(*v)),
                TransformOp::Rotate { axis, degrees } => {
                    Mat4::from_axis_angle(Vec3::from(*axis).normalize_or_zero(), degrees.to_radians())
                }
                TransformOp::Matrix(r) => Mat4::from_cols_array_2d(r).transpose(),
            };
            m = t * m;
        }
        let n = Mat3::from_mat4(m).inverse().transpose();
        Xform { m, n, identity: ops.is_empty() }
    }

    pub fn points(&self, v: [Vec3; 3]) -> [Vec3; 3] {
        if self.identity {
            v
        } else {
            v.map(|p| self.m.transform_point3(p))
        }
    }

    pub fn normals(&self, n: [Vec3; 3]) -> [Vec3; 3] {
        if self.identity {
            n
        } else {
            n.map(|x| (self.n * x).normalize_or_zero())
        }
    }
}

/// The square [-1, 1]^2 in the z = 0 plane, normal +z, uv = (x + 1, y + 1) / 2
/// (Mitsuba's rectangle), as two triangles.
pub(crate) fn unit_quad() -> [([Vec3; 3], [Vec3; 3], [Vec2; 3]); 2] {
    let p =
        [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)];
    let t = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
    [([p[0], p[1], p[2]], [Vec3::Z; 3], [t[0], t[1], t[2]]), ([p[0], p[2], p[3]], [Vec3::Z; 3], [t[0], t[2], t[3]])]
}

/// A UV sphere: 64 segments around, 32 from pole to pole, exact normals,
/// u along the longitude and v from the south pole (0) to the north (1).
pub(crate) fn tessellate_sphere(c: Vec3, r: f32) -> Vec<([Vec3; 3], [Vec3; 3], [Vec2; 3])> {
    const SEG: u32 = 64;
    const RINGS: u32 = 32;
    let dir = |i: u32, j: u32| {
        let phi = 2.0 * caustic_core::math::PI * i as f32 / SEG as f32;
        let theta = caustic_core::math::PI * j as f32 / RINGS as f32;
        Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin())
    };
    let uv = |i: u32, j: u32| Vec2::new(i as f32 / SEG as f32, 1.0 - j as f32 / RINGS as f32);
    let mut out = Vec::new();
    for j in 0..RINGS {
        for i in 0..SEG {
            let corners = [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)];
            // At the poles one of the two is a sliver with two corners on
            // the pole: left out, not made and dropped with a warning.
            let tris: &[[usize; 3]] = match j {
                0 => &[[0, 1, 2]],
                j if j == RINGS - 1 => &[[0, 2, 3]],
                _ => &[[0, 1, 2], [0, 2, 3]],
            };
            for &tri in tris {
                let d = tri.map(|k| dir(corners[k].0, corners[k].1));
                let t = tri.map(|k| uv(corners[k].0, corners[k].1));
                out.push((d.map(|d| c + d * r), d, t));
            }
        }
    }
    out
}

/// Segments around a disk or a cylinder.
const ROUND: u32 = 128;

/// The unit disk at z = 0, normal +z, uv = (x + 1, y + 1) / 2, as a fan.
pub(crate) fn unit_disk() -> Vec<([Vec3; 3], [Vec3; 3], [Vec2; 3])> {
    let at = |i: u32| {
        let phi = 2.0 * caustic_core::math::PI * i as f32 / ROUND as f32;
        Vec3::new(phi.cos(), phi.sin(), 0.0)
    };
    let uv = |p: Vec3| Vec2::new(0.5 * (p.x + 1.0), 0.5 * (p.y + 1.0));
    (0..ROUND)
        .map(|i| {
            let v = [Vec3::ZERO, at(i), at(i + 1)];
            (v, [Vec3::Z; 3], v.map(uv))
        })
        .collect()
}

/// The side of a cylinder from `p0` to `p1`, normals outward, u around
/// and v along the axis; empty when the axis or the radius is zero.
pub(crate) fn tessellate_cylinder(p0: Vec3, p1: Vec3, r: f32) -> Vec<([Vec3; 3], [Vec3; 3], [Vec2; 3])> {
    let axis = p1 - p0;
    if axis.length_squared() == 0.0 || r <= 0.0 {
        return Vec::new();
    }
    let frame = caustic_core::math::Frame::from_z(axis.normalize());
    let normal = |i: u32| {
        let phi = 2.0 * caustic_core::math::PI * i as f32 / ROUND as f32;
        frame.to_world(Vec3::new(phi.cos(), phi.sin(), 0.0))
    };
    let mut out = Vec::with_capacity(2 * ROUND as usize);
    for i in 0..ROUND {
        let (n0, n1) = (normal(i), normal(i + 1));
        let (u0, u1) = (i as f32 / ROUND as f32, (i + 1) as f32 / ROUND as f32);
        let (a, b, c, d) = (p0 + n0 * r, p0 + n1 * r, p1 + n1 * r, p1 + n0 * r);
        let (ta, tb, tc, td) = (Vec2::new(u0, 0.0), Vec2::new(u1, 0.0), Vec2::new(u1, 1.0), Vec2::new(u0, 1.0));
        out.push(([a, b, c], [n0, n1, n1], [ta, tb, tc]));
        out.push(([a, c, d], [n0, n1, n0], [ta, tc, td]));
    }
    out
}
