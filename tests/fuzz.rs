//! The readers under a short mutation-fuzzing run (`caustic fuzz` runs the
//! long campaign), and every kept regression input in tests/fuzz/.

mod common;

use caustic::bench::fuzz::{regressions, run, seeds, Reader};
use std::path::Path;

#[test]
fn no_reader_panics_or_hangs_on_mutated_inputs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shared = common::shared("");
    for r in Reader::ALL {
        let s = seeds(r, root, shared.as_deref());
        assert!(!s.is_empty(), "{}: no seeds", r.name());
        let rep = run(r, &s, 1500, 7, None);
        assert_eq!(rep.inputs, 1500, "{}", r.name());
        assert!(rep.failures.is_empty(), "{}: {:?}", r.name(), rep.failures);
        assert!(rep.passed(), "{}: peak resident memory {} KiB", r.name(), rep.peak_rss_kib);
        // The mutations reach past the first check: some inputs still read.
        assert!(rep.rejected < rep.inputs, "{}: every input was rejected", r.name());
    }
}

#[test]
fn kept_regression_inputs_still_read_without_a_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz");
    assert!(dir.is_dir(), "tests/fuzz/ holds the regression inputs");
    let failures = regressions(&dir);
    assert!(failures.is_empty(), "{failures:?}");
}
