//! The render loop: passes of samples over the film until the target spp is
//! reached or the render is cancelled. Each pass is deterministic by
//! (seed, pixel, sample index); a cancelled render keeps every tile it
//! finished. A render may cover any range of sample indices and start
//! from a film holding others ([`render_range`]: shards, resumed renders).

use crate::film::Film;
use crate::integrator::{Integrator, PassContext, PassStats};
use crate::scene::Scene;
use std::ops::Range;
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
    let film = Film::new(scene.camera.width, scene.camera.height);
    render_range(scene, integrator, settings, 0..settings.spp, film, cancel, progress, &mut |_, _| {})
}

/// Renders sample indices `samples` of every pixel into `film`, which may
/// hold other samples already (a resumed render: the film sums are exact,
/// so the result is the film of all of them whatever the order). Passes
/// of `settings.pass_spp` run from `samples.start`; after each complete
/// one, `after_pass` sees the film and the next sample index (a
/// checkpoint). The output's `spp` counts the samples of `samples` that
/// every pixel got.
#[allow(clippy::too_many_arguments)]
pub fn render_range(
    scene: &Scene,
    integrator: &dyn Integrator,
    settings: &RenderSettings,
    samples: Range<u32>,
    mut film: Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
    after_pass: &mut dyn FnMut(&Film, u32),
) -> RenderOutput {
    let start = Instant::now();
    let mut stats = PassStats::default();
    let mut next = samples.start;
    let pass_spp = settings.pass_spp.max(1);
    while next < samples.end && !cancel.load(Ordering::Relaxed) {
        let spp = pass_spp.min(samples.end - next);
        let ctx = PassContext::new(next, spp, settings.seed, cancel, progress);
        let s = integrator.render_pass(scene, &mut film, &ctx);
        stats.add(&s);
        if s.cancelled {
            break;
        }
        next += spp;
        after_pass(&film, next);
    }
    let done = next - samples.start;
    RenderOutput { film, spp: done, cancelled: stats.cancelled || next < samples.end, stats, elapsed: start.elapsed() }
}
