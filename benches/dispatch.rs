//! What a plugin BxDF costs: samples/s of the path tracer on the Cornell box
//! (64x64, 1 spp per iteration, seed 0, the default `PathIntegrator`, via
//! `render::render`) with
//! - `builtin`: the MTL's Lambertian materials as they are (`Material::Diffuse`,
//!   enum dispatch), and
//! - `plugin_dyn`: every one of them replaced by the same Lambert BxDF as a
//!   plugin material (`Material::Plugin(ConstantModel(DiffuseBxdf))`: one
//!   virtual call and one `catch_unwind` frame per `f` / `sample_f` / `pdf` /
//!   `flags`), in-process, no shared library needed.
//!
//! The two render the same image bit for bit (checked before timing), so
//! the difference is dispatch alone. Besides criterion's two timings, the
//! bench prints `plugin_dyn / builtin` samples/s as the median ratio of
//! interleaved runs, so drift of the machine cancels.
//!
//! Run with `cargo bench --bench dispatch`.

use caustic::bxdf::{ConstantModel, DiffuseBxdf, Material};
use caustic::integrator::PathIntegrator;
use caustic::render::{render, RenderSettings};
use caustic::scene::{build_scene, read_desc, Scene};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

const SIZE: u32 = 64;
/// Interleaved (builtin, plugin) pairs for the printed ratio.
const RATIO_PAIRS: usize = 31;
/// Renders per timed run of the ratio, so that one run takes ~50 ms.
const RENDERS_PER_RUN: usize = 8;

/// The Cornell box twice: as read, and with its Lambertian materials as
/// plugin materials. `None` (with a notice) when the scene cannot be read.
fn scenes() -> Option<(Scene, Scene, usize)> {
    let xml = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/cornell-box/cornell-box.xml");
    let build = || -> caustic::Result<Scene> {
        let mut desc = read_desc(&xml)?;
        desc.camera.width = SIZE;
        desc.camera.height = SIZE;
        Ok(build_scene(&desc)?.0)
    };
    let (builtin, mut plugin) = match (build(), build()) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("notice: cannot load {}: {e}; skipping the dispatch bench", xml.display());
            return None;
        }
    };
    let mut replaced = 0;
    for m in plugin.materials.iter_mut() {
        if let Some(r) = match m {
            Material::Diffuse(d) => d.reflectance.as_const(),
            _ => None,
        } {
            *m = Material::Plugin(Arc::new(ConstantModel(DiffuseBxdf { r })));
            replaced += 1;
        }
    }
    Some((builtin, plugin, replaced))
}

fn bench_dispatch(c: &mut Criterion) {
    let Some((builtin, plugin, replaced)) = scenes() else { return };
    let integrator = PathIntegrator::default();
    let settings = RenderSettings { spp: 1, seed: 0, pass_spp: 1 };
    let cancel = AtomicBool::new(false);
    let run = |scene: &Scene| render(scene, &integrator, &settings, &cancel, &|_| {});

    let (a, b) = (run(&builtin), run(&plugin));
    assert!(a.film.image() == b.film.image(), "the plugin Lambert must render exactly what the built-in renders");
    let samples = (SIZE * SIZE * settings.spp) as u64;
    eprintln!(
        "dispatch: cornell-box {SIZE}x{SIZE} @ 1 spp, {replaced} of {} materials as plugin materials, {} rays per render, \
         {} rayon threads",
        plugin.materials.len(),
        a.stats.rays,
        rayon::current_num_threads()
    );

    let mut g = c.benchmark_group("dispatch");
    g.sample_size(30).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(samples));
    let id = format!("cornell-box-{SIZE}x{SIZE}-1spp");
    g.bench_function(BenchmarkId::new("builtin", &id), |bch| bch.iter(|| run(&builtin)));
    g.bench_function(BenchmarkId::new("plugin_dyn", &id), |bch| bch.iter(|| run(&plugin)));
    g.finish();

    let time = |scene: &Scene| {
        let t = Instant::now();
        for _ in 0..RENDERS_PER_RUN {
            std::hint::black_box(run(scene));
        }
        t.elapsed().as_secs_f64()
    };
    // samples/s ratio = time(builtin) / time(plugin), per interleaved pair.
    let mut ratios: Vec<f64> = (0..RATIO_PAIRS).map(|_| time(&builtin) / time(&plugin)).collect();
    ratios.sort_by(f64::total_cmp);
    let (q1, median, q3) = (ratios[RATIO_PAIRS / 4], ratios[RATIO_PAIRS / 2], ratios[3 * RATIO_PAIRS / 4]);
    eprintln!(
        "dispatch: samples/s plugin_dyn / builtin = {median:.3} (median of {RATIO_PAIRS} interleaved pairs; \
         quartiles {q1:.3} .. {q3:.3})"
    );
}

criterion_group!(benches, bench_dispatch);
criterion_main!(benches);
