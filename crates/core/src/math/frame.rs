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
}
