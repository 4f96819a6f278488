//! Floating-point error bounds and error-bounded ray origins (pbrt-v4,
//! Pharr, Jakob & Humphreys, ch. 6.8).
//!
//! A computed surface point carries a conservative bound on its absolute
//! error per axis (`p_err`): the exact point lies in the box `p ± p_err`.
//! A ray leaving the surface starts from the point pushed along the
//! geometric normal just past that box ([`offset_ray_origin`]), so it starts
//! on the side it leaves whatever the rounding was, and cannot hit the
//! surface it leaves (tests/geometry.rs and the stress suite's grazing row
//! check this down to 1e-6 rad, at scales 1e-5 to 1e5). Shadow rays end at
//! the light sample offset the same way, with no length epsilon.
//! There is no scene-scale epsilon and no fixed ULP count: the offset is as
//! large as the arithmetic that made the point could be wrong, at any scale
//! and any distance from the origin.

use glam::Vec3;

/// Unit roundoff of f32 (half an ULP of 1).
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// Higham's gamma(n) = n u / (1 - n u): the relative error bound of n
/// successive rounded operations.
#[inline]
pub const fn gamma(n: i32) -> f32 {
    (n as f32 * MACHINE_EPSILON) / (1.0 - n as f32 * MACHINE_EPSILON)
}

/// The smallest f32 greater than `x` (`x` itself for +inf and NaN).
#[inline]
pub fn next_float_up(x: f32) -> f32 {
    if x.is_infinite() && x > 0.0 || x.is_nan() {
        return x;
    }
    let x = if x == 0.0 { 0.0 } else { x }; // -0 -> +0
    let bits = x.to_bits();
    f32::from_bits(if x >= 0.0 { bits + 1 } else { bits - 1 })
}

/// The largest f32 less than `x` (`x` itself for -inf and NaN).
#[inline]
pub fn next_float_down(x: f32) -> f32 {
    if x.is_infinite() && x < 0.0 || x.is_nan() {
        return x;
    }
    let x = if x == 0.0 { -0.0 } else { x }; // +0 -> -0
    let bits = x.to_bits();
    f32::from_bits(if x > 0.0 { bits - 1 } else { bits + 1 })
}

/// Moves a ray origin `p` (with absolute error bound `p_err` per axis) off
/// its surface along the unit normal `n`, to the side `n` points to: by the
/// projection of the error box on `n`, then rounded one more float outward
/// on every axis the offset moves (the addition itself rounds).
///
/// Pass `-ng` to leave on the other side (refraction, or a shadow ray toward
/// the back).
#[inline]
pub fn offset_ray_origin(p: Vec3, p_err: Vec3, n: Vec3) -> Vec3 {
    let d = n.abs().dot(p_err);
    let offset = n * d;
    let po = p + offset;
    let away = |po: f32, o: f32| {
        if o > 0.0 {
            next_float_up(po)
        } else if o < 0.0 {
            next_float_down(po)
        } else {
            po
        }
    };
    Vec3::new(away(po.x, offset.x), away(po.y, offset.y), away(po.z, offset.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_floats_step_one_ulp_across_zero() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_float_down(1.0), 1.0 - f32::EPSILON / 2.0);
        assert_eq!(next_float_up(-0.0), f32::from_bits(1));
        assert_eq!(next_float_down(0.0), -f32::from_bits(1));
        assert_eq!(next_float_up(-f32::from_bits(1)), 0.0);
        assert_eq!(next_float_up(f32::MAX), f32::INFINITY);
        assert_eq!(next_float_down(f32::INFINITY), f32::MAX);
        assert!(gamma(3) > 3.0 * MACHINE_EPSILON && gamma(3) < 3.0001 * MACHINE_EPSILON);
    }

    #[test]
    fn the_origin_leaves_the_error_box_on_the_normal_side() {
        let p = Vec3::new(1e4, -3.0, 0.5);
        let err = Vec3::new(1e-3, 2e-6, 3e-7);
        let n = Vec3::new(0.6, -0.8, 0.0);
        let o = offset_ray_origin(p, err, n);
        // Every corner of the error box is strictly behind the origin's
        // plane along n.
        for i in 0..8 {
            let s = |k: usize| if i >> k & 1 == 0 { -1.0 } else { 1.0 };
            let corner = p + Vec3::new(s(0) * err.x, s(1) * err.y, s(2) * err.z);
            assert!(((o - corner).as_dvec3()).dot(n.as_dvec3()) > 0.0, "corner {corner:?}");
        }
        // Untouched along an axis the normal has no component on.
        assert_eq!(o.z, p.z);
    }
}
