//! Core performance benchmarks: BVH build, ray-traversal throughput and
//! end-to-end path-tracing throughput, on the shared homework scenes.
//!
//! Run with `cargo bench --bench core`. Scenes are read from
//! `../shared/datasets` (relative to the crate root); when it is absent the
//! benches that need it print a notice and are skipped.
//!
//! Groups:
//! - `bvh_build`: `Bvh::build` on the staircase mesh, in triangles/s, with the
//!   default rayon pool and on a 1-thread pool.
//! - `traversal`: single-threaded `Bvh::intersect` / `Bvh::occluded` over a
//!   fixed batch of rays generated once outside the timed loop, in rays/s:
//!   `closest_hit/camera` (coherent primary rays over the film),
//!   `any_hit/shadow` (from the primary hit points toward random points in
//!   the scene bounds, `t_max` = the distance), `closest_hit/diffuse` and
//!   `any_hit/diffuse` (cosine-distributed directions from the hit points,
//!   the incoherent rays a path tracer mostly traces).
//! - `render`: `render::render` with the default `PathIntegrator` on the
//!   Cornell box at 64x64, 1 spp, seed 0, in samples/s (camera samples, not
//!   rays), on the default rayon pool.
//! - `sampler`: the draws of one path sample (the film position, then per
//!   bounce the light sample, whose first number also chooses the light,
//!   the lobe, the BSDF sample and the roulette, at their
//!   `sampler::layout` dimensions, as `path` makes them) for 5
//!   bounces, `sobol` against `independent`, in samples/s on one thread.
//! - `light_sampler`: next-event estimation's choice of a light at the
//!   first hits of a grid of camera rays, taken in random order, one
//!   thread, in choices/s:
//!   `choose` with `bvh` (its AVX2 entry points where the CPU has them, and
//!   the baseline x86-64 ones), `pmf` with `bvh` for the light chosen, and
//!   `choose` with `power` (a binary search: the baseline), on
//!   `scenes/many-lights.ron` (6,048 emissive triangles) and `veach-mis`.

use caustic::geometry::Bvh;
use caustic::integrator::PathIntegrator;
use caustic::light_sampler::{LightSampler, LightSamplerKind};
use caustic::math::{offset_ray_origin, warp, Frame, Pcg32, Ray, Vec3};
use caustic::render::{render, RenderSettings};
use caustic::sampler::layout::{bounce, Slot};
use caustic::sampler::Sampler;
use caustic::scene::{build_scene, load_scene, obj::load_obj, read_desc, Scene};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Rays per traversal batch.
const BATCH: usize = 100_000;
/// End-to-end render size.
const RENDER_SIZE: u32 = 64;

fn datasets() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("notice: {} not found; skipping the scene benchmarks", dir.display());
        None
    }
}

fn require(path: PathBuf) -> Option<PathBuf> {
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("notice: {} not found; skipping its benchmarks", path.display());
        None
    }
}

fn bench_bvh_build(c: &mut Criterion) {
    let Some(obj) = datasets().and_then(|d| require(d.join("staircase/stairscase.obj"))) else { return };
    let mesh = match load_obj(&obj) {
        Ok((m, _)) => m,
        Err(e) => {
            eprintln!("notice: cannot load {}: {e}; skipping bvh_build", obj.display());
            return;
        }
    };
    eprintln!(
        "bvh_build: staircase, {} triangles ({} degenerate and {} non-finite dropped), {} rayon threads",
        mesh.tris.len(),
        mesh.dropped_degenerate,
        mesh.dropped_non_finite,
        rayon::current_num_threads()
    );
    let tris = mesh.tris;

    let mut g = c.benchmark_group("bvh_build");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(tris.len() as u64));
    g.bench_function(BenchmarkId::new("staircase", "pool"), |b| b.iter(|| Bvh::build(black_box(&tris))));
    match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => {
            g.bench_function(BenchmarkId::new("staircase", "1thread"), |b| {
                b.iter(|| pool.install(|| Bvh::build(black_box(&tris))))
            });
        }
        Err(e) => eprintln!("notice: cannot make a 1-thread pool ({e}); skipping bvh_build/staircase/1thread"),
    }
    g.finish();
}

/// The side of the geometric normal the ray `d` arrived from.
fn facing(ng: Vec3, d: Vec3) -> Vec3 {
    if ng.dot(d) < 0.0 {
        ng
    } else {
        -ng
    }
}

struct Batches {
    camera: Vec<Ray>,
    shadow: Vec<Ray>,
    diffuse: Vec<Ray>,
    /// Fraction of camera rays that hit.
    camera_hit_rate: f64,
}

fn make_batches(scene: &Scene) -> Option<Batches> {
    let cam = &scene.camera;
    // A grid of about BATCH rays over the film with the film's aspect ratio.
    let aspect = cam.width as f64 / cam.height as f64;
    let ny = ((BATCH as f64 / aspect).sqrt().round() as usize).max(1);
    let nx = BATCH.div_ceil(ny);
    let mut camera = Vec::with_capacity(BATCH);
    'grid: for j in 0..ny {
        for i in 0..nx {
            if camera.len() == BATCH {
                break 'grid;
            }
            let x = (i as f32 + 0.5) / nx as f32 * cam.width as f32;
            let y = (j as f32 + 0.5) / ny as f32 * cam.height as f32;
            camera.push(cam.generate_ray(x, y));
        }
    }

    // Hit points of the camera rays (origin offset to the side the ray came
    // from, and the facing normal).
    let hits: Vec<(Vec3, Vec3, Vec3)> =
        camera.iter().filter_map(|r| scene.intersect(r).map(|h| (h.p, h.p_err, facing(h.ng, r.d)))).collect();
    if hits.is_empty() {
        eprintln!("notice: no camera ray hits the scene; skipping the secondary-ray batches");
        return None;
    }
    let camera_hit_rate = hits.len() as f64 / camera.len() as f64;

    let bounds = scene.bvh().bounds();
    let extent = bounds.extent();
    let mut rng = Pcg32::new(0x5eed, 1);
    let mut shadow = Vec::with_capacity(BATCH);
    let mut diffuse = Vec::with_capacity(BATCH);
    for k in 0..BATCH {
        let (p, p_err, n) = hits[k % hits.len()];
        // Shadow ray: toward a random point inside the scene bounds.
        let target = bounds.min + extent * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let to = target - p;
        let o = offset_ray_origin(p, p_err, if to.dot(n) >= 0.0 { n } else { -n });
        let v = target - o;
        let dist = v.length();
        if dist > 0.0 {
            shadow.push(Ray { o, d: v / dist, t_max: dist });
        }
        // Diffuse bounce: cosine-weighted about the facing normal.
        let [u1, u2] = rng.next_2d();
        let d = Frame::from_z(n).to_world(warp::cosine_hemisphere(u1, u2)).normalize();
        diffuse.push(Ray::new(offset_ray_origin(p, p_err, n), d));
    }
    Some(Batches { camera, shadow, diffuse, camera_hit_rate })
}

fn closest_hits(bvh: &Bvh, rays: &[Ray]) -> usize {
    rays.iter().filter(|r| bvh.intersect(black_box(r)).is_some()).count()
}

fn any_hits(bvh: &Bvh, rays: &[Ray]) -> usize {
    rays.iter().filter(|r| bvh.occluded(black_box(r))).count()
}

fn bench_traversal(c: &mut Criterion) {
    let Some(xml) = datasets().and_then(|d| require(d.join("staircase/staircase.xml"))) else { return };
    let scene = match load_scene(&xml) {
        Ok((s, _warnings)) => s,
        Err(e) => {
            eprintln!("notice: cannot load {}: {e}; skipping traversal", xml.display());
            return;
        }
    };
    let Some(b) = make_batches(&scene) else { return };
    let bvh = scene.bvh();
    eprintln!(
        "traversal: staircase, {} triangles; camera {} rays ({:.1}% hit), shadow {} rays ({:.1}% occluded), diffuse {} rays ({:.1}% hit)",
        bvh.len(),
        b.camera.len(),
        100.0 * b.camera_hit_rate,
        b.shadow.len(),
        100.0 * any_hits(bvh, &b.shadow) as f64 / b.shadow.len() as f64,
        b.diffuse.len(),
        100.0 * closest_hits(bvh, &b.diffuse) as f64 / b.diffuse.len() as f64,
    );

    let mut g = c.benchmark_group("traversal");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    let mut run = |name: &str, kind: &str, rays: &[Ray], f: fn(&Bvh, &[Ray]) -> usize| {
        g.throughput(Throughput::Elements(rays.len() as u64));
        g.bench_function(BenchmarkId::new(name, kind), |bch| bch.iter(|| f(bvh, rays)));
    };
    run("closest_hit", "camera", &b.camera, closest_hits);
    run("any_hit", "shadow", &b.shadow, any_hits);
    run("closest_hit", "diffuse", &b.diffuse, closest_hits);
    run("any_hit", "diffuse", &b.diffuse, any_hits);
    g.finish();
}

fn bench_render(c: &mut Criterion) {
    let Some(xml) = datasets().and_then(|d| require(d.join("cornell-box-cg21/cornell-box.xml"))) else { return };
    let scene = match read_desc(&xml).and_then(|mut desc| {
        desc.camera.width = RENDER_SIZE;
        desc.camera.height = RENDER_SIZE;
        build_scene(&desc)
    }) {
        Ok((s, _warnings)) => s,
        Err(e) => {
            eprintln!("notice: cannot load {}: {e}; skipping render", xml.display());
            return;
        }
    };
    let integrator = PathIntegrator::default();
    let settings = RenderSettings { spp: 1, seed: 0, pass_spp: 1 };
    let cancel = AtomicBool::new(false);
    let samples = (scene.camera.width * scene.camera.height * settings.spp) as u64;
    let probe = render(&scene, &integrator, &settings, &cancel, &|_| {});
    eprintln!(
        "render: cornell-box {}x{} @ {} spp, path max_depth {}, {} rayon threads; {} samples, {} rays per render",
        scene.camera.width,
        scene.camera.height,
        settings.spp,
        integrator.max_depth,
        rayon::current_num_threads(),
        probe.stats.samples,
        probe.stats.rays,
    );

    let mut g = c.benchmark_group("render");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(samples));
    g.bench_function(BenchmarkId::new("path", format!("cornell-box-{RENDER_SIZE}x{RENDER_SIZE}-1spp")), |b| {
        b.iter(|| render(&scene, &integrator, &settings, &cancel, &|_| {}))
    });
    g.finish();
}

/// Bounces per sample in the `sampler` group.
const SAMPLER_BOUNCES: u32 = 5;
/// Samples per iteration of the `sampler` group (a 64x64 film at 1 spp).
const SAMPLER_SAMPLES: u32 = 64 * 64;

/// The draws one path sample makes, summed so nothing is optimised away.
fn path_draws(s: &mut Sampler, pixel: [u32; 2], index: u32) -> f32 {
    s.start_pixel_sample(pixel, index);
    let [a, b] = s.pixel_2d();
    let mut sum = a + b;
    for depth in 0..SAMPLER_BOUNCES {
        s.set_dimension(bounce(depth, Slot::Light));
        let [x, y] = s.next_2d();
        s.set_dimension(bounce(depth, Slot::Lobe));
        sum += x + y + s.next_1d();
        let [x, y] = s.next_2d();
        s.set_dimension(bounce(depth, Slot::Roulette));
        sum += x + y + s.next_1d();
    }
    sum
}

fn bench_sampler(c: &mut Criterion) {
    let mut g = c.benchmark_group("sampler");
    g.sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(SAMPLER_SAMPLES as u64));
    for (name, sampler) in [("sobol", Sampler::sobol(7, 1024)), ("independent", Sampler::independent(7))] {
        g.bench_function(BenchmarkId::new("path_draws", name), |b| {
            let mut s = sampler.clone();
            let mut index = 0u32;
            b.iter(|| {
                index = index.wrapping_add(1);
                let mut sum = 0.0;
                for i in 0..SAMPLER_SAMPLES {
                    sum += path_draws(&mut s, [i % 64, i / 64], index);
                }
                black_box(sum)
            })
        });
    }
    g.finish();
}

/// Shading points per iteration of the `light_sampler` group.
const LIGHT_POINTS: usize = 4096;

fn bench_light_sampler(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut scenes = vec![("many-lights", root.join("scenes/many-lights.ron"))];
    if let Some(veach) = datasets().and_then(|d| require(d.join("veach-mis/veach-mis.xml"))) {
        scenes.push(("veach-mis", veach));
    }
    let mut g = c.benchmark_group("light_sampler");
    g.sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(LIGHT_POINTS as u64));
    for (name, path) in scenes {
        let scene = match load_scene(&path) {
            Ok((s, _)) => s,
            Err(e) => {
                eprintln!("notice: cannot load {}: {e}; skipping its light samplers", path.display());
                continue;
            }
        };
        let cam = &scene.camera;
        let side = (LIGHT_POINTS as f32).sqrt() as u32;
        let mut points = Vec::with_capacity(LIGHT_POINTS);
        let mut rng = Pcg32::new(0x11647, 3);
        for k in 0.. {
            if points.len() == LIGHT_POINTS || k == 16 * LIGHT_POINTS {
                break;
            }
            let (i, j) = (k as u32 % side, k as u32 / side % side);
            let r = cam.generate_ray(
                (i as f32 + rng.next_f32()) / side as f32 * cam.width as f32,
                (j as f32 + rng.next_f32()) / side as f32 * cam.height as f32,
            );
            if let Some(h) = scene.intersect(&r) {
                points.push((h.p, facing(h.ns, r.d), rng.next_f32()));
            }
        }
        if points.is_empty() {
            eprintln!("notice: no camera ray hits {name}; skipping its light samplers");
            continue;
        }
        // In random order: a path tracer's shading points follow one
        // another across the scene, not along the film.
        for i in (1..points.len()).rev() {
            points.swap(i, rng.next_u32() as usize % (i + 1));
        }
        let choose = |s: &LightSampler| {
            let mut sum = 0.0;
            for &(p, n, u) in &points {
                if let Some((light, pmf, _)) = s.choose(p, n, u) {
                    sum += pmf + light as f32;
                }
            }
            sum
        };
        let bvh = LightSampler::build(LightSamplerKind::Bvh, &scene.lights, &scene.sphere);
        let LightSampler::Bvh(tree) = &bvh else { unreachable!() };
        let baseline = LightSampler::Bvh(tree.clone().without_avx());
        let power = LightSampler::build(LightSamplerKind::Power, &scene.lights, &scene.sphere);
        eprintln!("light_sampler: {name}: {} points, {}", points.len(), bvh.describe());
        g.bench_function(BenchmarkId::new(format!("{name}/choose"), "bvh"), |b| b.iter(|| black_box(choose(&bvh))));
        g.bench_function(BenchmarkId::new(format!("{name}/choose"), "bvh-baseline-x86-64"), |b| {
            b.iter(|| black_box(choose(&baseline)))
        });
        let chosen: Vec<(Vec3, Vec3, usize)> =
            points.iter().filter_map(|&(p, n, u)| bvh.sample(p, n, u).map(|(l, _)| (p, n, l))).collect();
        g.bench_function(BenchmarkId::new(format!("{name}/pmf"), "bvh"), |b| {
            b.iter(|| black_box(chosen.iter().map(|&(p, n, l)| bvh.pmf(p, n, l)).sum::<f32>()))
        });
        g.bench_function(BenchmarkId::new(format!("{name}/choose"), "power"), |b| b.iter(|| black_box(choose(&power))));
    }
    g.finish();
}

criterion_group!(benches, bench_bvh_build, bench_traversal, bench_render, bench_sampler, bench_light_sampler);
criterion_main!(benches);
