//! Area lights: emissive triangles, made by the scene from the materials a
//! light names (not by registry name). Each emits a constant radiance on
//! the side its emission normal faces, or on both sides, and is sampled
//! uniformly by area, converted to solid angle at the reference point.

use super::{EmissionSample, LightFlags, LightHit, LightModel, LightSample, SceneSphere};
use crate::geometry::{barycentric_point, intersect_triangle, Aabb, RayPrecomp};
use crate::math::{warp, Frame, Rgb, Vec3, INV_PI, PI};

#[derive(Clone, Copy, Debug)]
pub struct AreaLight {
    /// The triangle's vertices, in the BVH's order (barycentrics agree).
    pub v: [Vec3; 3],
    /// Unit normal of the emitting side.
    pub n: Vec3,
    pub area: f32,
    pub radiance: Rgb,
    pub two_sided: bool,
    /// The scene triangle it is (None for a light alone): shadow rays
    /// toward it ignore that triangle.
    pub prim: Option<u32>,
}

impl AreaLight {
    pub fn new(v: [Vec3; 3], n: Vec3, radiance: Rgb, two_sided: bool) -> AreaLight {
        let e1 = v[1] - v[0];
        let e2 = v[2] - v[0];
        AreaLight { v, n, area: 0.5 * e1.cross(e2).length(), radiance, two_sided, prim: None }
    }

    pub fn translate(&mut self, by: Vec3) {
        self.v = self.v.map(|p| p + by);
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

    /// Solid-angle pdf of reaching point `p` on this light from `p_ref` by
    /// `sample_li` (0 from behind a one-sided light).
    #[inline]
    pub fn pdf(&self, p_ref: Vec3, p: Vec3) -> f32 {
        let d = p - p_ref;
        let dist2 = d.length_squared();
        let cos_l = -self.n.dot(d) / dist2.sqrt();
        let cos_l = if self.two_sided { cos_l.abs() } else { cos_l };
        if !(cos_l > 0.0) {
            return 0.0;
        }
        dist2 / (cos_l * self.area)
    }
}

impl LightModel for AreaLight {
    #[inline]
    fn sample_li(&self, p_ref: Vec3, u: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        let (b1, b2) = warp::uniform_triangle(u[0], u[1]);
        let (p, p_err) = barycentric_point(&self.v, b1, b2);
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
        Some(LightSample { p, p_err, wi, dist, n, radiance: self.radiance, pdf, infinite: false })
    }

    #[inline]
    fn pdf_li(&self, p_ref: Vec3, at: &LightHit) -> f32 {
        match at {
            LightHit::Surface { p } => self.pdf(p_ref, *p),
            LightHit::Infinite { .. } => 0.0,
        }
    }

    #[inline]
    fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb {
        match at {
            LightHit::Surface { .. } => self.emitted(w),
            LightHit::Infinite { .. } => Rgb::BLACK,
        }
    }

    fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit> {
        let h = intersect_triangle(&RayPrecomp::new(p, w), &self.v, f32::INFINITY)?;
        Some(LightHit::Surface { p: barycentric_point(&self.v, h.b1, h.b2).0 })
    }

    /// pi L A per lit side (the luminance of L).
    fn power(&self, _: &SceneSphere) -> f32 {
        self.radiance.luminance() * self.area * PI * if self.two_sided { 2.0 } else { 1.0 }
    }

    fn bounds(&self) -> Option<Aabb> {
        Some(Aabb::from_points(&self.v))
    }

    fn flags(&self) -> LightFlags {
        LightFlags::default()
    }

    /// A uniform point and a cosine-weighted direction on the emitting side
    /// (a two-sided light picks its side with probability 1/2, from the
    /// first half or the second of `u_dir[0]`).
    fn sample_le(&self, u_pos: [f32; 2], u_dir: [f32; 2], _: &SceneSphere) -> Option<EmissionSample> {
        let (b1, b2) = warp::uniform_triangle(u_pos[0], u_pos[1]);
        let (p, p_err) = barycentric_point(&self.v, b1, b2);
        let (n, u0, side) = match self.two_sided {
            false => (self.n, u_dir[0], 1.0),
            true if u_dir[0] < 0.5 => (self.n, 2.0 * u_dir[0], 0.5),
            true => (-self.n, (2.0 * u_dir[0] - 1.0).min(1.0), 0.5),
        };
        let local = warp::cosine_hemisphere(u0, u_dir[1]);
        if !(local.z > 0.0) || !(self.area > 0.0) {
            return None;
        }
        let w = Frame::from_z(n).to_world(local).normalize();
        Some(EmissionSample { p, p_err, w, n, radiance: self.radiance, pdf_pos: 1.0 / self.area, pdf_dir: side * local.z * INV_PI })
    }

    fn pdf_le(&self, _: &LightHit, _: Vec3, w: Vec3, _: &SceneSphere) -> (f32, f32) {
        let cos = self.n.dot(w);
        let pdf_dir = if self.two_sided { 0.5 * cos.abs() * INV_PI } else { cos.max(0.0) * INV_PI };
        (1.0 / self.area, pdf_dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPHERE: SceneSphere = SceneSphere { center: Vec3::ZERO, radius: 1.0 };

    fn quad_light(radiance: f32, size: f32) -> AreaLight {
        AreaLight::new([Vec3::ZERO, Vec3::new(size, 0.0, 0.0), Vec3::new(0.0, 0.0, size)], -Vec3::Y, Rgb::splat(radiance), false)
    }

    #[test]
    fn one_sided_light_is_dark_from_behind_and_pdfs_agree() {
        let l = quad_light(2.0, 1.0);
        assert!(l.sample_li(Vec3::new(0.2, 1.0, 0.2), [0.3, 0.3], &SPHERE).is_none());
        let below = Vec3::new(0.2, -1.0, 0.2);
        let s = l.sample_li(below, [0.3, 0.6], &SPHERE).unwrap();
        let at = l.intersect(below, s.wi).unwrap();
        assert!((l.pdf_li(below, &at) - s.pdf).abs() < 1e-3 * s.pdf);
        assert_eq!(l.radiance(&at, -s.wi), Rgb::splat(2.0));
        assert_eq!(l.radiance(&at, s.wi), Rgb::BLACK);
    }

    #[test]
    fn solid_angle_pdf_integrates_to_the_subtended_angle() {
        // Monte Carlo estimate of the solid angle = E[1/pdf] must match
        // direct integration of the same triangle by a fine grid.
        let l = quad_light(1.0, 1.0);
        let p = Vec3::new(0.3, -0.5, 0.3);
        let mut r = crate::math::Pcg32::new(1, 1);
        let n = 200_000;
        let est: f64 = (0..n).map(|_| 1.0 / l.sample_li(p, r.next_2d(), &SPHERE).unwrap().pdf as f64).sum::<f64>() / n as f64;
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
