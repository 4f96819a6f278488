//! Lights at infinity: a directional light (delta in direction) and a
//! constant environment (uniform sphere sampling).
//!
//! | light | parameter | default | meaning |
//! |---|---|---|---|
//! | `directional` | `direction` | (0, -1, 0) | direction the light travels |
//! | | `irradiance` | (1, 1, 1) | W/m^2 on a surface facing it |
//! | `environment` | `radiance` | (1, 1, 1) | from every direction |

use super::{LightSample, SceneSphere};
use crate::math::{warp, Rgb, Vec3, PI};

#[derive(Clone, Copy, Debug)]
pub struct DirectionalLight {
    /// Unit direction toward the light.
    pub w: Vec3,
    pub irradiance: Rgb,
}

impl DirectionalLight {
    #[inline]
    pub fn sample(&self, _sphere: &SceneSphere) -> LightSample {
        LightSample { p: Vec3::ZERO, wi: self.w, dist: f32::INFINITY, n: -self.w, radiance: self.irradiance, pdf: 1.0, infinite: true }
    }

    pub fn power(&self, s: &SceneSphere) -> f32 {
        PI * s.radius * s.radius * self.irradiance.luminance()
    }
}

#[derive(Clone, Copy, Debug)]
pub struct EnvironmentLight {
    pub radiance: Rgb,
}

impl EnvironmentLight {
    #[inline]
    pub fn sample(&self, u: [f32; 2]) -> LightSample {
        let wi = warp::uniform_sphere(u[0], u[1]);
        LightSample { p: Vec3::ZERO, wi, dist: f32::INFINITY, n: -wi, radiance: self.radiance, pdf: warp::UNIFORM_SPHERE_PDF, infinite: true }
    }

    /// Solid-angle pdf of `sample` for any direction.
    pub fn pdf(&self) -> f32 {
        warp::UNIFORM_SPHERE_PDF
    }

    pub fn power(&self, s: &SceneSphere) -> f32 {
        4.0 * PI * PI * s.radius * s.radius * self.radiance.luminance()
    }
}
