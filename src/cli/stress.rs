//! `caustic stress`: the numerical-stability suite; exits 1 on a failed row.

use anyhow::Result;
use std::path::PathBuf;

pub fn run(fast: bool, datasets: Option<PathBuf>, checks: &[String]) -> Result<i32> {
    use caustic::stress::{run, Check, StressOptions};
    let mut opts = if fast { StressOptions::fast() } else { StressOptions::full() };
    opts.checks =
        checks.iter().map(|c| c.parse::<Check>()).collect::<Result<_, String>>().map_err(anyhow::Error::msg)?;
    opts.datasets = datasets.or_else(|| Some(PathBuf::from("../shared/datasets")).filter(|p| p.is_dir()));
    if opts.datasets.is_none() {
        eprintln!("note: no datasets folder (../shared/datasets or --datasets): the dataset rows are skipped");
    }
    opts.progress = Some(Box::new(|row| eprintln!("{row}")));
    let report = run(&opts);
    println!("{report}");
    Ok(if report.passed() { 0 } else { 1 })
}
