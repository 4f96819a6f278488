//! Phase functions: the angular distribution of light scattered in a
//! medium. Conventions as pbrt-v4's: `wo` points back toward where the
//! light is going (the viewer), `wi` toward where it comes from, both away
//! from the scattering point; `p(wo, wi)` is per unit solid angle and
//! integrates to 1 over the sphere, and sampling draws `wi` with density
//! exactly `p`, so a sample's weight `p / pdf` is 1.
//!
//! | name | parameter | p(wo, wi) |
//! |---|---|---|
//! | `isotropic` | none | 1 / 4π |
//! | `hg` | `g` in (-1, 1), the mean cosine of the deflection (> 0 forward) | Henyey–Greenstein (1941): (1 - g²) / (4π (1 + g² + 2g cos θ)^(3/2)), cos θ = wo · wi |

use crate::math::warp::uniform_sphere;
use crate::math::{Frame, Vec3, INV_4PI};

/// A phase function (built-ins only: the enum dispatches statically).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    Isotropic,
    HenyeyGreenstein { g: f32 },
}

/// A direction drawn from a phase function.
#[derive(Clone, Copy, Debug)]
pub struct PhaseSample {
    pub wi: Vec3,
    /// The phase function's value at `wi`, which is also its pdf.
    pub p: f32,
}

/// Below this |g| the Henyey–Greenstein inversion loses precision; the
/// function is isotropic to within 1e-3 there and is sampled as such.
const HG_ISOTROPIC: f32 = 1e-3;

/// The Henyey–Greenstein density at `cos_theta` = wo · wi.
#[inline]
pub fn henyey_greenstein(cos_theta: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g + 2.0 * g * cos_theta;
    INV_4PI * (1.0 - g * g) / (denom * denom.max(0.0).sqrt()).max(f32::MIN_POSITIVE)
}

impl Phase {
    /// The phase function's value (and pdf) for the pair.
    #[inline]
    pub fn p(&self, wo: Vec3, wi: Vec3) -> f32 {
        match *self {
            Phase::Isotropic => INV_4PI,
            Phase::HenyeyGreenstein { g } if g.abs() < HG_ISOTROPIC => INV_4PI,
            Phase::HenyeyGreenstein { g } => henyey_greenstein(wo.dot(wi).clamp(-1.0, 1.0), g),
        }
    }

    /// Draws `wi` with density `p(wo, ·)` from two uniform numbers.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: [f32; 2]) -> PhaseSample {
        let g = match *self {
            Phase::HenyeyGreenstein { g } if g.abs() >= HG_ISOTROPIC => g,
            _ => {
                let wi = uniform_sphere(u[0], u[1]);
                return PhaseSample { wi, p: INV_4PI };
            }
        };
        // The inverse of the CDF in cos θ (pbrt-v4's form, θ measured from wo).
        let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u[0]);
        let cos_theta = (-(1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0);
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * u[1];
        let local = Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta);
        let wi = Frame::from_z(wo).to_world(local).normalize();
        PhaseSample { wi, p: henyey_greenstein(cos_theta, g) }
    }

    /// The mean cosine between `-wo` and `wi` (the asymmetry `g`).
    pub fn mean_cosine(&self) -> f32 {
        match *self {
            Phase::Isotropic => 0.0,
            Phase::HenyeyGreenstein { g } => g,
        }
    }
}
