//! A heterogeneous medium: a density on a regular 3D grid over an
//! axis-aligned box, trilinearly interpolated between samples at the voxel
//! centres (clamped at the faces, as Mitsuba's `gridvolume`), scaling
//! `sigma_t`; the albedo and the phase function are constant.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `filename` | (required) | the density: Mitsuba's `.vol` grid (float32, first channel), or a `.raw` file of little-endian float32 x-fastest with `resolution` |
//! | `resolution` | (0, 0, 0) | voxels along x, y, z of a `.raw` file |
//! | `min`, `max` | (0, 0, 0), (1, 1, 1) | the box the grid fills (scene units; before the scene's render-space shift) |
//! | `sigma_t` | 1 | extinction per unit of density, per RGB channel |
//! | `albedo` | 0.75 | single-scattering albedo |
//! | `scale` | 1 | factor on the density |
//! | `phase`, `g` | isotropic, 0 | as `homogeneous` |
//!
//! **Tracking.** The majorant is the maximum density over each of up to
//! 16³ coarse cells (each voxel's support: the interpolation reaches half
//! a voxel into its neighbours), walked along a ray by a 3D DDA: free
//! flight makes few null collisions where the density is low.

use super::{MediumPoint, Phase};
use crate::math::{Ray, Rgb, Vec3};
use std::sync::Arc;

/// Densities on a regular grid, x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGrid {
    pub res: [usize; 3],
    pub data: Arc<[f32]>,
}

impl DensityGrid {
    /// The grid, or why not (sizes disagree, a negative or non-finite value).
    pub fn new(res: [usize; 3], data: Vec<f32>) -> Result<DensityGrid, String> {
        let n = res.iter().product::<usize>();
        if res.contains(&0) || n != data.len() {
            return Err(format!(
                "a {}x{}x{} grid needs {n} values, the data has {}",
                res[0],
                res[1],
                res[2],
                data.len()
            ));
        }
        if let Some(i) = data.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!("density {} at index {i}: expected finite and >= 0", data[i]));
        }
        Ok(DensityGrid { res, data: data.into() })
    }

    #[inline]
    fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        self.data[(z * self.res[1] + y) * self.res[0] + x]
    }

    /// The density at `u` in the unit cube (clamped to it).
    #[inline]
    pub fn lookup(&self, u: Vec3) -> f32 {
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
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(self.at(x0, y0, z0), self.at(x1, y0, z0), f[0]);
        let c10 = lerp(self.at(x0, y1, z0), self.at(x1, y1, z0), f[0]);
        let c01 = lerp(self.at(x0, y0, z1), self.at(x1, y0, z1), f[0]);
        let c11 = lerp(self.at(x0, y1, z1), self.at(x1, y1, z1), f[0]);
        lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2])
    }
}

/// Coarse cells per axis of the majorant grid (at most).
const COARSE: usize = 16;

#[derive(Clone, Debug, PartialEq)]
pub struct GridMedium {
    pub grid: DensityGrid,
    /// The box the grid fills, in render space.
    pub min: Vec3,
    pub max: Vec3,
    /// Extinction per unit density (the `scale` folded in) and albedo.
    pub sigma_t: Rgb,
    pub albedo: Rgb,
    pub phase: Phase,
    coarse: [usize; 3],
    /// Maximum density per coarse cell, x fastest.
    majorants: Arc<[f32]>,
}

impl GridMedium {
    pub fn new(grid: DensityGrid, min: Vec3, max: Vec3, sigma_t: Rgb, albedo: Rgb, phase: Phase) -> GridMedium {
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
        GridMedium { grid, min, max, sigma_t, albedo, phase, coarse, majorants: majorants.into() }
    }

    /// Moves the box by `by` (into render space).
    pub fn translate(&mut self, by: Vec3) {
        self.min += by;
        self.max += by;
    }

    #[inline]
    fn to_unit(&self, p: Vec3) -> Vec3 {
        (p - self.min) / (self.max - self.min)
    }

    /// The coefficients at `p`: zero outside the box.
    #[inline]
    pub fn at(&self, p: Vec3) -> MediumPoint {
        let u = self.to_unit(p);
        let inside = u.cmpge(Vec3::ZERO).all() && u.cmple(Vec3::ONE).all();
        let d = if inside { self.grid.lookup(u) } else { 0.0 };
        let sigma_t = self.sigma_t * d;
        MediumPoint { sigma_a: sigma_t * (Rgb::WHITE - self.albedo), sigma_s: sigma_t * self.albedo }
    }

    /// Calls `f(t0, t1, sigma_maj)` for the majorant segments of `ray`
    /// over `[0, t_max)`, in order, until it returns false: one per coarse
    /// cell the ray crosses in the box (outside it the density is 0 and
    /// there is no segment).
    #[inline]
    pub fn for_each_segment(&self, ray: &Ray, t_max: f32, mut f: impl FnMut(f32, f32, Rgb) -> bool) {
        // The ray in the unit cube: t is unchanged by the affine map.
        let ext = self.max - self.min;
        let (o, d) = (self.to_unit(ray.o), ray.d / ext);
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
    /// steps (the conformance suite's reference).
    pub fn optical_depth(&self, ray: &Ray, t: f32) -> Rgb {
        const N: usize = 4096;
        let h = t / N as f32;
        let mut sum = Rgb::BLACK;
        for i in 0..N {
            let mp = self.at(ray.at((i as f32 + 0.5) * h));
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
        let grid = DensityGrid::new(res, data).unwrap();
        GridMedium::new(
            grid,
            Vec3::new(-1.0, 0.5, 2.0),
            Vec3::new(2.0, 1.5, 5.0),
            Rgb::new(1.0, 2.0, 0.5),
            Rgb::splat(0.5),
            Phase::Isotropic,
        )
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
                let u = m.to_unit(ray.at(last + 1e-3));
                u.cmpge(Vec3::splat(1e-3)).all() && u.cmple(Vec3::splat(1.0 - 1e-3)).all()
            };
            assert!(!inside_box || last >= 10.0 - 1e-3 || (mp.sigma_a + mp.sigma_s).max_component() == 0.0);
        }
        assert!(covered > 1000, "the rays must cross the box");
    }
}
