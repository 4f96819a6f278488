//! An isotropic point light: a delta position, reached only by light
//! sampling.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `position` | vector | (0, 0, 0) | where it is |
//! | `intensity` | rgb >= 0 | (1, 1, 1) | radiant intensity, W/sr |

use super::{BuiltinLight, EmissionSample, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::geometry::Aabb;
use crate::math::{warp, Rgb, Vec3, PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct PointLight {
    pub p: Vec3,
    pub intensity: Rgb,
}

impl LightModel for PointLight {
    #[inline]
    fn sample_li(&self, p_ref: Vec3, _: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        delta_sample(self.p, p_ref, |_| self.intensity)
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
    fn power(&self, _: &SceneSphere) -> f32 {
        4.0 * PI * self.intensity.luminance()
    }
    fn bounds(&self) -> Option<Aabb> {
        Some(Aabb::from_points(&[self.p]))
    }
    fn flags(&self) -> LightFlags {
        LightFlags { delta: true, infinite: false }
    }
    /// A uniform direction.
    fn sample_le(&self, _: [f32; 2], u: [f32; 2], _: &SceneSphere) -> Option<EmissionSample> {
        let w = warp::uniform_sphere(u[0], u[1]);
        Some(EmissionSample { p: self.p, p_err: Vec3::ZERO, w, n: Vec3::ZERO, radiance: self.intensity, pdf_pos: 1.0, pdf_dir: warp::UNIFORM_SPHERE_PDF })
    }
    fn pdf_le(&self, _: &LightHit, _: Vec3, _: Vec3, _: &SceneSphere) -> (f32, f32) {
        (0.0, warp::UNIFORM_SPHERE_PDF)
    }
}

impl BuiltinLight for PointLight {
    const NAME: &'static str = "point";
    const DOC: &'static str = "isotropic point light";

    fn params() -> Vec<ParamSpec> {
        vec![
            param("position", ParamKind::Vector, ParamValue::Rgb([0.0; 3]), "position (x, y, z)"),
            param("intensity", ParamKind::Rgb, ParamValue::Rgb([1.0; 3]), "radiant intensity, W/sr per channel").range(0.0, 1e20),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.push(Case::with("coloured, off the origin", &[
            ("position", ParamValue::Rgb([1.0, -2.0, 0.5])),
            ("intensity", ParamValue::Rgb([5.0, 2.0, 0.5])),
        ]));
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<PointLight> {
        Ok(PointLight { p: p.vector("position"), intensity: p.rgb("intensity") })
    }

    fn translate(&mut self, by: Vec3) {
        self.p += by;
    }
}

/// A delta light at `p` seen from `p_ref`: intensity toward `-wi` over
/// distance squared.
#[inline]
pub(super) fn delta_sample(p: Vec3, p_ref: Vec3, intensity: impl Fn(Vec3) -> Rgb) -> Option<LightSample> {
    let d = p - p_ref;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    let dist = dist2.sqrt();
    let wi = d / dist;
    let radiance = intensity(-wi) / dist2;
    if radiance.is_black() || !radiance.is_finite() {
        return None;
    }
    Some(LightSample { p, p_err: Vec3::ZERO, wi, dist, n: -wi, radiance, pdf: 1.0, infinite: false })
}
