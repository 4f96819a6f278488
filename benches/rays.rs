//! Ray-kernel benchmark: the binary BVH ([`BinaryBvh`], the renderer's
//! tree before the wide one) against the wide BVH ([`Bvh`]), single rays
//! and 8-ray packets, on three deterministic ray sets of each mesh
//! (`caustic::bench::raybench::sets`: primary, incoherent closest hit,
//! incoherent any hit), in one run.
//!
//! ```text
//! cargo bench --bench rays [-- [MESH.obj ...] [--sphere N] [--rays N] [--reps N]
//!                              [--threads N] [--configs] [--wide-only] [--set 0|1|2] [--dump DIR]]
//! ```
//!
//! | option | default | meaning |
//! |---|---|---|
//! | `MESH.obj`, `--sphere N` | the staircase and a 10^6-triangle sphere | meshes to measure (OBJs as the scene loader reads them) |
//! | `--rays` | 10^6 | incoherent and any-hit rays (the primary set is always 1000 x 1000) |
//! | `--reps` | 5 | timed runs per measurement, after one warm-up; medians are printed |
//! | `--threads` | 2 | rayon pool tracing 1024-ray chunks |
//! | `--configs` | off | also W4 / M8 widths and the SSE2 and portable kernels |
//! | `--wide-only`, `--set` | off, all | profiling aids: only the wide tree, only one set |
//! | `--dump DIR` | off | also write each mesh and its three ray sets to `DIR` as raw f32 (`scripts/embree_rays.py` traces them with Embree through Mitsuba 3) |
//!
//! Rates are printed three ways: per wall second (median), per CPU second
//! times the thread count (what the pool would do with its cores to
//! itself: steadier on a shared machine) and per wall second of the
//! fastest run. Only ratios within one run compare.

use caustic::bench::raybench::{brute_closest, mesh, sets};
use caustic::geometry::{Aabb, BinaryBvh, Bvh, Isa, WideBvhN};
use caustic::math::{Ray, Vec3};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

const NAMES: [&str; 3] = ["primary", "incoherent closest", "incoherent any-hit"];

struct Args {
    sources: Vec<Source>,
    rays: usize,
    reps: usize,
    threads: usize,
    configs: bool,
    wide_only: bool,
    sets: [bool; 3],
    dump: Option<PathBuf>,
}

enum Source {
    Obj(PathBuf),
    Sphere(usize),
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        sources: Vec::new(),
        rays: 1_000_000,
        reps: 5,
        threads: 2,
        configs: false,
        wide_only: false,
        sets: [true; 3],
        dump: None,
    };
    let mut it = std::env::args().skip(1);
    let num = |v: Option<String>, name: &str| -> Result<usize, String> {
        v.ok_or(format!("{name} needs a value"))?.replace('_', "").parse().map_err(|e| format!("{name}: {e}"))
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            // cargo bench passes --bench to harness = false targets.
            "--bench" => {}
            "--sphere" => a.sources.push(Source::Sphere(num(it.next(), "--sphere")?)),
            "--rays" => a.rays = num(it.next(), "--rays")?,
            "--reps" => a.reps = num(it.next(), "--reps")?.max(1),
            "--threads" => a.threads = num(it.next(), "--threads")?.max(1),
            "--configs" => a.configs = true,
            "--wide-only" => a.wide_only = true,
            "--dump" => a.dump = Some(it.next().ok_or("--dump needs a directory")?.into()),
            "--set" => {
                let i = num(it.next(), "--set")?;
                a.sets = [i == 0, i == 1, i == 2];
            }
            s if !s.starts_with("--") => a.sources.push(Source::Obj(s.into())),
            s => return Err(format!("unknown option {s}")),
        }
    }
    if a.sources.is_empty() {
        let stairs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/staircase/stairscase.obj");
        if stairs.is_file() {
            a.sources.push(Source::Obj(stairs));
        } else {
            eprintln!("notice: {} not found; measuring the sphere only", stairs.display());
        }
        a.sources.push(Source::Sphere(1_000_000));
    }
    Ok(a)
}

fn load_avg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// CPU seconds used by this process so far, all threads.
fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Median wall and CPU seconds, and the fastest wall time, of `reps`
/// runs of `f` after one warm-up run.
#[derive(Clone, Copy, Debug)]
struct Timing {
    wall: f64,
    cpu: f64,
    best: f64,
}

fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
    let mut out = f();
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (t, c) = (Instant::now(), cpu_seconds());
        out = f();
        wall.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
    }
    let best = wall.iter().cloned().fold(f64::INFINITY, f64::min);
    (Timing { wall: median(wall), cpu: median(cpu), best }, out)
}

/// Millions of items per second, as (wall median, CPU x threads, fastest).
type Rate = [f64; 3];

impl Timing {
    fn rate(self, items: usize, threads: usize) -> Rate {
        let m = items as f64 / 1e6;
        [m / self.wall, m / (self.cpu / threads as f64), m / self.best]
    }
}

/// One way of tracing rays.
trait Tracer: Sync {
    fn hit(&self, r: &Ray) -> Option<f32>;
    fn occluded(&self, r: &Ray) -> bool;
    /// Hits among `rays`, traced however the tracer likes best.
    fn hits_many(&self, rays: &[Ray]) -> u64 {
        rays.iter().map(|r| self.hit(r).is_some() as u64).sum()
    }
    fn occluded_many(&self, rays: &[Ray]) -> u64 {
        rays.iter().map(|r| self.occluded(r) as u64).sum()
    }
}

impl Tracer for BinaryBvh {
    fn hit(&self, r: &Ray) -> Option<f32> {
        self.intersect(r).map(|h| h.t)
    }
    fn occluded(&self, r: &Ray) -> bool {
        BinaryBvh::occluded(self, r)
    }
}

impl<const W: usize, const M: usize> Tracer for WideBvhN<W, M> {
    fn hit(&self, r: &Ray) -> Option<f32> {
        self.intersect(r).map(|h| h.t)
    }
    fn occluded(&self, r: &Ray) -> bool {
        WideBvhN::occluded(self, r)
    }
}

/// The wide tree through its 8-ray packet path.
struct Packets<'a>(&'a Bvh);

impl Tracer for Packets<'_> {
    fn hit(&self, r: &Ray) -> Option<f32> {
        self.0.intersect(r).map(|h| h.t)
    }
    fn occluded(&self, r: &Ray) -> bool {
        self.0.occluded(r)
    }
    fn hits_many(&self, rays: &[Ray]) -> u64 {
        let mut out = vec![None; rays.len()];
        self.0.intersect_many(rays, &mut out);
        out.iter().filter(|h| h.is_some()).count() as u64
    }
    fn occluded_many(&self, rays: &[Ray]) -> u64 {
        let mut out = vec![false; rays.len()];
        self.0.occluded_many(rays, &mut out);
        out.iter().filter(|&&o| o).count() as u64
    }
}

struct Row {
    name: String,
    build: Rate,
    rates: [Rate; 3],
    hits: [u64; 3],
}

fn measure(name: String, build: Rate, t: &dyn Tracer, sets: &[Vec<Ray>; 3], a: &Args) -> Row {
    let mut row = Row { name, build, rates: [[0.0; 3]; 3], hits: [0; 3] };
    for s in (0..3).filter(|&s| a.sets[s]) {
        let rays = &sets[s];
        let trace = |f: &(dyn Fn(&[Ray]) -> u64 + Sync)| rays.par_chunks(1024).map(f).sum::<u64>();
        let (timing, hits) = if s < 2 {
            time(a.reps, || trace(&|c| t.hits_many(c)))
        } else {
            time(a.reps, || trace(&|c| t.occluded_many(c)))
        };
        row.rates[s] = timing.rate(rays.len(), a.threads);
        row.hits[s] = hits;
    }
    row
}

/// Builds a wide tree (timed), prints its shape, measures it.
fn wide_row<const W: usize, const M: usize>(
    tris: &[[Vec3; 3]],
    isa: Isa,
    sets: &[Vec<Ray>; 3],
    a: &Args,
) -> (Row, WideBvhN<W, M>) {
    let (timing, bvh) = time(a.reps, || WideBvhN::<W, M>::build(tris));
    let bvh = bvh.with_isa(isa);
    let s = bvh.stats();
    println!(
        "  wide W{W} M{M} {isa:?}: {} nodes, {} leaves, {} groups ({:.0}% full), depth {}, SAH {:.2}, {:.1} MB",
        s.nodes,
        s.leaves,
        s.groups,
        100.0 * s.fill,
        s.max_depth,
        s.sah_cost,
        bvh.memory_bytes() as f64 / 1e6
    );
    let row = measure(format!("wide W{W} M{M} {isa:?}"), timing.rate(tris.len(), a.threads), &bvh, sets, a);
    (row, bvh)
}

/// Rays whose closest-hit distance (or any-hit answer) differs between
/// two tracers, and how many of those brute force decides for `b`.
fn disagreements(a: &dyn Tracer, b: &dyn Tracer, tris: &[[Vec3; 3]], sets: &[Vec<Ray>; 3]) -> [(usize, usize); 3] {
    let mut out = [(0, 0); 3];
    for (s, o) in out.iter_mut().enumerate() {
        let differ: Vec<&Ray> = sets[s]
            .par_iter()
            .filter(|r| if s < 2 { a.hit(r) != b.hit(r) } else { a.occluded(r) != b.occluded(r) })
            .collect();
        let b_right = differ
            .par_iter()
            .filter(|r| {
                let truth = brute_closest(tris, r).map(|h| h.1);
                if s < 2 {
                    b.hit(r) == truth
                } else {
                    b.occluded(r) == truth.is_some()
                }
            })
            .count();
        *o = (differ.len(), b_right);
    }
    out
}

fn print_tables(rows: &[Row]) {
    for (title, k) in
        [("wall clock, median", 0), ("per CPU second x threads, median", 1), ("wall clock, fastest run", 2)]
    {
        println!();
        println!("rates ({title}): build Mtris/s, rays Mrays/s");
        println!("| tree | build | {} | {} | {} |", NAMES[0], NAMES[1], NAMES[2]);
        println!("|---|---|---|---|---|");
        for r in rows {
            println!(
                "| {} | {:.2} | {:.1} | {:.2} | {:.2} |",
                r.name, r.build[k], r.rates[0][k], r.rates[1][k], r.rates[2][k]
            );
        }
        let o = &rows[0];
        for n in &rows[1..] {
            println!(
                "| ratio {} / binary | {:.2} | {:.2} | {:.2} | {:.2} |",
                n.name,
                n.build[k] / o.build[k],
                n.rates[0][k] / o.rates[0][k],
                n.rates[1][k] / o.rates[1][k],
                n.rates[2][k] / o.rates[2][k]
            );
        }
    }
    println!();
    for r in rows {
        println!("hits {}: {} / {} / {}", r.name, r.hits[0], r.hits[1], r.hits[2]);
    }
}

fn run(label: &str, tris: &[[Vec3; 3]], a: &Args) {
    let bounds = tris.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p));
    let incoherent = sets::incoherent(tris, a.rays, 7);
    let any_hit = sets::any_hit(&incoherent, bounds, 11);
    let rays = [sets::primary(bounds), incoherent, any_hit];
    if let Some(dir) = &a.dump {
        match dump(dir, label, tris, &rays) {
            Ok(stem) => println!("wrote {stem}.tris.f32 and {stem}.{{0,1,2}}.rays.f32"),
            Err(e) => {
                eprintln!("rays: --dump {}: {e}", dir.display());
                std::process::exit(1);
            }
        }
    }
    println!();
    println!(
        "mesh: {label}: {} triangles; rays: {} primary, {} incoherent; {} threads, median of {}; load average {}",
        tris.len(),
        rays[0].len(),
        rays[1].len(),
        a.threads,
        a.reps,
        load_avg()
    );
    if a.wide_only {
        let (r, wide) = wide_row::<8, 4>(tris, Isa::detect(), &rays, a);
        let p = measure("packets".into(), r.build, &Packets(&wide), &rays, a);
        print_tables(&[r, p]);
        return;
    }
    let (timing, old) = time(a.reps, || BinaryBvh::build(tris));
    let s = old.stats();
    println!("  binary: {} nodes, {} leaves, depth {}, SAH {:.2}", s.nodes, s.leaves, s.max_depth, s.sah_cost);
    let mut rows = vec![measure("binary".into(), timing.rate(tris.len(), a.threads), &old, &rays, a)];
    let (row, wide) = wide_row::<8, 4>(tris, Isa::detect(), &rays, a);
    let packets = measure(format!("{} 8-ray packets", row.name), row.build, &Packets(&wide), &rays, a);
    rows.extend([row, packets]);
    if a.configs {
        for isa in Isa::available().into_iter().skip(1) {
            rows.push(wide_row::<8, 4>(tris, isa, &rays, a).0);
        }
        rows.push(wide_row::<4, 4>(tris, Isa::detect(), &rays, a).0);
        rows.push(wide_row::<8, 8>(tris, Isa::detect(), &rays, a).0);
        rows.push(wide_row::<4, 8>(tris, Isa::detect(), &rays, a).0);
    }
    print_tables(&rows);
    let bad = disagreements(&old, &wide, tris, &rays);
    println!(
        "rays where binary and wide disagree (closest t, any-hit answer), and of those where brute force agrees with wide: {} ({}) / {} ({}) / {} ({})",
        bad[0].0, bad[0].1, bad[1].0, bad[1].1, bad[2].0, bad[2].1
    );
    println!("load average at end: {}", load_avg());
}

/// Writes `tris` (9 f32 each) and each ray set (7 f32 each: origin,
/// direction, t_max; an infinite t_max as f32::MAX) as little-endian raw
/// f32 under `dir`, named after the mesh; returns the files' common stem.
fn dump(dir: &Path, label: &str, tris: &[[Vec3; 3]], rays: &[Vec<Ray>; 3]) -> std::io::Result<String> {
    std::fs::create_dir_all(dir)?;
    let name: String = Path::new(label)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join("_");
    let stem = dir.join(name);
    let write = |path: PathBuf, floats: &mut dyn Iterator<Item = f32>| {
        let bytes: Vec<u8> = floats.flat_map(f32::to_le_bytes).collect();
        std::fs::write(path, bytes)
    };
    write(stem.with_extension("tris.f32"), &mut tris.iter().flatten().flat_map(|v| v.to_array()))?;
    for (i, set) in rays.iter().enumerate() {
        let mut floats = set.iter().flat_map(|r| {
            let (o, d) = (r.o.to_array(), r.d.to_array());
            [o[0], o[1], o[2], d[0], d[1], d[2], r.t_max.min(f32::MAX)]
        });
        write(stem.with_extension(format!("{i}.rays.f32")), &mut floats)?;
    }
    Ok(stem.display().to_string())
}

fn main() {
    let args = parse().unwrap_or_else(|e| {
        eprintln!("rays: {e}");
        std::process::exit(2);
    });
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().expect("rayon pool");
    for source in &args.sources {
        let (label, tris) = match source {
            Source::Obj(p) => (p.display().to_string(), mesh::obj_triangles(p).unwrap_or_else(|e| panic!("{e}"))),
            Source::Sphere(n) => (format!("displaced sphere ({n} requested)"), mesh::Mesh::displaced_sphere(*n).soup()),
        };
        pool.install(|| run(&label, &tris, &args));
    }
}
