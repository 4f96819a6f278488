//! The `caustic` command line. Errors are printed with their whole chain and
//! exit non-zero; nothing here panics on user input.

use anyhow::{bail, Context, Result};
use caustic::image_io::{write_exr, write_png, RgbImage};
use caustic::registry::{ParamValue, Params};
use caustic::registries::Registries;
use caustic::render::{render, RenderSettings};
use caustic::scene::desc::NamedDesc;
use caustic::reload::Overrides;
use caustic::scene::{build_integrator, build_scene_with, read_desc};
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
        #[arg(long, value_parser = parse_rect)]
        mask: Option<caustic::bench::metrics::Mask>,
        /// Leave out the "RENDERED USING MITSUBA" banner of the reference
        /// set's Mitsuba 0.5 EXRs (5x108 pixels near the bottom-right).
        #[arg(long, conflicts_with = "mask")]
        mitsuba_banner: bool,
    },
    /// Time against error: render scenes at an spp or time ladder with
    /// several integrator variants, compare with a reference, write a CSV,
    /// plots and an equal-time table.
    Bench(BenchArgs),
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
    },
}

#[derive(Args)]
struct BenchArgs {
    /// Scene files.
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Integrator variants, comma-separated: path, path:light, path:bsdf.
    #[arg(long, default_value = "path,path:light,path:bsdf")]
    integrators: String,
    /// spp ladder, comma-separated [default: 1,2,4,...,64].
    #[arg(long)]
    spp: Option<String>,
    /// Time ladder in seconds, comma-separated (instead of --spp).
    #[arg(long, conflicts_with = "spp")]
    time: Option<String>,
    /// Reference EXR (one scene); rendered once and cached when absent.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Samples per pixel of a rendered reference.
    #[arg(long)]
    reference_spp: Option<u32>,
    /// Image size WxH [default: the scenes'].
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file: .xml (course homework layout or native tags) or .ron.
    scene: PathBuf,
    /// Integrator by registry name (see `caustic plugins`) [default: the scene's, else path].
    #[arg(long)]
    integrator: Option<String>,
    /// Integrator parameter NAME=VALUE (repeatable); VALUE is an int, float,
    /// true/false, r,g,b or a string.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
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
    /// Path tracer sampling strategy: mis, light (light sampling only) or
    /// bsdf (BSDF sampling only); shorthand for --set strategy=...
    #[arg(long)]
    strategy: Option<String>,
    /// Plugin library to load (repeatable); the folders `caustic plugins`
    /// lists are searched too.
    #[arg(long = "plugin")]
    plugins: Vec<PathBuf>,
    /// Keep running: re-render when the scene file or anything it loaded
    /// changes, writing the outputs after each completed render.
    #[arg(long)]
    watch: bool,
}

/// The built-ins, then every plugin in the search folders, then `extra`.
fn registries(extra: &[PathBuf]) -> Result<Registries> {
    let mut r = Registries::with_builtins();
    let mut files: Vec<PathBuf> = caustic::plugin::search_paths().iter().flat_map(|d| caustic::plugin::plugin_files(d)).collect();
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

/// `--set` values: int, float, bool, "r,g,b", else a string.
fn parse_value(v: &str) -> ParamValue {
    if let Ok(i) = v.parse::<i64>() {
        return ParamValue::Int(i);
    }
    if let Ok(x) = v.parse::<f64>() {
        return ParamValue::Float(x);
    }
    match v {
        "true" => return ParamValue::Bool(true),
        "false" => return ParamValue::Bool(false),
        _ => {}
    }
    let parts: Vec<Option<f32>> = v.split(',').map(|t| t.trim().parse().ok()).collect();
    if parts.len() == 3 && parts.iter().all(Option::is_some) {
        return ParamValue::Rgb([parts[0].unwrap(), parts[1].unwrap(), parts[2].unwrap()]);
    }
    ParamValue::String(v.to_string())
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
        Command::View { scene, size, plugins } => cmd_view(scene, size, &plugins),
        Command::Plugins { plugins } => cmd_plugins(&plugins),
        Command::Bench(a) => cmd_bench(a),
        Command::Stress { fast, datasets } => cmd_stress(fast, datasets),
        Command::Compare { test, reference, blocks, error_image, error_metric, mask, mitsuba_banner } => {
            cmd_compare(&test, &reference, blocks, error_image.as_deref(), &error_metric, mask, mitsuba_banner)
        }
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

/// The command line's changes to a scene's settings.
fn overrides(a: &RenderArgs) -> Result<Overrides> {
    if a.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    let mut set = Vec::new();
    for kv in &a.set {
        let (k, v) = kv.split_once('=').ok_or_else(|| anyhow::anyhow!("--set {kv}: expected NAME=VALUE"))?;
        set.push((k.trim().to_string(), parse_value(v.trim())));
    }
    if let Some(s) = &a.strategy {
        set.push(("strategy".into(), ParamValue::String(s.clone())));
    }
    // --integrator replaces the scene's; --set, --strategy and --max-depth
    // adjust whichever is used.
    Ok(Overrides {
        size: a.size,
        spp: a.spp,
        max_depth: a.max_depth,
        seed: a.seed,
        integrator: a.integrator.clone().map(|kind| NamedDesc { kind, params: Params::new(), origin: Default::default() }),
        set,
    })
}

fn cmd_render(a: RenderArgs) -> Result<i32> {
    let ov = overrides(&a)?;
    if a.watch {
        return cmd_watch(&a, ov);
    }
    let mut desc = read_desc(&a.scene)?;
    ov.apply(&mut desc);
    let registries = registries(&a.plugins)?;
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
    let integrator = build_integrator(&desc, &registries)?;
    let (scene, _warnings) = pool.install(|| build_scene_with(&desc, &registries))?;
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
    let settings = RenderSettings { spp: scene.spp, seed: scene.seed, pass_spp: 1 };
    let progress = |n: u64| bar.inc(n);
    if let Some(t) = desc.render.max_time.filter(|t| *t > 0.0) {
        // A time limit stops at the end of the pass that crosses it, like Ctrl-C.
        let cancel = cancel.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs_f32(t));
            cancel.store(true, Ordering::SeqCst);
        });
    }
    let out = pool.install(|| render(&scene, integrator.as_ref(), &settings, &cancel, &progress));
    bar.finish_and_clear();

    let img = RgbImage { width: w, height: h, pixels: out.film.image() };
    let comment = format!(
        "caustic {}: {} spp{} of {} requested, seed {}, integrator {} {}",
        env!("CARGO_PKG_VERSION"),
        out.spp,
        if out.cancelled { " (interrupted)" } else { "" },
        scene.spp,
        scene.seed,
        desc.integrator.as_ref().map_or("path", |i| i.kind.as_str()),
        desc.integrator.as_ref().map(|i| i.params.values.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")).unwrap_or_default()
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

fn cmd_view(scene: Option<PathBuf>, size: Option<(u32, u32)>, plugins: &[PathBuf]) -> Result<i32> {
    #[cfg(feature = "viewer")]
    {
        let registries = Arc::new(registries(plugins)?);
        caustic::viewer::run(scene, registries, Overrides { size, ..Default::default() })?;
        Ok(0)
    }
    #[cfg(not(feature = "viewer"))]
    {
        let _ = (scene, size, plugins);
        bail!("this caustic was built without the viewer (cargo feature \"viewer\"); `caustic render --watch` re-renders without a window")
    }
}

/// `render --watch`: the viewer's reload loop without a window.
fn cmd_watch(a: &RenderArgs, overrides: Overrides) -> Result<i32> {
    use caustic::live::{Event, Session, SessionOptions};
    let registries = Arc::new(registries(&a.plugins)?);
    if let Some(t) = a.threads {
        if t == 0 {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().context("cannot start the worker threads")?;
    }
    let (png, exr) = output_paths(&a.scene, a.out.as_deref());
    let quit = Arc::new(AtomicBool::new(false));
    {
        let quit = quit.clone();
        ctrlc::set_handler(move || quit.store(true, Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    }
    let opts = SessionOptions { registries, overrides, watch: true, preview: false };
    let session = Session::start(Some(&a.scene), opts, Arc::new(|| {}))?;
    eprintln!("watching {}: save it, or a file it loads, to render again; Ctrl-C to stop", a.scene.display());
    let mut written = 0u64;
    let write = |snap: &caustic::live::Snapshot| -> Result<()> {
        let img = RgbImage { width: snap.width, height: snap.height, pixels: snap.pixels.to_vec() };
        let comment = format!(
            "caustic {}: {} spp{} of {} requested, seed {}, integrator {}",
            env!("CARGO_PKG_VERSION"),
            snap.spp,
            if snap.done { "" } else { " (interrupted)" },
            snap.target_spp,
            snap.seed,
            snap.integrator
        );
        write_exr(&exr, &img, &comment)?;
        write_png(&png, &img, a.exposure)?;
        Ok(())
    };
    loop {
        if quit.load(Ordering::SeqCst) {
            // An interrupted render keeps what it finished.
            if let Some(snap) = session.snapshot().filter(|s| s.generation != written && s.spp > 0 && !s.preview) {
                write(&snap)?;
                println!("interrupted at {} of {} spp -> {}, {}", snap.spp, snap.target_spp, png.display(), exr.display());
            }
            return Ok(130);
        }
        match session.next_event(std::time::Duration::from_millis(100)) {
            Some(Event::Finished { generation, image, .. }) => {
                let snap = *image;
                write(&snap)?;
                written = generation;
                println!(
                    "{}x{}, {} spp, {:.2} s, {:.3} Msamples/s, {} NaN/Inf samples discarded -> {}, {}",
                    snap.width,
                    snap.height,
                    snap.spp,
                    snap.elapsed.as_secs_f64(),
                    snap.samples_per_second() / 1e6,
                    snap.nonfinite,
                    png.display(),
                    exr.display()
                );
            }
            Some(Event::Failed { .. }) => eprintln!("keeping the last good render; fix the file and save to continue"),
            _ => {}
        }
    }
}

fn parse_rect(s: &str) -> Result<caustic::bench::metrics::Mask, String> {
    let v: Vec<u32> = s.split(',').map(|t| t.trim().parse().map_err(|_| format!("'{t}' is not a pixel coordinate"))).collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok(caustic::bench::metrics::Mask { x0: *x0, y0: *y0, x1: *x1, y1: *y1 }),
        _ => Err(format!("'{s}': expected X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1")),
    }
}

fn cmd_compare(
    test: &Path,
    reference: &Path,
    blocks: Option<u32>,
    error_image: Option<&Path>,
    metric: &str,
    mask: Option<caustic::bench::metrics::Mask>,
    mitsuba_banner: bool,
) -> Result<i32> {
    use caustic::bench::metrics::{block_average, compare, Mask};
    let t = caustic::image_io::read_image(test)?;
    let r = caustic::image_io::read_image(reference)?;
    // The banner: 5 to 10 pixels above and 5 to 113 left of the bottom-right corner.
    let mask = if mitsuba_banner {
        Some(Mask { x0: r.width.saturating_sub(113), y0: r.height.saturating_sub(10), x1: r.width.saturating_sub(5), y1: r.height.saturating_sub(5) })
    } else {
        mask
    };
    let c = caustic::bench::compare::compare_images(&t, &r, mask).map_err(|m| anyhow::anyhow!("{}: {m}", test.display()))?;
    println!("{c}");
    if let Some(k) = blocks.filter(|&k| k > 1) {
        let same = caustic::bench::size::match_sizes(&t, &r).map_err(|m| anyhow::anyhow!(m))?;
        let (t2, mut r2) = (same.test.into_owned(), same.reference.into_owned());
        // Masked pixels take the test's value, so they add no error to their block.
        if let Some(m) = mask.map(|m| caustic::bench::size::scale_mask(m, same.reference_scale)) {
            for y in m.y0..m.y1.min(r2.height) {
                for x in m.x0..m.x1.min(r2.width) {
                    let i = (y * r2.width + x) as usize;
                    r2.pixels[i] = t2.pixels[i];
                }
            }
        }
        let e = compare(&block_average(&t2, k), &block_average(&r2, k), None).map_err(|m| anyhow::anyhow!(m))?;
        println!("{k}x{k} blocks: relMSE {:.6e}  RMSE {:.6e}  MAE {:.6e}", e.rel_mse, e.rmse, e.mae);
    }
    if let Some(path) = error_image {
        let m: caustic::bench::error_image::ErrorMetric = metric.parse().map_err(|e: String| anyhow::anyhow!(e))?;
        caustic::bench::error_image::write_error_image(path, &t, &r, m)?;
        println!("error image -> {}", path.display());
    }
    Ok(0)
}

fn cmd_bench(a: BenchArgs) -> Result<i32> {
    use caustic::bench::harness::{run_bench, BenchScene, BenchSettings, Ladder, ProgressEvent};
    use caustic::bench::variant::Variant;
    let variants = Variant::parse_list(&a.integrators).map_err(|e| anyhow::anyhow!(e))?;
    let ladder = match (&a.spp, &a.time) {
        (_, Some(t)) => Ladder::parse_seconds(t),
        (Some(s), None) => Ladder::parse_spp(s),
        (None, None) => Ok(Ladder::doubling(64)),
    }
    .map_err(|e| anyhow::anyhow!(e))?;
    if a.reference.is_some() && a.scenes.len() != 1 {
        bail!("--reference applies to one scene; {} were given", a.scenes.len());
    }
    let scenes = a
        .scenes
        .iter()
        .map(|p| BenchScene { reference: a.reference.clone(), ..BenchScene::new(p) })
        .collect();
    let mut settings = BenchSettings::new(scenes, variants, ladder);
    settings.out_dir = a.out.clone();
    settings.size = a.size;
    if let Some(r) = a.reference_spp {
        settings.reference_spp = r;
    }
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    }
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{msg:30} [{elapsed_precise}] {wide_bar} {percent}% ETA {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = |e: ProgressEvent| match e {
        ProgressEvent::Phase { name, total, .. } => {
            bar.set_length(total);
            bar.set_position(0);
            bar.set_message(name.to_string());
        }
        ProgressEvent::Step { scene, variant } => bar.set_message(format!("{scene}: {variant}")),
        ProgressEvent::Advance(n) => bar.inc(n),
        ProgressEvent::Note(n) => bar.println(n),
        ProgressEvent::Rung(_) => {}
    };
    let report = run_bench(&settings, &cancel, &progress)?;
    bar.finish_and_clear();
    println!("{}", report.table_text);
    println!("CSV {}", report.csv.display());
    for p in &report.plots {
        println!("plot {}", p.display());
    }
    Ok(if report.cancelled { 130 } else { 0 })
}

fn cmd_plugins(extra: &[PathBuf]) -> Result<i32> {
    for d in caustic::plugin::search_paths() {
        println!("plugin folder: {}", d.display());
    }
    let r = registries(extra)?;
    let print = |kind: &str, entries: Vec<(&str, &str, &str, Vec<&caustic::registry::ParamSpec>)>| {
        println!("{kind}:");
        for (name, doc, origin, params) in entries {
            println!("  {name:<14} {doc}{}", if origin == "built-in" { String::new() } else { format!(" [{origin}]") });
            for p in params {
                let default = p.default.as_ref().map_or("required".to_string(), |d| format!("default {d}"));
                println!("      {:<16} {:<16} {:<22} {}", p.name, p.kind.name(), default, p.doc);
            }
        }
    };
    macro_rules! list {
        ($reg:expr) => {
            $reg.entries().map(|(n, e)| (n, e.doc, e.origin.as_str(), e.params.iter().collect())).collect()
        };
    }
    print("bxdfs", list!(r.bxdfs));
    print("textures", list!(r.textures));
    print("lights", list!(r.lights));
    print("integrators", list!(r.integrators));
    Ok(0)
}

fn cmd_stress(fast: bool, datasets: Option<PathBuf>) -> Result<i32> {
    use caustic::stress::{run, StressOptions};
    let mut opts = if fast { StressOptions::fast() } else { StressOptions::full() };
    opts.datasets = datasets.or_else(|| Some(PathBuf::from("../shared/datasets")).filter(|p| p.is_dir()));
    if opts.datasets.is_none() {
        eprintln!("note: no datasets folder (../shared/datasets or --datasets): the dataset rows are skipped");
    }
    opts.progress = Some(Box::new(|row| eprintln!("{row}")));
    let report = run(&opts);
    println!("{report}");
    Ok(if report.passed() { 0 } else { 1 })
}
