use glam::Vec3;

/// Orthonormal basis with `z` along a given unit normal (pbrt's shading frame).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub x: Vec3,
    pub y: Vec3,
    pub z: Vec3,
}

impl Frame {
    /// Builds a frame around unit `n` without branches on the normal's
    /// direction except its sign (Duff et al. 2017, "Building an Orthonormal
    /// Basis, Revisited").
    pub fn from_z(n: Vec3) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let x = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let y = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { x, y, z: n }
    }

    /// The frame around unit `n` whose x is `tangent` made orthogonal to
    /// `n` (Gram–Schmidt), y = n × x; [`from_z`](Self::from_z) where the
    /// tangent is (nearly) parallel to `n`, zero or not finite.
    pub fn from_z_x(n: Vec3, tangent: Vec3) -> Frame {
        let t = tangent - n * n.dot(tangent);
        let len2 = t.length_squared();
        if !(len2 > 1e-12 * tangent.length_squared()) || !len2.is_finite() {
            return Frame::from_z(n);
        }
        let x = t / len2.sqrt();
        Frame { x, y: n.cross(x), z: n }
    }

    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }

    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    #[test]
    fn frames_are_orthonormal_and_round_trip() {
        let mut rng = Pcg32::new(7, 1);
        for i in 0..10_000 {
            let n = if i < 4 {
                [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(0.0, 0.0, -0.9999999).normalize()][i]
            } else {
                crate::math::warp::uniform_sphere(rng.next_f32(), rng.next_f32())
            };
            let f = Frame::from_z(n);
            assert!((f.x.length() - 1.0).abs() < 1e-4, "{n:?}");
            assert!((f.y.length() - 1.0).abs() < 1e-4);
            assert!(f.x.dot(f.y).abs() < 1e-4 && f.x.dot(n).abs() < 1e-4 && f.y.dot(n).abs() < 1e-4);
            // Right-handed: x cross y = z.
            assert!((f.x.cross(f.y) - n).length() < 1e-3);
            let v = Vec3::new(0.3, -0.5, 0.8);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }

    #[test]
    fn tangent_frames_keep_the_tangent_and_fall_back_when_parallel() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let f = Frame::from_z_x(n, Vec3::new(2.0, 1.0, 0.0));
        assert!(f.x.dot(n).abs() < 1e-6 && (f.x.length() - 1.0).abs() < 1e-6);
        // x is the tangent's part orthogonal to n, same direction.
        assert!(f.x.dot(Vec3::new(2.0, 1.0, 0.0)) > 0.0 && f.x.x > 0.8);
        assert!((f.x.cross(f.y) - n).length() < 1e-5);
        for bad in [n * 3.0, Vec3::ZERO, Vec3::splat(f32::NAN)] {
            let g = Frame::from_z_x(n, bad);
            let h = Frame::from_z(n);
            assert_eq!((g.x, g.y), (h.x, h.y), "{bad:?}");
        }
    }
}
