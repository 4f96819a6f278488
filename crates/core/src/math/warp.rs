//! Warps from the unit square to directions and points, with their pdfs.
//! Solid-angle pdfs are per steradian; area pdfs per unit area.

use super::{Vec2, Vec3, INV_4PI, INV_PI, PI};

/// Concentric map of the square to the unit disk (Shirley & Chiu).
///
/// Branch-free: which wedge a point is in is random, so a branch on it
/// mispredicts half the time; and the angle's sine and cosine come from
/// [`sin_cos_quarter_turn`] rather than a libm call. In the wedge
/// `|a| > |b|` the angle is `pi/4 b/a` from the x axis; in the other it is
/// `pi/4 a/b` from the y axis, so there sine and cosine swap.
#[inline]
pub fn concentric_disk(u: f32, v: f32) -> Vec2 {
    let a = 2.0 * u - 1.0;
    let b = 2.0 * v - 1.0;
    let x_wedge = a.abs() > b.abs();
    let r = if x_wedge { a } else { b };
    let across = if x_wedge { b } else { a };
    // r is 0 only at the centre (a = b = 0), which maps to itself.
    let phi = if r == 0.0 { 0.0 } else { (PI / 4.0) * (across / r) };
    let (sin, cos) = sin_cos_quarter_turn(phi);
    let (x, y) = if x_wedge { (cos, sin) } else { (sin, cos) };
    Vec2::new(r * x, r * y)
}

/// `(sin x, cos x)` for `|x| <= pi/4`, within 2e-7 of the exact values:
/// the minimax polynomials of Cephes' `sinf`/`cosf` on that range.
#[inline]
pub fn sin_cos_quarter_turn(x: f32) -> (f32, f32) {
    let z = x * x;
    let sin = x + x * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    (sin, cos)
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
    // Selects, not a branch: which of u and v is smaller is random.
    let u_first = u < v;
    let half = 0.5 * if u_first { u } else { v };
    let b0 = if u_first { half } else { u - half };
    let b1 = if u_first { v - half } else { half };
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

    /// The textbook map, with its branch and libm's sine and cosine.
    fn concentric_disk_reference(u: f32, v: f32) -> Vec2 {
        let (a, b) = (2.0 * u as f64 - 1.0, 2.0 * v as f64 - 1.0);
        if a == 0.0 && b == 0.0 {
            return Vec2::ZERO;
        }
        let q = std::f64::consts::FRAC_PI_4;
        let (r, theta) = if a.abs() > b.abs() { (a, q * (b / a)) } else { (b, 2.0 * q - q * (a / b)) };
        Vec2::new((r * theta.cos()) as f32, (r * theta.sin()) as f32)
    }

    #[test]
    fn sine_and_cosine_of_a_quarter_turn_are_within_2e_7() {
        let q = std::f32::consts::FRAC_PI_4;
        for i in -100_000..=100_000 {
            let x = q * i as f32 / 100_000.0;
            let (s, c) = sin_cos_quarter_turn(x);
            let (es, ec) = (x as f64).sin_cos();
            assert!((s as f64 - es).abs() < 2e-7 && (c as f64 - ec).abs() < 2e-7, "x = {x}: {s} {c}");
        }
    }

    #[test]
    fn concentric_disk_is_the_textbook_map() {
        let mut r = Pcg32::new(11, 2);
        let edges = [0.0, 0.25, 0.5, 0.75, 1.0 - f32::EPSILON / 2.0, 0.5 + 1e-7, 0.5 - 3e-8];
        let grid = edges.iter().flat_map(|&u| edges.iter().map(move |&v| (u, v)));
        for (u, v) in grid.chain((0..200_000).map(|_| (r.next_f32(), r.next_f32()))) {
            let (d, e) = (concentric_disk(u, v), concentric_disk_reference(u, v));
            assert!((d - e).abs().max_element() < 5e-7, "({u}, {v}): {d} against {e}");
            assert!(d.length_squared() <= 1.0 + 1e-6, "({u}, {v}): {d} outside the disk");
        }
        assert_eq!(concentric_disk(0.5, 0.5), Vec2::ZERO);
    }

    #[test]
    fn triangle_barycentrics_are_heitz_s_map() {
        let mut r = Pcg32::new(6, 1);
        for _ in 0..100_000 {
            let (u, v) = (r.next_f32(), r.next_f32());
            let want = if u < v { (u / 2.0, v - u / 2.0) } else { (u - v / 2.0, v / 2.0) };
            assert_eq!(uniform_triangle(u, v), want, "({u}, {v})");
        }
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
