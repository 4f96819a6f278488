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

    /// How far from the pixel's centre `offset` can place a sample, pixels.
    pub fn radius(self) -> f32 {
        match self {
            PixelFilter::Box => 0.5,
            PixelFilter::Tent { radius } => radius,
            PixelFilter::Gaussian { stddev } => 4.0 * stddev,
        }
    }

    /// The density of `offset`'s positions at (dx, dy) from the pixel's
    /// corner (it integrates to 1 over the plane): the weight a splat at
    /// that offset gets in the pixel.
    pub fn density(self, dx: f32, dy: f32) -> f32 {
        match self {
            PixelFilter::Box => {
                if (0.0..1.0).contains(&dx) && (0.0..1.0).contains(&dy) {
                    1.0
                } else {
                    0.0
                }
            }
            PixelFilter::Tent { radius } => {
                let t = |d: f32| ((radius - (d - 0.5).abs()) / (radius * radius)).max(0.0);
                t(dx) * t(dy)
            }
            PixelFilter::Gaussian { stddev } => {
                let r2 = (dx - 0.5) * (dx - 0.5) + (dy - 0.5) * (dy - 0.5);
                let v = stddev * stddev;
                if r2 >= 16.0 * v {
                    return 0.0;
                }
                let norm = 2.0 * std::f32::consts::PI * v * (1.0 - (-8.0f32).exp());
                (-r2 / (2.0 * v)).exp() / norm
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

/// The camera seen from a point in the scene (light tracing, BDPT's t = 1
/// strategies).
#[derive(Clone, Copy, Debug)]
pub struct CameraSample {
    /// The point on the lens (the eye for a pinhole).
    pub p: Vec3,
    /// Unit direction from the reference point to `p`.
    pub wi: Vec3,
    pub dist: f32,
    /// Importance arriving along `-wi` ([`Camera::we`]).
    pub we: f32,
    /// Solid-angle pdf of `wi` at the reference point (the lens point's
    /// area density converted; for a pinhole, whose lens is a point, the
    /// same conversion of a unit "area", as pbrt does).
    pub pdf: f32,
    /// The camera's own density, per unit solid angle, of the ray from
    /// `p` along `-wi` ([`Camera::pdf_we`]'s second value, which this
    /// saves recomputing: the raster position again).
    pub pdf_dir: f32,
    pub raster: [f32; 2],
}

/// Importance (pbrt-v4 section 5.4, Veach 1997 section 8.1): the camera's
/// sensitivity to light arriving through the lens point `o` from the
/// direction `-w` (`w` points into the scene, like a camera ray's), with
/// the density of camera rays it matches, such that a camera ray's
/// `we * cos / (pdf_pos * pdf_dir)` is 1. With A the area of the image
/// plane at distance 1 and L the lens area (1 for a pinhole):
/// `we = 1 / (A L cos^4)`, `pdf_pos = 1 / L`, `pdf_dir = 1 / (A cos^3)`.
impl Camera {
    fn image_plane_area(&self) -> f32 {
        let aspect = self.width as f32 / self.height as f32;
        4.0 * self.tan_half * self.tan_half * aspect
    }

    fn lens_area(&self) -> f32 {
        if self.aperture > 0.0 {
            std::f32::consts::PI * self.aperture * self.aperture
        } else {
            1.0
        }
    }

    /// The view direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// Whether the lens is a point (no aperture).
    pub fn is_pinhole(&self) -> bool {
        self.aperture <= 0.0
    }

    /// Where a camera ray from lens point `o` along `w` came from on the
    /// film, in raster coordinates; `None` off the film or behind.
    pub fn raster(&self, o: Vec3, w: Vec3) -> Option<[f32; 2]> {
        let cos = w.dot(self.forward);
        if !(cos > 0.0) {
            return None;
        }
        // The point the ray crosses the plane in focus at, seen from the eye,
        // scaled to the plane at distance 1 (a pinhole ray's own direction).
        let d = if self.aperture > 0.0 {
            let focus = o + w * (self.focus_distance / cos);
            (focus - self.eye) / self.focus_distance
        } else {
            w / cos
        };
        let aspect = self.width as f32 / self.height as f32;
        let x = (d.dot(self.right) / (self.tan_half * aspect) + 1.0) * 0.5 * self.width as f32;
        let y = (1.0 - d.dot(self.up) / self.tan_half) * 0.5 * self.height as f32;
        let inside = (0.0..self.width as f32).contains(&x) && (0.0..self.height as f32).contains(&y);
        inside.then_some([x, y])
    }

    /// Importance of a camera ray from `o` along `w`, and where it lands.
    pub fn we(&self, o: Vec3, w: Vec3) -> Option<(f32, [f32; 2])> {
        let raster = self.raster(o, w)?;
        let cos = w.dot(self.forward);
        let c2 = cos * cos;
        Some((1.0 / (self.image_plane_area() * self.lens_area() * c2 * c2), raster))
    }

    /// Densities (lens area, solid angle) of the camera ray from `o` along
    /// `w`; zero off the film.
    pub fn pdf_we(&self, o: Vec3, w: Vec3) -> (f32, f32) {
        if self.raster(o, w).is_none() {
            return (0.0, 0.0);
        }
        (1.0 / self.lens_area(), self.pdf_dir(w.dot(self.forward)))
    }

    /// The solid-angle density of a camera ray on the film at cosine `cos`
    /// to the view direction.
    #[inline]
    fn pdf_dir(&self, cos: f32) -> f32 {
        1.0 / (self.image_plane_area() * cos * cos * cos)
    }

    /// Samples a point on the lens seen from `p_ref` (`u` picks it; a
    /// pinhole has one). `None` when the camera cannot see `p_ref`.
    pub fn sample_wi(&self, p_ref: Vec3, u: [f32; 2]) -> Option<CameraSample> {
        let p = if self.aperture > 0.0 {
            let l = warp::concentric_disk(u[0], u[1]) * self.aperture;
            self.eye + self.right * l.x + self.up * l.y
        } else {
            self.eye
        };
        let to = p - p_ref;
        let dist = to.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = to / dist;
        let (we, raster) = self.we(p, -wi)?;
        let cos_lens = self.forward.dot(-wi);
        let pdf = dist * dist / (cos_lens * self.lens_area());
        let pdf_dir = self.pdf_dir(cos_lens);
        pdf.is_finite().then_some(CameraSample { p, wi, dist, we, pdf, pdf_dir, raster })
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
    fn importance_inverts_ray_generation_and_integrates_to_one() {
        let d = CameraParams {
            pose: CameraPose::LookAt { eye: Vec3::new(1.0, 2.0, 3.0), look_at: Vec3::new(0.5, 1.5, -4.0), up: Vec3::Y },
            fovy: 50.0,
            aperture: 0.0,
            focus_distance: None,
            filter: PixelFilter::Box,
        };
        for aperture in [0.0, 0.2] {
            let c = Camera::new(&CameraParams { aperture, focus_distance: Some(3.0), ..d }, 48, 32);
            let mut rng = crate::math::Pcg32::new(3, 9);
            // Every camera ray maps back to the film position it was made for,
            // and its weight we cos / (pdf_pos pdf_dir) is 1.
            for _ in 0..1000 {
                let (x, y) = (rng.next_f32() * 48.0, rng.next_f32() * 32.0);
                let r = c.generate_ray_lens(x, y, rng.next_2d());
                let (we, raster) = c.we(r.o, r.d).unwrap();
                assert!((raster[0] - x).abs() < 1e-3 && (raster[1] - y).abs() < 1e-3, "{raster:?} vs {x} {y}");
                let (pp, pd) = c.pdf_we(r.o, r.d);
                let cos = r.d.dot(c.forward());
                assert!((we * cos / (pp * pd) - 1.0).abs() < 1e-4);
            }
            // Sampling the lens from a point in view lands where a camera ray
            // through that point comes from.
            let target = c.generate_ray(10.5, 20.5).at(3.0);
            let s = c.sample_wi(target, [0.5, 0.5]).unwrap();
            assert!((s.raster[0] - 10.5).abs() < 1e-2 && (s.raster[1] - 20.5).abs() < 1e-2, "{:?}", s.raster);
            assert_eq!(s.pdf_dir, c.pdf_we(s.p, -s.wi).1);
            assert!(c.raster(c.eye, -c.forward()).is_none());
        }
    }

    #[test]
    fn filter_densities_integrate_to_one() {
        for f in [PixelFilter::Box, PixelFilter::Tent { radius: 1.0 }, PixelFilter::Gaussian { stddev: 0.5 }] {
            let (n, lo, hi) = (400, -2.0f32, 3.0f32);
            let h = (hi - lo) / n as f32;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    sum += f.density(lo + (i as f32 + 0.5) * h, lo + (j as f32 + 0.5) * h) as f64 * (h * h) as f64;
                }
            }
            assert!((sum - 1.0).abs() < 2e-3, "{f:?}: {sum}");
        }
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
