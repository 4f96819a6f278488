//! Mutation fuzzing of every reader (`caustic fuzz`, and a short run in
//! the tests): seed files of each format (the repository's scenes, the
//! course datasets and Mitsuba references where present, small generated
//! images) are mutated (bit flips, interesting bytes and tokens, deleted,
//! duplicated and truncated ranges), written to a temporary folder under
//! the seed's name and read by the reader a user's file goes through. A
//! reader may reject an input; it must not panic, and no input may take
//! more than [`SLOW`]. An input's time is the smaller of its wall time and
//! the process's CPU time over the read ([`Stopwatch`]): a campaign niced
//! beside other work is starved for seconds at a time, and a reader that
//! waited for the scheduler is not a slow one (a campaign beside benchmark
//! runs kept six JPEGs as slow that decode in 0.01 s of CPU); a reader that
//! loops burns CPU and is caught either way.
//!
//! No nightly compiler is needed (cargo-fuzz's libFuzzer is not
//! coverage-blind, but needs one, and none is installed here): this is a
//! seeded mutation loop, deterministic for a seed, so a failure found once
//! is found again. Inputs that failed are written to the report's folder;
//! the ones worth keeping become files in `tests/fuzz/` that the tests read
//! every run.

use crate::stress::files::TempDir;
use caustic_core::math::Pcg32;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An input slower than this is a failure.
pub const SLOW: Duration = Duration::from_secs(1);

/// Times a read: the smaller of wall time and this process's CPU time
/// (every thread's: decoders may use several), see the module doc.
pub struct Stopwatch {
    wall: Instant,
    cpu: Option<Duration>,
}

impl Stopwatch {
    pub fn start() -> Stopwatch {
        Stopwatch { wall: Instant::now(), cpu: process_cpu_time() }
    }

    pub fn elapsed(&self) -> Duration {
        let cpu = self.cpu.zip(process_cpu_time()).map(|(a, b)| b.saturating_sub(a));
        read_time(self.wall.elapsed(), cpu)
    }
}

/// A read's time from its wall time and (where known) the CPU time spent
/// over it.
fn read_time(wall: Duration, cpu: Option<Duration>) -> Duration {
    cpu.map_or(wall, |c| wall.min(c))
}

/// CPU time of this process so far (`None` where it cannot be read).
#[cfg(unix)]
fn process_cpu_time() -> Option<Duration> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime only writes the timespec it is given.
    let ok = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0;
    ok.then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
}

#[cfg(not(unix))]
fn process_cpu_time() -> Option<Duration> {
    None
}

/// The readers fuzzed, by the kind of file they read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reader {
    /// Scene files through `read_desc` (course XML, our XML, RON, Mitsuba
    /// XML: the reader picks by extension and content).
    Scene,
    /// OBJ meshes (with their MTL) through `load_obj`.
    Obj,
    /// MTL libraries through `load_mtllibs`.
    Mtl,
    /// Images (PNG, JPEG, EXR, HDR) through the texture loader.
    Image,
    /// Mitsuba's mesh files: PLY (ASCII and binary) and `.serialized`.
    Mesh,
}

impl Reader {
    pub const ALL: [Reader; 5] = [Reader::Scene, Reader::Obj, Reader::Mtl, Reader::Image, Reader::Mesh];

    pub fn name(self) -> &'static str {
        match self {
            Reader::Scene => "scene",
            Reader::Obj => "obj",
            Reader::Mtl => "mtl",
            Reader::Image => "image",
            Reader::Mesh => "mesh",
        }
    }

    /// Reads `path` as this reader does; `Err` is a rejection.
    fn read(self, path: &Path) -> Result<(), String> {
        let r = match self {
            Reader::Scene => caustic_scene::read_desc(path).map(drop),
            Reader::Obj => caustic_scene::obj::load_obj(path).map(drop),
            Reader::Mtl => {
                let lib = caustic_scene::obj::load_mtllibs(&[path.to_path_buf()], path.parent().unwrap_or(path));
                return lib.error.map_or(Ok(()), Err);
            }
            Reader::Image => caustic_scene::images::load_image(path, caustic_core::texture::Encoding::Srgb).map(drop),
            Reader::Mesh if path.extension().is_some_and(|e| e == "ply") => {
                caustic_scene::mitsuba::ply::load_ply(path, false).map(drop)
            }
            Reader::Mesh => caustic_scene::mitsuba::serialized::load_serialized(path, 0, false).map(drop),
        };
        r.map_err(|e| e.to_string())
    }
}

/// One seed: a file name (its extension picks the format) and its bytes.
#[derive(Clone, Debug)]
pub struct Seed {
    pub name: String,
    pub bytes: Vec<u8>,
}

/// What a run found.
#[derive(Debug, Default)]
pub struct FuzzReport {
    pub inputs: u64,
    pub rejected: u64,
    /// (file name, what happened) per failing input; its bytes are in
    /// `kept` when a folder was given.
    pub failures: Vec<(String, String)>,
    pub slowest: Duration,
    pub elapsed: Duration,
    /// The process's peak resident set during the run, KiB (0 without
    /// /proc).
    pub peak_rss_kib: u64,
}

/// A reader's run may not need more memory than this.
pub const MAX_RSS_KIB: u64 = 1 << 20;

impl FuzzReport {
    pub fn passed(&self) -> bool {
        self.failures.is_empty() && self.peak_rss_kib <= MAX_RSS_KIB
    }
}

/// The peak resident set of this process since it started or since the
/// last reset, KiB.
pub fn peak_rss_kib() -> u64 {
    crate::memory::status_kib("self", "VmHWM")
}

/// The seeds of `reader`: files of the repository (`root`) and, where
/// given and present, of the course datasets and the reference scenes.
pub fn seeds(reader: Reader, root: &Path, shared: Option<&Path>) -> Vec<Seed> {
    let mut files: Vec<PathBuf> = Vec::new();
    let mut dirs = vec![root.join("datasets/cornell-box"), root.join("scenes"), root.join("tests/scenes")];
    if let Some(s) = shared {
        for sub in ["datasets", "references"] {
            if let Ok(rd) = std::fs::read_dir(s.join(sub)) {
                dirs.extend(rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()));
            }
        }
    }
    let wanted: &[&str] = match reader {
        Reader::Scene => &["xml", "ron"],
        Reader::Obj => &["obj"],
        Reader::Mtl => &["mtl"],
        Reader::Image => &["png", "jpg", "jpeg", "exr", "hdr"],
        Reader::Mesh => &["ply", "serialized"],
    };
    for d in dirs {
        let mut found: Vec<PathBuf> = walk(&d, 2)
            .into_iter()
            .filter(|p| {
                p.extension().and_then(|e| e.to_str()).is_some_and(|e| wanted.contains(&e.to_lowercase().as_str()))
            })
            // Large files make slow seeds: mutations of a 40 MB mesh test
            // the same code as those of a small one.
            .filter(|p| std::fs::metadata(p).is_ok_and(|m| m.len() <= 256 << 10))
            .collect();
        found.sort();
        files.extend(found);
    }
    let mut v: Vec<Seed> = files
        .iter()
        .filter_map(|p| {
            Some(Seed { name: p.file_name()?.to_string_lossy().into_owned(), bytes: std::fs::read(p).ok()? })
        })
        .collect();
    if reader == Reader::Image {
        v.extend(generated_images());
    }
    if reader == Reader::Mesh {
        v.extend(generated_plys());
    }
    v
}

fn walk(dir: &Path, depth: u32) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out = Vec::new();
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            if depth > 0 {
                out.extend(walk(&p, depth - 1));
            }
        } else {
            out.push(p);
        }
    }
    out
}

/// Small images of every format the texture loader reads.
/// A square with normals and UVs as ASCII and binary PLY (the shared
/// references hold `.serialized` meshes only).
fn generated_plys() -> Vec<Seed> {
    let header = |format: &str| {
        format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n\
             element face 2\nproperty list uchar int vertex_indices\nend_header\n"
        )
    };
    let verts: [[f32; 8]; 4] = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0],
    ];
    let faces: [[i32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
    let mut ascii = header("ascii");
    for v in &verts {
        ascii += &(v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" ") + "\n");
    }
    for f in &faces {
        ascii += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    let mut binary = header("binary_little_endian").into_bytes();
    for v in &verts {
        binary.extend(v.iter().flat_map(|x| x.to_le_bytes()));
    }
    for f in &faces {
        binary.push(3);
        binary.extend(f.iter().flat_map(|i| i.to_le_bytes()));
    }
    vec![
        Seed { name: "square-ascii.ply".into(), bytes: ascii.into_bytes() },
        Seed { name: "square-binary.ply".into(), bytes: binary },
    ]
}

fn generated_images() -> Vec<Seed> {
    use image::{ImageFormat, Rgb32FImage, RgbImage};
    let rgb = RgbImage::from_fn(5, 3, |x, y| image::Rgb([(x * 50) as u8, (y * 80) as u8, 7]));
    let hdr = Rgb32FImage::from_fn(5, 3, |x, y| image::Rgb([x as f32 * 0.5, y as f32, 2.0]));
    let mut v = Vec::new();
    let mut enc = |name: &str, f: ImageFormat, float: bool| {
        let mut buf = std::io::Cursor::new(Vec::new());
        let ok = if float { hdr.write_to(&mut buf, f).is_ok() } else { rgb.write_to(&mut buf, f).is_ok() };
        if ok {
            v.push(Seed { name: name.into(), bytes: buf.into_inner() });
        }
    };
    enc("gen.png", ImageFormat::Png, false);
    enc("gen.jpg", ImageFormat::Jpeg, false);
    enc("gen.exr", ImageFormat::OpenExr, true);
    enc("gen.hdr", ImageFormat::Hdr, true);
    v
}

/// Tokens that readers treat specially, spliced into inputs.
const TOKENS: &[&str] = &[
    "<",
    ">",
    "</",
    "/>",
    "\"",
    "=",
    "<include filename=\"x.xml\"/>",
    "<ref id=\"a\"/>",
    "$x",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "#",
    "nan",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "0",
    "-0",
    "1e-45",
    "4294967296",
    "-1",
    "99999999999999999999",
    "f 1 2 3",
    "f -1 -2 -3",
    "f 0 0 0",
    "v 1e30 1e30 1e30",
    "vt",
    "vn",
    "usemtl",
    "mtllib",
    "newmtl",
    "map_Kd",
    "Kd",
    "\n",
    "\r\n",
    "\t",
    " ",
    "\0",
    "\u{feff}",
    "é",
];

fn mutate(rng: &mut Pcg32, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    let n = 1 + (rng.next_u32() % 4) as usize;
    for _ in 0..n {
        let len = b.len();
        let at = |rng: &mut Pcg32| if len == 0 { 0 } else { rng.next_u32() as usize % (len + 1) };
        match rng.next_u32() % 8 {
            0 if len > 0 => {
                let i = at(rng).min(len - 1);
                b[i] ^= 1 << (rng.next_u32() % 8);
            }
            1 if len > 0 => {
                let i = at(rng).min(len - 1);
                const CHARS: &[u8] = b"0123456789.-+eE<>/=\"' \n(),:[]{}#";
                b[i] = CHARS[rng.next_u32() as usize % CHARS.len()];
            }
            2 => {
                let t = TOKENS[rng.next_u32() as usize % TOKENS.len()].as_bytes();
                let i = at(rng);
                b.splice(i..i, t.iter().copied());
            }
            3 if len > 0 => {
                let i = at(rng).min(len - 1);
                let j = (i + 1 + rng.next_u32() as usize % 64).min(len);
                b.drain(i..j);
            }
            4 if len > 0 => {
                let i = at(rng).min(len - 1);
                let j = (i + 1 + rng.next_u32() as usize % 256).min(len);
                let copy: Vec<u8> = b[i..j].to_vec();
                let k = at(rng).min(b.len());
                b.splice(k..k, copy);
            }
            5 => {
                // Truncated mid-write.
                let i = at(rng);
                b.truncate(i);
            }
            6 if len > 0 => {
                // A number's digits replaced by a huge or odd one.
                let i = at(rng).min(len - 1);
                if b[i].is_ascii_digit() {
                    let t = ["1e38", "nan", "-0", "16777217", "1e-40"][rng.next_u32() as usize % 5];
                    b.splice(i..i + 1, t.bytes());
                }
            }
            _ => {
                let i = at(rng);
                let byte = (rng.next_u32() & 0xff) as u8;
                b.insert(i, byte);
            }
        }
    }
    b
}

/// Runs `inputs` mutated inputs of `reader` from `seeds` (round robin), with
/// the random stream `rng_seed`. Failing inputs are written to `keep` when
/// given.
pub fn run(reader: Reader, seeds: &[Seed], inputs: u64, rng_seed: u64, keep: Option<&Path>) -> FuzzReport {
    let start = Instant::now();
    let mut report = FuzzReport::default();
    // Linux: "5" resets the process's peak resident set (VmHWM), so the
    // peak read at the end is this run's.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    if seeds.is_empty() {
        return report;
    }
    let Ok(dir) = TempDir::new(&format!("fuzz-{}", reader.name())) else {
        report.failures.push(("(setup)".into(), "no temporary folder".into()));
        return report;
    };
    // An allocation failure aborts the process, past any catch_unwind, and
    // the folder's Drop never runs: the input that did it stays there, and
    // `current` names it.
    eprintln!(
        "fuzz {}: inputs are written to {} (after an abort, `current` there names the input)",
        reader.name(),
        dir.path().display()
    );
    let mut rng = Pcg32::new(rng_seed, 0x0f22);
    for i in 0..inputs {
        let seed = &seeds[(i % seeds.len() as u64) as usize];
        let bytes = mutate(&mut rng, &seed.bytes);
        let path = dir.path().join(&seed.name);
        if std::fs::write(&path, &bytes).is_err() || std::fs::write(dir.path().join("current"), &seed.name).is_err() {
            continue;
        }
        let t = Stopwatch::start();
        let outcome = std::panic::catch_unwind(|| reader.read(&path));
        let took = t.elapsed();
        report.inputs += 1;
        report.slowest = report.slowest.max(took);
        let failure = match outcome {
            Ok(Ok(())) => None,
            Ok(Err(_)) => {
                report.rejected += 1;
                None
            }
            Err(p) => Some(format!("panicked: {}", panic_message(&p))),
        };
        let failure = failure.or_else(|| (took > SLOW).then(|| format!("took {:.2} s", took.as_secs_f64())));
        if let Some(what) = failure {
            let name = format!("{}-{i}-{}", reader.name(), seed.name);
            if let Some(k) = keep {
                let _ = std::fs::create_dir_all(k);
                let _ = std::fs::write(k.join(&name), &bytes);
            }
            report.failures.push((name, what));
        }
    }
    report.elapsed = start.elapsed();
    report.peak_rss_kib = peak_rss_kib();
    report
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Reads every regression input in `dir` (files named `<reader>-...`, as
/// [`run`] keeps them) with its reader: the failures that remain.
pub fn regressions(dir: &Path) -> Vec<(String, String)> {
    let mut failures = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else { return failures };
    let Ok(tmp) = TempDir::new("fuzz-regressions") else {
        return vec![("(setup)".into(), "no temporary folder".into())];
    };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(reader) = Reader::ALL.into_iter().find(|r| name.starts_with(&format!("{}-", r.name()))) else {
            continue;
        };
        // <reader>-<index>-<seed name>: the seed's name gives the format.
        let file = name.splitn(3, '-').nth(2).unwrap_or(&name).to_string();
        let path = tmp.path().join(&file);
        if std::fs::copy(e.path(), &path).is_err() {
            continue;
        }
        let t = Stopwatch::start();
        match std::panic::catch_unwind(|| reader.read(&path)) {
            Err(p) => failures.push((name, format!("panicked: {}", panic_message(&p)))),
            Ok(_) if t.elapsed() > SLOW => failures.push((name, format!("took {:.2} s", t.elapsed().as_secs_f64()))),
            Ok(_) => {}
        }
    }
    failures
}

#[cfg(test)]
mod stopwatch_tests {
    use super::*;

    #[test]
    fn a_read_takes_the_smaller_of_wall_and_cpu_time() {
        let ms = Duration::from_millis;
        // Starved: seconds of wall time, milliseconds of work.
        assert_eq!(read_time(ms(2000), Some(ms(10))), ms(10));
        // Other threads' work over a short read does not make it slow.
        assert_eq!(read_time(ms(5), Some(ms(900))), ms(5));
        assert_eq!(read_time(ms(2000), None), ms(2000));
    }

    #[cfg(unix)]
    #[test]
    fn the_process_cpu_clock_counts_work() {
        // Other tests' threads only add to the process's clock, so this
        // holds beside them.
        let before = process_cpu_time().expect("clock_gettime works on unix");
        let spin = Instant::now();
        let mut x = 0u64;
        while spin.elapsed() < Duration::from_millis(200) {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        let spent = process_cpu_time().unwrap().saturating_sub(before);
        assert!(spent > Duration::from_millis(20), "200 ms of work counted {spent:?}");
    }
}
