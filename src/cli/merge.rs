//! `caustic merge`: the partial EXRs of `render --shard` into one image.

use super::{output_paths, write_outputs, RenderRecord};
use anyhow::{Context, Result};
use caustic::image_io::RgbImage;
use caustic::scene::partial::{merge, read_partial_info};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct MergeArgs {
    /// The shards' partial EXRs (`render --shard I/N` outputs, or
    /// checkpoints), in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output image; the PNG and the EXR are both written, side by side.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Merge what is there even if shards are missing or unfinished (each
    /// pixel the mean of the samples it got).
    #[arg(long)]
    pub partial: bool,
    /// Exposure of the PNG in stops (the EXR is always linear).
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
}

pub fn run(a: MergeArgs) -> Result<i32> {
    let start = std::time::Instant::now();
    let settings = read_partial_info(&a.parts[0]).map(|i| i.header.settings).unwrap_or_default();
    let m = merge(&a.parts, a.partial).context("cannot merge")?;
    let (w, h) = (m.film.width, m.film.height);
    let img = RgbImage { width: w, height: h, pixels: m.film.image() };
    let (png, exr) = output_paths(&a.out, Some(&a.out));
    let record = format!("merged from {} of {} shards; {settings}", m.shards.0, m.shards.1);
    let rec = RenderRecord {
        spp: m.spp.0,
        target_spp: m.target_spp,
        interrupted: m.spp.0 < m.target_spp,
        seed: m.seed,
        integrator: &record,
        sampling: "",
    };
    write_outputs(&png, &exr, &img, a.exposure, &rec)?;
    let spp = if m.spp.0 == m.spp.1 {
        format!("{} spp", m.spp.0)
    } else {
        format!("{} to {} spp per pixel", m.spp.0, m.spp.1)
    };
    let timed = if m.timed_out.is_empty() {
        String::new()
    } else {
        format!(", shards {:?} stopped at their time limit", m.timed_out)
    };
    println!(
        "{w}x{h}, {} of {} shards, {spp} of {}{timed}, merged in {:.2} s -> {}, {}",
        m.shards.0,
        m.shards.1,
        m.target_spp,
        start.elapsed().as_secs_f64(),
        png.display(),
        exr.display()
    );
    Ok(0)
}
