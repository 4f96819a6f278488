//! An environment map: radiance from every direction at infinity, read
//! from a latitude-longitude texture (usually an `image` of an EXR or
//! Radiance HDR file), importance-sampled.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `radiance` | rgb or texture | 1 | the map, W/(sr m^2); u along the azimuth, v = 1 at the zenith |
//! | `scale` | float >= 0 | 1 | multiplies the map |
//! | `rotate_axis`, `rotate_degrees` | vector, float | (0, 1, 0), 0 | the map's rotation into the world (Mitsuba's `to_world`) |
//!
//! Directions follow Mitsuba 3's `envmap`: in the map's frame (+y up) a
//! direction d has azimuth u = atan2(d.x, -d.z) / 2π (wrapped to [0, 1))
//! and polar angle θ = acos(d.y); the image's top row is the zenith (v = 1
//! in our UVs, whose v = 0 is an image's bottom row). Radiance is the
//! texture's bilinear lookup.
//!
//! Sampling: a piecewise-constant density over the texture's texels (a
//! 256 x 128 grid for a procedural texture), each cell weighted by the
//! largest luminance of the texels its bilinear lookups read (so no
//! direction with radiance has density 0) times sin θ at its centre; the
//! solid-angle pdf is the cell density / (2π² sin θ). A constant map is
//! sampled uniformly over the sphere, exactly as `environment` is, so the
//! two render the same image bit for bit.

use super::{BuiltinLight, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::geometry::Aabb;
use crate::math::distribution::Distribution2D;
use crate::math::{warp, Rgb, Vec2, Vec3, PI};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;
use glam::Mat3;
use std::sync::Arc;

/// The grid a texture without texels of its own is sampled on.
const PROCEDURAL_GRID: (usize, usize) = (256, 128);

#[derive(Clone, Debug)]
pub struct EnvMapLight {
    radiance: TexParam,
    scale: f32,
    /// Map frame to world (a rotation), and back.
    to_world: Mat3,
    to_local: Mat3,
    rotated: bool,
    /// None for a constant map (uniform sampling).
    dist: Option<Arc<Distribution2D>>,
    /// ∫ luminance dω, for `power`.
    integral: f32,
}

/// (u, v) of the map for a local direction: v = θ / π, 0 at the zenith.
fn direction_uv(d: Vec3) -> (f32, f32) {
    let u = (d.x.atan2(-d.z) * (0.5 / PI)).rem_euclid(1.0);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

fn uv_direction(u: f32, v: f32) -> (Vec3, f32) {
    let (phi, theta) = (2.0 * PI * u, PI * v);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    (Vec3::new(sp * st, ct, -cp * st), st)
}

impl EnvMapLight {
    pub fn new(radiance: TexParam, scale: f32, to_world: Mat3) -> EnvMapLight {
        let to_local = to_world.transpose();
        let rotated = to_world != Mat3::IDENTITY;
        let lum = |uv: Vec2| (radiance.eval(uv) * scale).luminance().max(0.0);
        if radiance.is_const() {
            let integral = 4.0 * PI * lum(Vec2::ZERO);
            return EnvMapLight { radiance, scale, to_world, to_local, rotated, dist: None, integral };
        }
        let (nx, ny) = radiance.resolution().map_or(PROCEDURAL_GRID, |(w, h)| (w as usize, h as usize));
        // Luminance at texel (or grid cell) centres, row 0 at the zenith.
        let at = |i: usize, j: usize| lum(Vec2::new((i as f32 + 0.5) / nx as f32, 1.0 - (j as f32 + 0.5) / ny as f32));
        let texels: Vec<f32> = (0..ny).flat_map(|j| (0..nx).map(move |i| (i, j))).map(|(i, j)| at(i, j)).collect();
        let texel = |i: isize, j: isize| texels[j.clamp(0, ny as isize - 1) as usize * nx + i.rem_euclid(nx as isize) as usize];
        let mut func = Vec::with_capacity(nx * ny);
        let mut integral = 0.0f64;
        for j in 0..ny {
            let sin_theta = (PI * (j as f32 + 0.5) / ny as f32).sin();
            for i in 0..nx {
                let (ii, jj) = (i as isize, j as isize);
                let mut m = 0.0f32;
                for dj in -1..=1 {
                    for di in -1..=1 {
                        m = m.max(texel(ii + di, jj + dj));
                    }
                }
                func.push(m * sin_theta);
                integral += (texel(ii, jj) * sin_theta) as f64;
            }
        }
        // Each cell spans 2π/nx in azimuth and π/ny in θ.
        let integral = (integral * (2.0 * PI as f64 / nx as f64) * (PI as f64 / ny as f64)) as f32;
        let dist = Some(Arc::new(Distribution2D::new(&func, nx, ny)));
        EnvMapLight { radiance, scale, to_world, to_local, rotated, dist, integral }
    }

    fn eval_local(&self, d: Vec3) -> Rgb {
        let (u, v) = direction_uv(d);
        self.radiance.eval(Vec2::new(u, 1.0 - v)) * self.scale
    }

    fn pdf_local(&self, d: Vec3) -> f32 {
        let Some(dist) = &self.dist else { return warp::UNIFORM_SPHERE_PDF };
        let (u, v) = direction_uv(d);
        let sin_theta = (1.0 - d.y * d.y).max(0.0).sqrt();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        dist.pdf([u, v]) / (2.0 * PI * PI * sin_theta)
    }
}

impl LightModel for EnvMapLight {
    fn sample_li(&self, _: Vec3, u: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        let local = match &self.dist {
            None => warp::uniform_sphere(u[0], u[1]),
            Some(dist) => {
                let (p, pdf_uv) = dist.sample(u);
                let (d, sin_theta) = uv_direction(p[0], p[1]);
                if sin_theta <= 0.0 || pdf_uv <= 0.0 {
                    return None;
                }
                d
            }
        };
        let (wi, local) = if self.rotated {
            let wi = (self.to_world * local).normalize();
            (wi, self.to_local * wi)
        } else {
            (local, local)
        };
        // The density where the direction landed, as `pdf_li` finds it (a
        // sample on a cell's edge may round into its neighbour).
        let pdf = self.pdf_local(local);
        if pdf <= 0.0 {
            return None;
        }
        let radiance = self.eval_local(local);
        Some(LightSample { p: Vec3::ZERO, p_err: Vec3::ZERO, wi, dist: f32::INFINITY, n: -wi, radiance, pdf, infinite: true })
    }

    fn pdf_li(&self, _: Vec3, at: &LightHit) -> f32 {
        match at {
            LightHit::Infinite { dir } => self.pdf_local(if self.rotated { self.to_local * *dir } else { *dir }),
            LightHit::Surface { .. } => 0.0,
        }
    }

    fn radiance(&self, at: &LightHit, _: Vec3) -> Rgb {
        match at {
            LightHit::Infinite { dir } => self.eval_local(if self.rotated { self.to_local * *dir } else { *dir }),
            LightHit::Surface { .. } => Rgb::BLACK,
        }
    }

    fn intersect(&self, _: Vec3, w: Vec3) -> Option<LightHit> {
        Some(LightHit::Infinite { dir: w })
    }

    /// As the constant environment's: π r² times ∫ L dω.
    fn power(&self, s: &SceneSphere) -> f32 {
        PI * s.radius * s.radius * self.integral
    }

    fn bounds(&self) -> Option<Aabb> {
        None
    }

    fn flags(&self) -> LightFlags {
        LightFlags { delta: false, infinite: true }
    }
}

impl BuiltinLight for EnvMapLight {
    const NAME: &'static str = "envmap";
    const DOC: &'static str = "an importance-sampled latitude-longitude environment map at infinity";

    fn params() -> Vec<ParamSpec> {
        vec![
            param("radiance", ParamKind::Spectrum, ParamValue::Rgb([1.0; 3]), "the map (u: azimuth, v = 1: zenith), W/(sr m^2)"),
            param("scale", ParamKind::Float, ParamValue::Float(1.0), "multiplies the map").range(0.0, 1e20),
            param("rotate_axis", ParamKind::Vector, ParamValue::Rgb([0.0, 1.0, 0.0]), "axis of the map's rotation into the world"),
            param("rotate_degrees", ParamKind::Float, ParamValue::Float(0.0), "angle of that rotation"),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let tex = || ParamValue::Texture { texture: super::conformance::TEXTURE.into() };
        cases.push(Case::with("checker map", &[("radiance", tex())]));
        cases.push(Case::with("checker map, rotated", &[
            ("radiance", tex()),
            ("rotate_axis", ParamValue::Rgb([1.0, 0.3, 0.0])),
            ("rotate_degrees", ParamValue::Float(70.0)),
        ]));
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<EnvMapLight> {
        let axis = p.vector("rotate_axis");
        let degrees = p.float("rotate_degrees") as f32;
        let rot = if degrees == 0.0 {
            Mat3::IDENTITY
        } else {
            let a = axis.normalize_or_zero();
            if a == Vec3::ZERO {
                return Err(crate::Error::new(crate::ErrorKind::BadValue, "rotate_axis must be non-zero"));
            }
            Mat3::from_axis_angle(a, degrees.to_radians())
        };
        Ok(EnvMapLight::new(ctx.tex_param(p, "radiance")?, p.float("scale") as f32, rot))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    #[test]
    fn directions_and_map_coordinates_invert_each_other() {
        for (u, v) in [(0.1, 0.3), (0.6, 0.5), (0.95, 0.8)] {
            let (d, _) = uv_direction(u, v);
            let (u2, v2) = direction_uv(d);
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "({u}, {v}) -> ({u2}, {v2})");
        }
        // Mitsuba's axes: u = 0 looks down -z, the zenith is +y.
        assert!((uv_direction(0.0, 0.5).0 - Vec3::NEG_Z).length() < 1e-6);
        assert!((uv_direction(0.3, 0.0).0 - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn a_constant_map_samples_and_evaluates_as_the_constant_environment() {
        let c = Rgb::new(0.5, 1.0, 2.0);
        let env = super::super::EnvironmentLight { radiance: c };
        let map = EnvMapLight::new(TexParam::constant(c), 1.0, Mat3::IDENTITY);
        let s = SceneSphere { center: Vec3::ZERO, radius: 2.0 };
        let mut rng = Pcg32::new(1, 2);
        for _ in 0..100 {
            let u = [rng.next_f32(), rng.next_f32()];
            let (a, b) = (env.sample_li(Vec3::ZERO, u, &s).unwrap(), map.sample_li(Vec3::ZERO, u, &s).unwrap());
            assert_eq!((a.wi, a.pdf, a.radiance), (b.wi, b.pdf, b.radiance));
        }
        assert!((env.power(&s) - map.power(&s)).abs() < 1e-3 * env.power(&s));
    }
}
