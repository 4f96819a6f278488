//! `caustic stress`: the numerical-stability suite; exits 1 on a failed row.
//! `caustic fuzz`: mutation fuzzing of the readers; exits 1 on a failure.
//! `caustic storm`: an edit storm under a live session; exits 1 on a failure.

use anyhow::Result;
use std::path::PathBuf;

pub fn run(fast: bool, datasets: Option<PathBuf>, checks: &[String], scenes: Vec<String>) -> Result<i32> {
    use caustic::stress::{run, Check, StressOptions};
    let mut opts = if fast { StressOptions::fast() } else { StressOptions::full() };
    if !scenes.is_empty() {
        opts.settings.strategy_scenes = scenes;
    }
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

pub fn fuzz(inputs: u64, only: Option<&str>, seed: u64, keep: &std::path::Path) -> Result<i32> {
    use caustic::bench::fuzz::{run, seeds, Reader};
    let readers: Vec<Reader> = match only {
        None => Reader::ALL.to_vec(),
        Some(n) => vec![Reader::ALL.into_iter().find(|r| r.name() == n).ok_or_else(|| {
            let names: Vec<&str> = Reader::ALL.iter().map(|r| r.name()).collect();
            anyhow::anyhow!(
                "unknown reader '{n}': expected one of {}{}",
                names.join(", "),
                caustic::error::suggest(n, names.iter().copied())
            )
        })?],
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = Some(PathBuf::from("../shared")).filter(|p| p.is_dir());
    let mut failed = false;
    for r in readers {
        let s = seeds(r, &root, shared.as_deref());
        let rep = run(r, &s, inputs, seed, Some(keep));
        println!(
            "{:<6} {} seeds, {} inputs ({} rejected), {} failures, slowest {:.1} ms, {:.1} s, peak RSS {:.0} MiB",
            r.name(),
            s.len(),
            rep.inputs,
            rep.rejected,
            rep.failures.len(),
            rep.slowest.as_secs_f64() * 1e3,
            rep.elapsed.as_secs_f64(),
            rep.peak_rss_kib as f64 / 1024.0
        );
        for (name, what) in rep.failures.iter().take(20) {
            println!("  {name}: {what} (kept in {})", keep.display());
        }
        if rep.peak_rss_kib > caustic::bench::fuzz::MAX_RSS_KIB {
            println!("  the peak resident memory passed {} MiB", caustic::bench::fuzz::MAX_RSS_KIB / 1024);
        }
        failed |= !rep.passed();
    }
    Ok(if failed { 1 } else { 0 })
}

pub fn storm(saves: u32, seconds: f64, seed: u64, only: Option<&str>) -> Result<i32> {
    use caustic::bench::storm::{run, Front, StormOptions};
    let all = [Front::Session, Front::Watch];
    let fronts: Vec<Front> = match only {
        None => all.to_vec(),
        Some(n) => vec![all.into_iter().find(|f| f.name() == n).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|f| f.name()).collect();
            anyhow::anyhow!(
                "unknown front end '{n}': expected one of {}{}",
                names.join(", "),
                caustic::error::suggest(n, names.iter().copied())
            )
        })?],
    };
    if saves == 0 || !(seconds > 0.0) {
        anyhow::bail!("--saves and --seconds must be positive");
    }
    let exe = std::env::current_exe().ok();
    let opts = StormOptions { saves, seconds, seed, exe, ..Default::default() };
    let mut failed = false;
    for f in fronts {
        let rep = run(f, &opts);
        println!("{:<8} {rep}", f.name());
        failed |= !rep.passed();
    }
    Ok(if failed { 1 } else { 0 })
}
