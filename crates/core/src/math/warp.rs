//! Warps from the unit square to directions and points, with their pdfs.
//! Solid-angle pdfs are per steradian; area pdfs per unit area.

use super::{Vec2, Vec3, INV_4PI, INV_PI, PI};

/// Concentric map of the square to the unit disk (Shirley & Chiu).
#[inline]
pub fn concentric_disk(u: f32, v: f32) -> Vec2 {
    let a = 2.0 * u - 1.0;
    let b = 2.0 * v - 1.0;
    if a == 0.0 && b == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if a.abs() > b.abs() { (a, (PI / 4.0) * (b / a)) } else { (b, PI / 2.0 - (PI / 4.0) * (a / b)) };
    Vec2::new(r * theta.cos(), r * theta.sin())
}

/// Cosine-weighted hemisphere around +z; pdf = cos(theta) / pi.
#[inline]
pub fn cosine_hemisphere(u: f32, v: f32) -> Vec3 {
    let d = concentric_disk(u, v);
    let z = (1.0 - d.x * d.x - d.y * d.y).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

#[inline]
pub fn uniform_sphere(u: f32, v: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = INV_4PI;

/// Uniform direction in the cone of half-angle acos(cos_max) around +z.
#[inline]
pub fn uniform_cone(u: f32, v: f32, cos_max: f32) -> Vec3 {
    let cos_t = 1.0 - u * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentrics on a triangle (Heitz 2019, low distortion, no sqrt):
/// returns (b0, b1); b2 = 1 - b0 - b1.
#[inline]
pub fn uniform_triangle(u: f32, v: f32) -> (f32, f32) {
    let (b0, b1);
    if u < v {
        b0 = u / 2.0;
        b1 = v - b0;
    } else {
        b1 = v / 2.0;
        b0 = u - b1;
    }
    (b0, b1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    #[test]
    fn cosine_hemisphere_has_mean_cos_two_thirds() {
        // E[cos] under pdf cos/pi is 2/3.
        let mut r = Pcg32::new(3, 3);
        let n = 200_000;
        let mut s = 0.0f64;
        for _ in 0..n {
            let d = cosine_hemisphere(r.next_f32(), r.next_f32());
            assert!((d.length() - 1.0).abs() < 1e-4 && d.z >= 0.0);
            s += d.z as f64;
        }
        assert!((s / n as f64 - 2.0 / 3.0).abs() < 3e-3);
    }

    #[test]
    fn triangle_barycentrics_are_uniform() {
        // Mean barycentric of a uniform triangle sample is 1/3 each.
        let mut r = Pcg32::new(5, 9);
        let n = 200_000;
        let (mut s0, mut s1) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let (b0, b1) = uniform_triangle(r.next_f32(), r.next_f32());
            assert!(b0 >= 0.0 && b1 >= 0.0 && b0 + b1 <= 1.0 + 1e-6);
            s0 += b0 as f64;
            s1 += b1 as f64;
        }
        assert!((s0 / n as f64 - 1.0 / 3.0).abs() < 3e-3);
        assert!((s1 / n as f64 - 1.0 / 3.0).abs() < 3e-3);
    }

    #[test]
    fn cone_stays_in_cone() {
        let mut r = Pcg32::new(1, 1);
        for _ in 0..10_000 {
            let d = uniform_cone(r.next_f32(), r.next_f32(), 0.9);
            assert!(d.z >= 0.9 - 1e-6);
        }
    }
}
