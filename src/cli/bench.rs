//! `caustic bench`: time against error over spp or time ladders.

use super::parse_size;
use anyhow::{bail, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchArgs {
    /// Scene files.
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    /// Integrator variants, comma-separated: path, path:light, path:bsdf, or any registered integrator's name, with parameters as NAME:KEY=VALUE:... (restir:candidates=8); NAME@SAMPLER renders with that light sampler (path@bvh).
    #[arg(long, default_value = "path,path:light,path:bsdf")]
    pub integrators: String,
    /// spp ladder, comma-separated [default: 1,2,4,...,64].
    #[arg(long)]
    pub spp: Option<String>,
    /// Time ladder in seconds, comma-separated (instead of --spp).
    #[arg(long, conflicts_with = "spp")]
    pub time: Option<String>,
    /// Reference EXR (one scene; the file must exist) [default: rendered at --reference-spp and cached in the output folder].
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of a rendered reference.
    #[arg(long)]
    pub reference_spp: Option<u32>,
    /// Image size WxH [default: the scenes'].
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Plugin library to load (repeatable): its integrators can be benched by name (`--integrators path,bdpt --plugin bdpt`).
    #[arg(long = "plugin")]
    pub plugins: Vec<PathBuf>,
}

pub fn run(a: BenchArgs) -> Result<i32> {
    use caustic::bench::harness::{run_bench, BenchScene, BenchSettings, Ladder, ProgressEvent};
    use caustic::bench::variant::Variant;
    let registries = std::sync::Arc::new(super::registries(&a.plugins)?);
    let variants = Variant::parse_list_in(&a.integrators, Some(&registries)).map_err(|e| anyhow::anyhow!(e))?;
    let ladder = match (&a.spp, &a.time) {
        (_, Some(t)) => Ladder::parse_seconds(t),
        (Some(s), None) => Ladder::parse_spp(s),
        (None, None) => Ok(Ladder::doubling(64)),
    }
    .map_err(|e| anyhow::anyhow!(e))?;
    if a.reference.is_some() && a.scenes.len() != 1 {
        bail!("--reference applies to one scene; {} were given", a.scenes.len());
    }
    let scenes = a.scenes.iter().map(|p| BenchScene { reference: a.reference.clone(), ..BenchScene::new(p) }).collect();
    let mut settings = BenchSettings::new(scenes, variants, ladder);
    settings.out_dir = a.out.clone();
    settings.size = a.size;
    if let Some(r) = a.reference_spp {
        settings.reference_spp = r;
    }
    let cancel = super::on_ctrl_c()?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{msg:30} [{elapsed_precise}] {wide_bar} {percent}% ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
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
