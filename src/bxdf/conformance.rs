//! The conformance suite: properties every BxDF in [`super::cases`] must
//! have, checked at several incident directions (normal, 45°, grazing
//! cos = 0.01, and for transmitting BxDFs the same three from below).
//! A new case needs no new test code.
//!
//! | test | property |
//! |---|---|
//! | `sampling_matches_pdf_chi_square` | `sample_f` draws from the density `pdf` describes (Pearson chi-square, Mitsuba 3's `chi2.py` method) |
//! | `pdf_integrates_to_non_delta_probability` | the integral of `pdf` over the sphere is the probability that `sample_f` returns a non-delta sample |
//! | `albedo_is_at_most_one` | white furnace: `E[f cos / pdf] <= 1` (importance mode), and `= 1` for cases flagged lossless |
//! | `reflection_is_reciprocal` | `f(wo, wi) = f(wi, wo)` for reflection pairs |
//! | `no_nan_or_inf_on_degenerate_inputs` | finite, non-negative outputs and well-formed samples on awkward inputs |
//! | `sampled_f_and_pdf_match_evaluation` | a sample's `f` and `pdf` equal `f(wo, wi)` and `pdf(wo, wi)` (MIS needs this) |
//!
//! Each property is a `check_*` function over any [`BxdfModel`]; the tests
//! named `*_rejects_*` feed deliberately broken BxDFs to the same functions
//! to show that every check can fail.
//!
//! Convention relied on for BxDFs with delta lobes (pbrt-v4's): `pdf(wo, ·)`
//! is the density of the *non-delta* samples per call of `sample_f`, lobe
//! selection probability included, so it integrates to
//! P(`sample_f` returns a non-delta sample) < 1. The chi-square test
//! therefore histograms only non-delta samples and compares them with
//! `N ∫cell pdf`; delta samples and `None` go into one extra bin whose
//! expected count is the remainder `N (1 - ∫pdf)`. Delta-only BxDFs have no
//! density and skip the chi-square test.
//!
//! Everything is seeded from the case name, so runs are deterministic and
//! adding a case leaves other cases' samples unchanged.

// Checks are written `if !(x <= limit) { fail }` so that a NaN fails them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::cases::{cases, Case};
use super::{BsdfSample, BxdfFlags, BxdfModel, DiffuseBxdf, TransportMode};
use crate::math::{hash_u64, warp, Pcg32, Rgb, Vec3};
use quadrature::Rect;
use rayon::prelude::*;
use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::sync::OnceLock;

const MODE: TransportMode = TransportMode::Radiance;

/// Family-wise significance of all chi-square tests together; each test runs
/// at the Šidák-corrected level (see [`stats::sidak`]).
const SIGNIFICANCE: f64 = 0.01;
const CHI2_SAMPLES: u64 = 1_000_000;
const FURNACE_SAMPLES: u64 = 500_000;
const PAIRS: usize = 20_000;

// ---------------------------------------------------------------------------
// What the suite runs over

/// Azimuth of the incident directions: arbitrary, but off the axes and off
/// the histogram's bin edges, so that nothing lines up by accident.
const WO_PHI: f64 = 1.0;

/// `(label, wo)` pairs a BxDF is tested at.
fn incident_directions(flags: BxdfFlags) -> Vec<(&'static str, Vec3)> {
    let mut dirs = vec![("normal", incident(1.0)), ("45°", incident(FRAC_1_SQRT_2)), ("grazing", incident(0.01))];
    if flags.transmission {
        dirs.extend([
            ("normal, inside", incident(-1.0)),
            ("45°, inside", incident(-FRAC_1_SQRT_2)),
            ("grazing, inside", incident(-0.01)),
        ]);
    }
    dirs
}

/// The incident direction with z = `cos_theta`, its f32 components chosen
/// (within 2 ulps) to make its length 1 as nearly as f32 allows: a lobe of
/// exponent n scales with |wo|^n, so the ~1e-8 length error of a plain cast
/// would shift ∫pdf of Phong Ns = 10^4 by ~1e-4, for every sample alike.
fn incident(cos_theta: f64) -> Vec3 {
    let w = spherical(cos_theta, WO_PHI);
    let near = |c: f32| [c.next_down().next_down(), c.next_down(), c, c.next_up(), c.next_up().next_up()];
    let norm_error = |v: Vec3| (v.as_dvec3().length_squared() - 1.0).abs();
    let mut best = w;
    for x in near(w.x) {
        for y in near(w.y) {
            for z in near(w.z) {
                let v = Vec3::new(x, y, z);
                if norm_error(v) < norm_error(best) {
                    best = v;
                }
            }
        }
    }
    best
}

/// The direction with z = `cos_theta` and azimuth `phi`.
fn spherical(cos_theta: f64, phi: f64) -> Vec3 {
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (s, c) = phi.sin_cos();
    Vec3::new((sin_theta * c) as f32, (sin_theta * s) as f32, cos_theta as f32)
}

fn uniform_sphere(rng: &mut Pcg32) -> Vec3 {
    let [u, v] = rng.next_2d();
    warp::uniform_sphere(u, v)
}

fn upper_hemisphere(rng: &mut Pcg32) -> Vec3 {
    let w = uniform_sphere(rng);
    Vec3::new(w.x, w.y, w.z.abs())
}

/// A generator seeded by the labels of what it is used for.
fn rng_for(labels: &[&str]) -> Pcg32 {
    let mut h = 0x0063_6175_7374_6963; // "caustic"
    for label in labels {
        for b in label.bytes() {
            h = hash_u64(h ^ b as u64);
        }
        h = hash_u64(h ^ 0xff);
    }
    Pcg32::new(h, hash_u64(h))
}

/// `Ok(summary)` or `Err(why it failed)`.
type Outcome = Result<String, String>;

/// Every case at each of its incident directions.
fn incidences(cases: &[Case]) -> Vec<(&Case, &'static str, Vec3)> {
    cases
        .iter()
        .flat_map(|c| incident_directions(c.bxdf.flags()).into_iter().map(move |(label, wo)| (c, label, wo)))
        .collect()
}

/// Runs `check` for every case at every incident direction, in parallel.
fn over_incidences(check: impl Fn(&Case, &str, Vec3) -> Outcome + Sync) -> Vec<(String, Outcome)> {
    let cases = cases();
    let runs = incidences(&cases);
    runs.par_iter().map(|&(case, label, wo)| (format!("{} @ {label}", case.name), check(case, label, wo))).collect()
}

fn over_cases(check: impl Fn(&Case) -> Outcome + Sync) -> Vec<(String, Outcome)> {
    cases().par_iter().map(|case| (case.name.clone(), check(case))).collect()
}

/// Prints every outcome (visible with `--nocapture`) and fails with the list
/// of all failing runs, not just the first.
fn assert_all_pass(property: &str, outcomes: Vec<(String, Outcome)>) {
    let mut failures = Vec::new();
    for (label, outcome) in outcomes {
        match outcome {
            Ok(summary) => println!("{property} | {label} | {summary}"),
            Err(why) => {
                println!("{property} | {label} | FAILED: {why}");
                failures.push(format!("  {label}: {why}"));
            }
        }
    }
    assert!(failures.is_empty(), "{property} failed:\n{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------
// 1. Chi-square goodness of fit

/// Histogram resolution, Mitsuba's default: 101 bins in cos θ (odd, so the
/// horizon z = 0 lies inside a bin rather than on an edge where rounding
/// would pick the side), and 101 / aspect 2 = 50 bins in φ.
const COS_BINS: usize = 101;
const PHI_BINS: usize = 50;
const CELLS: usize = COS_BINS * PHI_BINS;

/// Quadrature accuracy per cell, as a fraction of the cell's Poisson noise
/// sqrt(count): an error δ adds about δ² / E to chi-square, so 5% of the
/// noise is invisible to the test.
const QUADRATURE_NOISE_FRACTION: f64 = 0.05;

/// The samples and the pdf, both binned over the sphere in (cos θ, φ).
/// That parameterisation preserves area (dω = d cos θ dφ), so a cell's
/// expected probability is the plain integral of `pdf` over its rectangle.
struct Fit {
    samples: u64,
    /// Non-delta samples per cell, index `row * PHI_BINS + col`, row in cos θ.
    observed: Vec<u64>,
    /// Samples that were `None` or delta: the mass `pdf` does not describe.
    unmatched: u64,
    /// `samples * ∫cell pdf`.
    expected: Vec<f64>,
    /// ∫sphere pdf and the quadrature's estimate of its own error.
    pdf_integral: f64,
    pdf_integral_error: f64,
}

impl Fit {
    fn new(bxdf: &impl BxdfModel, wo: Vec3, rng: &mut Pcg32, samples: u64) -> Fit {
        let mut observed = vec![0u64; CELLS];
        let mut unmatched = 0;
        for _ in 0..samples {
            let uc = rng.next_f32();
            match bxdf.sample_f(wo, uc, rng.next_2d(), MODE) {
                Some(s) if !s.delta => observed[cell_of(s.wi)] += 1,
                _ => unmatched += 1,
            }
        }
        let mut expected = vec![0.0; CELLS];
        let (mut pdf_integral, mut pdf_integral_error) = (0.0, 0.0);
        for (cell, e) in expected.iter_mut().enumerate() {
            // The observed count stands in for the expected one, which is
            // what is being computed; it only sets how hard to work.
            let tol = QUADRATURE_NOISE_FRACTION * (observed[cell].max(1) as f64).sqrt() / samples as f64;
            let (p, err) = integrate_pdf_over_cell(bxdf, wo, cell, tol);
            *e = p * samples as f64;
            pdf_integral += p;
            pdf_integral_error += err;
        }
        Fit { samples, observed, unmatched, expected, pdf_integral, pdf_integral_error }
    }

    fn non_delta_fraction(&self) -> f64 {
        (self.samples - self.unmatched) as f64 / self.samples as f64
    }

    /// Samples in cells where `pdf` is zero at every quadrature node: proof
    /// of a mismatch however few there are (Mitsuba rejects on these too).
    fn samples_where_pdf_is_zero(&self) -> u64 {
        self.observed.iter().zip(&self.expected).filter(|&(_, &e)| e == 0.0).map(|(&o, _)| o).sum()
    }

    /// Pearson's test over the cells plus the unmatched bin.
    fn chi2(&self) -> stats::Pearson {
        let mut observed: Vec<f64> = self.observed.iter().map(|&o| o as f64).collect();
        let mut expected = self.expected.clone();
        observed.push(self.unmatched as f64);
        expected.push((self.samples as f64 - expected.iter().sum::<f64>()).max(0.0));
        stats::pearson_pooled(&observed, &expected, 5.0)
    }
}

/// The histogram cell a direction falls in.
fn cell_of(w: Vec3) -> usize {
    let w = w.as_dvec3().normalize();
    let row = ((w.z.clamp(-1.0, 1.0) + 1.0) * 0.5 * COS_BINS as f64) as usize;
    let col = ((w.y.atan2(w.x) + PI) / (2.0 * PI) * PHI_BINS as f64) as usize;
    row.min(COS_BINS - 1) * PHI_BINS + col.min(PHI_BINS - 1)
}

fn cell_rect(cell: usize) -> Rect {
    let (row, col) = ((cell / PHI_BINS) as f64, (cell % PHI_BINS) as f64);
    let (dz, dphi) = (2.0 / COS_BINS as f64, 2.0 * PI / PHI_BINS as f64);
    Rect { x0: -1.0 + row * dz, x1: -1.0 + (row + 1.0) * dz, y0: -PI + col * dphi, y1: -PI + (col + 1.0) * dphi }
}

/// `(∫cell pdf, error estimate)`. The cell straddling the horizon is
/// integrated as two halves, because reflection and transmission lobes meet
/// there and a jump inside a rectangle is what Simpson's rule handles worst.
/// Nodes on a rectangle's cos θ edges are nudged inside (as Mitsuba does), so
/// a node at z = 0 takes the value of its own side.
fn integrate_pdf_over_cell(bxdf: &impl BxdfModel, wo: Vec3, cell: usize, tol: f64) -> (f64, f64) {
    let r = cell_rect(cell);
    let pieces = if r.x0 < 0.0 && r.x1 > 0.0 { vec![(r.x0, 0.0), (0.0, r.x1)] } else { vec![(r.x0, r.x1)] };
    let tol = tol / pieces.len() as f64;
    pieces.into_iter().fold((0.0, 0.0), |(sum, err), (x0, x1)| {
        let nudge = 1e-7 * (x1 - x0);
        let pdf = |x: f64, phi: f64| {
            let wi = spherical(x.clamp(x0 + nudge, x1 - nudge), phi);
            bxdf.pdf(wo, wi, MODE) as f64
        };
        let (p, e) = quadrature::integrate(&pdf, Rect { x0, x1, ..r }, tol);
        (sum + p, err + e)
    })
}

/// One fit per case and incident direction, shared by the chi-square and
/// normalisation tests: it is the costliest part of the suite, so it is
/// computed once, by whichever of the two tests runs first.
fn fits() -> &'static [(String, BxdfFlags, Fit)] {
    static FITS: OnceLock<Vec<(String, BxdfFlags, Fit)>> = OnceLock::new();
    FITS.get_or_init(|| {
        let cases = cases();
        incidences(&cases)
            .par_iter()
            .map(|&(case, label, wo)| {
                let fit = Fit::new(&case.bxdf, wo, &mut rng_for(&[&case.name, label, "fit"]), CHI2_SAMPLES);
                (format!("{} @ {label}", case.name), case.bxdf.flags(), fit)
            })
            .collect()
    })
}

/// Number of chi-square tests the suite runs, for the Šidák correction.
fn chi2_test_count() -> usize {
    incidences(&cases()).iter().filter(|(case, _, _)| !case.bxdf.flags().specular_only).count()
}

fn check_chi2(fit: &Fit, alpha: f64) -> Outcome {
    let zero = fit.samples_where_pdf_is_zero();
    if zero > 0 {
        return Err(format!("{zero} samples in cells where pdf = 0"));
    }
    let t = fit.chi2();
    let summary =
        format!("chi2 = {:.1}, dof = {}, p = {:.4} ({} cells pooled)", t.statistic, t.dof, t.p_value, t.pooled);
    if t.dof < 1 {
        return Err(format!("too few degrees of freedom: {summary}"));
    }
    if !(t.p_value >= alpha) {
        return Err(format!(
            "{summary} < alpha = {alpha:.2e}: sample_f does not draw from pdf (or a lobe is narrower than the \
             quadrature resolves: raise quadrature::MIN_DEPTH)"
        ));
    }
    Ok(summary)
}

#[test]
fn sampling_matches_pdf_chi_square() {
    let alpha = stats::sidak(SIGNIFICANCE, chi2_test_count());
    let outcomes = fits().iter().map(|(label, flags, fit)| {
        let outcome = if flags.specular_only {
            Ok("skipped: delta lobes only, no density".into())
        } else {
            check_chi2(fit, alpha)
        };
        (label.clone(), outcome)
    });
    assert_all_pass("chi-square", outcomes.collect());
}

// ---------------------------------------------------------------------------
// 2. Normalisation
//
// The integral of `pdf` is the sum of the chi-square fit's cell integrals
// (adaptive quadrature): deterministic, independent of `sample_f`, and
// accurate for lobes as narrow as Phong Ns = 10^4. A Monte Carlo estimate
// mean(pdf / q) with q a mixture of uniform and `sample_f` was rejected: it
// needs q's true density, and the only density known for `sample_f` is the
// `pdf` under test; in a peak where `sample_f` dominates q, a pdf off by a
// factor c gives pdf / q ≈ 2 whatever c is, so the error would cancel.

/// f32 rounding of `pdf` at the quadrature nodes alone moves ∫pdf by up to
/// 2e-5 (measured for Phong Ns = 10^4); normalisation errors below this
/// floor are not reported.
const NORMALISATION_FLOOR: f64 = 1e-4;

fn check_normalisation(fit: &Fit, flags: BxdfFlags) -> Outcome {
    let (integral, p) = (fit.pdf_integral, fit.non_delta_fraction());
    let summary = format!("∫pdf = {integral:.6}, P(non-delta sample) = {p:.6}");
    if flags.specular_only && (integral != 0.0 || p != 0.0) {
        return Err(format!("flagged specular_only but has a density: {summary}"));
    }
    let standard_error = (p * (1.0 - p) / fit.samples as f64).sqrt();
    let tol = 3.0 * standard_error + (3.0 * fit.pdf_integral_error).max(NORMALISATION_FLOOR);
    if !((integral - p).abs() <= tol) {
        return Err(format!("{summary}, differ by more than {tol:.2e}"));
    }
    Ok(summary)
}

#[test]
fn pdf_integrates_to_non_delta_probability() {
    let outcomes = fits().iter().map(|(label, flags, fit)| (label.clone(), check_normalisation(fit, *flags)));
    assert_all_pass("normalisation", outcomes.collect());
}

// ---------------------------------------------------------------------------
// 3. White furnace

/// Per-sample weights are f32; their rounding bounds how close to 1 a
/// lossless albedo can be.
const FURNACE_FLOOR: f64 = 1e-5;

/// Directional albedo per channel, `E[f |cos| / pdf]` over `sample_f`
/// (`None` counts as 0), with its standard error.
///
/// Sampled in importance mode, whose `f(wo, wi)` is the adjoint `f(wi, wo)`:
/// the estimate is then the fraction of the energy arriving from `wo` that
/// is scattered, which is what conservation bounds. In radiance mode
/// refraction carries the 1/η² of radiance compression, and a lossless
/// dielectric's radiance albedo is R + T/η², not 1. Reflection is reciprocal,
/// so for it the two modes agree.
fn albedo(bxdf: &impl BxdfModel, wo: Vec3, rng: &mut Pcg32) -> ([f64; 3], [f64; 3]) {
    let (mut sum, mut sum_sq) = ([0.0f64; 3], [0.0f64; 3]);
    for _ in 0..FURNACE_SAMPLES {
        let uc = rng.next_f32();
        let Some(s) = bxdf.sample_f(wo, uc, rng.next_2d(), TransportMode::Importance) else { continue };
        let weight = s.f * (s.wi.z.abs() / s.pdf);
        for c in 0..3 {
            sum[c] += weight.0[c] as f64;
            sum_sq[c] += (weight.0[c] as f64).powi(2);
        }
    }
    let n = FURNACE_SAMPLES as f64;
    let mean = sum.map(|s| s / n);
    let se = std::array::from_fn(|c| ((sum_sq[c] / n - mean[c] * mean[c]).max(0.0) / (n - 1.0)).sqrt());
    (mean, se)
}

fn check_albedo(bxdf: &impl BxdfModel, wo: Vec3, lossless: bool, rng: &mut Pcg32) -> Outcome {
    let (mean, se) = albedo(bxdf, wo, rng);
    let summary = format!("albedo = {mean:.5?} ± [{:.1e}, {:.1e}, {:.1e}]", se[0], se[1], se[2]);
    for c in 0..3 {
        let tol = 3.0 * se[c] + FURNACE_FLOOR;
        if !(mean[c] <= 1.0 + tol) {
            return Err(format!("creates energy: {summary}"));
        }
        if lossless && !((mean[c] - 1.0).abs() <= tol) {
            return Err(format!("flagged lossless but loses energy: {summary}"));
        }
    }
    Ok(summary)
}

#[test]
fn albedo_is_at_most_one() {
    assert_all_pass(
        "furnace",
        over_incidences(|case, label, wo| {
            check_albedo(&case.bxdf, wo, case.lossless, &mut rng_for(&[&case.name, label, "furnace"]))
        }),
    );
}

// ---------------------------------------------------------------------------
// 4. Reciprocity

const RECIPROCITY_TOLERANCE: f32 = 1e-4;

/// Pairs both above (and, for transmitting BxDFs, both below) the surface:
/// reflection is reciprocal for every BxDF, while radiance-mode transmission
/// carries 1/η² and is not. Half the pairs are uniform, half come from
/// `sample_f`, so narrow lobes are probed where `f` is not ~0.
fn check_reciprocity(bxdf: &impl BxdfModel, rng: &mut Pcg32) -> Outcome {
    let sides: &[f32] = if bxdf.flags().transmission { &[1.0, -1.0] } else { &[1.0] };
    let mut worst = 0.0f32;
    for &side in sides {
        for i in 0..PAIRS {
            let wo = upper_hemisphere(rng) * Vec3::new(1.0, 1.0, side);
            let wi = if i % 2 == 0 {
                upper_hemisphere(rng) * Vec3::new(1.0, 1.0, side)
            } else {
                let uc = rng.next_f32();
                match bxdf.sample_f(wo, uc, rng.next_2d(), MODE) {
                    Some(s) if !s.delta && s.wi.z * wo.z > 0.0 => s.wi,
                    _ => continue,
                }
            };
            let (a, b) = (bxdf.f(wo, wi, MODE), bxdf.f(wi, wo, MODE));
            let error = relative_difference(a, b);
            worst = worst.max(error);
            if !(error <= RECIPROCITY_TOLERANCE) {
                return Err(format!("f(wo, wi) = {a:?} but f(wi, wo) = {b:?} for wo = {wo}, wi = {wi}"));
            }
        }
    }
    Ok(format!("worst relative difference {worst:.1e}"))
}

/// Largest per-channel |a - b| / max(|a|, |b|); values below 1e-12 (f32
/// underflow of very narrow lobes) count as equal.
fn relative_difference(a: Rgb, b: Rgb) -> f32 {
    (0..3)
        .map(|c| {
            let (x, y) = (a.0[c], b.0[c]);
            let scale = x.abs().max(y.abs());
            if scale < 1e-12 {
                0.0
            } else {
                (x - y).abs() / scale
            }
        })
        .fold(0.0, |m, e| if e.is_nan() || m.is_nan() { f32::NAN } else { m.max(e) })
}

#[test]
fn reflection_is_reciprocal() {
    assert_all_pass(
        "reciprocity",
        over_cases(|case| check_reciprocity(&case.bxdf, &mut rng_for(&[&case.name, "reciprocity"]))),
    );
}

// ---------------------------------------------------------------------------
// 5. No NaN or Inf

/// Random numbers at the ends of [0, 1): 0.99999994 is the largest f32 below 1.
const U_EDGES: [f32; 3] = [0.0, 0.5, 1.0 - f32::EPSILON / 2.0];

/// Directions where frames, square roots and divisions by cos θ break.
fn awkward_directions() -> Vec<Vec3> {
    let mut dirs = vec![
        Vec3::Z,
        -Vec3::Z,
        Vec3::X,
        Vec3::Y,
        Vec3::new(1.0, 1.0, 0.0).normalize(),
        Vec3::new(1.0, 0.0, 1e-7).normalize(),
        Vec3::new(1.0, 0.0, -1e-7).normalize(),
        Vec3::new(0.0, 1.0, -1e-4).normalize(),
        Vec3::new(1e-7, 0.0, 1.0).normalize(),
        Vec3::new(1e-7, 0.0, -1.0).normalize(),
    ];
    for (_, w) in incident_directions(BxdfFlags { transmission: true, ..Default::default() }) {
        dirs.push(w);
    }
    dirs
}

/// What is wrong with a sample, if anything.
fn sample_defect(s: &BsdfSample, wo: Vec3, flags: BxdfFlags) -> Option<&'static str> {
    let crosses = s.wi.z * wo.z < 0.0;
    let stays = s.wi.z * wo.z > 0.0;
    if !s.wi.is_finite() || (s.wi.length() - 1.0).abs() > 1e-3 {
        Some("wi not a finite unit vector")
    } else if !s.f.is_finite() || s.f.0.iter().any(|&c| c < 0.0) {
        Some("f not finite and non-negative")
    } else if !(s.pdf.is_finite() && s.pdf > 0.0) {
        Some("pdf not finite and positive")
    } else if !(s.eta.is_finite() && s.eta > 0.0) {
        Some("eta not finite and positive")
    } else if (crosses && !flags.transmission) || (stays && !flags.reflection) {
        Some("sample in a hemisphere the flags rule out")
    } else if flags.specular_only && !s.delta {
        Some("non-delta sample from a specular_only BxDF")
    } else {
        None
    }
}

fn value_defect(f: Rgb, pdf: f32) -> Option<&'static str> {
    if !f.is_finite() || f.0.iter().any(|&c| c < 0.0) {
        Some("f not finite and non-negative")
    } else if !(pdf.is_finite() && pdf >= 0.0) {
        Some("pdf not finite and non-negative")
    } else {
        None
    }
}

fn check_finite(bxdf: &impl BxdfModel, rng: &mut Pcg32) -> Outcome {
    let flags = bxdf.flags();
    let mut wos = awkward_directions();
    wos.extend((0..64).map(|_| uniform_sphere(rng)));
    let mut problems = Vec::new();
    let (mut evaluations, mut samples) = (0, 0);
    for &wo in &wos {
        let mut wis = vec![wo, -wo, Vec3::new(-wo.x, -wo.y, wo.z), Vec3::new(wo.x, wo.y, -wo.z)];
        wis.extend(awkward_directions());
        wis.extend((0..16).map(|_| uniform_sphere(rng)));
        let mut us: Vec<[f32; 3]> = (0..27).map(|i| [U_EDGES[i % 3], U_EDGES[i / 3 % 3], U_EDGES[i / 9]]).collect();
        us.extend((0..32).map(|_| [rng.next_f32(), rng.next_f32(), rng.next_f32()]));
        for mode in [TransportMode::Radiance, TransportMode::Importance] {
            for &wi in &wis {
                evaluations += 1;
                if let Some(why) = value_defect(bxdf.f(wo, wi, mode), bxdf.pdf(wo, wi, mode)) {
                    problems.push(format!("{why} at wo = {wo}, wi = {wi}, {mode:?}"));
                }
            }
            for &[uc, u0, u1] in &us {
                let Some(s) = bxdf.sample_f(wo, uc, [u0, u1], mode) else { continue };
                samples += 1;
                if let Some(why) = sample_defect(&s, wo, flags) {
                    problems.push(format!("{why}: {s:?} from wo = {wo}, u = ({uc}, {u0}, {u1}), {mode:?}"));
                }
            }
        }
    }
    match problems.len() {
        0 => Ok(format!("{evaluations} evaluations, {samples} samples, all well-formed")),
        n => Err(format!("{n} problems, first: {}", problems[..n.min(3)].join("; "))),
    }
}

#[test]
fn no_nan_or_inf_on_degenerate_inputs() {
    assert_all_pass("finite", over_cases(|case| check_finite(&case.bxdf, &mut rng_for(&[&case.name, "finite"]))));
}

// ---------------------------------------------------------------------------
// 6. Samples agree with evaluation

/// Sampling and evaluation reach the same number along different f32 paths;
/// a Phong exponent of 10^4 amplifies their rounding to ~1e-3.
const CONSISTENCY_TOLERANCE: f32 = 1e-2;

fn check_sample_consistency(bxdf: &impl BxdfModel, wo: Vec3, rng: &mut Pcg32) -> Outcome {
    let mut worst = 0.0f32;
    for _ in 0..PAIRS {
        let uc = rng.next_f32();
        let Some(s) = bxdf.sample_f(wo, uc, rng.next_2d(), MODE) else { continue };
        if s.delta {
            continue;
        }
        let (f, pdf) = (bxdf.f(wo, s.wi, MODE), bxdf.pdf(wo, s.wi, MODE));
        let error = relative_difference(f, s.f).max(relative_difference(Rgb::splat(pdf), Rgb::splat(s.pdf)));
        worst = worst.max(error);
        if !(error <= CONSISTENCY_TOLERANCE) {
            return Err(format!("sample {s:?} but f = {f:?}, pdf = {pdf} at wi"));
        }
    }
    Ok(format!("worst relative difference {worst:.1e}"))
}

#[test]
fn sampled_f_and_pdf_match_evaluation() {
    assert_all_pass(
        "consistency",
        over_incidences(|case, label, wo| {
            check_sample_consistency(&case.bxdf, wo, &mut rng_for(&[&case.name, label, "consistency"]))
        }),
    );
}

// ---------------------------------------------------------------------------
// Every check can fail: broken BxDFs the checks above must reject.

/// Diffuse with one thing broken, selected by the variant.
#[derive(Clone, Copy)]
enum Broken {
    /// Samples cosine-weighted, claims a uniform hemisphere pdf.
    ClaimsUniformPdf,
    /// Samples cosine-weighted, claims a cos^1.1 lobe (a 10% exponent error).
    ClaimsWrongExponent,
    /// pdf 1% too large everywhere.
    PdfOnePercentHigh,
    /// f twice too large.
    DoubleF,
    /// f grows with cos θo: not reciprocal.
    ViewDependentF,
    /// pdf divides by cos θo, the usual source of NaN at tangent wo.
    NanAtTangentWo,
    /// A sample reports twice the pdf that `pdf()` returns.
    SamplePdfDoubled,
}

struct BrokenDiffuse(Broken, DiffuseBxdf);

impl BrokenDiffuse {
    fn new(how: Broken) -> BrokenDiffuse {
        BrokenDiffuse(how, DiffuseBxdf { r: Rgb::splat(0.9) })
    }
}

impl BxdfModel for BrokenDiffuse {
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let f = self.1.f(wo, wi, mode);
        match self.0 {
            Broken::DoubleF => f * 2.0,
            Broken::ViewDependentF => f * (0.5 + wo.z),
            _ => f,
        }
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        let mut s = self.1.sample_f(wo, uc, u, mode)?;
        s.f = self.f(wo, s.wi, mode);
        if let Broken::SamplePdfDoubled = self.0 {
            s.pdf *= 2.0;
        }
        Some(s)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let pdf = self.1.pdf(wo, wi, mode);
        let upper = wo.z > 0.0 && wi.z > 0.0;
        match self.0 {
            Broken::ClaimsUniformPdf if upper => 0.5 * std::f32::consts::FRAC_1_PI,
            Broken::ClaimsWrongExponent if upper => 2.1 / (2.0 * std::f32::consts::PI) * wi.z.powf(1.1),
            Broken::PdfOnePercentHigh => pdf * 1.01,
            Broken::NanAtTangentWo => pdf * wo.z.abs() / wo.z.abs(),
            _ => pdf,
        }
    }

    fn flags(&self) -> BxdfFlags {
        self.1.flags()
    }
}

fn broken_rng(how: Broken) -> Pcg32 {
    Pcg32::new(how as u64, 77)
}

fn broken_fit(how: Broken) -> Fit {
    Fit::new(&BrokenDiffuse::new(how), spherical(0.7, WO_PHI), &mut broken_rng(how), CHI2_SAMPLES)
}

#[test]
fn chi_square_rejects_a_pdf_that_does_not_match_sampling() {
    let alpha = stats::sidak(SIGNIFICANCE, chi2_test_count());
    for how in [Broken::ClaimsUniformPdf, Broken::ClaimsWrongExponent] {
        let outcome = check_chi2(&broken_fit(how), alpha);
        assert!(outcome.is_err(), "accepted: {outcome:?}");
    }
}

#[test]
fn normalisation_check_rejects_a_pdf_one_percent_high() {
    let how = Broken::PdfOnePercentHigh;
    let outcome = check_normalisation(&broken_fit(how), BrokenDiffuse::new(how).flags());
    assert!(outcome.is_err(), "accepted: {outcome:?}");
}

#[test]
fn furnace_rejects_energy_creation_and_a_false_lossless_flag() {
    let how = Broken::DoubleF;
    let doubled = check_albedo(&BrokenDiffuse::new(how), Vec3::Z, false, &mut broken_rng(how));
    assert!(doubled.is_err(), "accepted: {doubled:?}");
    let grey = check_albedo(&DiffuseBxdf { r: Rgb::splat(0.99) }, Vec3::Z, true, &mut broken_rng(how));
    assert!(grey.is_err(), "accepted: {grey:?}");
}

#[test]
fn reciprocity_check_rejects_a_view_dependent_f() {
    let how = Broken::ViewDependentF;
    let outcome = check_reciprocity(&BrokenDiffuse::new(how), &mut broken_rng(how));
    assert!(outcome.is_err(), "accepted: {outcome:?}");
}

#[test]
fn finite_check_rejects_nan_at_tangent_wo() {
    let how = Broken::NanAtTangentWo;
    let outcome = check_finite(&BrokenDiffuse::new(how), &mut broken_rng(how));
    assert!(outcome.is_err(), "accepted: {outcome:?}");
}

#[test]
fn consistency_check_rejects_a_sample_pdf_that_differs_from_pdf() {
    let how = Broken::SamplePdfDoubled;
    let outcome = check_sample_consistency(&BrokenDiffuse::new(how), spherical(0.7, WO_PHI), &mut broken_rng(how));
    assert!(outcome.is_err(), "accepted: {outcome:?}");
}

// ---------------------------------------------------------------------------
// The machinery's own tests

#[test]
fn cells_and_directions_agree() {
    for cell in [0, 1, PHI_BINS, CELLS / 2, CELLS - 1] {
        let r = cell_rect(cell);
        assert_eq!(cell_of(spherical(0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1))), cell);
    }
    assert_eq!(cell_of(Vec3::X) / PHI_BINS, COS_BINS / 2, "the horizon is inside the middle row");
}

/// A Phong-like lobe around the mirror direction, unclipped so that it
/// integrates to exactly 1 over the sphere: a known answer for the
/// quadrature at the narrowest lobe the suite must handle.
struct PhongLobe(f32);

impl BxdfModel for PhongLobe {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }
    fn sample_f(&self, _: Vec3, _: f32, _: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        None
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
        (self.0 + 1.0) / (2.0 * std::f32::consts::PI) * mirror.dot(wi).max(0.0).powf(self.0)
    }
    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, ..Default::default() }
    }
}

#[test]
fn quadrature_integrates_a_phong_lobe_of_exponent_ten_thousand_to_one() {
    for cos in [1.0, FRAC_1_SQRT_2, 0.01] {
        let wo = incident(cos);
        let tol = QUADRATURE_NOISE_FRACTION / CHI2_SAMPLES as f64;
        let (integral, error) = (0..CELLS)
            .map(|cell| integrate_pdf_over_cell(&PhongLobe(1e4), wo, cell, tol))
            .fold((0.0, 0.0), |(v, e), (a, b)| (v + a, e + b));
        // f32 nodes step z by 6e-8 near the pole, against a lobe 1e-4 wide in z:
        // that, not the quadrature, limits the accuracy to ~1e-5.
        assert!((integral - 1.0).abs() < 1e-4, "cos θo = {cos}: ∫pdf = {integral} ± {error}");
    }
}

#[test]
fn case_names_are_unique() {
    let mut names: Vec<String> = cases().into_iter().map(|c| c.name).collect();
    names.sort();
    let n = names.len();
    names.dedup();
    assert_eq!(names.len(), n, "two cases share a name, and so their random numbers");
}

// ---------------------------------------------------------------------------

/// Adaptive 2D Simpson quadrature on rectangles.
mod quadrature {
    #[derive(Clone, Copy, Debug)]
    pub struct Rect {
        pub x0: f64,
        pub x1: f64,
        pub y0: f64,
        pub y1: f64,
    }

    /// Subdivisions always made before a rectangle may be accepted (nodes
    /// 1/16 of the rectangle apart), so that a lobe much narrower than a
    /// histogram cell cannot fall between the first nodes and look like zero
    /// to both estimates. Enough for Phong Ns = 10^4 (lobe ~0.01 rad wide),
    /// which `quadrature_integrates_a_phong_lobe_of_exponent_ten_thousand_to_one`
    /// checks.
    pub const MIN_DEPTH: u32 = 2;
    const MAX_DEPTH: u32 = 10;

    /// 3×3 node values: `v[i][j] = f(x0 + i hx / 2, y0 + j hy / 2)`.
    type Nodes = [[f64; 3]; 3];

    /// `(∫∫ f over r, error estimate)`, aiming at an absolute error `tol`:
    /// tensor Simpson on 3×3 nodes against its four quarters (5×5 nodes),
    /// Richardson-corrected where they agree, subdivided where they do not.
    pub fn integrate(f: &impl Fn(f64, f64) -> f64, r: Rect, tol: f64) -> (f64, f64) {
        let v: Nodes = std::array::from_fn(|i| std::array::from_fn(|j| f(r.x(i as f64 / 2.0), r.y(j as f64 / 2.0))));
        refine(f, r, &v, simpson(&v, r), tol, 0)
    }

    impl Rect {
        fn x(&self, t: f64) -> f64 {
            self.x0 + t * (self.x1 - self.x0)
        }
        fn y(&self, t: f64) -> f64 {
            self.y0 + t * (self.y1 - self.y0)
        }
        fn area(&self) -> f64 {
            (self.x1 - self.x0) * (self.y1 - self.y0)
        }
    }

    fn simpson(v: &Nodes, r: Rect) -> f64 {
        const W: [f64; 3] = [1.0, 4.0, 1.0];
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                sum += W[i] * W[j] * v[i][j];
            }
        }
        sum * r.area() / 36.0
    }

    fn refine(f: &impl Fn(f64, f64) -> f64, r: Rect, v: &Nodes, whole: f64, tol: f64, depth: u32) -> (f64, f64) {
        let mut g = [[0.0; 5]; 5];
        for (i, row) in g.iter_mut().enumerate() {
            for (j, value) in row.iter_mut().enumerate() {
                *value = if i % 2 == 0 && j % 2 == 0 {
                    v[i / 2][j / 2]
                } else {
                    f(r.x(i as f64 / 4.0), r.y(j as f64 / 4.0))
                };
            }
        }
        let quarters: [(Rect, Nodes, f64); 4] = std::array::from_fn(|k| {
            let (a, b) = (k / 2, k % 2);
            let q = Rect {
                x0: r.x(a as f64 / 2.0),
                x1: r.x((a + 1) as f64 / 2.0),
                y0: r.y(b as f64 / 2.0),
                y1: r.y((b + 1) as f64 / 2.0),
            };
            let n: Nodes = std::array::from_fn(|i| std::array::from_fn(|j| g[2 * a + i][2 * b + j]));
            (q, n, simpson(&n, q))
        });
        let fine: f64 = quarters.iter().map(|q| q.2).sum();
        let diff = fine - whole;
        // Simpson's error falls 16× per halving, hence the 15s.
        let converged = depth >= MIN_DEPTH && diff.abs() <= 15.0 * tol;
        if converged || depth == MAX_DEPTH || !diff.is_finite() {
            let error = if converged { diff.abs() / 15.0 } else { diff.abs() };
            return (fine + diff / 15.0, error);
        }
        // tol/2 rather than tol/4 per quarter: along a kink or jump the
        // number of rectangles doubles per level while each one's error only
        // falls 4×, and a quarter of the tolerance would never be met.
        quarters.iter().fold((0.0, 0.0), |(sum, err), (q, n, s)| {
            let (a, e) = refine(f, *q, n, *s, tol / 2.0, depth + 1);
            (sum + a, err + e)
        })
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use std::f64::consts::PI;

        fn hemisphere() -> Rect {
            Rect { x0: 0.0, x1: 1.0, y0: -PI, y1: PI }
        }

        #[test]
        fn cosine_lobe_integrates_to_one() {
            let (v, _) = integrate(&|x, _| x / PI, hemisphere(), 1e-9);
            assert!((v - 1.0).abs() < 1e-12, "{v}");
        }

        #[test]
        fn off_grid_gaussian_integrates_to_one() {
            // sigma is half the first node spacing (1/16), the peak off every node.
            let (s, cx, cy) = (0.03, 0.3137, 0.2718);
            let g =
                |x: f64, y: f64| (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp() / (2.0 * PI * s * s);
            let (v, _) = integrate(&g, Rect { x0: 0.0, x1: 1.0, y0: 0.0, y1: 1.0 }, 1e-7);
            assert!((v - 1.0).abs() < 1e-5, "{v}");
        }

        #[test]
        fn jump_is_integrated_to_tolerance() {
            let (v, _) = integrate(
                &|x, y| if x + 0.3 * y > 0.5 { 1.0 } else { 0.0 },
                Rect { x0: 0.0, x1: 1.0, y0: 0.0, y1: 1.0 },
                1e-4,
            );
            assert!((v - 0.65).abs() < 1e-3, "{v}");
        }
    }
}

/// Chi-square statistics and the special functions behind its p-value.
mod stats {
    /// Per-test significance such that `tests` independent tests together
    /// reject a correct null hypothesis with probability `alpha` (Šidák).
    pub fn sidak(alpha: f64, tests: usize) -> f64 {
        1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
    }

    pub struct Pearson {
        pub statistic: f64,
        pub dof: usize,
        pub p_value: f64,
        /// Cells merged into the pooled bin.
        pub pooled: usize,
    }

    /// Pearson's chi-square over bins, with the bins expected to hold fewer
    /// than `min_expected` merged into one (more are added, smallest first,
    /// until the pool reaches `min_expected`): below that the chi-square
    /// approximation to the multinomial fails. Bins with nothing expected and
    /// nothing observed carry no information and are dropped.
    pub fn pearson_pooled(observed: &[f64], expected: &[f64], min_expected: f64) -> Pearson {
        let mut order: Vec<usize> = (0..observed.len()).filter(|&i| expected[i] > 0.0 || observed[i] > 0.0).collect();
        order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
        let (mut pool_o, mut pool_e, mut pooled) = (0.0, 0.0, 0);
        for &i in &order {
            if expected[i] >= min_expected && (pooled == 0 || pool_e >= min_expected) {
                break;
            }
            pool_o += observed[i];
            pool_e += expected[i];
            pooled += 1;
        }
        let term = |o: f64, e: f64| (o - e) * (o - e) / e;
        let mut statistic: f64 = order[pooled..].iter().map(|&i| term(observed[i], expected[i])).sum();
        let mut bins = order.len() - pooled;
        if pooled > 0 {
            statistic += term(pool_o, pool_e);
            bins += 1;
        }
        let dof = bins.saturating_sub(1);
        let p_value = if dof == 0 { f64::NAN } else { chi2_survival(statistic, dof) };
        Pearson { statistic, dof, p_value, pooled }
    }

    /// P(X >= x) for X chi-square distributed with `dof` degrees of freedom.
    pub fn chi2_survival(x: f64, dof: usize) -> f64 {
        gamma_q(dof as f64 / 2.0, x / 2.0)
    }

    const EPS: f64 = 1e-15;
    const MAX_TERMS: usize = 100_000;

    /// Regularised upper incomplete gamma function Q(a, x) = Γ(a, x) / Γ(a).
    /// Series for P = 1 - Q below x = a + 1, Lentz's continued fraction for Q
    /// above (Numerical Recipes §6.2): each converges fast on its side, and
    /// Q is never formed as 1 - P where it is small.
    pub fn gamma_q(a: f64, x: f64) -> f64 {
        if x.is_nan() {
            // A NaN chi-square statistic (a NaN pdf) must reject, not panic.
            return f64::NAN;
        }
        assert!(a > 0.0 && x >= 0.0, "gamma_q({a}, {x})");
        if x == 0.0 {
            1.0
        } else if x.is_infinite() {
            0.0
        } else if x < a + 1.0 {
            1.0 - gamma_p_series(a, x)
        } else {
            gamma_q_continued_fraction(a, x)
        }
    }

    /// x^a e^-x / Γ(a), the factor both expansions share.
    fn prefactor(a: f64, x: f64) -> f64 {
        (a * x.ln() - x - ln_gamma(a)).exp()
    }

    fn gamma_p_series(a: f64, x: f64) -> f64 {
        let (mut term, mut sum) = (1.0 / a, 1.0 / a);
        for n in 1..MAX_TERMS {
            term *= x / (a + n as f64);
            sum += term;
            if term.abs() < sum.abs() * EPS {
                return sum * prefactor(a, x);
            }
        }
        panic!("gamma_p_series({a}, {x}) did not converge");
    }

    fn gamma_q_continued_fraction(a: f64, x: f64) -> f64 {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..MAX_TERMS {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < EPS {
                return h * prefactor(a, x);
            }
        }
        panic!("gamma_q_continued_fraction({a}, {x}) did not converge");
    }

    /// ln Γ(x) for x > 0: Lanczos (g = 7, 9 terms, ~1e-15 relative), with the
    /// reflection formula below 1/2.
    pub fn ln_gamma(x: f64) -> f64 {
        use std::f64::consts::PI;
        const G: f64 = 7.0;
        const C: [f64; 9] = [
            0.999_999_999_999_809_9,
            676.520_368_121_885_1,
            -1_259.139_216_722_402_8,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507_343_278_686_905,
            -0.138_571_095_265_720_12,
            9.984_369_578_019_572e-6,
            1.505_632_735_149_311_6e-7,
        ];
        if x < 0.5 {
            return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
        }
        let z = x - 1.0;
        let t = z + G + 0.5;
        let series = C[1..].iter().enumerate().fold(C[0], |s, (i, c)| s + c / (z + (i + 1) as f64));
        0.5 * (2.0 * PI).ln() + (z + 0.5) * t.ln() - t + series.ln()
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        fn close(got: f64, want: f64, rel: f64) -> bool {
            (got - want).abs() <= rel * want.abs()
        }

        #[test]
        fn ln_gamma_matches_reference_values() {
            // Reference values from mpmath at 30 digits.
            for (x, want) in [
                (0.1, 2.252_712_651_734_206),
                (0.5, 0.572_364_942_924_700_1),
                (5.0, 3.178_053_830_347_945_6), // ln 24
                (100.5, 361.435_540_467_777_6),
                (2500.0, 17_057.121_976_001_84),
            ] {
                assert!(close(ln_gamma(x), want, 1e-13), "ln_gamma({x}) = {} != {want}", ln_gamma(x));
            }
        }

        #[test]
        fn gamma_q_matches_reference_values() {
            // (a, x, Q) from mpmath; the first four are the 5% and 1% points
            // of chi-square tables, the last ones the regime of the suite's
            // ~5000 degrees of freedom, where tails are tiny.
            for (a, x, want) in [
                (0.5, 1.920_729_410_347_062, 0.05),
                (0.5, 3.317_448_300_510_607_2, 0.01),
                (5.0, 9.153_519_026_637_573, 0.05),
                (50.0, 67.903_361_585_513_38, 0.01),
                (0.5, 1.0, 0.157_299_207_050_285_13),     // erfc(1)
                (1.0, 50.0, 1.928_749_847_963_917_8e-22), // e^-50
                (0.1, 0.05, 0.224_461_364_548_969_43),
                (3.0, 0.2, 0.998_851_518_755_137_9),
                (2500.0, 2400.0, 0.978_340_312_134_636_7),
                (2500.0, 2650.0, 0.001_595_824_944_134_730_6),
                (2500.0, 2800.0, 3.688_309_329_184_883_7e-9),
            ] {
                let got = gamma_q(a, x);
                assert!(close(got, want, 1e-9), "gamma_q({a}, {x}) = {got} != {want}");
            }
        }

        #[test]
        fn sidak_level_combines_to_the_family_level() {
            let per_test = sidak(0.01, 40);
            assert!(close(1.0 - (1.0 - per_test).powi(40), 0.01, 1e-12));
        }

        #[test]
        fn pooling_merges_small_bins_until_the_pool_is_big_enough() {
            // 0.5 + 1 + 2.5 = 4 < 5, so the 10 joins the pool: (13 - 14)² / 14.
            let t = pearson_pooled(&[0.0, 1.0, 2.0, 10.0, 20.0, 0.0], &[0.5, 1.0, 2.5, 10.0, 20.0, 0.0], 5.0);
            assert_eq!((t.pooled, t.dof), (4, 1));
            assert!(close(t.statistic, 1.0 / 14.0, 1e-12), "{}", t.statistic);
        }
    }
}
