//! Lights and how they are chosen.
//!
//! Area lights are emissive triangles: each is sampled uniformly by area
//! and emits a constant radiance on the side its emission normal faces (or
//! both). Point, spot and directional lights are delta lights (reached only
//! by light sampling); the constant environment surrounds the scene. Lights
//! are picked in proportion to their power.

mod infinite;
mod point;

pub use infinite::{DirectionalLight, EnvironmentLight};
pub use point::{PointLight, SpotLight};

use crate::math::{warp, Rgb, Vec3};
use crate::registry::{builtin, param, LightRegistry, ParamKind as K, ParamValue as V};

/// Any light. Area lights are made from materials; the others come from
/// the light registry by name.
#[derive(Clone, Copy, Debug)]
pub enum Light {
    Area(AreaLight),
    Point(PointLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
    Environment(EnvironmentLight),
}

/// Where the scene is, for lights at infinity (their power, and where a
/// directional light's rays start).
#[derive(Clone, Copy, Debug)]
pub struct SceneSphere {
    pub center: Vec3,
    pub radius: f32,
}

impl Light {
    /// Samples incident light at `p_ref`. For delta lights `pdf` is 1 and
    /// `radiance` is the incident radiance's Dirac weight.
    #[inline]
    pub fn sample(&self, p_ref: Vec3, u: [f32; 2], sphere: &SceneSphere) -> Option<LightSample> {
        match self {
            Light::Area(l) => l.sample(p_ref, u),
            Light::Point(l) => l.sample(p_ref),
            Light::Spot(l) => l.sample(p_ref),
            Light::Directional(l) => Some(l.sample(sphere)),
            Light::Environment(l) => Some(l.sample(u)),
        }
    }

    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point(_) | Light::Spot(_) | Light::Directional(_))
    }

    pub fn power(&self, sphere: &SceneSphere) -> f32 {
        match self {
            Light::Area(l) => l.power(),
            Light::Point(l) => l.power(),
            Light::Spot(l) => l.power(),
            Light::Directional(l) => l.power(sphere),
            Light::Environment(l) => l.power(sphere),
        }
    }
}

/// Registers point, spot, directional and environment lights.
pub fn register_builtins(r: &mut LightRegistry) -> crate::Result<()> {
    r.register(
        "point",
        builtin(
            "isotropic point light",
            vec![
                param("position", K::Vector, V::Rgb([0.0; 3]), "position (x, y, z)"),
                param("intensity", K::Rgb, V::Rgb([1.0; 3]), "radiant intensity, W/sr per channel"),
            ],
            |p, _| Ok(Light::Point(PointLight { p: p.vector("position"), intensity: p.rgb("intensity") })),
        ),
    )?;
    r.register(
        "spot",
        builtin(
            "spot light with a smooth falloff between two cone half-angles",
            vec![
                param("position", K::Vector, V::Rgb([0.0; 3]), "position (x, y, z)"),
                param("look_at", K::Vector, V::Rgb([0.0, -1.0, 0.0]), "point the cone's axis goes through"),
                param("intensity", K::Rgb, V::Rgb([1.0; 3]), "radiant intensity on the axis, W/sr"),
                param("cutoff", K::Float, V::Float(30.0), "half-angle of the cone, degrees"),
                param("falloff_start", K::Float, V::Float(25.0), "half-angle where the falloff begins, degrees"),
            ],
            |p, _| {
                let pos = p.vector("position");
                let axis = (p.vector("look_at") - pos).normalize_or_zero();
                if axis == Vec3::ZERO {
                    return Err(crate::Error::Invalid("spot light: look_at equals position".into()));
                }
                let cutoff = (p.float("cutoff") as f32).clamp(0.01, 90.0).to_radians();
                let start = (p.float("falloff_start") as f32).to_radians().clamp(0.0, cutoff);
                Ok(Light::Spot(SpotLight { p: pos, axis, intensity: p.rgb("intensity"), cos_cutoff: cutoff.cos(), cos_start: start.cos() }))
            },
        ),
    )?;
    r.register(
        "directional",
        builtin(
            "light from one direction at infinity (the sun)",
            vec![
                param("direction", K::Vector, V::Rgb([0.0, -1.0, 0.0]), "direction the light travels"),
                param("irradiance", K::Rgb, V::Rgb([1.0; 3]), "irradiance on a surface facing it, W/m^2"),
            ],
            |p, _| {
                let d = p.vector("direction").normalize_or_zero();
                if d == Vec3::ZERO {
                    return Err(crate::Error::Invalid("directional light: direction is zero".into()));
                }
                Ok(Light::Directional(DirectionalLight { w: -d, irradiance: p.rgb("irradiance") }))
            },
        ),
    )?;
    r.register(
        "environment",
        builtin(
            "constant radiance from every direction at infinity",
            vec![param("radiance", K::Rgb, V::Rgb([1.0; 3]), "radiance, W/(sr m^2)")],
            |p, _| Ok(Light::Environment(EnvironmentLight { radiance: p.rgb("radiance") })),
        ),
    )?;
    Ok(())
}

#[derive(Clone, Copy, Debug)]
pub struct AreaLight {
    pub p0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit normal of the emitting side.
    pub n: Vec3,
    pub area: f32,
    pub radiance: Rgb,
    pub two_sided: bool,
}

/// A point sampled on a light, seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub p: Vec3,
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

impl AreaLight {
    pub fn new(v: [Vec3; 3], n: Vec3, radiance: Rgb, two_sided: bool) -> AreaLight {
        let e1 = v[1] - v[0];
        let e2 = v[2] - v[0];
        AreaLight { p0: v[0], e1, e2, n, area: 0.5 * e1.cross(e2).length(), radiance, two_sided }
    }

    /// Emitted power (W per channel, luminance-weighted), for light selection.
    pub fn power(&self) -> f32 {
        self.radiance.luminance() * self.area * crate::math::PI * if self.two_sided { 2.0 } else { 1.0 }
    }

    /// Radiance leaving the light toward direction `w` (pointing away from it).
    #[inline]
    pub fn emitted(&self, w: Vec3) -> Rgb {
        if self.two_sided || self.n.dot(w) > 0.0 {
            self.radiance
        } else {
            Rgb::BLACK
        }
    }

    /// Uniform area sampling, converted to solid angle at `p_ref`. None when
    /// the point cannot receive light (behind a one-sided light, or at it).
    #[inline]
    pub fn sample(&self, p_ref: Vec3, u: [f32; 2]) -> Option<LightSample> {
        let (b1, b2) = warp::uniform_triangle(u[0], u[1]);
        let p = self.p0 + self.e1 * b1 + self.e2 * b2;
        let d = p - p_ref;
        let dist2 = d.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let dist = dist2.sqrt();
        let wi = d / dist;
        let cos_l = -self.n.dot(wi);
        let (n, cos_l) = if cos_l > 0.0 {
            (self.n, cos_l)
        } else if self.two_sided && cos_l < 0.0 {
            (-self.n, -cos_l)
        } else {
            return None;
        };
        let pdf = dist2 / (cos_l * self.area);
        if !pdf.is_finite() {
            return None;
        }
        Some(LightSample { p, wi, dist, n, radiance: self.radiance, pdf, infinite: false })
    }

    /// Solid-angle pdf of reaching point `p` on this light from `p_ref` by
    /// `sample` (0 from behind a one-sided light).
    #[inline]
    pub fn pdf(&self, p_ref: Vec3, p: Vec3) -> f32 {
        let d = p - p_ref;
        let dist2 = d.length_squared();
        let cos_l = -self.n.dot(d) / dist2.sqrt();
        let cos_l = if self.two_sided { cos_l.abs() } else { cos_l };
        if cos_l <= 0.0 {
            return 0.0;
        }
        dist2 / (cos_l * self.area)
    }
}

/// Picks lights with probability proportional to power (a CDF searched by
/// bisection).
#[derive(Clone, Debug, Default)]
pub struct PowerLightSampler {
    cdf: Vec<f32>,
    pmf: Vec<f32>,
}

impl PowerLightSampler {
    pub fn new(lights: &[Light], sphere: &SceneSphere) -> PowerLightSampler {
        let powers: Vec<f64> = lights.iter().map(|l| l.power(sphere).max(0.0) as f64).collect();
        let total: f64 = powers.iter().sum();
        if !(total > 0.0) {
            return PowerLightSampler::default();
        }
        let mut acc = 0.0;
        let mut cdf = Vec::with_capacity(lights.len());
        for p in &powers {
            acc += p;
            cdf.push((acc / total) as f32);
        }
        *cdf.last_mut().unwrap() = 1.0;
        let pmf = powers.iter().map(|p| (p / total) as f32).collect();
        PowerLightSampler { cdf, pmf }
    }

    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    /// Index and probability of the chosen light.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if self.cdf.is_empty() {
            return None;
        }
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        // Skip zero-power entries that a u exactly on a CDF step could pick.
        let p = self.pmf[i];
        if p > 0.0 {
            Some((i, p))
        } else {
            None
        }
    }

    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf.get(i).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_light(radiance: f32, size: f32) -> AreaLight {
        AreaLight::new(
            [Vec3::ZERO, Vec3::new(size, 0.0, 0.0), Vec3::new(0.0, 0.0, size)],
            -Vec3::Y,
            Rgb::splat(radiance),
            false,
        )
    }

    #[test]
    fn selection_is_proportional_to_power() {
        let lights = [quad_light(1.0, 1.0), quad_light(3.0, 1.0), quad_light(0.0, 1.0), quad_light(1.0, 2.0)].map(Light::Area);
        let s = PowerLightSampler::new(&lights, &SceneSphere { center: Vec3::ZERO, radius: 1.0 });
        // Powers 1 : 3 : 0 : 4.
        assert!((s.pmf(0) - 0.125).abs() < 1e-6 && (s.pmf(1) - 0.375).abs() < 1e-6);
        assert_eq!(s.pmf(2), 0.0);
        let mut counts = [0usize; 4];
        let n = 80_000;
        for i in 0..n {
            let (k, p) = s.sample((i as f32 + 0.5) / n as f32).unwrap();
            assert_eq!(p, s.pmf(k));
            counts[k] += 1;
        }
        assert_eq!(counts[2], 0);
        assert!((counts[3] as f32 / n as f32 - 0.5).abs() < 1e-3);
    }

    #[test]
    fn one_sided_light_is_dark_from_behind_and_pdfs_agree() {
        let l = quad_light(2.0, 1.0);
        assert!(l.sample(Vec3::new(0.2, 1.0, 0.2), [0.3, 0.3]).is_none());
        let below = Vec3::new(0.2, -1.0, 0.2);
        let s = l.sample(below, [0.3, 0.6]).unwrap();
        assert!((l.pdf(below, s.p) - s.pdf).abs() < 1e-3 * s.pdf);
        assert_eq!(l.emitted(-s.wi), Rgb::splat(2.0));
        assert_eq!(l.emitted(s.wi), Rgb::BLACK);
    }

    #[test]
    fn solid_angle_pdf_integrates_to_the_subtended_angle() {
        // Monte Carlo estimate of the solid angle = E[1/pdf] must match
        // direct integration of the same triangle by a fine grid.
        let l = quad_light(1.0, 1.0);
        let p = Vec3::new(0.3, -0.5, 0.3);
        let mut r = crate::math::Pcg32::new(1, 1);
        let n = 200_000;
        let est: f64 = (0..n).map(|_| 1.0 / l.sample(p, r.next_2d()).unwrap().pdf as f64).sum::<f64>() / n as f64;
        let g = 600;
        let mut grid = 0.0f64;
        for i in 0..g {
            for j in 0..g - i {
                let (x, z) = ((i as f32 + 0.33) / g as f32, (j as f32 + 0.33) / g as f32);
                let d = Vec3::new(x, 0.0, z) - p;
                grid += (d.y.abs() / d.length().powi(3)) as f64 / (g * g) as f64;
            }
        }
        assert!((est - grid).abs() < 0.01 * grid, "{est} vs {grid}");
    }
}
