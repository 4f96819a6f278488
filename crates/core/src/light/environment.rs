//! Constant radiance from every direction at infinity, sampled uniformly
//! over the sphere.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `radiance` | rgb >= 0 | (1, 1, 1) | W/(sr m^2), from every direction |

use super::{BuiltinLight, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::geometry::Aabb;
use crate::math::{warp, Rgb, Vec3, PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct EnvironmentLight {
    pub radiance: Rgb,
}

impl LightModel for EnvironmentLight {
    #[inline]
    fn sample_li(&self, _: Vec3, u: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        let wi = warp::uniform_sphere(u[0], u[1]);
        Some(LightSample { p: Vec3::ZERO, p_err: Vec3::ZERO, wi, dist: f32::INFINITY, n: -wi, radiance: self.radiance, pdf: warp::UNIFORM_SPHERE_PDF, infinite: true })
    }
    #[inline]
    fn pdf_li(&self, _: Vec3, at: &LightHit) -> f32 {
        match at {
            LightHit::Infinite { .. } => warp::UNIFORM_SPHERE_PDF,
            LightHit::Surface { .. } => 0.0,
        }
    }
    #[inline]
    fn radiance(&self, at: &LightHit, _: Vec3) -> Rgb {
        match at {
            LightHit::Infinite { .. } => self.radiance,
            LightHit::Surface { .. } => Rgb::BLACK,
        }
    }
    fn intersect(&self, _: Vec3, w: Vec3) -> Option<LightHit> {
        Some(LightHit::Infinite { dir: w })
    }
    /// The flux into the scene's bounding sphere: every point of it
    /// receives pi L from outside, over its area 4 pi r^2.
    fn power(&self, s: &SceneSphere) -> f32 {
        4.0 * PI * PI * s.radius * s.radius * self.radiance.luminance()
    }
    fn bounds(&self) -> Option<Aabb> {
        None
    }
    fn flags(&self) -> LightFlags {
        LightFlags { delta: false, infinite: true }
    }
}

impl BuiltinLight for EnvironmentLight {
    const NAME: &'static str = "environment";
    const DOC: &'static str = "constant radiance from every direction at infinity";

    fn params() -> Vec<ParamSpec> {
        vec![param("radiance", ParamKind::Rgb, ParamValue::Rgb([1.0; 3]), "radiance, W/(sr m^2)").range(0.0, 1e20)]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.push(Case::with("coloured", &[("radiance", ParamValue::Rgb([0.5, 2.0, 0.1]))]));
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<EnvironmentLight> {
        Ok(EnvironmentLight { radiance: p.rgb("radiance") })
    }
}
