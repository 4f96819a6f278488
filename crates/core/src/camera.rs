//! Perspective camera with a right-handed look-at frame: with the camera
//! looking along +z and up +y, image right is -x (the Cornell box's
//! LeftWall at x = 556 is on the image's left). A pinhole unless the
//! description gives an aperture: then a thin lens of that radius focused
//! at `focus_distance` (default: the look-at distance).

use crate::math::{warp, Ray, Vec3};
use serde::{Deserialize, Serialize};

/// How a pixel weights the image plane around it, by filter importance
/// sampling (Ernst et al. 2006): each sample's position is drawn from the
/// filter and counts with weight 1, which is the image convolved with the
/// normalised filter. `Box` is the pixel's own square (the default, the
/// jitter as drawn); `Tent` a triangle of `radius` pixels per axis (Mitsuba's
/// `tent`, radius 1); `Gaussian` of `stddev` pixels truncated at 4 stddev
/// (Mitsuba's `gaussian`, stddev 0.5; truncated to a disc rather than
/// Mitsuba's square, a difference of e^-8 of the weight).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum PixelFilter {
    #[default]
    Box,
    Tent {
        radius: f32,
    },
    Gaussian {
        stddev: f32,
    },
}

impl PixelFilter {
    /// The sample's position relative to the pixel's corner (the box's
    /// [0, 1)^2; wider filters reach beyond it) for a jitter `u` in [0, 1)^2.
    #[inline]
    pub fn offset(self, u: [f32; 2]) -> [f32; 2] {
        match self {
            PixelFilter::Box => u,
            PixelFilter::Tent { radius } => {
                let tent = |u: f32| {
                    if u < 0.5 {
                        radius * ((2.0 * u).sqrt() - 1.0)
                    } else {
                        radius * (1.0 - (2.0 - 2.0 * u).max(0.0).sqrt())
                    }
                };
                [0.5 + tent(u[0]), 0.5 + tent(u[1])]
            }
            PixelFilter::Gaussian { stddev } => {
                // Radius by the inverse CDF of the disc-truncated Gaussian.
                let tail = (-8.0f32).exp();
                let r = stddev * (-2.0 * (1.0 - u[0] * (1.0 - tail)).max(f32::MIN_POSITIVE).ln()).sqrt();
                let (s, c) = (2.0 * std::f32::consts::PI * u[1]).sin_cos();
                [0.5 + r * c, 0.5 + r * s]
            }
        }
    }
}

/// Where a camera is and where it looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraPose {
    /// A right-handed look-at frame (right = forward x up).
    LookAt { eye: Vec3, look_at: Vec3, up: Vec3 },
    /// Camera to world, row-major; the camera looks down -z with +y up.
    Matrix([[f32; 4]; 4]),
}

/// Everything that defines a camera but the film size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraParams {
    pub pose: CameraPose,
    /// Full vertical field of view, degrees.
    pub fovy: f32,
    /// Lens radius; 0 is a pinhole.
    pub aperture: f32,
    /// Distance of the plane in focus (default: the look-at distance).
    pub focus_distance: Option<f32>,
    pub filter: PixelFilter,
}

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
    pub aperture: f32,
    pub focus_distance: f32,
    pub filter: PixelFilter,
}

impl Camera {
    /// The film size may differ from the description's (`--size`); the
    /// vertical field of view is kept.
    pub fn new(d: &CameraParams, width: u32, height: u32) -> Camera {
        let (eye, forward, up_hint, look_dist) = match d.pose {
            CameraPose::Matrix(m) => {
                let col = |c: usize| Vec3::new(m[0][c], m[1][c], m[2][c]);
                (col(3), -col(2).normalize(), col(1), 1.0)
            }
            CameraPose::LookAt { eye, look_at, up } => {
                let to = look_at - eye;
                (eye, to.normalize(), up, to.length())
            }
        };
        let right = forward.cross(up_hint).normalize();
        let up = right.cross(forward);
        Camera {
            eye,
            forward,
            right,
            up,
            tan_half: (d.fovy.to_radians() * 0.5).tan(),
            width,
            height,
            aperture: d.aperture.max(0.0),
            focus_distance: d.focus_distance.unwrap_or(look_dist).max(1e-6),
            filter: d.filter,
        }
    }

    /// Like `generate_ray`, through a point of the lens picked by `u` (the
    /// same as the pinhole ray when there is no aperture).
    #[inline]
    pub fn generate_ray_lens(&self, x: f32, y: f32, u: [f32; 2]) -> Ray {
        let pinhole = self.generate_ray(x, y);
        if self.aperture <= 0.0 {
            return pinhole;
        }
        // Points at the focus distance along the view axis stay sharp.
        let t = self.focus_distance / pinhole.d.dot(self.forward);
        let focus = pinhole.at(t);
        let lens = warp::concentric_disk(u[0], u[1]) * self.aperture;
        let o = self.eye + self.right * lens.x + self.up * lens.y;
        Ray::new(o, (focus - o).normalize())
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
    fn filters_place_samples_by_their_weight() {
        let n = 200_000;
        let mut rng = crate::math::Pcg32::new(5, 6);
        for (f, var) in [(PixelFilter::Tent { radius: 1.0 }, 1.0 / 6.0), (PixelFilter::Gaussian { stddev: 0.5 }, 0.25)]
        {
            let (mut m, mut v) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let [x, _] = f.offset([rng.next_f32(), rng.next_f32()]);
                let d = x as f64 - 0.5;
                m += d;
                v += d * d;
            }
            let (m, v) = (m / n as f64, v / n as f64);
            assert!(m.abs() < 0.01 && (v - var).abs() < 0.01 * var.max(0.1), "{f:?}: mean {m}, variance {v}");
        }
        assert_eq!(PixelFilter::Box.offset([0.25, 0.75]), [0.25, 0.75]);
    }

    #[test]
    fn image_right_is_minus_x_when_looking_down_plus_z() {
        let d = CameraParams {
            pose: CameraPose::LookAt {
                eye: Vec3::new(278.0, 273.0, -800.0),
                look_at: Vec3::new(278.0, 273.0, -799.0),
                up: Vec3::Y,
            },
            fovy: 39.3077,
            aperture: 0.0,
            focus_distance: None,
            filter: PixelFilter::Box,
        };
        let c = Camera::new(&d, 64, 64);
        let centre = c.generate_ray(32.0, 32.0);
        assert!((centre.d - Vec3::Z).length() < 1e-6);
        assert!(c.generate_ray(63.0, 32.0).d.x < 0.0);
        assert!(c.generate_ray(32.0, 0.0).d.y > 0.0);
        // The top edge of the film is exactly fovy/2 above the axis.
        let top = c.generate_ray(32.0, 0.0).d;
        assert!((top.y.atan2(top.z).to_degrees() - 39.3077 / 2.0).abs() < 1e-3);
        // The same camera as a matrix (columns right, up, back, eye).
        let m = CameraParams {
            pose: CameraPose::Matrix([
                [-1.0, 0.0, 0.0, 278.0],
                [0.0, 1.0, 0.0, 273.0],
                [0.0, 0.0, -1.0, -800.0],
                [0.0, 0.0, 0.0, 1.0],
            ]),
            ..d
        };
        let cm = Camera::new(&m, 64, 64);
        for (x, y) in [(3.0, 5.0), (60.0, 33.0)] {
            assert!((cm.generate_ray(x, y).d - c.generate_ray(x, y).d).length() < 1e-6);
        }
        // A thin lens keeps points on the focal plane where the pinhole has them.
        let lens = Camera::new(&CameraParams { aperture: 5.0, focus_distance: Some(800.0), ..d }, 64, 64);
        let pin = c.generate_ray(20.0, 40.0);
        let focal = pin.at(800.0 / pin.d.dot(Vec3::Z));
        for u in [[0.1, 0.9], [0.7, 0.3]] {
            let r = lens.generate_ray_lens(20.0, 40.0, u);
            assert!(r.o != c.eye);
            let t = (focal.z - r.o.z) / r.d.z;
            assert!((r.at(t) - focal).length() < 1e-2);
        }
    }
}
