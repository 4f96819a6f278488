//! Light from one direction at infinity (the sun): a delta direction,
//! reached only by light sampling.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `direction` | vector | (0, -1, 0) | direction the light travels |
//! | `irradiance` | rgb >= 0 | (1, 1, 1) | W/m^2 on a surface facing it |

use super::{BuiltinLight, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::error::{Error, ErrorKind};
use crate::geometry::Aabb;
use crate::math::{Rgb, Vec3, PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct DirectionalLight {
    /// Unit direction toward the light.
    pub w: Vec3,
    pub irradiance: Rgb,
}

impl LightModel for DirectionalLight {
    #[inline]
    fn sample_li(&self, _: Vec3, _: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        Some(LightSample { p: Vec3::ZERO, p_err: Vec3::ZERO, wi: self.w, dist: f32::INFINITY, n: -self.w, radiance: self.irradiance, pdf: 1.0, infinite: true })
    }
    fn pdf_li(&self, _: Vec3, _: &LightHit) -> f32 {
        0.0
    }
    fn radiance(&self, _: &LightHit, _: Vec3) -> Rgb {
        Rgb::BLACK
    }
    fn intersect(&self, _: Vec3, _: Vec3) -> Option<LightHit> {
        None
    }
    /// The flux through the scene's bounding sphere: E pi r^2.
    fn power(&self, s: &SceneSphere) -> f32 {
        PI * s.radius * s.radius * self.irradiance.luminance()
    }
    fn bounds(&self) -> Option<Aabb> {
        None
    }
    fn flags(&self) -> LightFlags {
        LightFlags { delta: true, infinite: true }
    }
}

impl BuiltinLight for DirectionalLight {
    const NAME: &'static str = "directional";
    const DOC: &'static str = "light from one direction at infinity (the sun)";

    fn params() -> Vec<ParamSpec> {
        vec![
            param("direction", ParamKind::Vector, ParamValue::Rgb([0.0, -1.0, 0.0]), "direction the light travels"),
            param("irradiance", ParamKind::Rgb, ParamValue::Rgb([1.0; 3]), "irradiance on a surface facing it, W/m^2").range(0.0, 1e20),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.push(Case::with("slanted, coloured", &[
            ("direction", ParamValue::Rgb([1.0, -2.0, 0.5])),
            ("irradiance", ParamValue::Rgb([3.0, 2.0, 1.0])),
        ]));
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<DirectionalLight> {
        let d = p.vector("direction").normalize_or_zero();
        if d == Vec3::ZERO {
            return Err(Error::new(ErrorKind::BadValue, "directional light: direction is zero"));
        }
        Ok(DirectionalLight { w: -d, irradiance: p.rgb("irradiance") })
    }
}
