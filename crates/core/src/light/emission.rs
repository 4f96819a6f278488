//! Light leaving a light: sampling an emitted ray (a point and a direction)
//! and the densities of one, for light tracing and BDPT's light subpaths.
//!
//! Densities are split as pbrt's `SampleLe` / `PdfLe` split them: `pdf_pos`
//! per unit area of the light's surface (per unit area of the disc the
//! scene is entered through, for lights at infinity), `pdf_dir` per unit
//! solid angle of the direction. A delta in position (point and spot lights)
//! has `pdf_pos` 1 in a sample and 0 from [`LightModel::pdf_le`]; a delta in
//! direction (directional) the same for `pdf_dir`. So a strategy that would
//! have to hit a delta by chance gets weight 0 in MIS.
//!
//! Lights at infinity need no code of their own: [`infinite_sample_le`]
//! picks the direction with the light's own `sample_li` (whose pdf does not
//! depend on the reference point) and the point on the disc of the scene's
//! bounding sphere facing it, so plugin lights at infinity emit too. Other
//! plugin lights emit nothing (`None`, pdfs 0): BDPT reaches them by its
//! camera strategies only, which is still unbiased.

use super::{LightHit, LightModel, SceneSphere};
use crate::math::{Frame, Rgb, Vec3, PI};

/// A ray of light leaving a light.
#[derive(Clone, Copy, Debug)]
pub struct EmissionSample {
    pub p: Vec3,
    /// Bound on the absolute error of `p` per axis (rays start past it).
    pub p_err: Vec3,
    /// Unit direction the light travels.
    pub w: Vec3,
    /// Surface normal at `p` on the side `w` leaves (zero for point lights;
    /// `w` for lights at infinity).
    pub n: Vec3,
    /// Radiance along `w` (area lights, lights at infinity), intensity
    /// (point, spot) or irradiance (directional).
    pub radiance: Rgb,
    /// Area density of `p` (1 for a delta in position).
    pub pdf_pos: f32,
    /// Solid-angle density of `w` (1 for a delta in direction).
    pub pdf_dir: f32,
}

/// `sample_le` of a light at infinity: `u_dir` picks the direction by the
/// light's `sample_li` from the scene's centre, `u_pos` a point on the disc
/// of the bounding sphere perpendicular to it, on the light's side.
pub fn infinite_sample_le<L: LightModel + ?Sized>(
    light: &L,
    u_pos: [f32; 2],
    u_dir: [f32; 2],
    sphere: &SceneSphere,
) -> Option<EmissionSample> {
    let ls = light.sample_li(sphere.center, u_dir, sphere)?;
    if !(ls.pdf > 0.0) || ls.radiance.is_black() {
        return None;
    }
    let w = -ls.wi;
    let frame = Frame::from_z(w);
    let d = crate::math::warp::concentric_disk(u_pos[0], u_pos[1]) * sphere.radius;
    let p = sphere.center + ls.wi * sphere.radius + frame.x * d.x + frame.y * d.y;
    Some(EmissionSample {
        p,
        p_err: Vec3::ZERO,
        w,
        n: w,
        radiance: ls.radiance,
        pdf_pos: 1.0 / (PI * sphere.radius * sphere.radius),
        pdf_dir: ls.pdf,
    })
}

/// `pdf_le` of a light at infinity for light travelling along `w`.
pub fn infinite_pdf_le<L: LightModel + ?Sized>(light: &L, w: Vec3, sphere: &SceneSphere) -> (f32, f32) {
    let pdf_dir = light.pdf_li(sphere.center, &LightHit::Infinite { dir: -w });
    (1.0 / (PI * sphere.radius * sphere.radius), pdf_dir)
}
