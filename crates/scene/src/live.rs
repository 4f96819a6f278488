//! A live render session: a scene kept loaded and watched, rendered
//! progressively on a background thread, restarted when anything changes.
//! The viewer and `caustic render --watch` are both front ends of it.
//!
//! Two threads: the control thread owns the [`Reloader`] and the
//! [`FileWatcher`] and turns commands and file changes into render jobs;
//! the render thread renders a job pass by pass into a [`Snapshot`] the
//! front end reads. A reload first cancels the pass in flight (tiles check
//! the flag), so the build has the worker threads to itself and the old
//! scene stops within a tile's time; if the reload fails or changes
//! nothing, the old job goes on where it was. The first pass of a
//! job can be a preview at a fraction of the resolution, so an edit shows
//! within moments even on a large image.

use crate::desc::NamedDesc;
use crate::reload::{Changed, FileWatcher, Loaded, Overrides, Reloader};
use crate::{BuildCounters, Scene};
use caustic_core::film::Film;
use caustic_core::integrator::{Integrator, PassContext, MAX_DEPTH_PARAM};
use caustic_core::math::Rgb;
use caustic_core::registries::Registries;
use caustic_core::registry::ParamValue;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Pixels of a preview pass, about: its resolution is the image's divided
/// by a whole factor.
pub const PREVIEW_PIXELS: u32 = 16_384;

#[derive(Clone)]
pub struct SessionOptions {
    pub registries: Arc<Registries>,
    pub overrides: Overrides,
    /// Follow the scene's files and reload on change.
    pub watch: bool,
    /// Start each job with a low-resolution pass.
    pub preview: bool,
}

pub enum Command {
    /// Load a scene file (the viewer's Import) with these overrides.
    Open {
        path: PathBuf,
        overrides: Overrides,
    },
    /// New overrides (the viewer's controls): applied without re-reading.
    SetOverrides(Overrides),
    /// Re-read the scene now (as a file change would).
    Reload,
    Quit,
}

/// What the session reports, in order.
// A few events a second cross the channel; boxing `Loaded` would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Event {
    /// A scene was loaded or reloaded; its passes have `generation`.
    Loaded {
        generation: u64,
        path: PathBuf,
        changed: Changed,
        rebuilt: BuildCounters,
        warnings: Vec<String>,
        elapsed: Duration,
        /// The integrator, spp and max depth in force (overrides applied).
        integrator: NamedDesc,
        spp: u32,
        max_depth: u32,
    },
    /// Files changed but the scene did not (a save without edits).
    Unchanged,
    /// A load failed; the last good scene (if any) keeps rendering.
    Failed { path: PathBuf, error: String },
    /// A pass of `generation` finished: `spp` samples per pixel so far.
    Pass { generation: u64, spp: u32, preview: bool, at: Instant },
    /// `generation` reached its target samples per pixel; its image.
    Finished { generation: u64, spp: u32, elapsed: Duration, image: Box<Snapshot> },
}

/// The image so far.
#[derive(Clone)]
pub struct Snapshot {
    pub generation: u64,
    /// Size of `pixels` (a preview's is smaller than the image's).
    pub width: u32,
    pub height: u32,
    /// The image's size.
    pub full_width: u32,
    pub full_height: u32,
    /// Mean radiance, row by row from the top.
    pub pixels: Arc<Vec<Rgb>>,
    pub spp: u32,
    pub target_spp: u32,
    pub preview: bool,
    pub elapsed: Duration,
    pub samples: u64,
    pub nonfinite: u64,
    pub done: bool,
    /// Integrator name and the scene's path, for titles and file comments.
    pub integrator: String,
    /// The sampler and light sampler ([`Scene::sampling`]), for file comments.
    pub sampling: String,
    pub seed: u64,
}

impl std::fmt::Debug for Snapshot {
    /// Without the pixels.
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "Snapshot {{ generation: {}, {}x{} of {}x{}, {} / {} spp, preview: {}, done: {} }}",
            self.generation,
            self.width,
            self.height,
            self.full_width,
            self.full_height,
            self.spp,
            self.target_spp,
            self.preview,
            self.done
        )
    }
}

impl Snapshot {
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// To the render thread.
enum RenderMsg {
    Job(Job),
    /// The reload that paused the render changed nothing or failed: go on
    /// with the current job.
    Resume,
    Quit,
}

struct Job {
    generation: u64,
    scene: Arc<Scene>,
    integrator: Arc<dyn Integrator>,
    integrator_name: String,
}

enum Msg {
    /// Boxed: a command carries overrides, far larger than a file list.
    Command(Box<Command>),
    FilesChanged(Vec<PathBuf>),
}

pub struct Session {
    tx: Sender<Msg>,
    events: Mutex<Receiver<Event>>,
    snapshot: Arc<Mutex<Option<Snapshot>>>,
    control: Option<std::thread::JoinHandle<()>>,
}

impl Session {
    /// Starts the threads, and loads `path` if given. `wake` is called
    /// after every event and pass (a UI's repaint request).
    pub fn start(
        path: Option<&Path>,
        opts: SessionOptions,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> caustic_core::Result<Session> {
        let (tx, rx) = channel::<Msg>();
        let (etx, erx) = channel::<Event>();
        let snapshot: Arc<Mutex<Option<Snapshot>>> = Arc::default();
        let cancel = Arc::new(AtomicBool::new(false));
        let (jtx, jrx) = channel::<RenderMsg>();
        let render = RenderThread {
            jobs: jrx,
            cancel: cancel.clone(),
            snapshot: snapshot.clone(),
            events: etx.clone(),
            wake: wake.clone(),
            preview: opts.preview,
        };
        std::thread::Builder::new()
            .name("caustic-render".into())
            .spawn(move || render.run())
            .map_err(|e| caustic_core::Error::invalid(format!("cannot start the render thread: {e}")))?;
        let watcher = if opts.watch {
            let tx = tx.clone();
            Some(FileWatcher::new(move |files| {
                let _ = tx.send(Msg::FilesChanged(files));
            })?)
        } else {
            None
        };
        let overrides = opts.overrides.clone();
        let control = Control {
            opts,
            reloader: None,
            watcher,
            jobs: jtx,
            cancel,
            events: etx,
            wake,
            generation: Arc::new(AtomicU64::new(0)),
        };
        // The first load runs on the control thread too: the caller (a
        // UI) does not wait for it.
        if let Some(p) = path {
            let _ = tx.send(Msg::Command(Box::new(Command::Open { path: p.to_path_buf(), overrides })));
        }
        let handle = std::thread::Builder::new()
            .name("caustic-control".into())
            .spawn(move || control.run(rx))
            .map_err(|e| caustic_core::Error::invalid(format!("cannot start the control thread: {e}")))?;
        Ok(Session { tx, events: Mutex::new(erx), snapshot, control: Some(handle) })
    }

    pub fn send(&self, c: Command) {
        let _ = self.tx.send(Msg::Command(Box::new(c)));
    }

    /// The image so far (`None` before the first pass).
    pub fn snapshot(&self) -> Option<Snapshot> {
        self.snapshot.lock().unwrap().clone()
    }

    pub fn try_event(&self) -> Option<Event> {
        self.events.lock().unwrap().try_recv().ok()
    }

    /// The next event, waiting up to `timeout`.
    pub fn next_event(&self, timeout: Duration) -> Option<Event> {
        self.events.lock().unwrap().recv_timeout(timeout).ok()
    }
}

impl Drop for Session {
    /// Tells the threads to stop and returns at once (a build in progress
    /// would otherwise hold up closing a window); they end on their own.
    fn drop(&mut self) {
        self.send(Command::Quit);
        drop(self.control.take());
    }
}

/// A reload that panics (a bug, or a decoder's) is reported as a failed
/// load; the session goes on with the last good scene.
fn guard<T>(f: impl FnOnce() -> caustic_core::Result<T>) -> caustic_core::Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(caustic_core::Error::invalid(format!("internal error while loading (please report it): {msg}")))
    })
}

struct Control {
    opts: SessionOptions,
    reloader: Option<Reloader>,
    watcher: Option<FileWatcher>,
    jobs: Sender<RenderMsg>,
    cancel: Arc<AtomicBool>,
    events: Sender<Event>,
    wake: Arc<dyn Fn() + Send + Sync>,
    generation: Arc<AtomicU64>,
}

impl Control {
    fn run(mut self, rx: Receiver<Msg>) {
        while let Ok(m) = rx.recv() {
            let command = match m {
                Msg::Command(c) => *c,
                Msg::FilesChanged(files) => {
                    log::debug!("changed: {files:?}");
                    self.reload(false);
                    continue;
                }
            };
            match command {
                Command::Quit => break,
                Command::Open { path, overrides } => {
                    self.opts.overrides = overrides;
                    self.open(&path)
                }
                Command::Reload => self.reload(false),
                Command::SetOverrides(o) => {
                    self.opts.overrides = o;
                    let Some(r) = &mut self.reloader else { continue };
                    let ov = &self.opts.overrides;
                    match guard(|| r.apply(ov)) {
                        Ok(Some(l)) => self.submit(l),
                        Ok(None) => {}
                        Err(e) => self.failed(e),
                    }
                }
            }
        }
        self.cancel.store(true, Ordering::SeqCst);
        let _ = self.jobs.send(RenderMsg::Quit);
    }

    /// Stops the pass in flight while a reload runs: it would take the
    /// worker threads the build needs (a BVH build is parallel), and its
    /// scene is about to be replaced.
    fn pause(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    fn resume(&self) {
        self.cancel.store(false, Ordering::SeqCst);
        let _ = self.jobs.send(RenderMsg::Resume);
    }

    fn open(&mut self, path: &Path) {
        self.reloader = Some(Reloader::new(path, self.opts.registries.clone()));
        self.reload(true);
    }

    fn reload(&mut self, force: bool) {
        if self.reloader.is_none() {
            return;
        }
        self.pause();
        let r = self.reloader.as_mut().unwrap();
        let ov = &self.opts.overrides;
        let result = guard(|| r.reload(ov, force));
        if let Some(w) = &mut self.watcher {
            w.watch(r.files());
        }
        match result {
            Ok(Some(l)) => self.submit(l),
            Ok(None) => {
                self.resume();
                self.emit(Event::Unchanged)
            }
            Err(e) => {
                self.resume();
                self.failed(e)
            }
        }
    }

    fn failed(&self, e: caustic_core::Error) {
        let path = self.reloader.as_ref().map(|r| r.path().to_path_buf()).unwrap_or_default();
        log::error!("{e}");
        self.emit(Event::Failed { path, error: e.to_string() });
    }

    fn submit(&self, l: Loaded) {
        let generation = self.generation.fetch_add(1, Ordering::SeqCst) + 1;
        for w in &l.warnings {
            log::warn!("{w}");
        }
        let path = self.reloader.as_ref().map(|r| r.path().to_path_buf()).unwrap_or_default();
        log::info!(
            "{}: loaded in {:.1} ms (changed: {}; rebuilt: {})",
            path.display(),
            l.elapsed.as_secs_f64() * 1e3,
            l.changed,
            l.rebuilt
        );
        // Stop the pass in flight; the render thread clears the flag when
        // it starts the new job.
        self.cancel.store(true, Ordering::SeqCst);
        let integrator = l.desc.integrator.clone().unwrap_or(NamedDesc {
            kind: l.desc.default_integrator().into(),
            params: Default::default(),
            origin: Default::default(),
        });
        // The depth in force: the integrator's own, when it sets one.
        let own = match integrator.params.get(MAX_DEPTH_PARAM) {
            Some(ParamValue::Int(d)) if *d >= 0 => Some(*d as u32),
            _ => None,
        };
        let (spp, max_depth) = (l.scene.spp, own.unwrap_or(l.scene.max_depth));
        let _ = self.jobs.send(RenderMsg::Job(Job {
            generation,
            scene: l.scene,
            integrator: l.integrator,
            integrator_name: integrator.kind.clone(),
        }));
        self.emit(Event::Loaded {
            generation,
            path,
            changed: l.changed,
            rebuilt: l.rebuilt,
            warnings: l.warnings,
            elapsed: l.elapsed,
            integrator,
            spp,
            max_depth,
        });
    }

    fn emit(&self, e: Event) {
        let _ = self.events.send(e);
        (self.wake)();
    }
}

enum Next {
    Job(Job),
    Idle,
    Quit,
}

struct RenderThread {
    jobs: Receiver<RenderMsg>,
    cancel: Arc<AtomicBool>,
    snapshot: Arc<Mutex<Option<Snapshot>>>,
    events: Sender<Event>,
    wake: Arc<dyn Fn() + Send + Sync>,
    preview: bool,
}

impl RenderThread {
    fn run(self) {
        let mut next: Option<Job> = None;
        loop {
            let job = match next.take() {
                Some(j) => j,
                None => match self.jobs.recv() {
                    Ok(RenderMsg::Job(j)) => j,
                    Ok(RenderMsg::Resume) => continue,
                    Ok(RenderMsg::Quit) | Err(_) => return,
                },
            };
            // Only the newest job matters.
            let job = match self.newer() {
                Some(Some(j)) => j,
                Some(None) => return,
                None => job,
            };
            self.cancel.store(false, Ordering::SeqCst);
            next = match self.render(job) {
                Next::Job(j) => Some(j),
                Next::Idle => None,
                Next::Quit => return,
            };
        }
    }

    /// A job that arrived meanwhile: `Some(Some(job))`, `Some(None)` to
    /// quit, `None` if there is none (a `Resume` is nothing new).
    fn newer(&self) -> Option<Option<Job>> {
        let mut newest = None;
        for m in self.jobs.try_iter() {
            match m {
                RenderMsg::Job(j) => newest = Some(Some(j)),
                RenderMsg::Quit => return Some(None),
                RenderMsg::Resume => {}
            }
        }
        newest
    }

    /// After a cancelled pass: the job that replaces this one, or go on
    /// (`None`) when the reload that paused it came to nothing.
    fn after_cancel(&self) -> Option<Next> {
        match self.jobs.recv() {
            Ok(RenderMsg::Job(j)) => Some(Next::Job(j)),
            Ok(RenderMsg::Resume) => None,
            Ok(RenderMsg::Quit) | Err(_) => Some(Next::Quit),
        }
    }

    /// Renders `job` until its target or until a newer job arrives (which
    /// it returns).
    fn render(&self, job: Job) -> Next {
        let scene = &job.scene;
        let (w, h) = (scene.camera.width, scene.camera.height);
        let target = scene.spp.max(1);
        let start = Instant::now();
        let noop = |_: u64| {};
        let publish =
            |pixels: Vec<Rgb>, pw: u32, ph: u32, spp: u32, preview: bool, samples: u64, nonfinite: u64, done: bool| {
                *self.snapshot.lock().unwrap() = Some(Snapshot {
                    generation: job.generation,
                    width: pw,
                    height: ph,
                    full_width: w,
                    full_height: h,
                    pixels: Arc::new(pixels),
                    spp,
                    target_spp: target,
                    preview,
                    elapsed: start.elapsed(),
                    samples,
                    nonfinite,
                    done,
                    integrator: job.integrator_name.clone(),
                    sampling: job.scene.sampling(),
                    seed: scene.seed,
                });
            };
        if self.preview {
            let f = ((w as f64 * h as f64 / PREVIEW_PIXELS as f64).sqrt().ceil() as u32).max(1);
            if f > 1 {
                let mut small = (**scene).clone();
                small.camera.width = w.div_ceil(f);
                small.camera.height = h.div_ceil(f);
                let mut film = Film::new(small.camera.width, small.camera.height);
                let ctx = PassContext::new(0, 1, scene.seed, &self.cancel, &noop);
                let s = job.integrator.render_pass(&small, &mut film, &ctx);
                if s.cancelled {
                    if let Some(n) = self.after_cancel() {
                        return n;
                    }
                } else {
                    publish(film.image(), film.width, film.height, 0, true, 0, s.nonfinite, false);
                    self.event(Event::Pass { generation: job.generation, spp: 0, preview: true, at: Instant::now() });
                }
            }
        }
        let mut film = Film::new(w, h);
        let (mut spp, mut samples, mut nonfinite) = (0u32, 0u64, 0u64);
        // Passes grow so that the first full one is quick and later ones
        // spend little time on publishing.
        let mut pass = 1u32;
        while spp < target {
            match self.newer() {
                Some(Some(j)) => return Next::Job(j),
                Some(None) => return Next::Quit,
                None => {}
            }
            let n = pass.min(target - spp);
            let ctx = PassContext::new(spp, n, scene.seed, &self.cancel, &noop);
            let s = job.integrator.render_pass(scene, &mut film, &ctx);
            if s.cancelled {
                // Paused for a reload: the partial pass is dropped.
                match self.after_cancel() {
                    Some(n) => return n,
                    None => continue,
                }
            }
            spp += n;
            samples += s.samples;
            nonfinite += s.nonfinite;
            publish(film.image(), w, h, spp, false, samples, nonfinite, spp >= target);
            self.event(Event::Pass { generation: job.generation, spp, preview: false, at: Instant::now() });
            if start.elapsed() > Duration::from_millis(250) {
                pass = (pass * 2).min(16);
            }
        }
        // The last pass published the finished image.
        let last = self.snapshot.lock().unwrap().clone();
        if let Some(image) = last {
            self.event(Event::Finished {
                generation: job.generation,
                spp,
                elapsed: start.elapsed(),
                image: Box::new(image),
            });
        }
        Next::Idle
    }

    fn event(&self, e: Event) {
        let _ = self.events.send(e);
        (self.wake)();
    }
}

/// Waits for an event matching `f`, up to `timeout` (tests, benchmarks).
pub fn wait_for(session: &Session, timeout: Duration, mut f: impl FnMut(&Event) -> bool) -> Option<Event> {
    let end = Instant::now() + timeout;
    loop {
        let left = end.checked_duration_since(Instant::now())?;
        match session.events.lock().unwrap().recv_timeout(left) {
            Ok(e) if f(&e) => return Some(e),
            Ok(_) => {}
            Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => return None,
        }
    }
}
