//! Hot reload: watching the files a scene came from (notify, debounced),
//! and reloading it as a diff against the running description.
//!
//! Watching follows folders, not files: editors save by writing in place,
//! truncating then writing, writing a temporary file and renaming it over
//! the original, or deleting and re-creating it, and a watch on the file
//! itself is lost with its inode in the last two. Events are filtered by
//! name and grouped until the files have been quiet for a moment, so one
//! save is one change. A reload re-reads the description and rebuilds
//! through a [`SceneCache`], which reuses every stage whose inputs are
//! unchanged; a save that changes nothing (same description, same files)
//! is not a reload at all.

use crate::desc::NamedDesc;
use crate::{build_integrator, read_desc_with, BuildCounters, ReadOptions, Scene, SceneCache, SceneDesc, Stamp};
use caustic_core::error::{Error, Result};
use caustic_core::integrator::{Integrator, MAX_DEPTH_PARAM};
use caustic_core::registries::Registries;
use caustic_core::registry::{ParamValue, Params};
use notify::event::{AccessKind, AccessMode, EventKind};
use notify::Watcher as _;
use std::collections::{BTreeSet, HashSet};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long the watched files must be quiet before a change is reported.
pub const QUIET: Duration = Duration::from_millis(25);
/// A change is reported after this long even if writes go on.
pub const MAX_DELAY: Duration = Duration::from_millis(500);

/// Watches a set of files through their folders and calls back once per
/// burst of changes with the files that changed.
pub struct FileWatcher {
    watcher: notify::RecommendedWatcher,
    files: Arc<Mutex<HashSet<PathBuf>>>,
    dirs: HashSet<PathBuf>,
}

impl FileWatcher {
    pub fn new(on_change: impl Fn(Vec<PathBuf>) + Send + 'static) -> Result<FileWatcher> {
        let (tx, rx) = channel::<notify::Result<notify::Event>>();
        let watcher = notify::recommended_watcher(move |e: notify::Result<notify::Event>| {
            let _ = tx.send(e);
        })
        .map_err(|e| Error::invalid(format!("cannot watch files: {e}")))?;
        let files: Arc<Mutex<HashSet<PathBuf>>> = Arc::default();
        let watched = files.clone();
        std::thread::Builder::new()
            .name("caustic-watch".into())
            .spawn(move || {
                let relevant = |e: &notify::Result<notify::Event>| -> Vec<PathBuf> {
                    let files = watched.lock().unwrap();
                    let e = match e {
                        Ok(e) if !e.need_rescan() => e,
                        // Lost events (a queue overflow) or a watch error:
                        // anything may have changed.
                        _ => return files.iter().cloned().collect(),
                    };
                    // Reading a file (our own reload) is not a change.
                    let write = match e.kind {
                        EventKind::Access(AccessKind::Close(AccessMode::Write)) => true,
                        EventKind::Access(_) => false,
                        _ => true,
                    };
                    if !write {
                        return Vec::new();
                    }
                    e.paths.iter().map(|p| watch_key(p)).filter(|p| files.contains(p)).collect()
                };
                while let Ok(e) = rx.recv() {
                    let mut changed: BTreeSet<PathBuf> = relevant(&e).into_iter().collect();
                    if changed.is_empty() {
                        continue;
                    }
                    let start = Instant::now();
                    loop {
                        match rx.recv_timeout(QUIET) {
                            Ok(e) => changed.extend(relevant(&e)),
                            Err(RecvTimeoutError::Timeout) => break,
                            Err(RecvTimeoutError::Disconnected) => return,
                        }
                        if start.elapsed() > MAX_DELAY {
                            break;
                        }
                    }
                    on_change(changed.into_iter().collect());
                }
            })
            .map_err(|e| Error::invalid(format!("cannot start the watcher thread: {e}")))?;
        Ok(FileWatcher { watcher, files, dirs: HashSet::new() })
    }

    /// Watches exactly `files` (absolute or relative to the working
    /// folder). A file whose folder does not exist yet is watched once a
    /// later call finds its folder; a folder deleted and made again is
    /// watched again by the next call.
    pub fn watch(&mut self, files: impl IntoIterator<Item = PathBuf>) {
        let files: HashSet<PathBuf> = files.into_iter().map(|f| watch_key(&f)).collect();
        let dirs: HashSet<PathBuf> = files.iter().filter_map(|f| f.parent().map(Path::to_path_buf)).collect();
        for d in self.dirs.difference(&dirs) {
            let _ = self.watcher.unwatch(d);
        }
        let mut now = HashSet::new();
        for d in dirs {
            // Watching again is harmless, and renews a watch the folder's
            // deletion ended.
            if self.watcher.watch(&d, notify::RecursiveMode::NonRecursive).is_ok() {
                now.insert(d);
            }
        }
        self.dirs = now;
        *self.files.lock().unwrap() = files;
    }
}

/// How a file is known to the watcher: its folder resolved (links, `..`),
/// then its name, so that two spellings of one folder are one watch and
/// event paths match whichever spelling the scene used.
fn watch_key(p: &Path) -> PathBuf {
    let p = absolute(p);
    match (p.parent(), p.file_name()) {
        (Some(dir), Some(name)) => dir.canonicalize().map(|d| d.join(name)).unwrap_or(p.clone()),
        _ => p,
    }
}

/// `p` made absolute against the working folder, without resolving links
/// (events name the folder as it was watched).
pub fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// What the command line or the viewer puts on top of a scene's own
/// settings; they survive reloads.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    pub size: Option<(u32, u32)>,
    pub spp: Option<u32>,
    pub max_depth: Option<u32>,
    pub seed: Option<u64>,
    /// Replaces the scene's integrator (type and parameters).
    pub integrator: Option<NamedDesc>,
    /// Integrator parameters set on whichever integrator is used.
    pub set: Vec<(String, ParamValue)>,
    /// Replaces the scene's sampler (by name, its default parameters).
    pub sampler: Option<String>,
    /// Replaces the scene's light sampler (by name).
    pub light_sampler: Option<String>,
    /// How the scene file is read (Mitsuba's `-D` values).
    pub read: ReadOptions,
}

impl Overrides {
    pub fn apply(&self, desc: &mut SceneDesc) {
        if let Some((w, h)) = self.size {
            desc.camera.width = w;
            desc.camera.height = h;
        }
        if self.spp.is_some() {
            desc.render.spp = self.spp;
        }
        if self.max_depth.is_some() {
            desc.render.max_depth = self.max_depth;
        }
        if self.seed.is_some() {
            desc.render.seed = self.seed;
        }
        if let Some(kind) = &self.sampler {
            desc.render.sampler =
                Some(NamedDesc { kind: kind.clone(), params: Params::new(), origin: Default::default() });
        }
        if let Some(kind) = &self.light_sampler {
            desc.render.light_sampler =
                Some(NamedDesc { kind: kind.clone(), params: Params::new(), origin: Default::default() });
        }
        let mut integ = match &self.integrator {
            Some(i) => i.clone(),
            None => desc.integrator.clone().unwrap_or(NamedDesc {
                kind: desc.default_integrator().into(),
                params: Params::new(),
                origin: Default::default(),
            }),
        };
        // A max-depth override is the render setting; an integrator's own
        // `max_depth` would shadow it, whichever integrator it is (an
        // explicit `--set max_depth=..` still wins).
        if self.max_depth.is_some() {
            integ.params.remove(MAX_DEPTH_PARAM);
        }
        for (k, v) in &self.set {
            integ.params.set(k, v.clone(), None);
        }
        desc.integrator = Some(integ);
    }
}

/// Which parts of the description a reload changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Changed {
    pub camera: bool,
    pub render: bool,
    pub integrator: bool,
    pub textures: bool,
    pub materials: bool,
    pub media: bool,
    pub shapes: bool,
    pub lights: bool,
    /// A mesh, MTL or image file changed on disk.
    pub files: bool,
}

impl Changed {
    fn between(old: Option<&SceneDesc>, new: &SceneDesc, files: bool) -> Changed {
        let Some(old) = old else {
            return Changed {
                camera: true,
                render: true,
                integrator: true,
                textures: true,
                materials: true,
                media: true,
                shapes: true,
                lights: true,
                files: true,
            };
        };
        Changed {
            camera: old.camera != new.camera,
            render: old.render != new.render,
            integrator: old.integrator != new.integrator,
            textures: old.textures != new.textures,
            materials: old.materials != new.materials,
            media: old.media != new.media,
            shapes: old.shapes != new.shapes,
            lights: old.lights != new.lights,
            files,
        }
    }
}

impl std::fmt::Display for Changed {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let names = [
            ("camera", self.camera),
            ("render settings", self.render),
            ("integrator", self.integrator),
            ("textures", self.textures),
            ("materials", self.materials),
            ("media", self.media),
            ("shapes", self.shapes),
            ("lights", self.lights),
            ("files", self.files),
        ];
        let on: Vec<&str> = names.iter().filter(|(_, b)| *b).map(|(n, _)| *n).collect();
        f.write_str(&match on.len() {
            0 => "nothing".to_string(),
            n if n == names.len() => "everything".to_string(),
            _ => on.join(", "),
        })
    }
}

/// Build errors that do not say where they are (a shape naming a missing
/// material) say which scene they come from.
fn in_file(e: Error, path: &Path) -> Error {
    let msg = e.to_string();
    if msg.contains(".xml:")
        || msg.contains(".ron:")
        || msg.contains(".obj")
        || msg.contains(".mtl")
        || msg.starts_with('/')
    {
        e
    } else {
        Error::invalid(format!("{}: {msg}", path.display()))
    }
}

/// A successful (re)load.
pub struct Loaded {
    pub scene: Arc<Scene>,
    pub integrator: Arc<dyn Integrator>,
    /// The description with the overrides applied.
    pub desc: SceneDesc,
    pub changed: Changed,
    /// What the build redid.
    pub rebuilt: BuildCounters,
    pub warnings: Vec<String>,
    pub elapsed: Duration,
}

struct Good {
    /// As read, before overrides.
    read: SceneDesc,
    applied: SceneDesc,
    scene: Arc<Scene>,
    /// Every file the scene came from, with its stamp when it was read.
    stamps: Vec<(PathBuf, Option<Stamp>)>,
}

/// A scene file kept loaded: `reload` re-reads it and rebuilds what
/// changed; a failure leaves the last good scene in place.
pub struct Reloader {
    path: PathBuf,
    registries: Arc<Registries>,
    cache: SceneCache,
    good: Option<Good>,
    /// Includes of the last description read (good or not), for watching.
    includes: Vec<PathBuf>,
    /// The last attempt failed: the next good read is a reload even if it
    /// matches the last good scene (it clears the error).
    failed: bool,
}

/// How long a reload waits for a scene file that has vanished (an editor
/// deleting and re-creating it) before reporting it missing.
pub const VANISHED_GRACE: Duration = Duration::from_millis(1000);

impl Reloader {
    pub fn new(path: &Path, registries: Arc<Registries>) -> Reloader {
        Reloader {
            path: absolute(path),
            registries,
            cache: SceneCache::new(),
            good: None,
            includes: Vec::new(),
            failed: false,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The last good scene, if any.
    pub fn scene(&self) -> Option<&Arc<Scene>> {
        self.good.as_ref().map(|g| &g.scene)
    }

    /// Files to watch: the scene file, its includes, and what the scene
    /// was built from.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut v = vec![self.path.clone()];
        v.extend(self.includes.iter().cloned());
        if let Some(g) = &self.good {
            v.extend(g.stamps.iter().map(|(p, _)| p.clone()));
        }
        v.extend(self.cache.files());
        v.sort();
        v.dedup();
        v
    }

    /// Re-reads the scene file and rebuilds what changed. `Ok(None)`: the
    /// description and every file it depends on are as they were (and
    /// the overrides too), so there is nothing to do. `force` rebuilds the
    /// integrator and scene even then (the overrides changed).
    pub fn reload(&mut self, overrides: &Overrides, force: bool) -> Result<Option<Loaded>> {
        let r = self.try_reload(overrides, force || self.failed);
        self.failed = r.is_err();
        r
    }

    fn try_reload(&mut self, overrides: &Overrides, force: bool) -> Result<Option<Loaded>> {
        let start = Instant::now();
        let deadline = start + VANISHED_GRACE;
        while !self.path.exists() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        if !force {
            if let Some(g) = &self.good {
                if g.stamps.iter().all(|(p, s)| Stamp::still(s, p)) {
                    return Ok(None);
                }
            }
        }
        let scene_files_before: Vec<(PathBuf, Option<Stamp>)> = std::iter::once(self.path.clone())
            .chain(self.includes.iter().cloned())
            .map(|p| (p.clone(), Stamp::of(&p)))
            .collect();
        let read = read_desc_with(&self.path, &overrides.read)?;
        self.includes = read.include.iter().map(|p| absolute(p)).collect();
        let mut applied = read.clone();
        overrides.apply(&mut applied);
        // Dependencies other than the scene file and its includes.
        let deps_changed = self.good.as_ref().is_some_and(|g| {
            g.stamps
                .iter()
                .filter(|(p, _)| !scene_files_before.iter().any(|(q, _)| q == p))
                .any(|(p, s)| !Stamp::still(s, p))
        });
        let old = self.good.as_ref().map(|g| &g.applied);
        if !force && !deps_changed && old == Some(&applied) {
            // Saved without a change: remember the new stamps.
            if let Some(g) = &mut self.good {
                for (p, s) in &mut g.stamps {
                    *s = Stamp::of(p);
                }
            }
            return Ok(None);
        }
        let changed = Changed::between(old, &applied, deps_changed);
        let before = self.cache.counters();
        let integrator: Arc<dyn Integrator> = Arc::from(build_integrator(&applied, &self.registries)?);
        let (scene, warnings) = self.cache.build(&applied, &self.registries).map_err(|e| in_file(e, &self.path))?;
        let scene = Arc::new(scene);
        let mut stamps = scene_files_before;
        stamps.extend(self.cache.file_stamps().iter().cloned());
        for inc in &self.includes {
            if !stamps.iter().any(|(p, _)| p == inc) {
                stamps.push((inc.clone(), Stamp::of(inc)));
            }
        }
        let rebuilt = self.cache.counters().since(&before);
        self.good = Some(Good { read, applied: applied.clone(), scene: scene.clone(), stamps });
        Ok(Some(Loaded { scene, integrator, desc: applied, changed, rebuilt, warnings, elapsed: start.elapsed() }))
    }

    /// Applies new overrides to the last description read without reading
    /// the files again (the viewer's controls). `Ok(None)` when there is
    /// no good scene yet.
    pub fn apply(&mut self, overrides: &Overrides) -> Result<Option<Loaded>> {
        let Some(g) = &self.good else { return Ok(None) };
        let start = Instant::now();
        let mut applied = g.read.clone();
        overrides.apply(&mut applied);
        let changed = Changed::between(Some(&g.applied), &applied, false);
        let before = self.cache.counters();
        let integrator: Arc<dyn Integrator> = Arc::from(build_integrator(&applied, &self.registries)?);
        let scene = if applied.camera == g.applied.camera && applied.render == g.applied.render {
            g.scene.clone()
        } else {
            Arc::new(self.cache.build(&applied, &self.registries)?.0)
        };
        let rebuilt = self.cache.counters().since(&before);
        let g = self.good.as_mut().unwrap();
        g.applied = applied.clone();
        g.scene = scene.clone();
        Ok(Some(Loaded {
            scene,
            integrator,
            desc: applied,
            changed,
            rebuilt,
            warnings: Vec::new(),
            elapsed: start.elapsed(),
        }))
    }
}
