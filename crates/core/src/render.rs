//! The render loop: passes of samples over the film until the target spp is
//! reached or the render is cancelled. Each pass is deterministic by
//! (seed, pixel, sample index); a cancelled render keeps every tile it
//! finished.

use crate::film::Film;
use crate::integrator::{Integrator, PassContext, PassStats};
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub struct RenderSettings {
    pub spp: u32,
    pub seed: u64,
    /// Samples per pixel in one pass (progress and cancellation granularity).
    pub pass_spp: u32,
}

pub struct RenderOutput {
    pub film: Film,
    /// Complete passes' samples per pixel.
    pub spp: u32,
    pub stats: PassStats,
    pub elapsed: Duration,
    pub cancelled: bool,
}

pub fn render(
    scene: &Scene,
    integrator: &dyn Integrator,
    settings: &RenderSettings,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> RenderOutput {
    let start = Instant::now();
    let mut film = Film::new(scene.camera.width, scene.camera.height);
    let mut stats = PassStats::default();
    let mut done = 0u32;
    let pass_spp = settings.pass_spp.max(1);
    while done < settings.spp && !cancel.load(Ordering::Relaxed) {
        let spp = pass_spp.min(settings.spp - done);
        let ctx = PassContext::new(done, spp, settings.seed, cancel, progress);
        let s = integrator.render_pass(scene, &mut film, &ctx);
        stats.add(&s);
        if s.cancelled {
            break;
        }
        done += spp;
    }
    RenderOutput { film, spp: done, cancelled: stats.cancelled || done < settings.spp, stats, elapsed: start.elapsed() }
}
