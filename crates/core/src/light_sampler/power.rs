//! Choosing a light for next-event estimation in proportion to its power
//! (a CDF searched by bisection).

use crate::light::{Light, LightModel, SceneSphere};
use crate::math::ONE_MINUS_EPSILON;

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
        *cdf.last_mut().expect("total > 0 needs a light") = 1.0;
        let pmf = powers.iter().map(|p| (p / total) as f32).collect();
        PowerLightSampler { cdf, pmf }
    }

    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    /// Index and probability of the chosen light.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        self.choose(u).map(|(i, p, _)| (i, p))
    }

    /// Index and probability of the chosen light, and `u` remapped over
    /// its CDF step ([`super::LightSampler::choose`]).
    #[inline]
    pub fn choose(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.cdf.is_empty() {
            return None;
        }
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        // Skip zero-power entries that a u exactly on a CDF step could pick.
        let p = self.pmf[i];
        if !(p > 0.0) {
            return None;
        }
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        Some((i, p, ((u - lo) / (self.cdf[i] - lo)).clamp(0.0, ONE_MINUS_EPSILON)))
    }

    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf.get(i).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::AreaLight;
    use crate::math::{Rgb, Vec3};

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
        let lights =
            [quad_light(1.0, 1.0), quad_light(3.0, 1.0), quad_light(0.0, 1.0), quad_light(1.0, 2.0)].map(Light::Area);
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
}
