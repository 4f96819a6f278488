//! The numerical-stability stress suite behind `caustic stress`: scenes
//! that a renderer with fragile numerics gets wrong, each reduced to a
//! number and a bound.
//!
//! | check | what must hold |
//! |---|---|
//! | [`Check::Scale`] | a box scene scaled by 1e-5 to 1e5 and moved up to 1e6 from the origin renders the scale-1 image within noise; a camera 1e6 away sees what one 1e4 away sees; rays grazing a plane never hit it again |
//! | [`Check::Leak`] | a closed box (one wall, or two walls 1e-4 or 1e-6 apart) around a bright light leaves the outside exactly black |
//! | [`Check::Furnace`] | in a uniform emitter of radiance 1: diffuse Kd 0.5 shows 0.5, a mirror Ks 0.9 shows 0.9, glass Ni 1.5 vanishes (1.0) |
//! | [`Check::Media`] | `volpath` volume furnaces (albedo-1 spheres in a sky of radiance 1 show 1): thin (sigma_t 1e-3), dense (1e3), 1e5 from the origin, chromatic; an opaque absorber (1e5) shows exactly 0 |
//! | [`Check::Hostile`] | NaN/Inf/degenerate geometry, normals, radiance, colours, textures, empty scenes...: rendered without NaN, or rejected with a message naming the file; never a panic |
//! | [`Check::DatasetNan`] | no NaN/Inf sample on any scene of the datasets folder |
//! | [`Check::Strategies`] | light-only, BSDF-only and MIS path tracing converge to the same image on every dataset scene |
//!
//! Comparisons of two noisy images use [`stats::agreement`]: its bound is
//! estimated from the images' own noise (two seeds per side), and a check
//! that could not see a 5% brightness change fails as underpowered.
//!
//! Every scene goes through the public path a user's file takes (homework
//! XML + OBJ + MTL in a temporary folder, [`caustic_scene::read_desc`],
//! [`caustic_scene::build_scene`], [`caustic_core::render::render`]), and every
//! load and render runs under `catch_unwind`: a panic is a failed row, not
//! an aborted suite.

pub mod datasets;
pub mod files;
pub mod furnace;
mod harness;
pub mod hostile;
pub mod leak;
pub mod media;
mod report;
pub mod scale;
pub mod stats;

pub use harness::{bad_pixels, fit, guarded, load, path_tracer, render_files, render_scene, Rendered};
pub use report::{Row, Status, StressReport};

use std::path::PathBuf;
use std::time::Instant;

/// The groups of checks, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Check {
    Scale,
    Leak,
    Furnace,
    Media,
    Hostile,
    DatasetNan,
    Strategies,
}

impl Check {
    pub const ALL: [Check; 7] =
        [Check::Scale, Check::Leak, Check::Furnace, Check::Media, Check::Hostile, Check::DatasetNan, Check::Strategies];

    /// The name in the report's first column (and on the command line).
    pub fn name(self) -> &'static str {
        match self {
            Check::Scale => "scale",
            Check::Leak => "leak",
            Check::Furnace => "furnace",
            Check::Media => "media",
            Check::Hostile => "hostile",
            Check::DatasetNan => "nan",
            Check::Strategies => "strategies",
        }
    }
}

impl std::str::FromStr for Check {
    type Err = String;
    fn from_str(s: &str) -> Result<Check, String> {
        Check::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Check::ALL.iter().map(|c| c.name()).collect();
            format!(
                "unknown check '{s}': expected one of {}{}",
                names.join(", "),
                caustic_core::error::suggest(s, names.iter().copied())
            )
        })
    }
}

/// Image sizes and sample counts. [`Settings::fast`] is for the test suite
/// (about 25 s on two cores), [`Settings::full`] for the command (about 15
/// minutes on two cores, half of it the NaN sweep at the datasets' own
/// resolutions).
#[derive(Clone, Debug)]
pub struct Settings {
    /// Scale invariance: square image side, spp per render (2 renders per
    /// placement, 2 for scale 1), block side in pixels, and the placements
    /// compared against scale 1.
    pub scale_size: u32,
    pub scale_spp: u32,
    pub scale_block: u32,
    pub scale_placements: Vec<scale::Placement>,
    /// Light leaks: square image side and spp.
    pub leak_size: u32,
    pub leak_spp: u32,
    /// Furnaces: square image side and spp (the glass gets max_depth 64).
    pub furnace_size: u32,
    pub furnace_spp: u32,
    /// Hostile input: image side and spp of each render.
    pub hostile_size: u32,
    pub hostile_spp: u32,
    /// Dataset NaN sweep: spp, and the longer image side (None: the scene's
    /// own size).
    pub nan_spp: u32,
    pub nan_size: Option<u32>,
    /// Strategies: longer image side, spp per render (6 renders a scene),
    /// block side in pixels, and the dataset folders to run on (empty: all).
    pub strategy_size: u32,
    pub strategy_spp: u32,
    pub strategy_block: u32,
    pub strategy_scenes: Vec<String>,
    /// A side whose comparison cannot see a 5% change gets two more renders
    /// at `strategy_spp` (new seeds, averaged in), up to this many rounds in
    /// all: heavy-tailed estimators (light sampling of Phong lobes with
    /// exponents of 1e4-1e5) need many times the samples of the others.
    pub strategy_rounds: u32,
}

impl Settings {
    pub fn fast() -> Settings {
        Settings {
            scale_size: 48,
            scale_spp: 64,
            scale_block: 4,
            scale_placements: scale::placements(false),
            leak_size: 32,
            leak_spp: 16,
            furnace_size: 32,
            furnace_spp: 32,
            hostile_size: 16,
            hostile_spp: 4,
            nan_spp: 4,
            nan_size: Some(48),
            // The scenes where 64 px and 384 spp resolve a 5% difference
            // for both strategies with margin. Light-only sampling of the
            // staircase's and the veach-mis scenes' glossy surfaces is
            // heavy-tailed: it needs the full settings (and veach-mis-cg21,
            // with Phong exponents of 1e4 and 1e5, several rounds of them).
            strategy_size: 64,
            strategy_spp: 384,
            strategy_block: 4,
            strategy_scenes: vec!["cornell-box-walls".into(), "cornell-box-cg21".into()],
            strategy_rounds: 1,
        }
    }

    pub fn full() -> Settings {
        Settings {
            scale_size: 128,
            scale_spp: 256,
            scale_block: 8,
            scale_placements: scale::placements(true),
            leak_size: 128,
            leak_spp: 64,
            furnace_size: 64,
            furnace_spp: 256,
            hostile_size: 32,
            hostile_spp: 16,
            nan_spp: 64,
            nan_size: None,
            strategy_size: 128,
            strategy_spp: 1024,
            strategy_block: 8,
            strategy_scenes: Vec::new(),
            strategy_rounds: 16,
        }
    }
}

/// Called with each finished row.
pub type Progress = Box<dyn Fn(&Row) + Send + Sync>;

pub struct StressOptions {
    pub settings: Settings,
    /// The course datasets (one folder per scene, each with its XML);
    /// None skips the checks that need them, with a notice row.
    pub datasets: Option<PathBuf>,
    /// Which checks to run; empty runs all.
    pub checks: Vec<Check>,
    /// Called with each row as soon as it is measured (the command prints
    /// rows as they come; the suite takes minutes at full settings).
    pub progress: Option<Progress>,
}

impl StressOptions {
    pub fn fast() -> StressOptions {
        StressOptions { settings: Settings::fast(), datasets: None, checks: Vec::new(), progress: None }
    }

    pub fn full() -> StressOptions {
        StressOptions { settings: Settings::full(), ..StressOptions::fast() }
    }

    fn wants(&self, c: Check) -> bool {
        self.checks.is_empty() || self.checks.contains(&c)
    }
}

/// Runs the selected checks and collects their rows.
pub fn run(opts: &StressOptions) -> StressReport {
    let start = Instant::now();
    let mut rows = Vec::new();
    let s = &opts.settings;
    let ds = opts.datasets.as_deref();
    for check in Check::ALL.into_iter().filter(|c| opts.wants(*c)) {
        // A row's time is the work since the previous row (shared work,
        // such as a reference render, counts toward the first row using it).
        let mut last = Instant::now();
        let mut emit = |mut r: Row| {
            r.elapsed = last.elapsed();
            last = Instant::now();
            if let Some(p) = &opts.progress {
                p(&r);
            }
            rows.push(r);
        };
        let group = |sink: &mut dyn FnMut(Row)| match check {
            Check::Scale => scale::run(s, sink),
            Check::Leak => leak::run(s, sink),
            Check::Furnace => furnace::run(s, sink),
            Check::Media => media::run(s, sink),
            Check::Hostile => hostile::run(s, sink),
            Check::DatasetNan => datasets::run_nan(s, ds, sink),
            Check::Strategies => datasets::run_strategies(s, ds, sink),
        };
        // Renders are guarded one by one inside the groups; this catches a
        // panic anywhere else, so that one check cannot take the suite down.
        if let Err(e) = guarded(|| group(&mut emit)) {
            emit(Row::error(check, "(suite)", format!("the check itself failed: {e}")));
        }
    }
    StressReport { rows, elapsed: start.elapsed() }
}
