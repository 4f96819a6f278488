//! The suite over every case of every registered built-in (what each
//! entry declares), one test per property, and the tests that show each
//! check can fail.

use super::*;
use crate::bxdf::{Bxdf, DiffuseBxdf};
use crate::registries::Registries;
use std::sync::OnceLock;

/// A case of a registered entry, made once for all tests.
struct Case {
    name: String,
    bxdf: Bxdf<'static>,
    demands: Demands,
}

/// Every case of every built-in BxDF.
fn cases() -> &'static [Case] {
    static CASES: OnceLock<Vec<Case>> = OnceLock::new();
    static MATERIALS: OnceLock<Vec<EntryCase>> = OnceLock::new();
    CASES.get_or_init(|| {
        let made = MATERIALS.get_or_init(|| {
            let r = Registries::with_builtins();
            let names: Vec<String> = r.bxdfs.names().map(String::from).collect();
            names.iter().flat_map(|n| entry_cases(&r.bxdfs, n).unwrap_or_else(|e| panic!("{e}"))).collect()
        });
        made.iter()
            .map(|c| Case { name: c.name.clone(), bxdf: c.material.bxdf(CASE_UV), demands: c.demands() })
            .collect()
    })
}

/// Every case at each of its incident directions.
fn incidences(cases: &[Case]) -> Vec<(&Case, &'static str, Vec3)> {
    cases
        .iter()
        .flat_map(|c| incident_directions(c.bxdf.flags()).into_iter().map(move |(label, wo)| (c, label, wo)))
        .collect()
}

/// Runs `check` for every case at every incident direction, in parallel.
fn over_incidences(check: impl Fn(&Case, &str, Vec3) -> Outcome + Sync) -> Vec<(String, Outcome)> {
    let runs = incidences(cases());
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

/// One fit per case and incident direction, shared by the chi-square and
/// normalisation tests: it is the costliest part of the suite, so it is
/// computed once, by whichever of the two tests runs first. A case that
/// declares its lobe unresolvable at grazing incidence has no fit there.
fn fits() -> &'static [(String, BxdfFlags, Fit)] {
    static FITS: OnceLock<Vec<(String, BxdfFlags, Fit)>> = OnceLock::new();
    FITS.get_or_init(|| {
        incidences(cases())
            .par_iter()
            .filter(|&&(case, label, _)| fitted(label, case.demands.fit_at_grazing))
            .map(|&(case, label, wo)| {
                let fit = Fit::new(&case.bxdf, wo, &mut rng_for(&[&case.name, label, "fit"]), CHI2_SAMPLES);
                (format!("{} @ {label}", case.name), case.bxdf.flags(), fit)
            })
            .collect()
    })
}

/// Number of chi-square tests the suite runs, for the Šidák correction.
fn chi2_test_count() -> usize {
    cases().iter().map(|c| chi2_tests(&c.bxdf, c.demands.fit_at_grazing)).sum()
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

#[test]
fn pdf_integrates_to_non_delta_probability() {
    let outcomes = fits().iter().map(|(label, flags, fit)| (label.clone(), check_normalisation(fit, *flags)));
    assert_all_pass("normalisation", outcomes.collect());
}

#[test]
fn albedo_is_at_most_one() {
    assert_all_pass(
        "furnace",
        over_incidences(|case, label, wo| {
            let d = &case.demands;
            check_albedo(&case.bxdf, wo, d.lossless, d.max_albedo, &mut rng_for(&[&case.name, label, "furnace"]))
        }),
    );
}

#[test]
fn reflection_is_reciprocal() {
    assert_all_pass(
        "reciprocity",
        over_cases(|case| check_reciprocity(&case.bxdf, &mut rng_for(&[&case.name, "reciprocity"]))),
    );
}

#[test]
fn no_nan_or_inf_on_degenerate_inputs() {
    assert_all_pass("finite", over_cases(|case| check_finite(&case.bxdf, &mut rng_for(&[&case.name, "finite"]))));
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
    let doubled = check_albedo(&BrokenDiffuse::new(how), Vec3::Z, false, 1.0, &mut broken_rng(how));
    assert!(doubled.is_err(), "accepted: {doubled:?}");
    let grey = check_albedo(&DiffuseBxdf { r: Rgb::splat(0.99) }, Vec3::Z, true, 1.0, &mut broken_rng(how));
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
            .map(|cell| integrate_pdf_over_cell(&PhongLobe(1e4), wo, cell, tol, quadrature::MIN_DEPTH))
            .fold((0.0, 0.0), |(v, e), (a, b)| (v + a, e + b));
        // f32 nodes step z by 6e-8 near the pole, against a lobe 1e-4 wide in z:
        // that, not the quadrature, limits the accuracy to ~1e-5.
        assert!((integral - 1.0).abs() < 1e-4, "cos θo = {cos}: ∫pdf = {integral} ± {error}");
    }
}

#[test]
fn case_names_are_unique() {
    let mut names: Vec<String> = cases().iter().map(|c| c.name.clone()).collect();
    names.sort();
    let n = names.len();
    names.dedup();
    assert_eq!(names.len(), n, "two cases share a name, and so their random numbers");
}

#[test]
fn an_entry_without_cases_or_without_the_standard_ones_fails_the_suite() {
    use crate::bxdf::{bxdf_entry, BxdfRegistry, ConstantModel};
    use crate::registry::{param, Case as ParamCase, ParamKind, ParamValue};
    let mut r = BxdfRegistry::new("bxdf");
    let lambert = |_: &crate::registry::CheckedParams, _: &crate::context::BuildContext| {
        Ok(ConstantModel(DiffuseBxdf { r: Rgb::splat(0.5) }))
    };
    r.register("caseless", bxdf_entry("", vec![], lambert)).unwrap();
    assert_eq!(
        check_entry(&r, "caseless"),
        ["bxdf 'caseless' declares no conformance case: give its entry `with_cases`"]
    );
    let ranged = vec![param("sigma", ParamKind::Float, ParamValue::Float(0.0), "").range(0.0, 90.0)];
    let only_defaults =
        bxdf_entry("", ranged, lambert).with_cases(vec![ParamCase::new("defaults", Default::default())]);
    r.register("partial", only_defaults).unwrap();
    assert_eq!(
        check_entry(&r, "partial"),
        ["bxdf 'partial' lacks the standard cases sigma=0, sigma=90 (see Case::standard)"]
    );
}
