//! Checks over the course datasets (one folder per scene with its XML, as
//! in ../shared/datasets):
//! - no NaN or infinite sample on any scene ([`run_nan`]);
//! - the path tracer's light-only, BSDF-only and MIS strategies converge to
//!   the same image ([`run_strategies`]): each is rendered with two seeds,
//!   and light-only and BSDF-only are compared against MIS with
//!   [`super::stats::agreement`].

use super::stats::{agreement, Agreement};
use super::{bad_pixels, fit, guarded, load, path_tracer, render_scene, Check, Rendered, Row, Settings};
use caustic_core::integrator::{PathIntegrator, Strategy};
use std::path::{Path, PathBuf};

/// The XML files of every scene folder in `dir` (folders starting with `_`,
/// such as `_renders`, hold no scene), sorted.
pub fn dataset_scenes(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut v = Vec::new();
    for d in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if !d.is_dir() || d.file_name().is_some_and(|n| n.to_string_lossy().starts_with('_')) {
            continue;
        }
        let files = std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))?;
        v.extend(
            files
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("xml"))),
        );
    }
    v.sort();
    Ok(v)
}

/// The row label of a dataset scene: its folder's name.
fn label(xml: &Path) -> String {
    xml.parent()
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| xml.display().to_string())
}

/// The scenes, or the one row that says why there are none.
fn scenes_or_row(check: Check, dir: Option<&Path>) -> Result<Vec<PathBuf>, Row> {
    let Some(dir) = dir else {
        return Err(Row::skip(
            check,
            "(datasets)",
            "no datasets folder given (../shared/datasets in the tests): skipped",
        ));
    };
    match dataset_scenes(dir) {
        Ok(v) if v.is_empty() => Err(Row::error(check, dir.display().to_string(), "no scene folder with an .xml")),
        Ok(v) => Ok(v),
        Err(e) => Err(Row::error(check, dir.display().to_string(), e)),
    }
}

/// Film size: the scene's own, or `long` pixels on its longer side.
fn film_size(xml: &Path, long: Option<u32>) -> Result<Option<(u32, u32)>, String> {
    let Some(long) = long else { return Ok(None) };
    let d = caustic_scene::read_desc(xml).map_err(|e| e.to_string())?;
    Ok(Some(fit(d.camera.width, d.camera.height, long)))
}

pub fn run_nan(s: &Settings, dir: Option<&Path>, sink: &mut dyn FnMut(Row)) {
    let scenes = match scenes_or_row(Check::DatasetNan, dir) {
        Ok(v) => v,
        Err(row) => return sink(row),
    };
    for xml in scenes {
        let r = guarded(|| -> Result<Row, String> {
            let (scene, _) = load(&xml, film_size(&xml, s.nan_size)?)?;
            let r = render_scene(&scene, &path_tracer(&scene), s.nan_spp, 1);
            let bad = bad_pixels(&r.image);
            let mut msg =
                format!("{}x{}, {} spp, {} samples", scene.camera.width, scene.camera.height, s.nan_spp, r.samples);
            if bad > 0 {
                msg += &format!("; {bad} bad pixels");
            }
            Ok(Row::new(
                Check::DatasetNan,
                label(&xml),
                r.nonfinite == 0 && bad == 0,
                format!("{} NaN/Inf", r.nonfinite),
                "== 0",
                msg,
            ))
        });
        sink(r.and_then(|r| r).unwrap_or_else(|e| Row::error(Check::DatasetNan, label(&xml), e)));
    }
}

pub fn run_strategies(s: &Settings, dir: Option<&Path>, sink: &mut dyn FnMut(Row)) {
    let scenes = match scenes_or_row(Check::Strategies, dir) {
        Ok(v) => v,
        Err(row) => return sink(row),
    };
    let labels: Vec<String> = scenes.iter().map(|x| label(x)).collect();
    for missing in s.strategy_scenes.iter().filter(|n| !labels.contains(n)) {
        let why = format!(
            "no dataset scene '{missing}'{}",
            caustic_core::error::suggest(missing, labels.iter().map(String::as_str))
        );
        sink(Row::error(Check::Strategies, format!("{missing}: strategies"), why));
    }
    for xml in scenes.iter().filter(|x| s.strategy_scenes.is_empty() || s.strategy_scenes.contains(&label(x))) {
        for row in strategies_on(xml, s) {
            sink(row);
        }
    }
}

/// `into`, the mean of `n` renders, becomes the mean of those and `more`.
fn average_in(into: &mut Rendered, more: &Rendered, n: u32) {
    let (a, b) = (n as f32 / (n + 1) as f32, 1.0 / (n + 1) as f32);
    for (p, q) in into.image.pixels.iter_mut().zip(&more.image.pixels) {
        *p = *p * a + *q * b;
    }
    into.nonfinite += more.nonfinite;
    into.samples += more.samples;
}

/// Two rows for one scene: light-only against MIS, BSDF-only against MIS.
/// A side that leaves the comparison unable to see a 5% change gets more
/// renders, up to `strategy_rounds` (the noise decides, not the
/// difference: the rounds stop on the sensitivity alone); a heavy-tailed
/// one must then see 10% (see [`super::stats`]).
pub fn strategies_on(xml: &Path, s: &Settings) -> Vec<Row> {
    let name = label(xml);
    // Each compared side: its two renders, its rounds, the comparison.
    type Side = (&'static str, [Rendered; 2], u32, Result<Agreement, String>);
    let rendered = guarded(|| -> Result<([Rendered; 2], Vec<Side>), String> {
        let (scene, _) = load(xml, film_size(xml, Some(s.strategy_size))?)?;
        let pt = path_tracer(&scene);
        // Distinct seeds for every render: the sides must be independent.
        let mut next_seed = 1u64;
        let mut pair = |strategy: Strategy| {
            let i = PathIntegrator { strategy, ..pt.clone() };
            let seed = next_seed;
            next_seed += 2;
            [render_scene(&scene, &i, s.strategy_spp, seed), render_scene(&scene, &i, s.strategy_spp, seed + 1)]
        };
        let mis = pair(Strategy::Mis);
        let mut rows = Vec::new();
        for (which, strategy) in [("light", Strategy::Light), ("bsdf", Strategy::Bsdf)] {
            let mut side = pair(strategy);
            let mut rounds = 1;
            let g = loop {
                let g = agreement([&side[0].image, &side[1].image], [&mis[0].image, &mis[1].image], s.strategy_block);
                // Rounds until a 5% change shows, even where a heavy tail
                // would pass with less.
                let underpowered = matches!(&g, Ok(g) if !g.at_full_power());
                if !underpowered || rounds >= s.strategy_rounds.max(1) {
                    break g;
                }
                let more = pair(strategy);
                for (into, m) in side.iter_mut().zip(&more) {
                    average_in(into, m, rounds);
                }
                rounds += 1;
            };
            rows.push((which, side, rounds, g));
        }
        Ok((mis, rows))
    });
    let (mis, sides) = match rendered.and_then(|r| r) {
        Ok(r) => r,
        Err(e) => return vec![Row::error(Check::Strategies, format!("{name}: strategies"), e)],
    };
    sides
        .into_iter()
        .map(|(which, side, rounds, g)| {
            let input = format!("{name}: {which} vs mis");
            let g = match g {
                Ok(g) => g,
                Err(e) => return Row::error(Check::Strategies, input, e),
            };
            let nonfinite: u64 = side.iter().chain(mis.iter()).map(|r| r.nonfinite).sum();
            let spp = if rounds > 1 {
                format!("{} spp ({} on the {which} side: {rounds} rounds)", s.strategy_spp, s.strategy_spp * rounds)
            } else {
                format!("{} spp", s.strategy_spp)
            };
            let mut msg =
                format!("{}x{}, {spp} x 2 seeds each: {}", mis[0].image.width, mis[0].image.height, g.message());
            if nonfinite > 0 {
                msg += &format!("; FAIL: {nonfinite} NaN/Inf samples");
            }
            Row::new(Check::Strategies, input, g.passes() && nonfinite == 0, g.measured_text(), g.bound_text(), msg)
        })
        .collect()
}
