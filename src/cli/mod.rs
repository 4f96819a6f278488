//! The `caustic` command line: one file per command, and what they share
//! (loading plugins, the worker pool, output files, Ctrl-C). Errors are
//! returned with their whole chain; `main` prints them and exits non-zero.
//! Nothing here panics on user input.

mod bench;
mod compare;
mod convert;
mod merge;
mod plugins;
mod render;
mod stress;
mod view;
mod watch;

use anyhow::{bail, Context, Result};
use caustic::image_io::{write_exr, write_png, RenderRecord, RgbImage};
use caustic::registries::Registries;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "caustic", version, about = "A physically based renderer")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to a linear EXR and a tone-mapped sRGB PNG.
    Render(render::RenderArgs),
    /// Open the viewer: a progressive render that follows edits to the
    /// scene's files, with integrator and display controls.
    View {
        /// Scene file (.xml or .ron); Import one from the window otherwise.
        scene: Option<PathBuf>,
        /// Image size WxH [default: the camera's].
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Plugin library to load (repeatable).
        #[arg(long = "plugin")]
        plugins: Vec<PathBuf>,
    },
    /// List every registered BxDF, texture, light and integrator with its
    /// parameters, and the plugin folders searched.
    Plugins {
        /// Plugin libraries to load first (repeatable).
        #[arg(long = "plugin")]
        plugins: Vec<PathBuf>,
    },
    /// Compare an image with a reference: relMSE, RMSE, MAE, mean FLIP.
    Compare {
        test: PathBuf,
        reference: PathBuf,
        /// Also compare k x k block averages (shows bias under the noise).
        #[arg(long)]
        blocks: Option<u32>,
        /// Write a false-colour error image (PNG).
        #[arg(long)]
        error_image: Option<PathBuf>,
        /// Metric of the error image: flip or relmse.
        #[arg(long, default_value = "flip")]
        error_metric: String,
        /// Leave out a rectangle X0,Y0,X1,Y1 of the reference's pixels
        /// (exclusive ends), e.g. a renderer's banner.
        #[arg(long, value_parser = compare::parse_rect)]
        mask: Option<caustic::bench::metrics::Mask>,
        /// Leave out the "RENDERED USING MITSUBA" banner of the reference
        /// set's Mitsuba 0.5 EXRs (5x108 pixels near the bottom-right).
        #[arg(long, conflicts_with = "mask")]
        mitsuba_banner: bool,
        /// Only check that the two images are the same bit for bit (every
        /// pixel's f32 values); exits 1 where one differs.
        #[arg(long, conflicts_with_all = ["blocks", "error_image", "mask", "mitsuba_banner"])]
        exact: bool,
    },
    /// Merge the partial EXRs of `render --shard` into the image of the
    /// whole render (bit for bit the single-machine render's).
    Merge(merge::MergeArgs),
    /// Time against error: render scenes at an spp or time ladder with
    /// several integrator variants, compare with a reference, write a CSV,
    /// plots and an equal-time table.
    Bench(bench::BenchArgs),
    /// Write any scene caustic reads (Mitsuba XML, course XML, native XML,
    /// RON) as the RON DSL; the result renders the same image bit for bit.
    Convert {
        /// The scene to read.
        input: PathBuf,
        /// The .ron file to write.
        output: PathBuf,
        /// A Mitsuba scene's $NAME (over its <default>), as Mitsuba's -D
        /// (repeatable).
        #[arg(short = 'D', value_name = "NAME=VALUE")]
        defines: Vec<String>,
    },
    /// Numerical-stability checks (scale invariance, light leaks, furnaces,
    /// hostile input, NaN counts, strategy agreement); prints a table and
    /// exits non-zero on any failure.
    Stress {
        /// Quick settings (the test suite's) instead of the full ones.
        #[arg(long)]
        fast: bool,
        /// The course datasets [default: ../shared/datasets when present].
        #[arg(long)]
        datasets: Option<PathBuf>,
        /// Run only this group of checks (scale, leak, furnace, media,
        /// hostile, nan, strategies); repeat for several [default: all].
        #[arg(long = "check", value_name = "NAME")]
        checks: Vec<String>,
        /// Run the strategy rows on this dataset scene only (a folder name
        /// of the datasets, e.g. veach-mis-cg21); repeatable.
        #[arg(long = "scene", value_name = "NAME")]
        scenes: Vec<String>,
    },
    /// Mutation-fuzzes the readers (scene files, OBJ, MTL, images, PLY and
    /// .serialized meshes) from seed files; exits 1 if any input panics,
    /// takes over a second, or the reader's peak memory passes 1 GiB.
    Fuzz {
        /// Inputs per reader.
        #[arg(long, default_value_t = 100_000)]
        inputs: u64,
        /// Only this reader (scene, obj, mtl, image, mesh) [default: all].
        #[arg(long)]
        reader: Option<String>,
        /// Seed of the mutations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Where failing inputs are written.
        #[arg(long, default_value = "fuzz-failures")]
        keep: PathBuf,
    },
    /// An edit storm: hundreds of valid and broken saves a second to a
    /// scene's XML, OBJ and MTL under the viewer's session and under
    /// `render --watch`; checks that the final image equals a fresh render
    /// bit for bit and that memory stays flat; exits 1 otherwise.
    Storm {
        /// Saves in the storm.
        #[arg(long, default_value_t = 1000)]
        saves: u32,
        /// Over this many seconds.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Seed of the edits (and of the renders).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Only this front end: session or watch [default: both].
        #[arg(long)]
        front: Option<String>,
    },
}

/// Runs the command; the exit code on success (130 when interrupted).
pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Render(a) if a.watch && (a.shard.is_some() || a.checkpoint.is_some()) => {
            bail!("--watch renders the scene again on every change; it does not go with --shard or --checkpoint")
        }
        Command::Render(a) if a.watch => watch::run(&a, render::overrides(&a)?),
        Command::Render(a) => render::run(a),
        Command::View { scene, size, plugins } => view::run(scene, size, &plugins),
        Command::Plugins { plugins } => plugins::run(&plugins),
        Command::Bench(a) => bench::run(a),
        Command::Stress { fast, datasets, checks, scenes } => stress::run(fast, datasets, &checks, scenes),
        Command::Fuzz { inputs, reader, seed, keep } => stress::fuzz(inputs, reader.as_deref(), seed, &keep),
        Command::Storm { saves, seconds, seed, front } => stress::storm(saves, seconds, seed, front.as_deref()),
        Command::Convert { input, output, defines } => convert::run(&input, &output, &defines),
        Command::Compare { test, reference, exact: true, .. } => compare::exact(&test, &reference),
        Command::Compare { test, reference, blocks, error_image, error_metric, mask, mitsuba_banner, exact: false } => {
            compare::run(&test, &reference, blocks, error_image.as_deref(), &error_metric, mask, mitsuba_banner)
        }
        Command::Merge(a) => merge::run(a),
    }
}

/// The built-ins, then every plugin in the search folders, then `extra`.
pub(crate) fn registries(extra: &[PathBuf]) -> Result<Registries> {
    let mut r = Registries::with_builtins();
    let mut files: Vec<PathBuf> =
        caustic::plugin::search_paths().iter().flat_map(|d| caustic::plugin::plugin_files(d)).collect();
    for e in extra {
        // A path, or a bare name found in the plugin folders or beside the executable.
        if e.exists() {
            files.push(e.clone());
        } else {
            let name = e.to_string_lossy();
            files.push(caustic::plugin::find_plugin(&name).ok_or_else(|| {
                anyhow::anyhow!("--plugin {name}: no such file, and no lib{name}.so in the plugin folders or beside the executable (build it with `cargo build --release -p {name}`)")
            })?);
        }
    }
    for f in files {
        let p = caustic::plugin::load_plugin(&f, &mut r)?;
        log::info!("loaded plugin {} from {}", p.name, f.display());
    }
    Ok(r)
}

pub(crate) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}': expected WxH, e.g. 512x512"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("'{w}' is not a width"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("'{h}' is not a height"))?;
    if w == 0 || h == 0 || w > 65536 || h > 65536 {
        return Err(format!("{w}x{h}: width and height must be in 1..=65536"));
    }
    Ok((w, h))
}

/// Where the PNG and EXR go: `--out` with either extension names both.
pub(crate) fn output_paths(scene: &Path, out: Option<&Path>) -> (PathBuf, PathBuf) {
    let base = match out {
        Some(p) => p.to_path_buf(),
        None => Path::new("out").join(scene.file_stem().unwrap_or_default()).with_extension("png"),
    };
    match base.extension().and_then(|e| e.to_str()) {
        Some("exr") => (base.with_extension("png"), base),
        Some("png") => (base.clone(), base.with_extension("exr")),
        _ => (base.with_extension("png"), base.with_extension("exr")),
    }
}

/// A worker pool of `threads` threads (all cores when `None`).
pub(crate) fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPoolBuilder> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            bail!("--threads must be at least 1");
        }
        b = b.num_threads(t);
    }
    Ok(b)
}

/// A flag that Ctrl-C sets.
pub(crate) fn on_ctrl_c() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    ctrlc::set_handler(move || f.store(true, std::sync::atomic::Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;
    Ok(flag)
}

/// Writes the linear EXR (with the record) and the tone-mapped PNG.
pub(crate) fn write_outputs(png: &Path, exr: &Path, img: &RgbImage, exposure: f32, rec: &RenderRecord) -> Result<()> {
    write_exr(exr, img, &rec.comment())?;
    write_png(png, img, exposure)?;
    Ok(())
}
