//! The medium conformance suite: what every registered medium must do, at
//! every case its entry declares.
//!
//! | check | property |
//! |---|---|
//! | `chi-square` | `Phase::sample` draws from the density `Phase::p` describes (Pearson chi-square over cells in (θ, φ) about `-wo`, expected counts by adaptive quadrature) |
//! | `normalisation` | `∫sphere p = 1` (the same quadrature) |
//! | `reciprocity` | `p(wo, wi) = p(wi, wo)` |
//! | `consistency` | a sample's `p` equals `p(wo, wi)`, its direction is unit length, both finite |
//! | `free flight` | the fraction of walks of [`Medium::sample_t_maj`] with no real collision before `t` is `exp(-τ)` in the hero channel, each channel as hero (binomial bound) |
//! | `ratio tracking` | the mean of [`ratio_tracking`] is `exp(-τ)` per channel, each channel as hero, `τ` from [`Medium::optical_depth`] (5 standard errors) |
//! | `closed form` | [`Medium::transmittance`] is `exp(-τ)` |
//!
//! Segments are chosen with an optical depth near 1 in the densest
//! channel, so the checks have power at every case's scale. Seeds come from
//! the case's label: runs are deterministic.

// `if !(x <= limit)` so that a NaN fails.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{Medium, MediumRegistry, Phase};
use crate::error::Location;
use crate::math::quadrature::{integrate, Rect};
use crate::math::rng_for;
use crate::math::{stats, Frame, Pcg32, Ray, Rgb, Vec3};
use crate::registry::Conformance;
use std::f64::consts::PI;

const THETA_BINS: usize = 48;
const PHI_BINS: usize = 16;
const CHI2_SAMPLES: usize = 400_000;
const FLIGHTS: usize = 40_000;
/// Per-test significance of a chi-square test (the suite makes a few dozen).
const ALPHA: f64 = 1e-4;

/// The file name the suite's volume loader serves a made-up grid for (any
/// name but [`ALBEDO_GRID`] gets the same grid).
pub const GRID: &str = "conformance.vol";
/// The name it serves a 3-channel grid of albedos in [0, 1] for.
pub const ALBEDO_GRID: &str = "conformance-albedo.vol";

/// Serves an 8x6x5 grid of smooth bumps, holes (zeros) and one spike, in
/// the box [-0.5, 1.5] x [0, 1] x [0, 2], for any path but
/// [`ALBEDO_GRID`], for which a 3x4x2 grid of RGB albedos.
struct ConformanceVolumes;

impl super::VolumeLoader for ConformanceVolumes {
    fn load(&self, path: &std::path::Path, _: [usize; 3]) -> crate::Result<(super::DensityGrid, Option<(Vec3, Vec3)>)> {
        if path == std::path::Path::new(ALBEDO_GRID) {
            let data = (0..24).flat_map(|i| [(i % 5) as f32 / 4.0, 0.9, (i % 3) as f32 / 2.0]).collect();
            let grid = super::DensityGrid::new([3, 4, 2], 3, data).map_err(crate::Error::invalid)?;
            return Ok((grid, None));
        }
        let res = [8usize, 6, 5];
        let mut data = Vec::with_capacity(240);
        for z in 0..res[2] {
            for y in 0..res[1] {
                for x in 0..res[0] {
                    let v = ((x as f32 * 0.9).sin() * (y as f32 * 1.3).cos() + (z as f32 * 0.7).sin()).max(0.0);
                    data.push(if (x, y, z) == (5, 2, 3) { 6.0 } else { v });
                }
            }
        }
        let grid = super::DensityGrid::new(res, 1, data).map_err(crate::Error::invalid)?;
        Ok((grid, Some((Vec3::new(-0.5, 0.0, 0.0), Vec3::new(1.5, 1.0, 2.0)))))
    }
}

/// The context the suite builds media with.
pub fn context() -> super::MediumContext {
    super::MediumContext { volumes: std::sync::Arc::new(ConformanceVolumes) }
}

/// The ratio-tracking estimate of the transmittance along `ray` over
/// `[0, t)` per channel, with tentative collisions drawn by `hero`'s
/// majorant: the product of `sigma_n / sigma_maj` over them, spectrally
/// weighted (unbiased for every channel whatever the hero).
pub fn ratio_tracking(medium: &Medium, ray: &Ray, t: f32, hero: usize, rng: &mut Pcg32) -> Rgb {
    let mut tr = Rgb::WHITE;
    let u = rng.next_f32();
    let end = medium.sample_t_maj(ray, t, hero, u, rng, |_, mp, sigma_maj, t_maj, _| {
        let sigma_n = (sigma_maj - mp.sigma_a - mp.sigma_s).map(|x| x.max(0.0));
        let pdf = t_maj.0[hero] * sigma_maj.0[hero];
        tr *= t_maj * sigma_n / pdf;
        tr.max_component() > 0.0
    });
    if tr.max_component() > 0.0 {
        tr * end / end.0[hero]
    } else {
        Rgb::BLACK
    }
}

/// Runs the suite on entry `name` of `registry`; one line per failure
/// (empty: it passed).
pub fn check_entry(registry: &MediumRegistry, name: &str) -> Vec<String> {
    let Some(entry) = registry.get(name) else { return vec![format!("medium '{name}' is not registered")] };
    let cases = match &entry.conformance {
        Conformance::Exempt(_) => return Vec::new(),
        Conformance::Cases(c) if c.is_empty() => {
            return vec![format!("medium '{name}' declares no conformance case: give its entry `with_cases`")]
        }
        Conformance::Cases(c) => c,
    };
    let ctx = context();
    let mut failures = Vec::new();
    for case in cases {
        let what = format!("medium '{name}' [{}]", case.label);
        match registry.create(name, &case.params, &ctx, &Location::default()) {
            Ok(m) => failures.extend(check(&what, &m).into_iter().map(|f| format!("{what}: {f}"))),
            Err(e) => failures.push(format!("{what}: cannot be made: {e}")),
        }
    }
    failures
}

/// Every check on one medium, seeded by `label`.
pub fn check(label: &str, m: &Medium) -> Vec<String> {
    let mut failures = check_phase(label, &m.phase());
    failures.extend(check_transmittance(label, m));
    failures
}

/// The incident directions the phase checks run at.
fn incident() -> [Vec3; 3] {
    [Vec3::Z, Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.3, 0.9, -0.3).normalize()]
}

fn cell_of(local: Vec3) -> usize {
    let theta = (local.z.clamp(-1.0, 1.0) as f64).acos();
    let phi = (local.y as f64).atan2(local.x as f64) + PI;
    let row = ((theta / PI) * THETA_BINS as f64) as usize;
    let col = (phi / (2.0 * PI) * PHI_BINS as f64) as usize;
    row.min(THETA_BINS - 1) * PHI_BINS + col.min(PHI_BINS - 1)
}

/// The checks on one phase function.
pub fn check_phase(label: &str, phase: &Phase) -> Vec<String> {
    check_phase_fns(label, |wo, wi| phase.p(wo, wi), |wo, u| phase.sample(wo, u))
}

/// The phase checks on a value `p` and a sampling routine `sample`.
pub fn check_phase_fns(
    label: &str,
    p_fn: impl Fn(Vec3, Vec3) -> f32,
    sample_fn: impl Fn(Vec3, [f32; 2]) -> super::PhaseSample,
) -> Vec<String> {
    let mut failures = Vec::new();
    for (k, wo) in incident().into_iter().enumerate() {
        let at = format!("wo #{k}");
        let frame = Frame::from_z(-wo);
        // Expected probability per cell: ∫ p sin θ dθ dφ about -wo.
        let dir = |theta: f64, phi: f64| {
            let (s, c) = theta.sin_cos();
            frame.to_world(Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, c as f32))
        };
        let density = |theta: f64, phi: f64| p_fn(wo, dir(theta, phi)) as f64 * theta.sin();
        let (dt, dp) = (PI / THETA_BINS as f64, 2.0 * PI / PHI_BINS as f64);
        let expected: Vec<f64> = (0..THETA_BINS * PHI_BINS)
            .map(|cell| {
                let (row, col) = ((cell / PHI_BINS) as f64, (cell % PHI_BINS) as f64);
                let r = Rect { x0: row * dt, x1: (row + 1.0) * dt, y0: -PI + col * dp, y1: -PI + (col + 1.0) * dp };
                integrate(&density, r, 1e-7).0
            })
            .collect();
        let total: f64 = expected.iter().sum();
        if !((total - 1.0).abs() <= 1e-3) {
            failures.push(format!("normalisation @ {at}: ∫p = {total:.6}, expected 1"));
        }
        let mut rng = rng_for(&[label, &at, "phase"]);
        let mut observed = vec![0.0; expected.len()];
        let mut inconsistent = None;
        for _ in 0..CHI2_SAMPLES {
            let s = sample_fn(wo, [rng.next_f32(), rng.next_f32()]);
            let p = p_fn(wo, s.wi);
            let unit = (s.wi.length() - 1.0).abs() <= 1e-4;
            if !(s.p.is_finite() && s.p > 0.0 && unit && (s.p - p).abs() <= 1e-3 * p.max(1e-6))
                && inconsistent.is_none()
            {
                inconsistent = Some(format!("sample wi = {:?} has p = {}, p(wo, wi) = {p}", s.wi, s.p));
            }
            observed[cell_of(frame.to_local(s.wi))] += 1.0;
        }
        if let Some(why) = inconsistent {
            failures.push(format!("consistency @ {at}: {why}"));
        }
        let exp_counts: Vec<f64> = expected.iter().map(|e| e / total * CHI2_SAMPLES as f64).collect();
        let t = stats::pearson_pooled(&observed, &exp_counts, 5.0);
        if !(t.p_value >= ALPHA) {
            failures.push(format!(
                "chi-square @ {at}: chi2 = {:.1}, dof = {}, p = {:.2e} < {ALPHA:.0e}: sample does not draw from p",
                t.statistic, t.dof, t.p_value
            ));
        }
    }
    let mut rng = rng_for(&[label, "reciprocity"]);
    for _ in 0..10_000 {
        let a = crate::math::warp::uniform_sphere(rng.next_f32(), rng.next_f32());
        let b = crate::math::warp::uniform_sphere(rng.next_f32(), rng.next_f32());
        let (pab, pba) = (p_fn(a, b), p_fn(b, a));
        if !((pab - pba).abs() <= 1e-5 * pab.max(pba)) {
            failures.push(format!("reciprocity: p(wo, wi) = {pab}, p(wi, wo) = {pba} at {a:?}, {b:?}"));
            break;
        }
    }
    failures
}

/// A binomial / mean check passes within 5 standard errors plus a floor
/// for f32 rounding.
fn within(estimate: f64, expected: f64, std_err: f64) -> bool {
    (estimate - expected).abs() <= 5.0 * std_err + 1e-4
}

/// The transmittance checks.
pub fn check_transmittance(label: &str, m: &Medium) -> Vec<String> {
    let mut failures = Vec::new();
    let ray = Ray::new(Vec3::new(0.3, -0.2, 0.1), Vec3::new(1.0, 2.0, -0.5).normalize());
    // Optical depth ~1 in the densest channel over the segment.
    let dense = m.optical_depth(&ray, 1.0).max_component();
    let t = if dense > 0.0 { 1.0 / dense } else { 1.0 };
    let tau = m.optical_depth(&ray, t);
    let exact = tau.map(|x| (-x).exp());
    if let Some(closed) = m.transmittance(&ray, t) {
        for c in 0..3 {
            if !((closed.0[c] - exact.0[c]).abs() <= 1e-5) {
                failures.push(format!("closed form: channel {c} T = {}, exp(-τ) = {}", closed.0[c], exact.0[c]));
            }
        }
    }
    for hero in 0..3 {
        let mut rng = rng_for(&[label, "flight", &hero.to_string()]);
        let mut escaped = 0usize;
        let mut ratio = [0.0f64; 3];
        let mut ratio2 = [0.0f64; 3];
        for _ in 0..FLIGHTS {
            let mut real = false;
            let u = rng.next_f32();
            m.sample_t_maj(&ray, t, hero, u, &mut rng, |_, mp, sigma_maj, _, rng| {
                let p_real = (mp.sigma_a + mp.sigma_s).0[hero] / sigma_maj.0[hero];
                real = rng.next_f32() < p_real;
                !real
            });
            escaped += usize::from(!real);
            let r = ratio_tracking(m, &ray, t, hero, &mut rng);
            for c in 0..3 {
                ratio[c] += r.0[c] as f64;
                ratio2[c] += (r.0[c] as f64).powi(2);
            }
        }
        let n = FLIGHTS as f64;
        let (p, e) = (escaped as f64 / n, exact.0[hero] as f64);
        if !within(p, e, (e * (1.0 - e) / n).sqrt()) {
            failures.push(format!("free flight (hero {hero}): {p:.5} of walks escape, exp(-τ) = {e:.5}"));
        }
        for c in 0..3 {
            let mean = ratio[c] / n;
            let var = (ratio2[c] / n - mean * mean).max(0.0);
            let e = exact.0[c] as f64;
            if !within(mean, e, (var / n).sqrt()) {
                failures.push(format!("ratio tracking (hero {hero}): channel {c} E[T] = {mean:.5}, exp(-τ) = {e:.5}"));
            }
        }
    }
    failures
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::{Homogeneous, Medium};
    use crate::registries::Registries;

    #[test]
    fn every_registered_medium_passes() {
        let r = Registries::with_builtins();
        let failures: Vec<String> = r.media.names().flat_map(|n| check_entry(&r.media, n)).collect();
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        assert!(r.media.names().count() >= 1);
    }

    /// A phase function whose sampling and value disagree is caught by the
    /// chi-square and consistency checks; one that is not normalised or
    /// not reciprocal by theirs.
    #[test]
    fn the_phase_checks_can_fail() {
        let hg = Phase::HenyeyGreenstein { g: 0.5 };
        let iso = Phase::Isotropic;
        let lies = check_phase_fns("lies", |wo, wi| iso.p(wo, wi), |wo, u| hg.sample(wo, u));
        assert!(lies.iter().any(|f| f.starts_with("chi-square")), "{lies:?}");
        assert!(lies.iter().any(|f| f.starts_with("consistency")), "{lies:?}");
        let twice = check_phase_fns("twice", |wo, wi| 2.0 * hg.p(wo, wi), |wo, u| hg.sample(wo, u));
        assert!(twice.iter().any(|f| f.starts_with("normalisation")), "{twice:?}");
        let skew = |wo: Vec3, wi: Vec3| crate::math::INV_4PI * (1.0 + 0.5 * (wo.z - wi.z));
        let nonrecip = check_phase_fns("skew", skew, |wo, u| iso.sample(wo, u));
        assert!(nonrecip.iter().any(|f| f.starts_with("reciprocity")), "{nonrecip:?}");
    }

    /// Beer–Lambert holds for the estimators from optical depth 1e-3 to
    /// 1e3 per unit (the checks scale the segment; here the segment is
    /// fixed at one unit).
    #[test]
    fn estimators_match_beer_lambert_over_six_decades() {
        for sigma in [1e-3f32, 1e-1, 1.0, 10.0, 1e3] {
            let m = Medium::Homogeneous(Homogeneous {
                sigma_a: Rgb::new(0.5 * sigma, 0.0, sigma),
                sigma_s: Rgb::new(0.5 * sigma, 0.1 * sigma, 0.0),
                radiance: Rgb::BLACK,
                phase: Phase::Isotropic,
            });
            let f = check_transmittance(&format!("sigma {sigma}"), &m);
            assert!(f.is_empty(), "{f:?}");
        }
    }
}
