//! Point and spot lights: delta positions, reached only by light sampling.
//!
//! | light | parameter | default | meaning |
//! |---|---|---|---|
//! | `point` | `position` | (0, 0, 0) | |
//! | | `intensity` | (1, 1, 1) | radiant intensity, W/sr |
//! | `spot` | `position`, `look_at` | | the cone's apex and a point on its axis |
//! | | `intensity` | (1, 1, 1) | on the axis, W/sr |
//! | | `cutoff`, `falloff_start` | 30, 25 | cone half-angles, degrees; smoothstep between |

use super::LightSample;
use crate::math::{Rgb, Vec3, PI};

#[derive(Clone, Copy, Debug)]
pub struct PointLight {
    pub p: Vec3,
    pub intensity: Rgb,
}

impl PointLight {
    #[inline]
    pub fn sample(&self, p_ref: Vec3) -> Option<LightSample> {
        delta_sample(self.p, p_ref, |_| self.intensity)
    }

    pub fn power(&self) -> f32 {
        4.0 * PI * self.intensity.luminance()
    }
}

#[derive(Clone, Copy, Debug)]
pub struct SpotLight {
    pub p: Vec3,
    pub axis: Vec3,
    pub intensity: Rgb,
    pub cos_cutoff: f32,
    pub cos_start: f32,
}

impl SpotLight {
    /// Smoothstep from the cutoff (0) to the falloff start (1).
    fn falloff(&self, cos_t: f32) -> f32 {
        if cos_t <= self.cos_cutoff {
            return 0.0;
        }
        if cos_t >= self.cos_start {
            return 1.0;
        }
        let t = (cos_t - self.cos_cutoff) / (self.cos_start - self.cos_cutoff);
        t * t * (3.0 - 2.0 * t)
    }

    #[inline]
    pub fn sample(&self, p_ref: Vec3) -> Option<LightSample> {
        delta_sample(self.p, p_ref, |w_out| self.intensity * self.falloff(self.axis.dot(w_out)))
    }

    pub fn power(&self) -> f32 {
        // pbrt-v4's approximation: the cone's solid angle at mid-falloff.
        self.intensity.luminance() * 2.0 * PI * (1.0 - 0.5 * (self.cos_start + self.cos_cutoff))
    }
}

/// A delta light at `p` seen from `p_ref`: intensity / distance^2.
#[inline]
fn delta_sample(p: Vec3, p_ref: Vec3, intensity: impl Fn(Vec3) -> Rgb) -> Option<LightSample> {
    let d = p - p_ref;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    let dist = dist2.sqrt();
    let wi = d / dist;
    let radiance = intensity(-wi) / dist2;
    if radiance.is_black() {
        return None;
    }
    Some(LightSample { p, wi, dist, n: -wi, radiance, pdf: 1.0, infinite: false })
}
