//! The numerical-stability stress suite (`caustic stress`) at fast
//! settings: every row must pass. Then tests that the checks can fail: a
//! leaky box is caught, a 5% brighter light is told apart from the
//! original, and a rejection that does not name its file is not accepted.

mod common;

use caustic::stress::hostile::{self, Culprit};
use caustic::stress::leak::{self, LeakScene};
use caustic::stress::{self, render_files, scale, stats, Check, Status, StressOptions, StressReport};

/// Rows that fail today because of a renderer bug, by (check, input): they
/// are printed but do not fail these tests, so that the suite guards
/// everything else meanwhile. Each says what is wrong; the command
/// (`caustic stress`) still reports them as FAILED. Remove an entry when
/// its bug is fixed (the test says when a listed row passes).
const KNOWN_BUGS: &[(&str, &str, &str)] = &[];

fn run(checks: &[Check]) -> StressReport {
    // Only the dataset checks look for ../shared (absent under CI=true, that
    // fails them; elsewhere they skip with a notice).
    let needs_data = checks.iter().any(|c| matches!(c, Check::DatasetNan | Check::Strategies));
    let datasets = if needs_data { common::shared("datasets") } else { None };
    let opts = StressOptions { checks: checks.to_vec(), datasets, ..StressOptions::fast() };
    let report = stress::run(&opts);
    println!("{report}");
    report
}

fn assert_passes(report: &StressReport) {
    let mut unexpected = Vec::new();
    for row in &report.rows {
        let known = KNOWN_BUGS.iter().find(|(c, i, _)| *c == row.check.name() && *i == row.input);
        match (row.status, known) {
            (Status::Fail, Some((_, _, why))) => {
                eprintln!("KNOWN BUG (not failing this test): {} / {}: {why}", row.check.name(), row.input)
            }
            (Status::Fail, None) => unexpected.push(format!(
                "{} / {}: {} (bound {}): {}",
                row.check.name(),
                row.input,
                row.measured,
                row.bound,
                row.message
            )),
            (_, Some(_)) => eprintln!(
                "NOTE: {} / {} is listed in KNOWN_BUGS but passes now: remove the entry",
                row.check.name(),
                row.input
            ),
            _ => {}
        }
    }
    assert!(unexpected.is_empty(), "failed rows:\n{}\n\n{report}", unexpected.join("\n"));
}

#[test]
fn scale_invariance() {
    let r = run(&[Check::Scale]);
    // The placements, the far camera and the grazing rays.
    assert_eq!(r.rows.len(), scale::placements(false).len() + 2, "{r}");
    assert_passes(&r);
}

#[test]
fn light_leaks() {
    let r = run(&[Check::Leak]);
    assert_eq!(r.rows.len(), leak::scenes().len(), "{r}");
    assert_passes(&r);
}

#[test]
fn analytic_furnaces() {
    let r = run(&[Check::Furnace]);
    assert_eq!(r.rows.len(), 3, "{r}");
    assert_passes(&r);
}

#[test]
fn media_furnaces_emitters_and_an_opaque_absorber() {
    let r = run(&[Check::Media]);
    assert_eq!(r.rows.len(), 7, "{r}");
    assert_passes(&r);
}

#[test]
fn hostile_input_is_rendered_or_rejected_never_a_panic_or_nan() {
    let r = run(&[Check::Hostile]);
    assert_eq!(r.rows.len(), hostile::cases().len(), "{r}");
    // Both outcomes occur: the cases are not all trivially accepted.
    assert!(
        r.rows.iter().any(|x| x.measured == "rejected") && r.rows.iter().any(|x| x.measured.starts_with("rendered")),
        "{r}"
    );
    assert_passes(&r);
}

#[test]
fn datasets_render_without_nan_samples() {
    let r = run(&[Check::DatasetNan]);
    if common::shared("datasets").is_some() {
        assert!(r.rows.len() >= 6 && r.rows.iter().all(|x| x.status != Status::Skip), "{r}");
    }
    assert_passes(&r);
}

#[test]
fn strategies_converge_to_the_same_image_on_every_dataset_scene() {
    let r = run(&[Check::Strategies]);
    if common::shared("datasets").is_some() {
        // Two rows (light vs mis, bsdf vs mis) for each fast-mode scene.
        assert_eq!(r.rows.len(), 2 * caustic::stress::Settings::fast().strategy_scenes.len(), "{r}");
        assert!(r.rows.iter().all(|x| x.status != Status::Skip), "{r}");
    }
    assert_passes(&r);
}

#[test]
fn without_datasets_the_dataset_checks_skip_with_a_notice() {
    let opts = StressOptions { checks: vec![Check::DatasetNan, Check::Strategies], ..StressOptions::fast() };
    let r = stress::run(&opts);
    assert_eq!(r.rows.len(), 2, "{r}");
    assert!(r.rows.iter().all(|x| x.status == Status::Skip && !x.message.is_empty()), "{r}");
    assert!(r.passed());
}

#[test]
fn a_box_with_a_hole_leaks_and_is_caught() {
    let holed = LeakScene { hole: true, ..LeakScene::new("two walls with a hole", 2, 1e-4) };
    let row = leak::check(&holed, 32, 8);
    assert_eq!(row.status, Status::Fail, "{row:?}");
    assert!(row.measured.starts_with("max ") && row.measured != "max 0.000e0", "{row:?}");
}

#[test]
fn a_five_percent_brighter_light_is_told_apart() {
    // The comparison behind the scale and strategy checks, on real renders
    // at the scale check's fast settings: the same scene agrees with
    // itself and is told apart from itself with a 5% brighter light.
    let s = caustic::stress::Settings::fast();
    let one = scale::Placement { scale: 1.0, offset: 0.0 };
    let base = scale::box_scene(one, s.scale_size);
    let mut brighter = base.clone();
    brighter.xml = brighter.xml.replace("radiance=\"12, 12, 12\"", "radiance=\"12.6, 12.6, 12.6\"");
    assert_ne!(brighter.xml, base.xml);
    let a = render_files(&base, None, s.scale_spp, [1, 2]).unwrap();
    let b = render_files(&base, None, s.scale_spp, [3, 4]).unwrap();
    let c = render_files(&brighter, None, s.scale_spp, [3, 4]).unwrap();
    let same = stats::agreement([&a[0].image, &a[1].image], [&b[0].image, &b[1].image], s.scale_block).unwrap();
    assert!(same.passes(), "{same:?}");
    let diff = stats::agreement([&a[0].image, &a[1].image], [&c[0].image, &c[1].image], s.scale_block).unwrap();
    assert!(!diff.agrees(), "a 5% brighter light went unnoticed: {diff:?}");
    assert!((diff.mean_diff + 0.05).abs() < 0.02, "{diff:?}");
}

#[test]
fn a_rejection_that_does_not_name_the_file_at_fault_fails() {
    let mut cases = hostile::cases();
    let mut c = cases.swap_remove(cases.iter().position(|c| c.label == "xml: NaN radiance").unwrap());
    // The XML is at fault and is named; pretend the texture was.
    c.culprit = Culprit::File("elsewhere.png".into());
    let row = hostile::check(&c, 8, 1);
    assert_eq!((row.status, row.measured.as_str()), (Status::Fail, "rejected"), "{row:?}");
}

#[test]
fn report_prints_a_table() {
    let r = StressReport {
        rows: vec![
            stress::Row::new(Check::Leak, "one wall", true, "max 0", "== 0", "fine"),
            stress::Row::new(Check::Leak, "a much longer input name", false, "max 1", "== 0", "lit"),
        ],
        elapsed: std::time::Duration::from_secs(1),
    };
    let t = r.to_string();
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(lines.len(), 4, "{t}");
    assert!(lines[0].starts_with("check") && lines[2].contains("FAILED") && lines[3].contains("1 ok, 1 failed"), "{t}");
    // Columns line up: "measured" starts at the same offset on every line.
    let col = lines[0].find("measured").unwrap();
    assert_eq!(&lines[1][col..col + 5], "max 0");
    assert!(!r.passed());
}
