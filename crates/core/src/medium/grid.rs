//! A heterogeneous medium: a density on a regular 3D grid over a box (any
//! position, size and rotation), trilinearly interpolated between samples
//! at the voxel centres (clamped at the faces, as Mitsuba's
//! `gridvolume`), scaling `sigma_t`; the albedo is a constant or a second
//! grid over the same box, and the phase function is constant.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `filename` | (required) | the density: Mitsuba's `.vol` grid (float32, first channel), or a `.raw` file of little-endian float32 x-fastest with `resolution` |
//! | `resolution` | (0, 0, 0) | voxels along x, y, z of a `.raw` file |
//! | `min`, `max` | (0, 0, 0), (1, 1, 1) | the box the grid fills (scene units; before the scene's render-space shift) |
//! | `rotate_axis`, `rotate_degrees` | (0, 1, 0), 0 | a rotation of the box about its centre |
//! | `sigma_t` | 1 | extinction per unit of density, per RGB channel |
//! | `albedo` | 0.75 | single-scattering albedo |
//! | `albedo_filename` | | a grid of albedos over the same box (1 or 3 channels, values in [0, 1]; its own resolution) in place of `albedo` |
//! | `scale` | 1 | factor on the density |
//! | `radiance` | 0 | emitted radiance: the medium emits `sigma_a · radiance` per unit length |
//! | `phase`, `g` | isotropic, 0 | as `homogeneous` |
//!
//! **Tracking.** The majorant is the maximum density over each of up to
//! 16³ coarse cells (each voxel's support: the interpolation reaches half
//! a voxel into its neighbours), walked along a ray by a 3D DDA in the
//! grid's unit cube (an affine map, so distances along the ray are the
//! same there): free flight makes few null collisions where the density
//! is low.

use super::{MediumPoint, Phase};
use crate::math::{Ray, Rgb, Vec3};
use glam::{Affine3A, Quat};
use std::sync::Arc;

/// Values on a regular grid, x fastest, `channels` per voxel (a density
/// has one; an albedo grid one or three).
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGrid {
    pub res: [usize; 3],
    pub channels: usize,
    pub data: Arc<[f32]>,
}

impl DensityGrid {
    /// The grid, or why not (sizes disagree, a negative or non-finite value).
    pub fn new(res: [usize; 3], channels: usize, data: Vec<f32>) -> Result<DensityGrid, String> {
        let n = res.iter().try_fold(1usize, |a, &r| a.checked_mul(r)).unwrap_or(usize::MAX);
        if res.contains(&0) || channels == 0 || n.checked_mul(channels) != Some(data.len()) {
            return Err(format!(
                "a {}x{}x{} grid of {channels} channel(s) needs {} values, the data has {}",
                res[0],
                res[1],
                res[2],
                n.saturating_mul(channels),
                data.len()
            ));
        }
        if let Some(i) = data.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!("value {} at index {i}: expected finite and >= 0", data[i]));
        }
        Ok(DensityGrid { res, channels, data: data.into() })
    }

    /// The largest value.
    pub fn max_value(&self) -> f32 {
        self.data.iter().fold(0.0, |m, &v| m.max(v))
    }

    #[inline]
    fn index(&self, x: usize, y: usize, z: usize) -> usize {
        ((z * self.res[1] + y) * self.res[0] + x) * self.channels
    }

    #[inline]
    fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        self.data[self.index(x, y, z)]
    }

    /// Trilinear interpolation at `u` in the unit cube (clamped to it) of
    /// `fetch(voxel's first value index)`.
    #[inline]
    fn interpolate<T>(&self, u: Vec3, fetch: impl Fn(usize) -> T) -> T
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f32, Output = T>,
    {
        let mut i = [0usize; 3];
        let mut f = [0.0f32; 3];
        for a in 0..3 {
            let r = self.res[a];
            let s = (u[a].clamp(0.0, 1.0) * r as f32 - 0.5).clamp(0.0, (r - 1) as f32);
            let i0 = (s.floor() as usize).min(r.saturating_sub(2));
            i[a] = i0;
            f[a] = if r > 1 { s - i0 as f32 } else { 0.0 };
        }
        let step = |a: usize| usize::from(self.res[a] > 1);
        let (x0, y0, z0) = (i[0], i[1], i[2]);
        let (x1, y1, z1) = (x0 + step(0), y0 + step(1), z0 + step(2));
        let v = |x, y, z| fetch(self.index(x, y, z));
        let lerp = |a: T, b: T, t: f32| a + (b - a) * t;
        let c00 = lerp(v(x0, y0, z0), v(x1, y0, z0), f[0]);
        let c10 = lerp(v(x0, y1, z0), v(x1, y1, z0), f[0]);
        let c01 = lerp(v(x0, y0, z1), v(x1, y0, z1), f[0]);
        let c11 = lerp(v(x0, y1, z1), v(x1, y1, z1), f[0]);
        lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2])
    }

    /// The first channel at `u` in the unit cube (clamped to it).
    #[inline]
    pub fn lookup(&self, u: Vec3) -> f32 {
        self.interpolate(u, |i| self.data[i])
    }

    /// The first three channels at `u` (one channel: grey).
    #[inline]
    pub fn lookup_rgb(&self, u: Vec3) -> Rgb {
        if self.channels >= 3 {
            self.interpolate(u, |i| Rgb::new(self.data[i], self.data[i + 1], self.data[i + 2]))
        } else {
            Rgb::splat(self.lookup(u))
        }
    }
}

/// The map from a box `min..max`, rotated by `rotation` about its centre,
/// to the unit cube.
pub fn box_to_unit(min: Vec3, max: Vec3, rotation: Quat) -> Affine3A {
    let (centre, ext) = ((min + max) * 0.5, max - min);
    Affine3A::from_scale(ext.recip())
        * Affine3A::from_translation(ext * 0.5)
        * Affine3A::from_quat(rotation.inverse())
        * Affine3A::from_translation(-centre)
}

/// Coarse cells per axis of the majorant grid (at most).
const COARSE: usize = 16;

#[derive(Clone, Debug, PartialEq)]
pub struct GridMedium {
    pub grid: DensityGrid,
    /// Render space to the grid's unit cube.
    pub to_unit: Affine3A,
    /// Extinction per unit density (the `scale` folded in) and albedo.
    pub sigma_t: Rgb,
    pub albedo: Rgb,
    /// Albedos over the unit cube, in place of `albedo`.
    pub albedo_grid: Option<DensityGrid>,
    /// Emitted radiance (emission `sigma_a * radiance` per unit length).
    pub radiance: Rgb,
    pub phase: Phase,
    coarse: [usize; 3],
    /// Maximum density per coarse cell, x fastest.
    majorants: Arc<[f32]>,
}

impl GridMedium {
    /// The medium with a constant albedo and no emission: set
    /// `albedo_grid` and `radiance` after.
    pub fn new(grid: DensityGrid, to_unit: Affine3A, sigma_t: Rgb, albedo: Rgb, phase: Phase) -> GridMedium {
        let coarse = grid.res.map(|r| r.clamp(1, COARSE));
        let mut majorants = vec![0.0f32; coarse.iter().product()];
        // Voxel v's value reaches the interpolated density over
        // [(v - 0.5) / r, (v + 1.5) / r] of the cube: every coarse cell
        // that range touches bounds it.
        for z in 0..grid.res[2] {
            for y in 0..grid.res[1] {
                for x in 0..grid.res[0] {
                    let d = grid.at(x, y, z);
                    let range = |v: usize, a: usize| {
                        let (r, c) = (grid.res[a] as f32, coarse[a] as f32);
                        let lo = (((v as f32 - 0.5) / r) * c).floor().max(0.0) as usize;
                        let hi = (((v as f32 + 1.5) / r) * c).floor().min(c - 1.0) as usize;
                        lo..=hi
                    };
                    for cz in range(z, 2) {
                        for cy in range(y, 1) {
                            for cx in range(x, 0) {
                                let m = &mut majorants[(cz * coarse[1] + cy) * coarse[0] + cx];
                                *m = m.max(d);
                            }
                        }
                    }
                }
            }
        }
        GridMedium {
            grid,
            to_unit,
            sigma_t,
            albedo,
            albedo_grid: None,
            radiance: Rgb::BLACK,
            phase,
            coarse,
            majorants: majorants.into(),
        }
    }

    /// Moves the box by `by` (into render space).
    pub fn translate(&mut self, by: Vec3) {
        self.to_unit *= Affine3A::from_translation(-by);
    }

    #[inline]
    fn unit(&self, p: Vec3) -> Vec3 {
        self.to_unit.transform_point3(p)
    }

    /// The coefficients at `p`: zero outside the box.
    #[inline]
    pub fn at(&self, p: Vec3) -> MediumPoint {
        let u = self.unit(p);
        let inside = u.cmpge(Vec3::ZERO).all() && u.cmple(Vec3::ONE).all();
        if !inside {
            return MediumPoint { sigma_a: Rgb::BLACK, sigma_s: Rgb::BLACK, le: self.radiance };
        }
        let sigma_t = self.sigma_t * self.grid.lookup(u);
        let albedo = self.albedo_grid.as_ref().map_or(self.albedo, |g| g.lookup_rgb(u));
        MediumPoint { sigma_a: sigma_t * (Rgb::WHITE - albedo), sigma_s: sigma_t * albedo, le: self.radiance }
    }

    /// Calls `f(t0, t1, sigma_maj)` for the majorant segments of `ray`
    /// over `[0, t_max)`, in order, until it returns false: one per coarse
    /// cell the ray crosses in the box (outside it the density is 0 and
    /// there is no segment).
    #[inline]
    pub fn for_each_segment(&self, ray: &Ray, t_max: f32, mut f: impl FnMut(f32, f32, Rgb) -> bool) {
        // The ray in the unit cube: t is unchanged by the affine map.
        let (o, d) = (self.unit(ray.o), self.to_unit.transform_vector3(ray.d));
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            let inv = 1.0 / d[a];
            let (mut near, mut far) = ((0.0 - o[a]) * inv, (1.0 - o[a]) * inv);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            if near.is_nan() || far.is_nan() {
                // d[a] == 0 and o on a face: inside along this axis iff o is.
                if !(0.0..=1.0).contains(&o[a]) {
                    return;
                }
                continue;
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
        }
        if !(t0 < t1) {
            return;
        }
        let c = self.coarse;
        let p = o + d * t0;
        let mut cell = [0usize; 3];
        let mut next = [f32::INFINITY; 3];
        let mut delta = [f32::INFINITY; 3];
        let mut step = [0isize; 3];
        for a in 0..3 {
            let n = c[a] as f32;
            let ci = ((p[a] * n).floor().max(0.0) as usize).min(c[a] - 1);
            cell[a] = ci;
            if d[a] > 0.0 {
                step[a] = 1;
                next[a] = t0 + ((ci + 1) as f32 / n - p[a]) / d[a];
                delta[a] = 1.0 / (n * d[a]);
            } else if d[a] < 0.0 {
                step[a] = -1;
                next[a] = t0 + (ci as f32 / n - p[a]) / d[a];
                delta[a] = -1.0 / (n * d[a]);
            }
        }
        let mut t = t0;
        loop {
            let a = if next[0] < next[1] && next[0] < next[2] {
                0
            } else if next[1] < next[2] {
                1
            } else {
                2
            };
            let end = next[a].min(t1);
            let m = self.majorants[(cell[2] * c[1] + cell[1]) * c[0] + cell[0]];
            if end > t && !f(t, end, self.sigma_t * m) {
                return;
            }
            if next[a] >= t1 {
                return;
            }
            t = end;
            let ni = cell[a] as isize + step[a];
            if ni < 0 || ni >= c[a] as isize {
                return;
            }
            cell[a] = ni as usize;
            next[a] += delta[a];
        }
    }

    /// The optical depth over `[0, t)` by the midpoint rule on 4096
    /// steps over the part of it inside the box (the conformance suite's
    /// reference).
    pub fn optical_depth(&self, ray: &Ray, t: f32) -> Rgb {
        const N: usize = 4096;
        let (mut t0, mut t1) = (f32::INFINITY, 0.0f32);
        self.for_each_segment(ray, t, |a, b, _| {
            (t0, t1) = (t0.min(a), t1.max(b));
            true
        });
        if !(t1 > t0) {
            return Rgb::BLACK;
        }
        let h = (t1 - t0) / N as f32;
        let mut sum = Rgb::BLACK;
        for i in 0..N {
            let mp = self.at(ray.at(t0 + (i as f32 + 0.5) * h));
            sum += mp.sigma_a + mp.sigma_s;
        }
        sum * h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    fn bumpy() -> GridMedium {
        let res = [7usize, 5, 9];
        let data = (0..res.iter().product::<usize>()).map(|i| ((i * 7919) % 13) as f32 * 0.3).collect();
        let grid = DensityGrid::new(res, 1, data).unwrap();
        let rotation = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
        GridMedium::new(
            grid,
            box_to_unit(Vec3::new(-1.0, 0.5, 2.0), Vec3::new(2.0, 1.5, 5.0), rotation),
            Rgb::new(1.0, 2.0, 0.5),
            Rgb::splat(0.5),
            Phase::Isotropic,
        )
    }

    #[test]
    fn the_box_maps_to_the_unit_cube_rotated_about_its_centre() {
        let (min, max) = (Vec3::new(-1.0, 0.5, 2.0), Vec3::new(2.0, 1.5, 5.0));
        let r = Quat::from_axis_angle(Vec3::Y, std::f32::consts::FRAC_PI_2);
        let m = box_to_unit(min, max, r);
        let centre = (min + max) * 0.5;
        assert!((m.transform_point3(centre) - Vec3::splat(0.5)).length() < 1e-6);
        // A quarter turn about y takes the box's +x face to -z.
        let face = centre + r * Vec3::new(1.5, 0.0, 0.0);
        assert!((m.transform_point3(face) - Vec3::new(1.0, 0.5, 0.5)).length() < 1e-5);
        assert!((face - (centre - Vec3::new(0.0, 0.0, 1.5))).length() < 1e-5);
        let moved = {
            let mut g = bumpy();
            g.to_unit = m;
            g.translate(Vec3::new(3.0, -2.0, 1.0));
            g.to_unit
        };
        assert!((moved.transform_point3(centre + Vec3::new(3.0, -2.0, 1.0)) - Vec3::splat(0.5)).length() < 1e-5);
    }

    #[test]
    fn three_channel_grids_interpolate_each_channel() {
        let data: Vec<f32> = (0..8).flat_map(|i| [i as f32, 0.5, 1.0 - i as f32 / 8.0]).collect();
        let g = DensityGrid::new([2, 2, 2], 3, data).unwrap();
        let c = g.lookup_rgb(Vec3::splat(0.5));
        assert!(
            (c.0[0] - 3.5).abs() < 1e-5 && (c.0[1] - 0.5).abs() < 1e-6 && (c.0[2] - (1.0 - 3.5 / 8.0)).abs() < 1e-5
        );
        assert_eq!(g.lookup(Vec3::splat(0.5)), c.0[0]);
        assert!(DensityGrid::new([2, 2, 2], 3, vec![0.0; 8]).is_err());
        // A resolution whose voxel count overflows is an error, not a panic.
        assert!(DensityGrid::new([usize::MAX / 2, 4, 4], 1, vec![0.0; 8]).is_err());
    }

    #[test]
    fn lookup_is_the_voxel_value_at_voxel_centres() {
        let g = &bumpy().grid;
        for (x, y, z) in [(0, 0, 0), (3, 2, 4), (6, 4, 8)] {
            let u = Vec3::new((x as f32 + 0.5) / 7.0, (y as f32 + 0.5) / 5.0, (z as f32 + 0.5) / 9.0);
            assert!((g.lookup(u) - g.at(x, y, z)).abs() < 1e-5);
        }
    }

    #[test]
    fn majorant_segments_bound_the_density_and_tile_the_box() {
        let m = bumpy();
        let mut rng = Pcg32::new(3, 4);
        let mut covered = 0;
        for _ in 0..2000 {
            let o = Vec3::new(rng.next_f32() * 6.0 - 2.5, rng.next_f32() * 3.0 - 0.5, rng.next_f32() * 6.0 + 0.5);
            let d = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            let ray = Ray::new(o, d);
            let mut last = 0.0f32;
            m.for_each_segment(&ray, 10.0, |t0, t1, maj| {
                assert!(t0 >= last - 1e-5 && t1 > t0, "segments in order: {last} {t0} {t1}");
                last = t1;
                covered += 1;
                for k in 0..16 {
                    let p = ray.at(t0 + (t1 - t0) * (k as f32 + 0.5) / 16.0);
                    let mp = m.at(p);
                    let st = mp.sigma_a + mp.sigma_s;
                    for c in 0..3 {
                        assert!(
                            st.0[c] <= maj.0[c] * (1.0 + 1e-5) + 1e-6,
                            "density {} > majorant {}",
                            st.0[c],
                            maj.0[c]
                        );
                    }
                }
                true
            });
            // Outside the segments the density is 0.
            let mp = m.at(ray.at(last + 1e-3));
            let inside_box = {
                let u = m.unit(ray.at(last + 1e-3));
                u.cmpge(Vec3::splat(1e-3)).all() && u.cmple(Vec3::splat(1.0 - 1e-3)).all()
            };
            assert!(!inside_box || last >= 10.0 - 1e-3 || (mp.sigma_a + mp.sigma_s).max_component() == 0.0);
        }
        assert!(covered > 1000, "the rays must cross the box");
    }
}
