//! A spot light: a delta position whose intensity falls off with the angle
//! from its axis, smoothly (smoothstep in the cosine) between two cone
//! half-angles.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `position` | vector | (0, 0, 0) | the cone's apex |
//! | `look_at` | vector | (0, -1, 0) | a point on its axis |
//! | `intensity` | rgb >= 0 | (1, 1, 1) | on the axis, W/sr |
//! | `cutoff` | float in [0.01, 90] | 30 | half-angle of the cone, degrees |
//! | `falloff_start` | float in [0, 90] | 25 | half-angle where the falloff begins, degrees (at most `cutoff`) |

use super::point::delta_sample;
use super::{BuiltinLight, EmissionSample, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::error::{Error, ErrorKind};
use crate::geometry::Aabb;
use crate::math::{warp, Frame, Rgb, Vec3, PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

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
}

impl LightModel for SpotLight {
    #[inline]
    fn sample_li(&self, p_ref: Vec3, _: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        delta_sample(self.p, p_ref, |w_out| self.intensity * self.falloff(self.axis.dot(w_out)))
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
    /// I times the integral of the falloff over the sphere: smoothstep in
    /// the cosine integrates to half the falloff band, so this is exact.
    fn power(&self, _: &SceneSphere) -> f32 {
        self.intensity.luminance() * 2.0 * PI * (1.0 - 0.5 * (self.cos_start + self.cos_cutoff))
    }
    fn bounds(&self) -> Option<Aabb> {
        Some(Aabb::from_points(&[self.p]))
    }
    fn flags(&self) -> LightFlags {
        LightFlags { delta: true, infinite: false }
    }
    /// A uniform direction in the cutoff cone.
    fn sample_le(&self, _: [f32; 2], u: [f32; 2], _: &SceneSphere) -> Option<EmissionSample> {
        let w = Frame::from_z(self.axis).to_world(warp::uniform_cone(u[0], u[1], self.cos_cutoff)).normalize();
        let radiance = self.intensity * self.falloff(self.axis.dot(w));
        let pdf_dir = warp::uniform_cone_pdf(self.cos_cutoff);
        // A cone too narrow for f32 has no density to sample it by.
        if !pdf_dir.is_finite() {
            return None;
        }
        Some(EmissionSample { p: self.p, p_err: Vec3::ZERO, w, n: Vec3::ZERO, radiance, pdf_pos: 1.0, pdf_dir })
    }
    fn pdf_le(&self, _: &LightHit, _: Vec3, w: Vec3, _: &SceneSphere) -> (f32, f32) {
        let inside = self.axis.dot(w) >= self.cos_cutoff;
        (0.0, if inside { warp::uniform_cone_pdf(self.cos_cutoff) } else { 0.0 })
    }
}

impl BuiltinLight for SpotLight {
    const NAME: &'static str = "spot";
    const DOC: &'static str = "spot light with a smooth falloff between two cone half-angles";

    fn params() -> Vec<ParamSpec> {
        vec![
            param("position", ParamKind::Vector, ParamValue::Rgb([0.0; 3]), "position (x, y, z)"),
            param("look_at", ParamKind::Vector, ParamValue::Rgb([0.0, -1.0, 0.0]), "point the cone's axis goes through"),
            param("intensity", ParamKind::Rgb, ParamValue::Rgb([1.0; 3]), "radiant intensity on the axis, W/sr").range(0.0, 1e20),
            param("cutoff", ParamKind::Float, ParamValue::Float(30.0), "half-angle of the cone, degrees").range(0.01, 90.0),
            param("falloff_start", ParamKind::Float, ParamValue::Float(25.0), "half-angle where the falloff begins, degrees").range(0.0, 90.0),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        cases.push(Case::with("narrow, tilted", &[
            ("look_at", ParamValue::Rgb([1.0, -1.0, 0.3])),
            ("cutoff", ParamValue::Float(5.0)),
            ("falloff_start", ParamValue::Float(2.0)),
        ]));
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<SpotLight> {
        let pos = p.vector("position");
        let axis = (p.vector("look_at") - pos).normalize_or_zero();
        if axis == Vec3::ZERO {
            return Err(Error::new(ErrorKind::BadValue, "spot light: look_at equals position"));
        }
        let cutoff = (p.float("cutoff") as f32).to_radians();
        let start = (p.float("falloff_start") as f32).to_radians().min(cutoff);
        Ok(SpotLight { p: pos, axis, intensity: p.rgb("intensity"), cos_cutoff: cutoff.cos(), cos_start: start.cos() })
    }

    fn translate(&mut self, by: Vec3) {
        self.p += by;
    }
}
