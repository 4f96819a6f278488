//! Lights, and how one is chosen for next-event estimation.
//!
//! Every light implements [`LightModel`]: sampling incident light at a
//! point, the solid-angle pdf of that sampling for a point or direction the
//! light was reached at by other means (MIS), the radiance it emits there,
//! finding it along a ray (for lights no BVH holds: the conformance suite's
//! pdf integral, lights at infinity), its power, its bounds and whether it
//! is a delta or an infinite light. The path tracer uses only this
//! interface, so a plugin's light is handled like a built-in.
//!
//! Area lights are emissive triangles the scene makes from materials
//! (sampled uniformly by area, one-sided unless `two_sided`); point, spot
//! and directional lights are delta lights (reached only by light
//! sampling); the environment surrounds the scene. A built-in is one file
//! and one line in the list below (docs/extending.md).

#[macro_use]
mod builtin;
pub mod conformance;
pub mod emission;
mod plugin;

pub use builtin::BuiltinLight;
pub use emission::{infinite_pdf_le, infinite_sample_le, EmissionSample};
pub use plugin::{light_entry, PluginLight};

use crate::geometry::Aabb;
use crate::guard::{record_panic, PluginPanic};
use crate::math::{Rgb, Vec3};
use crate::registry::Registry;

builtin_lights! {
    made_by_the_scene: area::AreaLight => Area;
    registered:
        point::PointLight => Point,
        spot::SpotLight => Spot,
        directional::DirectionalLight => Directional,
        environment::EnvironmentLight => Environment,
        envmap::EnvMapLight => EnvMap,
}

pub type LightRegistry = Registry<Light, crate::context::BuildContext>;

/// The interface every light implements (conventions: `wi` points from the
/// reference point toward the light, `w` away from the light; pdfs are per
/// unit solid angle at the reference point).
pub trait LightModel {
    /// Samples incident light at `p_ref`. For delta lights `pdf` is 1 and
    /// `radiance` is the incident radiance's Dirac weight. `None` when the
    /// light cannot reach `p_ref` (behind a one-sided light).
    fn sample_li(&self, p_ref: Vec3, u: [f32; 2], sphere: &SceneSphere) -> Option<LightSample>;
    /// The solid-angle pdf with which `sample_li` from `p_ref` picks `at`
    /// (0 for delta lights, and where `sample_li` never goes).
    fn pdf_li(&self, p_ref: Vec3, at: &LightHit) -> f32;
    /// Radiance leaving the light at `at` in direction `w`.
    fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb;
    /// Where the ray from `p` along unit `w` meets the light (never for
    /// delta lights; always for lights at infinity).
    fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit>;
    /// Emitted power (luminance-weighted W), for choosing lights.
    fn power(&self, sphere: &SceneSphere) -> f32;
    /// Where the light is (`None` at infinity).
    fn bounds(&self) -> Option<Aabb>;
    fn flags(&self) -> LightFlags;
    /// Samples a ray of emitted light ([`emission`]): `u_pos` the point,
    /// `u_dir` the direction. The default serves lights at infinity and
    /// emits nothing from others.
    fn sample_le(&self, u_pos: [f32; 2], u_dir: [f32; 2], sphere: &SceneSphere) -> Option<EmissionSample> {
        if self.flags().infinite {
            infinite_sample_le(self, u_pos, u_dir, sphere)
        } else {
            None
        }
    }
    /// Densities (area, solid angle) with which `sample_le` makes light
    /// leaving `at` (with surface normal `n`) along `w`; 0 for a delta.
    fn pdf_le(&self, at: &LightHit, n: Vec3, w: Vec3, sphere: &SceneSphere) -> (f32, f32) {
        let _ = (at, n);
        if self.flags().infinite {
            infinite_pdf_le(self, w, sphere)
        } else {
            (0.0, 0.0)
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LightFlags {
    /// A Dirac in position or direction: reached only by `sample_li`.
    pub delta: bool,
    /// At infinity: rays that escape the scene see it; shadow rays toward
    /// it have no end point.
    pub infinite: bool,
}

/// Where a ray reached a light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightHit {
    /// A point on its surface.
    Surface { p: Vec3 },
    /// A light at infinity, in direction `dir` (unit, from the scene toward
    /// the light).
    Infinite { dir: Vec3 },
}

/// A point sampled on a light, seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub p: Vec3,
    /// Bound on the absolute error of `p` per axis (zero where `p` is exact,
    /// e.g. a point light's position): shadow rays end at `p` offset past
    /// it (`math::offset_ray_origin`).
    pub p_err: Vec3,
    /// Unit direction from the reference point to `p`.
    pub wi: Vec3,
    pub dist: f32,
    /// Emission normal at `p`, oriented toward the reference point when the
    /// light is two-sided.
    pub n: Vec3,
    pub radiance: Rgb,
    /// Solid-angle pdf of `wi` given that this light was chosen (1 for
    /// delta lights).
    pub pdf: f32,
    /// At infinity: shadow rays have no end point.
    pub infinite: bool,
}

impl LightSample {
    /// The shadow ray from `origin` (a point already offset off its
    /// surface) to this sample: along `wi` without end for a light at
    /// infinity, else to `p` offset past its error box along `n` (so the
    /// light's own triangle cannot block it). `None` when the two ends
    /// meet (no direction between them).
    #[inline]
    pub fn shadow_ray(&self, origin: Vec3) -> Option<crate::math::Ray> {
        if self.infinite {
            return Some(crate::math::Ray { o: origin, d: self.wi, t_max: f32::INFINITY });
        }
        let to = crate::math::offset_ray_origin(self.p, self.p_err, self.n) - origin;
        let len = to.length();
        (len > 0.0).then(|| crate::math::Ray { o: origin, d: to / len, t_max: len })
    }
}

/// Where the scene is, for lights at infinity (their power, and where a
/// directional light's rays start).
#[derive(Clone, Copy, Debug)]
pub struct SceneSphere {
    pub center: Vec3,
    pub radius: f32,
}

/// A plugin light's call, or what an inert light returns if it panicked.
#[inline]
fn guarded<T>(r: Result<T, PluginPanic>, inert: T) -> T {
    r.unwrap_or_else(|p| {
        record_panic(&p);
        inert
    })
}
