//! The `caustic` command line. Errors are printed with their whole chain and
//! exit non-zero; nothing here panics on user input.

use anyhow::{bail, Context, Result};
use caustic::image_io::{write_exr, write_png, RgbImage};
use caustic::integrator::{PathIntegrator, Strategy};
use caustic::render::{render, RenderSettings};
use caustic::scene::{build_scene, read_desc};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "caustic", version, about = "A physically based renderer")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a linear EXR and a tone-mapped sRGB PNG.
    Render(RenderArgs),
    /// Compare an image with a reference: relMSE, RMSE, MAE.
    Compare {
        test: PathBuf,
        reference: PathBuf,
        /// Also compare k x k block averages (shows bias under the noise).
        #[arg(long)]
        blocks: Option<u32>,
    },
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (.xml in the course-homework layout).
    scene: PathBuf,
    /// Samples per pixel [default: the scene's, else 64].
    #[arg(long)]
    spp: Option<u32>,
    /// Scattering events per path: 0 = emitters only, 1 = direct light [default: the scene's, else 5].
    #[arg(long)]
    max_depth: Option<u32>,
    /// Image size WxH [default: the camera's].
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Output image; the PNG and the EXR are both written, side by side
    /// [default: out/SCENE.png].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Random seed; the same seed and spp give the same image on any thread count.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Exposure of the PNG in stops (the EXR is always linear).
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Path tracer sampling strategy: mis, light (light sampling only) or bsdf (BSDF sampling only).
    #[arg(long, default_value = "mis")]
    strategy: Strategy,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}': expected WxH, e.g. 512x512"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("'{w}' is not a width"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("'{h}' is not a height"))?;
    if w == 0 || h == 0 || w > 65536 || h > 65536 {
        return Err(format!("{w}x{h}: width and height must be in 1..=65536"));
    }
    Ok((w, h))
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info"))
        .format_timestamp(None)
        .format_target(false)
        .init();
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Render(a) => cmd_render(a),
        Command::Compare { test, reference, blocks } => cmd_compare(&test, &reference, blocks),
    };
    match r {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    }
}

/// Where the PNG and EXR go: `--out` with either extension names both.
fn output_paths(scene: &Path, out: Option<&Path>) -> (PathBuf, PathBuf) {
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

fn cmd_render(a: RenderArgs) -> Result<i32> {
    let mut desc = read_desc(&a.scene)?;
    if let Some((w, h)) = a.size {
        desc.camera.width = w;
        desc.camera.height = h;
    }
    if a.spp.is_some() {
        desc.render.spp = a.spp;
    }
    if a.max_depth.is_some() {
        desc.render.max_depth = a.max_depth;
    }
    if a.seed.is_some() {
        desc.render.seed = a.seed;
    }
    if a.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = a.threads {
            if t == 0 {
                bail!("--threads must be at least 1");
            }
            b = b.num_threads(t);
        }
        b.build().context("cannot start the worker threads")?
    };
    let load_start = std::time::Instant::now();
    let (scene, _warnings) = pool.install(|| build_scene(&desc))?;
    log::info!(
        "{}: {} triangles, {} emissive, {} materials, loaded in {:.2} s",
        a.scene.display(),
        scene.stats.triangles,
        scene.stats.emissive_triangles,
        scene.materials.len(),
        load_start.elapsed().as_secs_f64()
    );
    let (png, exr) = output_paths(&a.scene, a.out.as_deref());

    let cancel = Arc::new(AtomicBool::new(false));
    let presses = Arc::new(AtomicU32::new(0));
    {
        let (cancel, presses) = (cancel.clone(), presses.clone());
        ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) > 0 {
                eprintln!("\ninterrupted twice: exiting without writing");
                std::process::exit(130);
            }
            cancel.store(true, Ordering::SeqCst);
        })
        .context("cannot install the Ctrl-C handler")?;
    }

    let (w, h) = (scene.camera.width, scene.camera.height);
    let total = w as u64 * h as u64 * scene.spp as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent}% {per_sec} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let integrator = PathIntegrator { max_depth: scene.max_depth, strategy: a.strategy, ..Default::default() };
    let settings = RenderSettings { spp: scene.spp, seed: scene.seed, pass_spp: 1 };
    let progress = |n: u64| bar.inc(n);
    let out = pool.install(|| render(&scene, &integrator, &settings, &cancel, &progress));
    bar.finish_and_clear();

    let img = RgbImage { width: w, height: h, pixels: out.film.image() };
    let comment = format!(
        "caustic {}: {} spp{} of {} requested, seed {}, max_depth {}, strategy {:?}",
        env!("CARGO_PKG_VERSION"),
        out.spp,
        if out.cancelled { " (interrupted)" } else { "" },
        scene.spp,
        scene.seed,
        scene.max_depth,
        a.strategy
    );
    write_exr(&exr, &img, &comment)?;
    write_png(&png, &img, a.exposure)?;
    let secs = out.elapsed.as_secs_f64().max(1e-9);
    println!(
        "{w}x{h}, {} spp{}, {:.2} s, {:.3} Msamples/s, {:.2} Mrays/s, {} NaN/Inf samples discarded -> {}, {}",
        out.spp,
        if out.cancelled { format!(" (interrupted, {} requested)", scene.spp) } else { String::new() },
        secs,
        out.stats.samples as f64 / secs / 1e6,
        out.stats.rays as f64 / secs / 1e6,
        out.stats.nonfinite,
        png.display(),
        exr.display()
    );
    Ok(if out.cancelled { 130 } else { 0 })
}

fn cmd_compare(test: &Path, reference: &Path, blocks: Option<u32>) -> Result<i32> {
    use caustic::bench::metrics::{block_average, compare};
    let t = caustic::image_io::read_image(test)?;
    let r = caustic::image_io::read_image(reference)?;
    let e = compare(&t, &r, None).map_err(|m| anyhow::anyhow!("{}: {m}", test.display()))?;
    println!("relMSE {:.6e}  RMSE {:.6e}  MAE {:.6e}", e.rel_mse, e.rmse, e.mae);
    if let Some(k) = blocks.filter(|&k| k > 1) {
        let e = compare(&block_average(&t, k), &block_average(&r, k), None).map_err(|m| anyhow::anyhow!(m))?;
        println!("{k}x{k} blocks: relMSE {:.6e}  RMSE {:.6e}  MAE {:.6e}", e.rel_mse, e.rmse, e.mae);
    }
    Ok(0)
}
