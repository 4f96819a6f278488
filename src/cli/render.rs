//! `caustic render`: one scene to an EXR and a PNG, with a progress bar;
//! Ctrl-C writes what is finished. (`--watch` is [`super::watch`].)

use super::{output_paths, parse_size, registries, thread_pool, write_outputs, RenderRecord};
use anyhow::{bail, Context, Result};
use caustic::image_io::RgbImage;
use caustic::registry::{ParamValue, Params};
use caustic::reload::Overrides;
use caustic::render::{render, RenderSettings};
use caustic::scene::desc::NamedDesc;
use caustic::scene::{build_integrator, build_scene_with, read_desc_with, ReadOptions};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file: .xml (Mitsuba 0.5/3, course homework layout or native tags) or .ron.
    pub scene: PathBuf,
    /// Integrator by registry name (see `caustic plugins`) [default: the scene's, else volpath if it has media, else path].
    #[arg(long)]
    pub integrator: Option<String>,
    /// Integrator parameter NAME=VALUE (repeatable); VALUE is an int, float,
    /// true/false, r,g,b or a string.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Samples per pixel [default: the scene's, else 64].
    #[arg(long)]
    pub spp: Option<u32>,
    /// Scattering events per path: 0 = emitters only, 1 = direct light [default: the scene's, else 5].
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Image size WxH [default: the camera's].
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Output image; the PNG and the EXR are both written, side by side
    /// [default: out/SCENE.png].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Random seed; the same seed and spp give the same image on any thread count.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Exposure of the PNG in stops (the EXR is always linear).
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// Sampler by registry name: sobol (low discrepancy) or independent
    /// [default: the scene's, else sobol].
    #[arg(long)]
    pub sampler: Option<String>,
    /// Light sampler for next-event estimation by registry name: power,
    /// uniform or bvh [default: the scene's, else bvh].
    #[arg(long)]
    pub light_sampler: Option<String>,
    /// Path tracer sampling strategy: mis, light (light sampling only) or
    /// bsdf (BSDF sampling only); shorthand for --set strategy=...
    #[arg(long)]
    pub strategy: Option<String>,
    /// Plugin library to load (repeatable); the folders `caustic plugins`
    /// lists are searched too.
    #[arg(long = "plugin")]
    pub plugins: Vec<PathBuf>,
    /// Keep running: re-render when the scene file or anything it loaded
    /// changes, writing the outputs after each completed render.
    #[arg(long)]
    pub watch: bool,
    /// A Mitsuba scene's $NAME (over its <default>), as Mitsuba's -D
    /// (repeatable).
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub defines: Vec<String>,
}

/// The command line's changes to a scene's settings.
pub(crate) fn overrides(a: &RenderArgs) -> Result<Overrides> {
    if a.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    let mut set = Vec::new();
    for kv in &a.set {
        let (k, v) = kv.split_once('=').ok_or_else(|| anyhow::anyhow!("--set {kv}: expected NAME=VALUE"))?;
        set.push((k.trim().to_string(), ParamValue::from_text(v.trim())));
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
        integrator: a.integrator.clone().map(|kind| NamedDesc {
            kind,
            params: Params::new(),
            origin: Default::default(),
        }),
        set,
        sampler: a.sampler.clone(),
        light_sampler: a.light_sampler.clone(),
        read: ReadOptions { defines: caustic::scene::mitsuba::parse_defines(&a.defines)? },
    })
}

pub fn run(a: RenderArgs) -> Result<i32> {
    let ov = overrides(&a)?;
    let mut desc = read_desc_with(&a.scene, &ov.read)?;
    ov.apply(&mut desc);
    let registries = registries(&a.plugins)?;
    let pool = thread_pool(a.threads)?.build().context("cannot start the worker threads")?;
    let load_start = std::time::Instant::now();
    let integrator = build_integrator(&desc, &registries)?;
    let (scene, _warnings) = pool.install(|| build_scene_with(&desc, &registries))?;
    log::info!(
        "{}: {} triangles, {} emissive, {} materials, light sampler {}, loaded in {:.2} s",
        a.scene.display(),
        scene.stats.triangles,
        scene.stats.emissive_triangles,
        scene.materials.len(),
        scene.light_sampler.describe(),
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
    let integrator = match &desc.integrator {
        Some(i) => std::iter::once(i.kind.clone())
            .chain(i.params.values.iter().map(|(k, v)| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" "),
        None => "path".to_string(),
    };
    let rec = RenderRecord {
        spp: out.spp,
        target_spp: scene.spp,
        interrupted: out.cancelled,
        seed: scene.seed,
        integrator: &integrator,
    };
    write_outputs(&png, &exr, &img, a.exposure, &rec)?;
    let secs = out.elapsed.as_secs_f64().max(1e-9);
    // Misbehaving plugins, if any (each was named once in a warning).
    let mut plugins = String::new();
    let (panics, bad) = (caustic::guard::plugin_panics(), caustic::guard::plugin_bad_values());
    if panics > 0 {
        plugins += &format!(", {panics} plugin calls panicked");
    }
    if bad > 0 {
        plugins += &format!(", {bad} bad plugin values discarded");
    }
    println!(
        "{w}x{h}, {} spp{}, {:.2} s, {:.3} Msamples/s, {:.2} Mrays/s, {} NaN/Inf samples discarded{plugins} -> {}, {}",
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
