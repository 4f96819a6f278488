//! Energy compensation for single-scattering microfacet reflection
//! (Kulla & Conty 2017, "Revisiting Physically Based Shading at
//! Imageworks"; also Turquin 2019, "Practical multiple scattering
//! compensation for microfacet models"): a diffuse-like lobe that returns
//! the energy single scattering loses to masking.
//!
//! | quantity | meaning |
//! |---|---|
//! | E(μ, α) | directional albedo of a white (F = 1) single-scattering lobe at cos θo = μ |
//! | E_avg(α) | its hemispherical average 2∫ E(μ) μ dμ |
//! | F_avg | the Fresnel term's hemispherical average (per channel) |
//!
//! f_ms(wo, wi) = F_add (1 - E(μo)) (1 - E(μi)) / (π (1 - E_avg)),
//! F_add = F_avg² E_avg / (1 - F_avg (1 - E_avg)).
//! For F = 1 the albedo of f + f_ms is exactly 1 at every μo (the
//! tables' interpolant is integrated exactly, so E_avg is consistent with
//! the E that is interpolated); for coloured conductors F_add is the sum
//! over further bounces, each with Fresnel F_avg.
//!
//! Tables (`energy_compensation/tables.rs`, written by `examples/gen_albedo_tables.rs`):
//! one per distribution (GGX, Beckmann) and masking (height-correlated,
//! separable), 64 samples in t = √μ (dense at grazing angles, where E
//! changes fastest) by 32 samples of α uniform on [0, 1]; bicubic
//! (Catmull–Rom) interpolation in (t, α); α > 1 uses the α = 1 row. The
//! compensated white lobe's albedo is 1 + E(μo) - E_table(μo), so the
//! table's error is what remains (< 1e-5: cubic interpolation, and
//! entries converged to ~1e-6). Each entry is a 128 × 128-node
//! Gauss–Legendre integral over the visible-normal sample square
//! ([`directional_albedo`]); a unit test recomputes entries and compares.
//! Anisotropic distributions use α = √(αx αy) (an approximation).
//!
//! Off by default; a dielectric version is not provided.

mod tables;
use super::gauss_legendre::{gauss_legendre01, smoothstep_composite01};
use super::microfacet::{reflect, Masking, MicrofacetDistribution, MicrofacetKind};
use crate::math::{Rgb, Vec3};

pub const MU_SAMPLES: usize = 64;
pub const ALPHA_SAMPLES: usize = 32;

/// E(μ, α) sampled at μ = t², t = i / (MU_SAMPLES - 1) (row-major in α),
/// and E_avg(α) of the piecewise-linear interpolant in t.
#[derive(Debug)]
pub struct AlbedoTable {
    pub e: &'static [f32; MU_SAMPLES * ALPHA_SAMPLES],
    pub e_avg: &'static [f32; ALPHA_SAMPLES],
}

pub fn albedo_table(kind: MicrofacetKind, masking: Masking) -> &'static AlbedoTable {
    match (kind, masking) {
        (MicrofacetKind::Ggx, Masking::HeightCorrelated) => &tables::GGX_HEIGHT_CORRELATED,
        (MicrofacetKind::Ggx, Masking::Separable) => &tables::GGX_SEPARABLE,
        (MicrofacetKind::Beckmann, Masking::HeightCorrelated) => &tables::BECKMANN_HEIGHT_CORRELATED,
        (MicrofacetKind::Beckmann, Masking::Separable) => &tables::BECKMANN_SEPARABLE,
    }
}

impl AlbedoTable {
    /// (row, fraction towards the next row) for α.
    #[inline]
    fn alpha_index(alpha: f32) -> (usize, f32) {
        let x = (alpha.clamp(0.0, 1.0)) * (ALPHA_SAMPLES - 1) as f32;
        let i = (x as usize).min(ALPHA_SAMPLES - 2);
        (i, x - i as f32)
    }

    /// Bicubic (Catmull–Rom) interpolation in (√μ, α).
    #[inline]
    pub fn e(&self, mu: f32, alpha: f32) -> f32 {
        let (j, fa) = Self::alpha_index(alpha);
        let x = mu.clamp(0.0, 1.0).sqrt() * (MU_SAMPLES - 1) as f32;
        let i = (x as usize).min(MU_SAMPLES - 2);
        let fm = x - i as f32;
        let rows: [f32; ALPHA_SAMPLES] = std::array::from_fn(|k| {
            // Only the four rows around j are needed.
            if k + 1 >= j && k <= j + 2 {
                catmull_rom(&self.e[k * MU_SAMPLES..(k + 1) * MU_SAMPLES], i, fm)
            } else {
                0.0
            }
        });
        catmull_rom(&rows, j, fa)
    }

    /// The average of [`AlbedoTable::e`] over μ: the per-row averages
    /// interpolated the same way in α (integration over μ commutes with
    /// the interpolation weights).
    #[inline]
    pub fn e_avg(&self, alpha: f32) -> f32 {
        let (j, fa) = Self::alpha_index(alpha);
        catmull_rom(&self.e_avg[..], j, fa)
    }
}

/// Catmull–Rom interpolation of `r` between samples i and i + 1 at
/// fraction f, extended linearly beyond the ends (so linear data stays
/// exact).
#[inline]
pub fn catmull_rom<T: Copy + Into<f64>>(r: &[T], i: usize, f: f32) -> f32 {
    let n = r.len() as isize;
    let get = |k: isize| -> f64 { r[k as usize].into() };
    let at = |k: isize| {
        if k < 0 {
            2.0 * get(0) - get(1)
        } else if k >= n {
            2.0 * get(n - 1) - get(n - 2)
        } else {
            get(k)
        }
    };
    let (p0, p1, p2, p3) = (at(i as isize - 1), at(i as isize), at(i as isize + 1), at(i as isize + 2));
    let f = f as f64;
    let v = p1 + 0.5 * f * (p2 - p0 + f * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + f * (3.0 * (p1 - p2) + p3 - p0)));
    v as f32
}

/// The compensation lobe of one hit: table, α, and the colour factor.
#[derive(Clone, Copy, Debug)]
pub struct MultipleScattering {
    table: &'static AlbedoTable,
    alpha: f32,
    /// F_add / (π (1 - E_avg)).
    scale: Rgb,
}

impl MultipleScattering {
    /// `f_avg`: the hemispherical average of the lobe's colour
    /// (Fresnel times any tint).
    pub fn new(distribution: &MicrofacetDistribution, masking: Masking, f_avg: Rgb) -> Self {
        let table = albedo_table(distribution.kind, masking);
        let alpha = (distribution.alpha_x * distribution.alpha_y).sqrt();
        let e_avg = table.e_avg(alpha);
        let f_add = f_avg.map(|f| f * f * e_avg / (1.0 - f * (1.0 - e_avg)).max(1e-6));
        let denom = std::f32::consts::PI * (1.0 - e_avg);
        let scale = if denom > 1e-6 { f_add / denom } else { Rgb::BLACK };
        MultipleScattering { table, alpha, scale }
    }

    /// 1 - E(μ): the white energy single scattering misses at cos θ = μ.
    #[inline]
    pub fn missing_energy(&self, mu: f32) -> f32 {
        (1.0 - self.table.e(mu, self.alpha)).clamp(0.0, 1.0)
    }

    #[inline]
    pub fn f(&self, cos_o: f32, cos_i: f32) -> Rgb {
        self.scale * (self.missing_energy(cos_o) * self.missing_energy(cos_i))
    }
}

/// Directional albedo ∫ f cos θi dωi of the white single-scattering lobe
/// at cos θo = `mu`, in f64: the visible-normal estimator's weight
/// G2 / G1(wo) integrated over the sample square (32 panels of 8
/// Gauss–Legendre points per axis, smoothstep-mapped: see
/// [`smoothstep_composite01`]; converged to ~1e-6).
pub fn directional_albedo(kind: MicrofacetKind, masking: Masking, alpha: f32, mu: f32) -> f64 {
    let d = MicrofacetDistribution::isotropic(kind, alpha);
    let mu = mu.max(1e-6);
    let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let (x, w) = nodes();
    let g1o = d.g1(wo) as f64;
    let mut sum = 0.0;
    for (u0, w0) in x.iter().zip(w) {
        for (u1, w1) in x.iter().zip(w) {
            let wm = d.sample_visible(wo, [*u0 as f32, *u1 as f32]);
            let wi = reflect(wo, wm);
            if wi.z > 0.0 {
                sum += w0 * w1 * d.g2(wo, wi, masking) as f64 / g1o;
            }
        }
    }
    sum
}

fn nodes() -> &'static (Vec<f64>, Vec<f64>) {
    static NODES: std::sync::OnceLock<(Vec<f64>, Vec<f64>)> = std::sync::OnceLock::new();
    NODES.get_or_init(|| smoothstep_composite01(32, 8))
}

/// E_avg of a row sampled at t_i = i/(n-1), μ = t²: the integral of
/// 2 μ E over μ, i.e. ∫ 4 t³ E(t) dt, for E the Catmull–Rom interpolant
/// [`AlbedoTable::e`] uses (4-point Gauss–Legendre per segment: exact for
/// its degree-6 integrand up to the f32 rounding of the interpolant).
pub fn average_of_row(row: &[f64]) -> f64 {
    let n = row.len();
    let h = 1.0 / (n - 1) as f64;
    let (x, w) = gauss_legendre01(4);
    let mut sum = 0.0;
    for i in 0..n - 1 {
        for (f, w) in x.iter().zip(&w) {
            let t = (i as f64 + f) * h;
            sum += w * h * 4.0 * t.powi(3) * catmull_rom(row, i, *f as f32) as f64;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::gauss_legendre::composite01;

    #[test]
    fn committed_tables_match_a_fresh_computation() {
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            for masking in [Masking::HeightCorrelated, Masking::Separable] {
                let table = albedo_table(kind, masking);
                for (i, j) in [(0, 5), (10, 31), (40, 16), (63, 31), (63, 1), (20, 8)] {
                    let t = i as f32 / (MU_SAMPLES - 1) as f32;
                    let alpha = j as f32 / (ALPHA_SAMPLES - 1) as f32;
                    let want = directional_albedo(kind, masking, alpha, t * t);
                    let got = table.e[j * MU_SAMPLES + i] as f64;
                    assert!(
                        (got - want).abs() < 2e-6,
                        "{kind:?} {masking:?} mu {} alpha {alpha}: {got} vs {want}",
                        t * t
                    );
                }
            }
        }
    }

    #[test]
    fn albedo_is_one_at_zero_roughness_and_falls_with_alpha() {
        let t = albedo_table(MicrofacetKind::Ggx, Masking::HeightCorrelated);
        assert!((t.e(0.5, 0.0) - 1.0).abs() < 1e-3);
        assert!(t.e(1.0, 1.0) < t.e(1.0, 0.5) && t.e(1.0, 0.5) < t.e(1.0, 0.1));
        let s = albedo_table(MicrofacetKind::Ggx, Masking::Separable);
        assert!(s.e(0.3, 1.0) < t.e(0.3, 1.0), "separable masking loses more");
    }

    #[test]
    fn average_of_row_integrates_the_interpolant() {
        // E = 1 everywhere: 2∫μ dμ = 1. E = t (= √μ): 2∫ μ^1.5 dμ = 0.8;
        // Catmull–Rom reproduces linear data exactly inside the row.
        assert!((average_of_row(&[1.0; 9]) - 1.0).abs() < 1e-7);
        let row: Vec<f64> = (0..9).map(|i| i as f64 / 8.0).collect();
        assert!((average_of_row(&row) - 0.8).abs() < 1e-7, "{}", average_of_row(&row));
    }

    #[test]
    fn compensated_white_lobe_is_lossless() {
        // E + ∫ f_ms cos = E + (1 - E) (1 - E_avg') / (1 - E_avg) with E_avg'
        // the table's own average: exactly 1 for the interpolant.
        let d = MicrofacetDistribution::isotropic(MicrofacetKind::Ggx, 1.0);
        let ms = MultipleScattering::new(&d, Masking::HeightCorrelated, Rgb::WHITE);
        // ∫ f_ms cos dω = 2π ∫ f_ms μ dμ = 4π ∫ f_ms t³ dt with μ = t².
        let (x, w) = composite01(63, 4);
        let int: f64 = x
            .iter()
            .zip(&w)
            .map(|(t, w)| w * 4.0 * std::f64::consts::PI * t.powi(3) * ms.f(0.7, (t * t) as f32).r() as f64)
            .sum();
        let e = ms.table.e(0.7, 1.0) as f64;
        assert!((e + int - 1.0).abs() < 1e-4, "{}", e + int);
    }
}
