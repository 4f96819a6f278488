//! `caustic render --watch`: the viewer's reload loop without a window,
//! writing the outputs after each completed render.

use super::render::RenderArgs;
use super::{output_paths, registries, thread_pool, write_outputs, RenderRecord};
use anyhow::{Context, Result};
use caustic::image_io::RgbImage;
use caustic::reload::Overrides;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// `render --watch`: the viewer's reload loop without a window.
pub fn run(a: &RenderArgs, overrides: Overrides) -> Result<i32> {
    use caustic::live::{Event, Session, SessionOptions};
    let registries = Arc::new(registries(&a.plugins)?);
    if a.threads.is_some() {
        thread_pool(a.threads)?.build_global().context("cannot start the worker threads")?;
    }
    let (png, exr) = output_paths(&a.scene, a.out.as_deref());
    let quit = super::on_ctrl_c()?;
    let opts = SessionOptions { registries, overrides, watch: true, preview: false };
    let session = Session::start(Some(&a.scene), opts, Arc::new(|| {}))?;
    eprintln!("watching {}: save it, or a file it loads, to render again; Ctrl-C to stop", a.scene.display());
    let mut written = 0u64;
    let write = |snap: &caustic::live::Snapshot| -> Result<()> {
        let img = RgbImage { width: snap.width, height: snap.height, pixels: snap.pixels.to_vec() };
        let rec = RenderRecord {
            spp: snap.spp,
            target_spp: snap.target_spp,
            interrupted: !snap.done,
            seed: snap.seed,
            integrator: &snap.integrator,
            sampling: &snap.sampling,
        };
        write_outputs(&png, &exr, &img, a.exposure, &rec)
    };
    loop {
        if quit.load(Ordering::SeqCst) {
            // An interrupted render keeps what it finished.
            if let Some(snap) = session.snapshot().filter(|s| s.generation != written && s.spp > 0 && !s.preview) {
                write(&snap)?;
                println!(
                    "interrupted at {} of {} spp -> {}, {}",
                    snap.spp,
                    snap.target_spp,
                    png.display(),
                    exr.display()
                );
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
