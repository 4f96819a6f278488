//! Perspective pinhole camera with a right-handed look-at frame: with the
//! camera looking along +z and up +y, image right is -x (the Cornell box's
//! LeftWall at x = 556 is on the image's left).

use crate::math::{Ray, Vec3};
use crate::scene::desc::CameraDesc;

#[derive(Clone, Debug)]
pub struct Camera {
    pub eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// tan(fovy / 2).
    tan_half: f32,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    /// The film size may differ from the description's (`--size`); the
    /// vertical field of view is kept.
    pub fn new(d: &CameraDesc, width: u32, height: u32) -> Camera {
        let eye = Vec3::from(d.eye);
        let forward = (Vec3::from(d.look_at) - eye).normalize();
        let right = forward.cross(Vec3::from(d.up)).normalize();
        let up = right.cross(forward);
        Camera { eye, forward, right, up, tan_half: (d.fovy.to_radians() * 0.5).tan(), width, height }
    }

    /// Ray through film position (x, y) in pixels, (0, 0) the top-left corner.
    #[inline]
    pub fn generate_ray(&self, x: f32, y: f32) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * x / self.width as f32 - 1.0) * self.tan_half * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f32) * self.tan_half;
        let d = (self.forward + self.right * sx + self.up * sy).normalize();
        Ray::new(self.eye, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_right_is_minus_x_when_looking_down_plus_z() {
        let d = CameraDesc { eye: [278.0, 273.0, -800.0], look_at: [278.0, 273.0, -799.0], up: [0.0, 1.0, 0.0], fovy: 39.3077, width: 64, height: 64 };
        let c = Camera::new(&d, 64, 64);
        let centre = c.generate_ray(32.0, 32.0);
        assert!((centre.d - Vec3::Z).length() < 1e-6);
        assert!(c.generate_ray(63.0, 32.0).d.x < 0.0);
        assert!(c.generate_ray(32.0, 0.0).d.y > 0.0);
        // The top edge of the film is exactly fovy/2 above the axis.
        let top = c.generate_ray(32.0, 0.0).d;
        assert!((top.y.atan2(top.z).to_degrees() - 39.3077 / 2.0).abs() < 1e-3);
    }
}
