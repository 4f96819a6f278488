//! `caustic render`: one scene to an EXR and a PNG, with a progress bar;
//! Ctrl-C writes what is finished. (`--watch` is [`super::watch`].)

use super::{output_paths, parse_size, registries, thread_pool, write_outputs, RenderRecord};
use anyhow::{bail, Context, Result};
use caustic::film::Film;
use caustic::image_io::RgbImage;
use caustic::registry::{ParamValue, Params};
use caustic::reload::Overrides;
use caustic::render::{render_range, RenderSettings};
use caustic::scene::desc::NamedDesc;
use caustic::scene::partial::{
    read_partial, scene_hash, settings_difference, settings_text, shard_samples, write_partial, Partial, PartialHeader,
    Stop,
};
use caustic::scene::{build_integrator, read_desc_with, ReadOptions, SceneCache};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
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
    /// uniform or bvh [default: the scene's, else bvh, or power for at most 2 lights].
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
    /// Render shard I of N: the I-th of N contiguous blocks of every
    /// pixel's sample indices, written as a partial EXR (exact sums) for
    /// `caustic merge` [default output: out/SCENE.shard-I-of-N.exr].
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(u32, u32)>,
    /// Stop after SECS seconds, at the end of the pass that crosses it
    /// [default: the scene's max_time, else none]. A shard stopped so
    /// merges with the others, each pixel weighted by the samples it got.
    #[arg(long, value_name = "SECS")]
    pub max_time: Option<f32>,
    /// Write the partial render here after every pass (atomically), for
    /// --resume.
    #[arg(long, value_name = "PATH")]
    pub checkpoint: Option<PathBuf>,
    /// Continue from the --checkpoint file if it exists (it must be of
    /// the same scene, settings and shard); start afresh if it does not.
    #[arg(long, requires = "checkpoint")]
    pub resume: bool,
    /// Write the checkpoint at most every SECS seconds (at the end of the
    /// first pass after that), rather than after every pass.
    #[arg(long, value_name = "SECS", default_value_t = 0.0, requires = "checkpoint")]
    pub checkpoint_every: f64,
}

fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let (i, n) = s.split_once('/').ok_or_else(|| format!("'{s}': expected I/N, e.g. 0/4"))?;
    let (i, n): (u32, u32) = match (i.trim().parse(), n.trim().parse()) {
        (Ok(i), Ok(n)) => (i, n),
        _ => return Err(format!("'{s}': expected I/N with whole numbers, e.g. 0/4")),
    };
    if n == 0 || i >= n {
        return Err(format!("'{s}': the shard index runs from 0 to N-1"));
    }
    Ok((i, n))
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
    if let Some(t) = a.max_time {
        desc.render.max_time = Some(t);
    }
    let registries = registries(&a.plugins)?;
    let pool = thread_pool(a.threads)?.build().context("cannot start the worker threads")?;
    let load_start = std::time::Instant::now();
    let integrator = build_integrator(&desc, &registries)?;
    let mut cache = SceneCache::new();
    let (scene, _warnings) = pool.install(|| cache.build(&desc, &registries))?;
    log::info!(
        "{}: {} triangles, {} emissive, {} materials, light sampler {}, loaded in {:.2} s",
        a.scene.display(),
        scene.stats.triangles,
        scene.stats.emissive_triangles,
        scene.materials.len(),
        scene.light_sampler.describe(),
        load_start.elapsed().as_secs_f64()
    );
    let integrator_name = match &desc.integrator {
        Some(i) => std::iter::once(i.kind.clone())
            .chain(i.params.values.iter().map(|(k, v)| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" "),
        None => "path".to_string(),
    };
    // A shard, or a render that checkpoints: its partial's header.
    let partial = if a.shard.is_some() || a.checkpoint.is_some() {
        let (index, count) = a.shard.unwrap_or((0, 1));
        if !integrator.independent_samples() {
            bail!(
                "integrator {integrator_name}: its samples depend on the passes before them (it keeps state from \
                 pass to pass), so a render of it cannot be split into shards or resumed; render it in one piece"
            );
        }
        if count > scene.spp {
            bail!(
                "--shard {index}/{count}: more shards than samples per pixel ({}); use at most {} shards",
                scene.spp,
                scene.spp
            );
        }
        let files: Vec<PathBuf> = desc.include.iter().cloned().chain(cache.files()).collect();
        let samples = shard_samples(index, count, scene.spp);
        Some(PartialHeader {
            scene_hash: scene_hash(&a.scene, &files)?,
            settings: settings_text(&desc, &scene),
            shard: (index, count),
            spp: scene.spp,
            seed: scene.seed,
            next: samples.start,
            samples,
            stop: Stop::Interrupted,
            version: env!("CARGO_PKG_VERSION").to_string(),
        })
    } else {
        None
    };
    let (png, exr) = match a.shard {
        Some((i, n)) if a.out.is_none() => {
            let stem = a.scene.file_stem().unwrap_or_default().to_string_lossy();
            let p = Path::new("out").join(format!("{stem}.shard-{i}-of-{n}.exr"));
            (p.with_extension("png"), p)
        }
        Some(_) => {
            let out = a.out.clone().unwrap_or_default();
            (out.with_extension("png"), out.with_extension("exr"))
        }
        None => output_paths(&a.scene, a.out.as_deref()),
    };

    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut film = Film::new(w, h);
    let mut samples = partial.as_ref().map_or(0..scene.spp, |p| p.samples.clone());
    if let (Some(header), true, Some(ck)) = (&partial, a.resume, &a.checkpoint) {
        if ck.exists() {
            let old =
                read_partial(ck).with_context(|| format!("--resume: cannot read the checkpoint {}", ck.display()))?;
            check_resumable(ck, header, &old)?;
            log::info!("resuming {} from sample {} of {:?}", ck.display(), old.header.next, header.samples);
            samples.start = old.header.next;
            film = old.film;
        }
    }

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

    let total = w as u64 * h as u64 * samples.len() as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent}% {per_sec} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let settings = RenderSettings { spp: scene.spp, seed: scene.seed, pass_spp: 1 };
    let progress = |n: u64| bar.inc(n);
    let timed_out = Arc::new(AtomicBool::new(false));
    if let Some(t) = desc.render.max_time.filter(|t| *t > 0.0) {
        // A time limit stops at the end of the pass that crosses it, like Ctrl-C.
        let (cancel, timed_out) = (cancel.clone(), timed_out.clone());
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs_f32(t));
            timed_out.store(true, Ordering::SeqCst);
            cancel.store(true, Ordering::SeqCst);
        });
    }
    let mut last_checkpoint = std::time::Instant::now();
    let mut checkpoint_error = None;
    let mut after_pass = |film: &Film, next: u32| {
        let (Some(ck), Some(header)) = (&a.checkpoint, &partial) else { return };
        if next < samples.end && last_checkpoint.elapsed().as_secs_f64() < a.checkpoint_every {
            return;
        }
        let stop = if next == header.samples.end { Stop::Done } else { Stop::Interrupted };
        let p = Partial { header: PartialHeader { next, stop, ..header.clone() }, film: film.clone() };
        if let Err(e) = write_partial(ck, &p) {
            checkpoint_error.get_or_insert(e);
            cancel.store(true, Ordering::SeqCst);
        }
        last_checkpoint = std::time::Instant::now();
    };
    let start_sample = samples.start;
    let out = pool.install(|| {
        render_range(&scene, integrator.as_ref(), &settings, samples.clone(), film, &cancel, &progress, &mut after_pass)
    });
    bar.finish_and_clear();
    if let Some(e) = checkpoint_error {
        return Err(anyhow::Error::new(e).context("cannot write the checkpoint"));
    }
    let next = start_sample + out.spp;
    let timed = timed_out.load(Ordering::SeqCst) && presses.load(Ordering::SeqCst) == 0;
    let interrupted = out.cancelled && !timed;

    if let (Some(header), Some(_)) = (&partial, a.shard) {
        let stop = if !out.cancelled {
            Stop::Done
        } else if timed {
            Stop::MaxTime
        } else {
            Stop::Interrupted
        };
        let p = Partial { header: PartialHeader { next, stop, ..header.clone() }, film: out.film };
        write_partial(&exr, &p)?;
        let counts = p.film.counts();
        println!(
            "shard {}/{}: samples {}..{} of {} spp{}, {:.2} s -> {}",
            header.shard.0,
            header.shard.1,
            header.samples.start,
            next,
            header.spp,
            match stop {
                Stop::Done => String::new(),
                _ => format!(
                    " ({}; pixels have {} to {} of its {})",
                    stop.name(),
                    counts.iter().min().unwrap_or(&0),
                    counts.iter().max().unwrap_or(&0),
                    header.samples.len()
                ),
            },
            out.elapsed.as_secs_f64(),
            exr.display()
        );
        return Ok(if interrupted { 130 } else { 0 });
    }

    let img = RgbImage { width: w, height: h, pixels: out.film.image() };
    let done_spp = next - partial.as_ref().map_or(0, |p| p.samples.start);
    let rec = RenderRecord {
        spp: done_spp,
        target_spp: scene.spp,
        interrupted: out.cancelled,
        seed: scene.seed,
        integrator: &integrator_name,
        sampling: &scene.sampling(),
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
        done_spp,
        if out.cancelled { format!(" (interrupted, {} requested)", scene.spp) } else { String::new() },
        secs,
        out.stats.samples as f64 / secs / 1e6,
        out.stats.rays as f64 / secs / 1e6,
        out.stats.nonfinite,
        png.display(),
        exr.display()
    );
    Ok(if interrupted { 130 } else { 0 })
}

/// A checkpoint continues this render only if it is of the same scene,
/// settings, shard and caustic version, and every pixel has the same
/// samples (checkpoints are written at the end of passes).
fn check_resumable(path: &Path, want: &PartialHeader, old: &Partial) -> Result<()> {
    let h = &old.header;
    let what = if h.scene_hash != want.scene_hash {
        Some("the scene (its file, or a file it loads) has changed since".to_string())
    } else if h.settings != want.settings {
        Some(format!("the settings differ (checkpoint vs now: {})", settings_difference(&h.settings, &want.settings)))
    } else if h.shard != want.shard || h.samples != want.samples || h.spp != want.spp {
        Some(format!(
            "it is of shard {}/{}, this render is shard {}/{}",
            h.shard.0, h.shard.1, want.shard.0, want.shard.1
        ))
    } else if h.version != want.version {
        Some(format!("it was written by caustic {}, this is {}", h.version, want.version))
    } else if old.film.counts().iter().any(|&c| c != h.next - h.samples.start) {
        Some("its pixels have different sample counts (it is not a checkpoint of whole passes)".to_string())
    } else {
        None
    };
    match what {
        Some(w) => bail!("--resume: {} does not continue this render: {w}; delete it to start afresh", path.display()),
        None => Ok(()),
    }
}
