//! What a bench run is asked to do: the scenes, the integrator variants,
//! the ladder of sample counts or time budgets, and where the outputs go.

use crate::metrics::Mask;
use crate::variant::Variant;
use std::path::PathBuf;

/// The rungs of a ladder, increasing.
#[derive(Clone, Debug, PartialEq)]
pub enum Ladder {
    /// Samples per pixel at each rung.
    Spp(Vec<u32>),
    /// Seconds of rendering at each rung (a rung ends with the first pass
    /// that reaches its time).
    Seconds(Vec<f64>),
}

impl Ladder {
    /// 1, 2, 4, ... up to `max_spp` (which ends the ladder even when it is
    /// not a power of two).
    pub fn doubling(max_spp: u32) -> Ladder {
        let mut v: Vec<u32> =
            std::iter::successors(Some(1u32), |&s| s.checked_mul(2)).take_while(|&s| s < max_spp).collect();
        v.push(max_spp.max(1));
        Ladder::Spp(v)
    }

    /// "1,2,4,8" (spp), increasing and at least 1.
    pub fn parse_spp(list: &str) -> Result<Ladder, String> {
        let v: Vec<u32> =
            parse_list(list, |s| s.parse::<u32>().ok().filter(|&n| n >= 1), "a sample count of at least 1")?;
        Ladder::Spp(v).validated()
    }

    /// "0.5,1,2" (seconds), increasing and positive.
    pub fn parse_seconds(list: &str) -> Result<Ladder, String> {
        let v: Vec<f64> = parse_list(
            list,
            |s| s.parse::<f64>().ok().filter(|t| t.is_finite() && *t > 0.0),
            "a positive number of seconds",
        )?;
        Ladder::Seconds(v).validated()
    }

    pub(crate) fn validated(self) -> Result<Ladder, String> {
        let increasing = match &self {
            Ladder::Spp(v) => !v.is_empty() && v.windows(2).all(|w| w[0] < w[1]),
            Ladder::Seconds(v) => !v.is_empty() && v.windows(2).all(|w| w[0] < w[1]),
        };
        if increasing {
            Ok(self)
        } else {
            Err("a ladder needs at least one rung, in increasing order".into())
        }
    }
}

fn parse_list<T>(list: &str, parse: impl Fn(&str) -> Option<T>, what: &str) -> Result<Vec<T>, String> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| parse(s).ok_or_else(|| format!("'{s}' is not {what}")))
        .collect()
}

/// A scene to bench and, optionally, its reference image and a region of
/// the reference to leave out (in the reference's pixels, e.g. a banner).
#[derive(Clone, Debug)]
pub struct BenchScene {
    pub path: PathBuf,
    pub reference: Option<PathBuf>,
    pub mask: Option<Mask>,
}

impl BenchScene {
    pub fn new(path: impl Into<PathBuf>) -> BenchScene {
        BenchScene { path: path.into(), reference: None, mask: None }
    }
}

pub struct BenchSettings {
    pub scenes: Vec<BenchScene>,
    pub variants: Vec<Variant>,
    pub ladder: Ladder,
    /// Default `bench-out`.
    pub out_dir: PathBuf,
    /// Overrides of the scenes' own settings.
    pub size: Option<(u32, u32)>,
    pub max_depth: Option<u32>,
    pub seed: Option<u64>,
    /// Samples per pixel of the references the harness renders.
    pub reference_spp: u32,
    /// Samples per pixel in one pass: the granularity of a time ladder and
    /// of cancellation.
    pub pass_spp: u32,
}

impl BenchSettings {
    /// Defaults: output in `bench-out`, the scenes' own size, depth and
    /// seed, references at [`default_reference_spp`], passes of 1 spp.
    pub fn new(scenes: Vec<BenchScene>, variants: Vec<Variant>, ladder: Ladder) -> BenchSettings {
        let reference_spp = default_reference_spp(&ladder);
        BenchSettings {
            scenes,
            variants,
            ladder,
            out_dir: PathBuf::from("bench-out"),
            size: None,
            max_depth: None,
            seed: None,
            reference_spp,
            pass_spp: 1,
        }
    }
}

/// 16 times the top of an spp ladder (its noise then adds ~6% to the last
/// rung's relMSE), at least 1024; 4096 for a time ladder.
pub fn default_reference_spp(ladder: &Ladder) -> u32 {
    match ladder {
        Ladder::Spp(v) => v.last().copied().unwrap_or(1).saturating_mul(16).max(1024),
        Ladder::Seconds(_) => 4096,
    }
}
