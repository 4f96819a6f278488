//! The conformance suite: properties every BxDF must have, checked at
//! several incident directions (normal, 45°, grazing cos = 0.01, and for
//! transmitting BxDFs the same three from below).
//!
//! | check | property |
//! |---|---|
//! | `chi-square` | `sample_f` draws from the density `pdf` describes (Pearson chi-square, Mitsuba 3's `chi2.py` method) |
//! | `normalisation` | the integral of `pdf` over the sphere is the probability that `sample_f` returns a non-delta sample |
//! | `furnace` | white furnace: `E[f cos / pdf] <= 1` (importance mode), and `= 1` for BxDFs flagged lossless |
//! | `reciprocity` | `f(wo, wi) = f(wi, wo)` for reflection pairs |
//! | `finite` | finite, non-negative outputs and well-formed samples on awkward inputs |
//! | `consistency` | a sample's `f` and `pdf` equal `f(wo, wi)` and `pdf(wo, wi)` (MIS needs this); a BxDF that declares one lobe (`chooses_lobe` false) samples the same whatever `uc` |
//!
//! Two ways in:
//! - the unit tests (`tests.rs`) run every check over every case every
//!   registered built-in declares (`cases()` in its file), one `#[test]`
//!   per property, so a new built-in needs no new test code;
//! - [`check_all`] (or [`run_all`], which also returns the passing
//!   summaries) runs every check on one arbitrary BxDF, e.g. a plugin's
//!   loaded from a shared library (`tests/plugins.rs`). It takes seconds
//!   in a release build (three or six million samples, the quadrature).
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
//! Everything is seeded from the BxDF's name (the case name in the unit
//! tests), so runs are deterministic and adding a case leaves other cases'
//! samples unchanged; `check_all("diffuse R=0.5", ..)` sees exactly the
//! samples the unit tests' case of that name sees.

// Checks are written `if !(x <= limit) { fail }` so that a NaN fails them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(test)]
mod tests;

use super::{BsdfSample, BxdfFlags, BxdfModel, TransportMode};
use crate::math::quadrature::{self, Rect};
pub(crate) use crate::math::rng_for;
use crate::math::{stats, warp, Pcg32, Rgb, Vec3};
use rayon::prelude::*;
use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::fmt;

const MODE: TransportMode = TransportMode::Radiance;

/// Family-wise significance of all chi-square tests of one run together
/// (the whole unit-test suite, or one [`check_all`] call); each test runs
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

/// `Ok(summary)` or `Err(why it failed)`.
type Outcome = Result<String, String>;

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
        let matched = (samples - unmatched).max(1) as f64;
        let tolerance = |cell: usize| {
            // The observed count stands in for the expected one, which is
            // what is being computed; it only sets how hard to work.
            let own_noise = (observed[cell].max(1) as f64).sqrt();
            // The unmatched bin's expected count is N (1 - Σ cells), so
            // every cell's error lands in it too. When it holds few
            // samples (a sharp lobe that loses 1e-4 of its samples below
            // the horizon, or none at all) its noise is the stricter bound:
            // share it among the cells in proportion to their samples. The
            // floor of 25 keeps the bin's total error near one count when
            // it is empty.
            let unmatched_noise = (unmatched.max(25) as f64).sqrt();
            let unmatched_share = 4.0 * unmatched_noise * observed[cell].max(1) as f64 / matched;
            let noise = own_noise.min(unmatched_share);
            QUADRATURE_NOISE_FRACTION * noise / samples as f64
        };
        let mut cells: Vec<(f64, f64, u32)> = (0..CELLS)
            .map(|cell| {
                let (p, err) = integrate_pdf_over_cell(bxdf, wo, cell, tolerance(cell), quadrature::MIN_DEPTH);
                (p, err, quadrature::MIN_DEPTH)
            })
            .collect();
        // A lobe thinner than the first nodes' spacing (a glossy lobe at
        // grazing incidence is ~1e-4 rad wide in φ) is partly or wholly
        // stepped over by the nodes. Where samples landed far beyond what
        // the integral allows, look again with finer nodes, most
        // implausible cells first and at most LOOK_AGAIN_CELLS of them (a
        // wrong pdf flags many cells; it must fail, not take minutes). A
        // pdf that really is too low there stays too low and still fails.
        let mut suspects: Vec<(f64, usize)> = (0..CELLS)
            .filter_map(|cell| implausibly_low(observed[cell], cells[cell].0 * samples as f64).map(|z| (z, cell)))
            .collect();
        suspects.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(_, cell) in suspects.iter().take(LOOK_AGAIN_CELLS) {
            while implausibly_low(observed[cell], cells[cell].0 * samples as f64).is_some()
                && cells[cell].2 + 2 <= LOOK_AGAIN_MAX_DEPTH
            {
                let depth = cells[cell].2 + 2;
                let (p, err) = integrate_pdf_over_cell(bxdf, wo, cell, tolerance(cell), depth);
                cells[cell] = (p, err, depth);
            }
        }
        let expected: Vec<f64> = cells.iter().map(|c| c.0 * samples as f64).collect();
        let pdf_integral = cells.iter().map(|c| c.0).sum();
        let pdf_integral_error = cells.iter().map(|c| c.1).sum();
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

/// Deepest forced subdivision when looking again at a cell (the
/// quadrature's own limit: 4^10 rectangles, ~1 s per cell), and how many
/// cells may be looked at again.
const LOOK_AGAIN_MAX_DEPTH: u32 = quadrature::MAX_DEPTH;
const LOOK_AGAIN_CELLS: usize = 64;

/// `Some(z)` when a cell holds at least 20 samples and more than 5
/// standard deviations above the `expected` count the quadrature found:
/// for a correct pdf that is a one-in-a-million event per cell, so it
/// flags nodes that stepped over a lobe rather than noise.
fn implausibly_low(observed: u64, expected: f64) -> Option<f64> {
    let z = (observed as f64 - expected) / (expected + 1.0).sqrt();
    (observed >= 20 && z > 5.0).then_some(z)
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
///
/// The polar rows (a cap around z = ±1) are integrated in v with
/// 1 ∓ z = (1 ∓ z_edge) v⁴, dz = 4 (1 ∓ z_edge) v³ dv: v is proportional
/// to the square root of the polar angle, so a lobe around the pole
/// θ < θ0 wide (a refraction lobe at normal incidence through an
/// interface of eta ≈ 1 is 3e-3 rad wide) spans v < √(θ0 / θ_edge) ≈ 0.1
/// instead of the θ0² / θ_edge² ≈ 2e-4 of the row in z, which no node
/// spacing resolves.
fn integrate_pdf_over_cell(bxdf: &impl BxdfModel, wo: Vec3, cell: usize, tol: f64, min_depth: u32) -> (f64, f64) {
    let r = cell_rect(cell);
    let pieces = if r.x0 < 0.0 && r.x1 > 0.0 { vec![(r.x0, 0.0), (0.0, r.x1)] } else { vec![(r.x0, r.x1)] };
    let tol = tol / pieces.len() as f64;
    pieces.into_iter().fold((0.0, 0.0), |(sum, err), (x0, x1)| {
        let nudge = 1e-7 * (x1 - x0);
        let pdf_z = |x: f64, phi: f64| {
            let wi = spherical(x.clamp(x0 + nudge, x1 - nudge), phi);
            bxdf.pdf(wo, wi, MODE) as f64
        };
        let (p, e) = if x1 >= 1.0 || x0 <= -1.0 {
            // (pole, width in 1 ∓ z) of the cap.
            let (pole, width) = if x1 >= 1.0 { (1.0, 1.0 - x0) } else { (-1.0, x1 + 1.0) };
            let pdf_v = |v: f64, phi: f64| {
                let v2 = v * v;
                let z = pole - pole * width * v2 * v2;
                let wi = spherical(z.clamp(x0, x1), phi);
                bxdf.pdf(wo, wi, MODE) as f64 * 4.0 * width * v2 * v
            };
            quadrature::integrate_from_depth(&pdf_v, Rect { x0: 0.0, x1: 1.0, ..r }, tol, min_depth)
        } else {
            quadrature::integrate_from_depth(&pdf_z, Rect { x0, x1, ..r }, tol, min_depth)
        };
        (sum + p, err + e)
    })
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

// ---------------------------------------------------------------------------
// 3. White furnace

/// Per-sample weights are f32; their rounding bounds how close to 1 a
/// lossless albedo can be.
const FURNACE_FLOOR: f64 = 1e-5;

/// Standard errors a furnace estimate may stray. 3σ fails a correct
/// lossless BxDF once in 370 checks, and the case list holds over a
/// hundred of them (one did, at 3.4σ; 32M samples then gave
/// 1.000006 ± 1.7e-5); 4σ fails once in 16,000, still catching any bias
/// above ~5e-4.
const FURNACE_SIGMAS: f64 = 4.0;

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

fn check_albedo(bxdf: &impl BxdfModel, wo: Vec3, lossless: bool, max_albedo: f64, rng: &mut Pcg32) -> Outcome {
    let (mean, se) = albedo(bxdf, wo, rng);
    let summary = format!("albedo = {mean:.5?} ± [{:.1e}, {:.1e}, {:.1e}]", se[0], se[1], se[2]);
    for c in 0..3 {
        let tol = FURNACE_SIGMAS * se[c] + FURNACE_FLOOR;
        if !(mean[c] <= max_albedo + tol) {
            return Err(format!("creates energy (allowed up to {max_albedo}): {summary}"));
        }
        if lossless && !((mean[c] - 1.0).abs() <= tol) {
            return Err(format!("flagged lossless but loses energy: {summary}"));
        }
    }
    Ok(summary)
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

// ---------------------------------------------------------------------------
// 6. Samples agree with evaluation

/// Sampling and evaluation reach the same number along different f32 paths;
/// a Phong exponent of 10^4 amplifies their rounding to ~1e-3.
const CONSISTENCY_TOLERANCE: f32 = 1e-2;

fn check_sample_consistency(bxdf: &impl BxdfModel, wo: Vec3, rng: &mut Pcg32) -> Outcome {
    let mut worst = 0.0f32;
    for _ in 0..PAIRS {
        let (uc, u) = (rng.next_f32(), rng.next_2d());
        let sample = bxdf.sample_f(wo, uc, u, MODE);
        if !bxdf.chooses_lobe() {
            // It declared one lobe: the integrators pass it no lobe number.
            let other = bxdf.sample_f(wo, rng.next_f32(), u, MODE);
            if format!("{sample:?}") != format!("{other:?}") {
                return Err(format!("chooses_lobe() is false, but uc changes the sample: {sample:?} / {other:?}"));
            }
        }
        let Some(s) = sample else { continue };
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

// ---------------------------------------------------------------------------
// One arbitrary BxDF

/// One check's result at one incident direction (or over all directions,
/// for `reciprocity` and `finite`).
#[derive(Clone, Debug)]
pub struct CheckOutcome {
    /// `chi-square`, `normalisation`, `furnace`, `reciprocity`, `finite` or
    /// `consistency`.
    pub check: &'static str,
    /// `NAME @ DIRECTION` (e.g. `oren_nayar @ 45°`), or `NAME`.
    pub at: String,
    /// `Ok(summary)` or `Err(why it failed)`.
    pub outcome: Result<String, String>,
}

/// A failed check: what, where, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckFailure {
    pub check: &'static str,
    pub at: String,
    pub why: String,
}

impl fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} | {}: {}", self.check, self.at, self.why)
    }
}

/// Every check on `bxdf`, seeded by `name`; `lossless` demands albedo = 1
/// (a white BxDF that scatters everything) instead of <= 1. Incident
/// directions run in parallel on the calling thread's rayon pool.
pub fn run_all<B: BxdfModel + Sync>(name: &str, bxdf: &B, lossless: bool) -> Vec<CheckOutcome> {
    run_in_family(name, bxdf, &Demands::lossless(lossless), chi2_tests(bxdf, true))
}

/// What a case asks of the checks beyond the defaults (see
/// [`Case`](crate::registry::Case)): albedo = 1, a furnace bound other
/// than 1, no density fit at grazing incidence.
#[derive(Clone, Copy, Debug)]
struct Demands {
    lossless: bool,
    max_albedo: f64,
    fit_at_grazing: bool,
}

impl Demands {
    fn lossless(lossless: bool) -> Demands {
        Demands { lossless, max_albedo: 1.0, fit_at_grazing: true }
    }
}

/// The incident directions whose density `bxdf` is fitted at.
fn fitted(label: &str, fit_at_grazing: bool) -> bool {
    fit_at_grazing || !label.starts_with("grazing")
}

/// The chi-square tests `run_all` makes on `bxdf`.
fn chi2_tests(bxdf: &impl BxdfModel, fit_at_grazing: bool) -> usize {
    let flags = bxdf.flags();
    if flags.specular_only {
        0
    } else {
        incident_directions(flags).iter().filter(|(label, _)| fitted(label, fit_at_grazing)).count()
    }
}

/// `run_all` as one of `family` chi-square tests run together (Šidák).
fn run_in_family<B: BxdfModel + Sync>(name: &str, bxdf: &B, demands: &Demands, family: usize) -> Vec<CheckOutcome> {
    let flags = bxdf.flags();
    let dirs = incident_directions(flags);
    let alpha = stats::sidak(SIGNIFICANCE, family);
    let outcome = |check, at: &str, outcome| CheckOutcome { check, at: at.to_string(), outcome };
    let mut all: Vec<CheckOutcome> = dirs
        .par_iter()
        .flat_map_iter(|&(label, wo)| {
            let at = format!("{name} @ {label}");
            let furnace_rng = &mut rng_for(&[name, label, "furnace"]);
            let furnace = check_albedo(bxdf, wo, demands.lossless, demands.max_albedo, furnace_rng);
            let consistency = check_sample_consistency(bxdf, wo, &mut rng_for(&[name, label, "consistency"]));
            let (chi2, normalisation) = if !fitted(label, demands.fit_at_grazing) {
                let why = "skipped: the lobe is narrower at grazing incidence than the quadrature resolves (declared)";
                (Ok(why.to_string()), Ok(why.to_string()))
            } else {
                let fit = Fit::new(bxdf, wo, &mut rng_for(&[name, label, "fit"]), CHI2_SAMPLES);
                let chi2 = if flags.specular_only {
                    Ok("skipped: delta lobes only, no density".into())
                } else {
                    check_chi2(&fit, alpha)
                };
                (chi2, check_normalisation(&fit, flags))
            };
            [
                outcome("chi-square", &at, chi2),
                outcome("normalisation", &at, normalisation),
                outcome("furnace", &at, furnace),
                outcome("consistency", &at, consistency),
            ]
        })
        .collect();
    all.push(outcome("reciprocity", name, check_reciprocity(bxdf, &mut rng_for(&[name, "reciprocity"]))));
    all.push(outcome("finite", name, check_finite(bxdf, &mut rng_for(&[name, "finite"]))));
    const ORDER: [&str; 6] = ["chi-square", "normalisation", "furnace", "reciprocity", "finite", "consistency"];
    all.sort_by_key(|o| ORDER.iter().position(|&c| c == o.check));
    all
}

/// The failures of [`run_all`]; empty when `bxdf` conforms.
pub fn check_all<B: BxdfModel + Sync>(name: &str, bxdf: &B, lossless: bool) -> Vec<CheckFailure> {
    run_all(name, bxdf, lossless)
        .into_iter()
        .filter_map(|o| o.outcome.err().map(|why| CheckFailure { check: o.check, at: o.at, why }))
        .collect()
}

// ---------------------------------------------------------------------------
// Registered entries

/// A registered BxDF made at one of its conformance cases: the material
/// (its BxDF is taken at uv (0.5, 0.5)) and what the case demands.
pub struct EntryCase {
    /// `ENTRY [CASE]`: unique, and the seed of the case's random numbers.
    pub name: String,
    pub material: super::Material,
    pub lossless: bool,
    pub max_albedo: f64,
    pub fit_at_grazing: bool,
}

impl EntryCase {
    fn demands(&self) -> Demands {
        Demands { lossless: self.lossless, max_albedo: self.max_albedo, fit_at_grazing: self.fit_at_grazing }
    }

    /// Every check on this case, as one of `family` chi-square tests.
    pub fn run_in_family(&self, family: usize) -> Vec<CheckOutcome> {
        run_in_family(&self.name, &self.material.bxdf(CASE_UV), &self.demands(), family)
    }

    /// The chi-square tests this case makes.
    pub fn chi2_tests(&self) -> usize {
        chi2_tests(&self.material.bxdf(CASE_UV), self.fit_at_grazing)
    }
}

/// The uv every case's BxDF is evaluated at.
pub const CASE_UV: crate::math::Vec2 = crate::math::Vec2::new(0.5, 0.5);

/// The cases entry `name` declares, made through its factory; `Err` says
/// why the entry cannot be tested: it is missing, declares no case, lacks
/// one of the standard cases (its defaults and the ends of every
/// parameter range), or a case cannot be made. An exempt entry has none.
pub fn entry_cases(registry: &super::BxdfRegistry, name: &str) -> Result<Vec<EntryCase>, String> {
    use crate::registry::{Case, Conformance};
    let entry = registry.get(name).ok_or_else(|| format!("bxdf '{name}' is not registered"))?;
    let cases = match &entry.conformance {
        Conformance::Exempt(_) => return Ok(Vec::new()),
        Conformance::Cases(c) if c.is_empty() => {
            return Err(format!("bxdf '{name}' declares no conformance case: give its entry `with_cases`"))
        }
        Conformance::Cases(c) => c,
    };
    let missing = Case::missing_standard(&entry.params, cases);
    if !missing.is_empty() {
        return Err(format!("bxdf '{name}' lacks the standard cases {} (see Case::standard)", missing.join(", ")));
    }
    let ctx = crate::context::BuildContext::default();
    cases
        .iter()
        .map(|c| {
            let material = registry
                .create(name, &c.params, &ctx, &crate::error::Location::default())
                .map_err(|e| format!("bxdf '{name}' [{}] cannot be made: {e}", c.label))?;
            Ok(EntryCase {
                name: format!("{name} [{}]", c.label),
                material,
                lossless: c.lossless,
                max_albedo: c.max_albedo,
                fit_at_grazing: c.fit_at_grazing,
            })
        })
        .collect()
}

/// Every check at every case of entry `name`: one line per failure, empty
/// when it conforms (what `tests/plugins.rs` runs on a plugin loaded from
/// its shared library). The chi-square tests of all cases together run at
/// the suite's family-wise level.
pub fn check_entry(registry: &super::BxdfRegistry, name: &str) -> Vec<String> {
    let cases = match entry_cases(registry, name) {
        Err(why) => return vec![why],
        Ok(cases) => cases,
    };
    let family: usize = cases.iter().map(EntryCase::chi2_tests).sum();
    cases
        .iter()
        .flat_map(|c| c.run_in_family(family))
        .filter_map(|o| o.outcome.err().map(|why| CheckFailure { check: o.check, at: o.at, why }.to_string()))
        .collect()
}

// ---------------------------------------------------------------------------
// The density checks for other samplers

/// The chi-square and normalisation checks of any direction sampler with a
/// density, posed as a BxDF at incident direction `wo` (the light suite
/// wraps a light seen from a point this way), with `samples` samples.
/// `family` is the number of chi-square tests run together, for the Šidák
/// correction; `labels` seed the samples.
pub(crate) fn density_checks(
    model: &impl BxdfModel,
    wo: Vec3,
    labels: &[&str],
    family: usize,
    samples: u64,
) -> [Outcome; 2] {
    let flags = model.flags();
    let mut seed: Vec<&str> = labels.to_vec();
    seed.push("fit");
    let fit = Fit::new(model, wo, &mut rng_for(&seed), samples);
    let chi2 = if flags.specular_only {
        Ok("skipped: delta only, no density".to_string())
    } else if fit.unmatched == fit.samples && fit.pdf_integral == 0.0 {
        Ok("skipped: no sample and no density from here".to_string())
    } else {
        check_chi2(&fit, stats::sidak(SIGNIFICANCE, family.max(1)))
    };
    [chi2, check_normalisation(&fit, flags)]
}
