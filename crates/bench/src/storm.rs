//! An edit storm (`caustic storm`, and a short one in the tests): a scene's
//! three files (homework XML, OBJ, MTL) are saved hundreds of times a
//! second, with valid edits and broken ones (truncated, corrupted, files
//! read half-written), the way editors save (in place, in two writes with a
//! pause between, to a temporary file renamed over the original), while a
//! live session follows them: the viewer's [`Session`] in this process, or
//! `caustic render --watch` as a child process. Then each file is given its
//! last valid version, and once the session is quiet its image must equal
//! a fresh render of those files bit for bit, with the resident memory
//! about what it was before the storm.
//!
//! Valid versions of the three files combine into a valid scene whatever
//! their mix (the MTL always defines the materials the OBJ and the XML
//! name), so "the last valid files" is a scene. The MTL's numbers keep their
//! width, so most MTL saves keep the file's size: two such saves within one
//! tick of the file system's clock have equal stamps but for the contents
//! (see [`caustic_scene::stamp`]).

use crate::stress::files::{CameraSpec, ObjWriter, SceneFiles, TempDir};
use caustic_core::integrator::PassContext;
use caustic_core::math::{Pcg32, Rgb};
use caustic_core::registries::Registries;
use caustic_scene::live::{Event, Session, SessionOptions};
use caustic_scene::reload::Overrides;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long the session must be quiet after the storm to count as settled.
const QUIET: Duration = Duration::from_millis(1500);
/// The longest a session may take to settle.
const SETTLE_LIMIT: Duration = Duration::from_secs(60);
/// Memory "flat": the resident set after the storm may exceed the one
/// before by this fraction plus [`RSS_SLACK_KIB`] (allocator arenas keep
/// some of what a build freed).
pub const RSS_GROWTH: f64 = 0.25;
pub const RSS_SLACK_KIB: u64 = 32 * 1024;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Front {
    /// The viewer's session (`caustic_scene::live`), in this process.
    Session,
    /// `caustic render --watch`, a child process.
    Watch,
}

impl Front {
    pub fn name(self) -> &'static str {
        match self {
            Front::Session => "session",
            Front::Watch => "watch",
        }
    }
}

#[derive(Clone, Debug)]
pub struct StormOptions {
    pub saves: u32,
    pub seconds: f64,
    pub seed: u64,
    /// Image side in pixels.
    pub size: u32,
    pub spp: u32,
    /// The `caustic` executable, for [`Front::Watch`].
    pub exe: Option<PathBuf>,
}

impl Default for StormOptions {
    /// The storm: 1,000 saves in 10 s.
    fn default() -> Self {
        StormOptions { saves: 1000, seconds: 10.0, seed: 1, size: 48, spp: 4, exe: None }
    }
}

#[derive(Clone, Debug, Default)]
pub struct StormReport {
    pub saves: u32,
    /// Saves of a truncated or corrupted file.
    pub broken: u32,
    /// Saves written in two parts with a pause between.
    pub split: u32,
    /// Saves to a temporary file renamed over the original.
    pub renamed: u32,
    pub storm: Duration,
    /// Renders finished (session: loads) during and after the storm.
    pub renders: u64,
    /// Loads that failed (session only: `--watch` reports them on stderr).
    pub failed: u64,
    pub rss_before_kib: u64,
    pub rss_after_kib: u64,
    /// From the last save to the session's last event.
    pub settle: Duration,
    /// Pixels (channels) that differ from the fresh render.
    pub differing: usize,
    pub pixels: usize,
    /// Why the storm could not be judged (the session never settled...).
    pub error: Option<String>,
}

impl StormReport {
    pub fn rss_flat(&self) -> bool {
        self.rss_after_kib as f64 <= self.rss_before_kib as f64 * (1.0 + RSS_GROWTH) + RSS_SLACK_KIB as f64
    }

    pub fn passed(&self) -> bool {
        self.error.is_none() && self.differing == 0 && self.pixels > 0 && self.rss_flat()
    }
}

impl std::fmt::Display for StormReport {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "{} saves in {:.1} s ({} broken, {} in two writes, {} renamed), {} renders, {} failed loads; \
             RSS {:.1} -> {:.1} MiB ({}); settled {:.2} s after the last save; ",
            self.saves,
            self.storm.as_secs_f64(),
            self.broken,
            self.split,
            self.renamed,
            self.renders,
            self.failed,
            self.rss_before_kib as f64 / 1024.0,
            self.rss_after_kib as f64 / 1024.0,
            if self.rss_flat() { "flat" } else { "GREW" },
            self.settle.as_secs_f64(),
        )?;
        match &self.error {
            Some(e) => write!(f, "FAILED: {e}"),
            None if self.differing == 0 => {
                write!(f, "the image equals a fresh render bit for bit ({} values)", self.pixels)
            }
            None => write!(f, "FAILED: {} of {} values differ from a fresh render", self.differing, self.pixels),
        }
    }
}

const NAME: &str = "storm";
const XML: usize = 0;
const OBJ: usize = 1;
const MTL: usize = 2;

fn uniform(rng: &mut Pcg32, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next_f32() as f64
}

/// Rounded to `d` decimals, so that the text has a fixed width.
fn fixed(x: f64, d: i32) -> f64 {
    let s = 10f64.powi(d);
    (x * s).round() / s
}

/// A valid version of file `which` (the three always fit together).
fn valid(which: usize, rng: &mut Pcg32, size: u32) -> String {
    match which {
        XML => {
            let cam = CameraSpec {
                eye: [fixed(uniform(rng, -0.3, 0.3), 3), 1.0, fixed(uniform(rng, 3.5, 4.0), 3)],
                look_at: [0.0, 1.0, 0.0],
                up: [0.0, 1.0, 0.0],
                fovy: fixed(uniform(rng, 38.0, 46.0), 2),
                width: size,
                height: size,
            };
            let radiance = format!("{:.2}, {:.2}, {:.2}", uniform(rng, 8.0, 12.0), 10.0, uniform(rng, 8.0, 12.0));
            SceneFiles::new(NAME, &cam, &[("Light", &radiance)], &ObjWriter::default(), "").xml
        }
        OBJ => {
            let mut o = ObjWriter::default();
            o.usemtl("White");
            // The camera is inside, near the +z wall.
            o.closed_box([-1.0, 0.0, -1.0], [1.0, 2.0, 4.5], true);
            o.usemtl("Light");
            o.closed_box([-0.3, 1.9, -0.3], [0.3, 1.98, 0.3], false);
            o.usemtl("Red");
            let (x, z, h) =
                (fixed(uniform(rng, -0.5, 0.5), 3), fixed(uniform(rng, -0.5, 0.5), 3), uniform(rng, 0.3, 0.9));
            o.closed_box([x - 0.25, 0.0, z - 0.25], [x + 0.25, fixed(h, 3), z + 0.25], false);
            SceneFiles::new(NAME, &cam_any(size), &[], &o, "").obj
        }
        _ => {
            let mut c = || format!("{:.3}", uniform(rng, 0.2, 0.8));
            format!(
                "newmtl White\nKd {} {} {}\n\nnewmtl Red\nKd {} 0.100 0.100\n\nnewmtl Light\nKd 0 0 0\n",
                c(),
                c(),
                c(),
                c()
            )
        }
    }
}

fn cam_any(size: u32) -> CameraSpec {
    CameraSpec {
        eye: [0.0, 1.0, 3.6],
        look_at: [0.0, 1.0, 0.0],
        up: [0.0, 1.0, 0.0],
        fovy: 40.0,
        width: size,
        height: size,
    }
}

/// A broken version of `text`: cut short, or with a hostile token put in.
fn broken(text: &str, rng: &mut Pcg32) -> Vec<u8> {
    let b = text.as_bytes();
    let at = rng.next_u32() as usize % b.len().max(1);
    if rng.next_u32().is_multiple_of(2) {
        return b[..at].to_vec();
    }
    const TOKENS: [&str; 8] = ["<", "\"", "nan", "f 1 2 99999", "\nKd 1 2\n", "\nusemtl\n", "-", "\0\u{ff}"];
    let t = TOKENS[rng.next_u32() as usize % TOKENS.len()];
    [&b[..at], t.as_bytes(), &b[at..]].concat()
}

enum Save {
    InPlace,
    /// The first part, a pause, the rest: a reader may see the first part.
    Split,
    Rename,
}

fn save(path: &Path, bytes: &[u8], how: Save, rng: &mut Pcg32) -> std::io::Result<()> {
    match how {
        Save::InPlace => std::fs::write(path, bytes),
        Save::Split => {
            let mut f = std::fs::File::create(path)?;
            let cut = rng.next_u32() as usize % bytes.len().max(1);
            f.write_all(&bytes[..cut])?;
            f.flush()?;
            std::thread::sleep(Duration::from_micros(500 + (rng.next_u32() % 4000) as u64));
            f.write_all(&bytes[cut..])
        }
        Save::Rename => {
            let tmp = path.with_extension("storm-tmp");
            std::fs::write(&tmp, bytes)?;
            std::fs::rename(&tmp, path)
        }
    }
}

/// The resident set of process `pid` (`self` for this one), KiB.
fn rss_kib(pid: &str) -> u64 {
    crate::memory::status_kib(pid, "VmRSS")
}

/// The storm itself: fills `report` with the storm's counts, then restores
/// every file's last valid version. `idle` runs between saves (draining
/// the session's events).
fn storm(
    files: &[PathBuf; 3],
    opts: &StormOptions,
    report: &mut StormReport,
    mut idle: impl FnMut(),
) -> std::io::Result<()> {
    let mut rng = Pcg32::new(opts.seed, 0x5707);
    let mut last_valid: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap_or_default()).collect();
    let mut now: Vec<Vec<u8>> = last_valid.clone();
    let start = Instant::now();
    let step = Duration::from_secs_f64(opts.seconds / opts.saves.max(1) as f64);
    for i in 0..opts.saves {
        let due = start + step * i;
        while Instant::now() < due {
            idle();
            std::thread::sleep((due - Instant::now().min(due)).min(Duration::from_millis(2)));
        }
        let which = rng.next_u32() as usize % 3;
        let text = valid(which, &mut rng, opts.size);
        let bad = rng.next_u32().is_multiple_of(4);
        let bytes = if bad { broken(&text, &mut rng) } else { text.into_bytes() };
        let how = match rng.next_u32() % 4 {
            0 => Save::Split,
            1 => Save::Rename,
            _ => Save::InPlace,
        };
        match how {
            Save::Split => report.split += 1,
            Save::Rename => report.renamed += 1,
            Save::InPlace => {}
        }
        save(&files[which], &bytes, how, &mut rng)?;
        if bad {
            report.broken += 1;
        } else {
            last_valid[which] = bytes.clone();
        }
        now[which] = bytes;
        report.saves += 1;
    }
    // The storm ends with the last valid version of every file.
    for (k, f) in files.iter().enumerate() {
        if now[k] != last_valid[k] {
            std::fs::write(f, &last_valid[k])?;
        }
    }
    report.storm = start.elapsed();
    Ok(())
}

fn write_scene(dir: &Path, opts: &StormOptions) -> std::io::Result<[PathBuf; 3]> {
    let mut rng = Pcg32::new(opts.seed, 0xbeef);
    let files = [XML, OBJ, MTL].map(|k| dir.join(format!("{NAME}.{}", ["xml", "obj", "mtl"][k])));
    // The OBJ and the MTL first: the XML is what a session opens.
    for k in [OBJ, MTL, XML] {
        std::fs::write(&files[k], valid(k, &mut rng, opts.size))?;
    }
    Ok(files)
}

fn overrides(opts: &StormOptions) -> Overrides {
    Overrides { spp: Some(opts.spp), seed: Some(opts.seed), ..Default::default() }
}

/// A fresh render of the files as they are, as a new session's first load
/// would build and render it (one pass of every sample).
fn fresh(xml: &Path, opts: &StormOptions, registries: &Registries) -> Result<(u32, u32, Vec<Rgb>), String> {
    let mut desc = caustic_scene::read_desc(xml).map_err(|e| e.to_string())?;
    overrides(opts).apply(&mut desc);
    let integrator = caustic_scene::build_integrator(&desc, registries).map_err(|e| e.to_string())?;
    let (scene, _) = caustic_scene::build_scene_with(&desc, registries).map_err(|e| e.to_string())?;
    let mut film = caustic_core::film::Film::new(scene.camera.width, scene.camera.height);
    let cancel = AtomicBool::new(false);
    let ctx = PassContext::new(0, scene.spp, scene.seed, &cancel, &|_| {});
    integrator.render_pass(&scene, &mut film, &ctx);
    Ok((film.width, film.height, film.image()))
}

/// Compares the session's last image with the fresh render; a storm that
/// left the image as it was, or a black scene, proves nothing.
fn judge(report: &mut StormReport, first: &[Rgb], last: &[Rgb], fresh: &[Rgb]) -> Result<(), String> {
    if fresh.iter().all(|p| p.0 == [0.0; 3]) {
        return Err("the fresh render is black: the storm's scene shows nothing".into());
    }
    if count_differing(first, fresh) == 0 {
        return Err("the last valid files render as the first ones: the storm changed nothing".into());
    }
    report.pixels = fresh.len() * 3;
    report.differing = count_differing(last, fresh);
    Ok(())
}

fn count_differing(a: &[Rgb], b: &[Rgb]) -> usize {
    if a.len() != b.len() {
        return a.len().max(b.len()) * 3;
    }
    a.iter().zip(b).map(|(x, y)| (0..3).filter(|&c| x.0[c].to_bits() != y.0[c].to_bits()).count()).sum()
}

/// Runs a storm against `front`.
pub fn run(front: Front, opts: &StormOptions) -> StormReport {
    let mut report = StormReport::default();
    if let Err(e) = run_into(front, opts, &mut report) {
        report.error = Some(e);
    }
    report
}

fn run_into(front: Front, opts: &StormOptions, report: &mut StormReport) -> Result<(), String> {
    let dir = TempDir::new(&format!("storm-{}", front.name())).map_err(|e| e.to_string())?;
    let files = write_scene(dir.path(), opts).map_err(|e| e.to_string())?;
    let registries = Arc::new(Registries::with_builtins());
    match front {
        Front::Session => session_storm(&files, opts, &registries, report)?,
        Front::Watch => watch_storm(dir.path(), &files, opts, report)?,
    }
    Ok(())
}

fn session_storm(
    files: &[PathBuf; 3],
    opts: &StormOptions,
    registries: &Arc<Registries>,
    report: &mut StormReport,
) -> Result<(), String> {
    // As the viewer starts it: watching, with preview passes.
    let sopts =
        SessionOptions { registries: registries.clone(), overrides: overrides(opts), watch: true, preview: true };
    let session = Session::start(Some(&files[XML]), sopts, Arc::new(|| {})).map_err(|e| e.to_string())?;
    let mut renders = 0u64;
    let mut failed = 0u64;
    let mut last_event = Instant::now();
    let count = |e: &Event, renders: &mut u64, failed: &mut u64| match e {
        Event::Finished { .. } => *renders += 1,
        Event::Failed { .. } => *failed += 1,
        _ => {}
    };
    // The first image.
    let first = caustic_scene::live::wait_for(&session, SETTLE_LIMIT, |e| {
        matches!(e, Event::Finished { .. } | Event::Failed { .. })
    });
    let first = match first {
        Some(Event::Finished { image, .. }) => image.pixels.to_vec(),
        other => return Err(format!("the first load did not render: {other:?}")),
    };
    renders += 1;
    report.rss_before_kib = rss_kib("self");
    storm(files, opts, report, || {
        while let Some(e) = session.try_event() {
            count(&e, &mut renders, &mut failed);
        }
    })
    .map_err(|e| e.to_string())?;
    let end = Instant::now();
    loop {
        match session.next_event(Duration::from_millis(50)) {
            Some(e) => {
                count(&e, &mut renders, &mut failed);
                last_event = Instant::now();
            }
            None => {
                let quiet = Instant::now().duration_since(last_event.max(end));
                let done = session.snapshot().is_some_and(|s| s.done && !s.preview);
                if quiet >= QUIET && done {
                    break;
                }
                if end.elapsed() > SETTLE_LIMIT {
                    return Err(format!("the session did not settle within {} s", SETTLE_LIMIT.as_secs()));
                }
            }
        }
    }
    report.settle = last_event.max(end) - end;
    report.renders = renders;
    report.failed = failed;
    report.rss_after_kib = rss_kib("self");
    let snap = session.snapshot().ok_or("no image")?;
    let (w, h, pixels) = fresh(&files[XML], opts, registries)?;
    if (snap.width, snap.height) != (w, h) {
        return Err(format!("the session's image is {}x{}, a fresh render {w}x{h}", snap.width, snap.height));
    }
    judge(report, &first, &snap.pixels, &pixels)
}

fn watch_storm(dir: &Path, files: &[PathBuf; 3], opts: &StormOptions, report: &mut StormReport) -> Result<(), String> {
    let exe = opts.exe.as_deref().ok_or("the watch storm needs the caustic executable")?;
    let args = |out: &Path| -> Vec<String> {
        vec![
            "render".into(),
            files[XML].display().to_string(),
            "--spp".into(),
            opts.spp.to_string(),
            "--seed".into(),
            opts.seed.to_string(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let watched = dir.join("watch.exr");
    let mut child = std::process::Command::new(exe)
        .args(args(&watched))
        .arg("--watch")
        .stdout(std::process::Stdio::piped())
        .stderr(std::fs::File::create(dir.join("watch.log")).map_err(|e| e.to_string())?)
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
    // Kills the child however this returns.
    struct Kill(std::process::Child);
    impl Drop for Kill {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let stdout = child.stdout.take().ok_or("no stdout")?;
    let child = Kill(child);
    let pid = child.0.id().to_string();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    // Each finished render prints one line.
    rx.recv_timeout(SETTLE_LIMIT).map_err(|_| "caustic render --watch printed no first render".to_string())?;
    report.renders = 1;
    let first = caustic_scene::image_io::read_exr(&watched).map_err(|e| e.to_string())?.pixels;
    report.rss_before_kib = rss_kib(&pid);
    let mut renders = 0u64;
    storm(files, opts, report, || renders += rx.try_iter().count() as u64).map_err(|e| e.to_string())?;
    let end = Instant::now();
    let mut last = end;
    loop {
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(_) => {
                renders += 1;
                last = Instant::now();
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) if last.elapsed() >= QUIET => break,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(_) => return Err(format!("caustic render --watch exited (see {})", dir.join("watch.log").display())),
        }
        if end.elapsed() > SETTLE_LIMIT {
            return Err(format!("caustic render --watch did not settle within {} s", SETTLE_LIMIT.as_secs()));
        }
    }
    report.settle = last - end;
    report.renders += renders;
    report.rss_after_kib = rss_kib(&pid);
    report.failed = std::fs::read_to_string(dir.join("watch.log"))
        .map(|l| l.lines().filter(|l| l.contains("keeping the last good render")).count() as u64)
        .unwrap_or(0);
    drop(child);
    let fresh = dir.join("fresh.exr");
    let out = std::process::Command::new(exe).args(args(&fresh)).output().map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(format!("the fresh render failed: {}", String::from_utf8_lossy(&out.stderr)));
    }
    let a = caustic_scene::image_io::read_exr(&watched).map_err(|e| e.to_string())?;
    let b = caustic_scene::image_io::read_exr(&fresh).map_err(|e| e.to_string())?;
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!("the watched image is {}x{}, a fresh render {}x{}", a.width, a.height, b.width, b.height));
    }
    judge(report, &first, &a.pixels, &b.pixels)
}
