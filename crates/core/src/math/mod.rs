//! Small maths kit: colours, rays, local frames, warps, random numbers.
//!
//! Conventions: directions are `glam::Vec3` (unit length unless a name says
//! otherwise), colours are [`Rgb`] so that one can never be passed for the
//! other. Local shading frames have z along the normal (pbrt's convention).

pub mod distribution;
mod frame;
mod offset;
pub mod quadrature;
mod rgb;
mod rng;
pub mod spectrum;
pub mod stats;
pub mod warp;

pub use frame::Frame;
pub use offset::{gamma, next_float_down, next_float_up, offset_ray_origin, MACHINE_EPSILON};
pub use rgb::Rgb;
pub use rng::{hash_u64, rng_for, Pcg32};

pub use glam::{Vec2, Vec3};

pub const PI: f32 = std::f32::consts::PI;
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
pub const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
pub const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;
/// The largest f32 below 1: where a number meant to be in [0, 1) is clamped.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// A ray `o + t d`, valid for `t` in `(0, t_max)`. `d` need not be unit length
/// for intersection, but every ray the integrators make has a unit `d`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_max: f32,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, t_max: f32::INFINITY }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Power heuristic with beta = 2 (Veach), for one sample from each strategy.
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let a = pdf_a * pdf_a;
    let b = pdf_b * pdf_b;
    if a.is_infinite() {
        return 1.0;
    }
    if a + b == 0.0 {
        0.0
    } else {
        a / (a + b)
    }
}
