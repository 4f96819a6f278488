//! Plugins: crates that add BxDFs, textures, lights or integrators to the
//! registries, linked in or loaded at run time from a shared library.
//!
//! A plugin implements [`Plugin`] (a name and one `build` that registers
//! everything) and calls [`export_plugin!`](crate::export_plugin) once. The
//! host loads it with [`load_plugin`]; from then on scenes name what it
//! registered like any built-in.
//!
//! # ABI rules
//!
//! Rust has no stable ABI, so a plugin and the host share types (`Params`,
//! `Material`, `Scene`, trait objects) only because both were compiled the
//! same way from the same source. What the loader enforces and what a
//! plugin must respect:
//!
//! 1. **One entry symbol, one header.** The library exports
//!    `extern "C" fn caustic_plugin_entry() -> *const PluginHeader`. The
//!    `#[repr(C)]` [`PluginHeader`] starts with a magic number, the header
//!    version and the ABI fingerprint; the loader reads these, and nothing
//!    of the plugin runs before they match.
//! 2. **Same fingerprint.** [`ABI_FINGERPRINT`] (made by `build.rs`) holds the
//!    caustic version, a hash of the library's source, the full `rustc -vV`,
//!    the target, the cargo profile, debug assertions, the panic strategy,
//!    the enabled features (but `viewer`, which changes no type a plugin
//!    sees) and RUSTFLAGS. A plugin carries the fingerprint
//!    of the caustic it was compiled against; any difference is refused with
//!    an error that says what to rebuild (`rebuild the plugin with
//!    cargo build --release -p NAME`). `rust-toolchain.toml` pins the
//!    compiler so that a rebuild is all it takes. Dependencies are not in the
//!    fingerprint: build plugins in this workspace (one `Cargo.lock`).
//! 3. **Panics are caught inside the plugin.** A cdylib links its own copy
//!    of std, and a panic thrown by that copy cannot be caught by the
//!    host's `catch_unwind`: the host aborts with "Rust cannot catch foreign
//!    exceptions". So every host-to-plugin call goes through code compiled
//!    into the plugin that catches there: the `create` function the macro
//!    generates, the plugin's `name` and `build`, every factory it
//!    registers (wrapped after `build` returns, whatever way they were
//!    made), every per-sample BxDF call (the `guarded_*` methods of
//!    [`PluginMaterial`](crate::bxdf::PluginMaterial), instantiated for the
//!    plugin's type), and an integrator's `render_pass`. A panic in `build`,
//!    `create` or a factory becomes an [`Error`]; a panicking BxDF call
//!    counts in [`plugin_panics`] and returns black (no sample, `f` = 0,
//!    `pdf` = 0, no lobes); a panicking integrator pass is logged, counted
//!    and ends the render as cancelled. Not covered: `Drop` of a plugin's
//!    objects (it must not panic), and host callbacks a plugin calls.
//! 4. **Keys are strings, values a closed enum.** Registries are keyed by
//!    name and parameters are [`ParamValue`](crate::registry::ParamValue);
//!    no `TypeId` or `Any` crosses the boundary.
//! 5. **Statics are per copy.** The plugin has its own copy of every static
//!    of caustic and its dependencies: its `log` macros go to no logger,
//!    rayon's global pool would be a second pool, and caustic's counters in
//!    the plugin are not the host's. The host owns parallelism: BxDFs are
//!    called from the host's render threads and must not start threads or
//!    use rayon (the render context gives them nothing to run on). Report
//!    through return values and errors.
//! 6. **One allocator.** Host and plugin free each other's allocations, so
//!    neither may set a `#[global_allocator]` (both use the system `malloc`).
//! 7. **Never unloaded.** A plugin's code may be referenced by any object it
//!    made, so libraries are never closed. Every load, including a reload
//!    after a rebuild, copies the file to a fresh name in
//!    `$TMPDIR/caustic-plugins/` (the dynamic loader would return the
//!    already-loaded copy for the same path), opens the copy and leaks the
//!    handle on purpose. On Unix the copy is deleted right after opening
//!    (the mapping stays valid).
//! 8. **Not linked twice.** The entry symbol is unmangled: two plugins
//!    linked statically into one binary would clash, so a statically linked
//!    plugin must not call the macro.
//!
//! # Where plugins are found
//!
//! [`search_paths`] are folders in which every shared library
//! (`lib*.so`, `*.dylib`, `*.dll`) is a plugin to load at start-up, in
//! this order:
//! 1. each entry of `$CAUSTIC_PLUGIN_PATH` (separated like `$PATH`);
//! 2. `plugins/` next to the caustic executable (an installed layout);
//! 3. `$XDG_DATA_HOME/caustic/plugins` (default
//!    `~/.local/share/caustic/plugins`; `%APPDATA%\caustic\plugins` on
//!    Windows).
//!
//! A bare name (`--plugin oren_nayar`) is resolved by [`find_plugin`] to
//! `liboren_nayar.so` in those folders and then in the executable's own
//! folder, which is where `cargo build --release -p oren_nayar` puts it
//! (`target/release/`, beside `target/release/caustic`). The executable's
//! own folder is not auto-loaded: the workspace's test plugins live there.
//!
//! # Write a BxDF plugin
//!
//! 1. Make a crate beside the others and add it to `[workspace] members`
//!    in the root `Cargo.toml`: `cargo new --lib plugins/my_bxdf`.
//! 2. Its `Cargo.toml`:
//!    ```toml
//!    [package]
//!    name = "my_bxdf"
//!    version = "0.1.0"
//!    edition = "2021"
//!    publish = false
//!
//!    [lib]
//!    crate-type = ["rlib", "cdylib"]
//!
//!    [dependencies]
//!    caustic = { path = "../.." }
//!    ```
//! 3. Its `src/lib.rs`: a plain [`BxdfModel`](crate::bxdf::BxdfModel)
//!    struct (local frame, z = normal, `f` without the cosine, `pdf` per
//!    solid angle), registered with one call, and the macro:
//!    ```ignore
//!    use caustic::bxdf::{bxdf_entry, BsdfSample, BxdfFlags, BxdfModel, TexturedModel, TransportMode};
//!    use caustic::math::{warp, Rgb, Vec3, INV_PI};
//!    use caustic::registry::{param, ParamKind, ParamValue, Registries};
//!
//!    #[derive(Clone, Copy)]
//!    pub struct Tinted { pub r: Rgb }
//!
//!    impl BxdfModel for Tinted {
//!        fn f(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> Rgb {
//!            if wo.z > 0.0 && wi.z > 0.0 { self.r * INV_PI } else { Rgb::BLACK }
//!        }
//!        fn sample_f(&self, wo: Vec3, _uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
//!            let wi = warp::cosine_hemisphere(u[0], u[1]);
//!            let pdf = self.pdf(wo, wi, mode);
//!            (pdf > 0.0).then(|| BsdfSample { wi, f: self.f(wo, wi, mode), pdf, delta: false, eta: 1.0 })
//!        }
//!        fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
//!            if wo.z > 0.0 && wi.z > 0.0 { warp::cosine_hemisphere_pdf(wi.z) } else { 0.0 }
//!        }
//!        fn flags(&self) -> BxdfFlags {
//!            BxdfFlags { reflection: true, ..Default::default() }
//!        }
//!    }
//!
//!    pub struct MyPlugin;
//!
//!    impl caustic::plugin::Plugin for MyPlugin {
//!        fn name(&self) -> &str {
//!            "my_bxdf"
//!        }
//!        fn build(&self, r: &mut Registries) -> caustic::Result<()> {
//!            let params = vec![param("reflectance", ParamKind::Spectrum, ParamValue::Float(0.5), "albedo in [0, 1]")];
//!            r.bxdfs.register("tinted", bxdf_entry("a Lambertian example", params, |p, ctx| {
//!                let refl = ctx.tex_param(p, "reflectance")?; // a constant or a texture
//!                Ok(TexturedModel::new(move |uv| Tinted { r: refl.eval(uv) }))
//!            }))
//!        }
//!    }
//!
//!    caustic::export_plugin!(MyPlugin);
//!    ```
//!    With constant parameters only, return `ConstantModel(Tinted { .. })`
//!    instead of a `TexturedModel`.
//! 4. Build it with the same profile as caustic:
//!    `cargo build --release -p my_bxdf` makes `target/release/libmy_bxdf.so`.
//! 5. Load it (`caustic render scene.ron --plugin my_bxdf`, a path, or a
//!    copy in a plugin folder) and name it in the scene:
//!    `materials: [(name: "rough", type: "tinted", params: {"reflectance": 0.8})]`;
//!    the shipped example is `plugins/oren_nayar`:
//!    `materials: [(name: "rough", type: "oren_nayar", params: {"sigma": 20.0})]`.
//! 6. Check it: `caustic::bxdf::conformance::check_all("tinted", &bxdf, false)`
//!    runs the chi-square, normalisation, furnace, reciprocity, NaN and
//!    consistency checks every built-in passes (see `tests/plugins.rs`).

use crate::error::{Error, Result};
use crate::film::Film;
use crate::integrator::{Integrator, PassContext, PassStats};
use crate::registry::{CheckedParams, Registries, Registry};
use crate::scene::Scene;
use std::any::Any;
use std::collections::BTreeMap;
use std::ffi::{c_char, CStr};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};

include!(concat!(env!("OUT_DIR"), "/abi_fingerprint.rs"));

/// A plugin: registers what it adds. `build` gets empty registries; what it
/// registered is merged into the host's when it returns, all or nothing (a
/// name the host already has is an error, and then nothing is added).
pub trait Plugin: Send + Sync {
    fn name(&self) -> &str;
    fn build(&self, registries: &mut Registries) -> Result<()>;
}

// ---------------------------------------------------------------------------
// Panics

/// What a caught panic said. Boxed so that a guarded call's
/// `Result<Rgb, PluginPanic>` is 16 bytes (24 with a bare `String`) and
/// comes back in registers.
#[allow(clippy::box_collection)]
pub struct PluginPanic(Box<String>);

impl PluginPanic {
    #[cold]
    fn from_payload(payload: Box<dyn Any + Send>) -> PluginPanic {
        let msg = if let Some(s) = payload.downcast_ref::<&str>() {
            s.to_string()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "(a panic without a message)".to_string()
        };
        PluginPanic(Box::new(msg))
    }

    pub fn message(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for PluginPanic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl fmt::Debug for PluginPanic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PluginPanic({:?})", self.0)
    }
}

/// Runs `f`, turning a panic into `Err`. It only catches panics of the
/// copy of std it is compiled into, so the host calls it only through code
/// that the plugin compiled (see the module docs, rule 3).
#[inline]
pub fn catch_panic<R>(f: impl FnOnce() -> R) -> Result<R, PluginPanic> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => Ok(r),
        Err(payload) => Err(PluginPanic::from_payload(payload)),
    }
}

static PANICS: AtomicU64 = AtomicU64::new(0);
static FIRST_PANIC: OnceLock<String> = OnceLock::new();

/// Plugin calls that panicked since start-up (per-sample BxDF calls and
/// integrator passes; factory panics are errors instead), for the render
/// summary.
pub fn plugin_panics() -> u64 {
    PANICS.load(Ordering::Relaxed)
}

/// The message of the first counted plugin panic.
pub fn first_plugin_panic() -> Option<&'static str> {
    FIRST_PANIC.get().map(String::as_str)
}

/// Counts a panic caught in a plugin call; the first one is logged.
#[cold]
#[inline(never)]
pub fn record_panic(p: &PluginPanic) {
    report_panic(p.message());
}

/// The host's panic sink, handed to plugins as a function pointer so that
/// the count lands in the host's static, not in the plugin's copy of it.
fn report_panic(msg: &str) {
    PANICS.fetch_add(1, Ordering::Relaxed);
    if FIRST_PANIC.set(msg.to_string()).is_ok() {
        log::error!(
            "a plugin panicked: {msg}; the call counts as black (no light), and later plugin panics are only counted"
        );
    }
}

/// Prints the first few panics of a loaded plugin and then only a notice:
/// a panicking BxDF would otherwise print once per sample. Installed in the
/// plugin's copy of std (called from the plugin's `create`), so the host's
/// hook is untouched.
fn install_quiet_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    static SHOWN: AtomicU64 = AtomicU64::new(0);
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| match SHOWN.fetch_add(1, Ordering::Relaxed) {
            0..3 => default(info),
            3 => eprintln!("(further panics in this plugin are not printed; caustic counts them)"),
            _ => {}
        }));
    });
}

// ---------------------------------------------------------------------------
// The header

/// The symbol every plugin library exports.
pub const ENTRY_SYMBOL: &str = "caustic_plugin_entry";
pub const PLUGIN_MAGIC: [u8; 8] = *b"caustic\0";
/// Version of [`PluginHeader`]'s layout. Every version starts with
/// `magic`, `header_version` and `abi_fingerprint`, in that order.
pub const PLUGIN_HEADER_VERSION: u32 = 1;

/// What `caustic_plugin_entry` returns (a pointer to a static).
#[repr(C)]
pub struct PluginHeader {
    pub magic: [u8; 8],
    pub header_version: u32,
    /// NUL-terminated: the [`ABI_FINGERPRINT`] of the caustic the plugin was
    /// compiled against.
    pub abi_fingerprint: *const c_char,
    /// NUL-terminated: the plugin crate's package name and version.
    pub package: *const c_char,
    pub package_version: *const c_char,
    /// Makes the plugin; called only once the fingerprint matched, so a
    /// Rust-ABI function is safe here.
    pub create: CreateFn,
}

pub type CreateFn = fn() -> Result<Box<dyn PluginObject>>;

// Only pointers to immutable statics.
unsafe impl Sync for PluginHeader {}

impl PluginHeader {
    pub const fn new(package: &'static CStr, package_version: &'static CStr, create: CreateFn) -> PluginHeader {
        PluginHeader {
            magic: PLUGIN_MAGIC,
            header_version: PLUGIN_HEADER_VERSION,
            abi_fingerprint: ABI_FINGERPRINT_C.as_ptr(),
            package: package.as_ptr(),
            package_version: package_version.as_ptr(),
            create,
        }
    }
}

/// A NUL-terminated literal as a `CStr`, in const context (for the macro).
#[doc(hidden)]
pub const fn c_str(s: &'static str) -> &'static CStr {
    match CStr::from_bytes_with_nul(s.as_bytes()) {
        Ok(c) => c,
        Err(_) => panic!("not NUL-terminated"),
    }
}

/// Exports `caustic_plugin_entry` for a plugin: `export_plugin!(MyPlugin)`
/// with a unit struct, or any expression that makes the plugin
/// (`export_plugin!(MyPlugin::new())`). The expression runs when the host
/// loads the library, under `catch_unwind`.
#[macro_export]
macro_rules! export_plugin {
    ($plugin:expr) => {
        #[doc(hidden)]
        #[unsafe(no_mangle)]
        pub extern "C" fn caustic_plugin_entry() -> *const $crate::plugin::PluginHeader {
            fn create() -> $crate::Result<::std::boxed::Box<dyn $crate::plugin::PluginObject>> {
                $crate::plugin::guarded_create(|| $plugin)
            }
            static HEADER: $crate::plugin::PluginHeader = $crate::plugin::PluginHeader::new(
                $crate::plugin::c_str(concat!(env!("CARGO_PKG_NAME"), "\0")),
                $crate::plugin::c_str(concat!(env!("CARGO_PKG_VERSION"), "\0")),
                create,
            );
            &HEADER
        }
    };
}

/// The host's view of a plugin: its calls with panics caught on the
/// plugin's side. Made by [`export_plugin!`](crate::export_plugin).
#[doc(hidden)]
pub trait PluginObject: Send + Sync {
    fn name(&self) -> Result<String>;
    /// Builds into empty registries whose factories are guarded.
    fn stage(&self, report: fn(&str)) -> Result<Registries>;
}

struct Guarded<P>(P);

impl<P: Plugin> PluginObject for Guarded<P> {
    fn name(&self) -> Result<String> {
        catch_panic(|| self.0.name().to_string()).map_err(|p| Error::Invalid(format!("panicked in Plugin::name: {p}")))
    }
    fn stage(&self, report: fn(&str)) -> Result<Registries> {
        stage(&self.0, report)
    }
}

/// The macro's `create`: makes the plugin under `catch_unwind`.
#[doc(hidden)]
pub fn guarded_create<P: Plugin + 'static>(make: impl FnOnce() -> P) -> Result<Box<dyn PluginObject>> {
    install_quiet_panic_hook();
    match catch_panic(make) {
        Ok(p) => Ok(Box::new(Guarded(p))),
        Err(p) => Err(Error::Invalid(format!("panicked while being created: {p}"))),
    }
}

// ---------------------------------------------------------------------------
// Staging: build into empty registries, then guard every factory

/// Runs `plugin.build` on empty registries and wraps what it registered so
/// that no call can unwind out of the plugin. Runs in the plugin's code
/// when the plugin is a library (through [`PluginObject::stage`]), so the
/// wrappers are the plugin's too.
fn stage(plugin: &dyn Plugin, report: fn(&str)) -> Result<Registries> {
    let name = catch_panic(|| plugin.name().to_string()).unwrap_or_else(|_| "?".into());
    let mut staged = Registries::empty();
    match catch_panic(|| plugin.build(&mut staged)) {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(e),
        Err(p) => return Err(Error::Invalid(format!("plugin '{name}' panicked in build: {p}"))),
    }
    // Destructured so that a new kind of registry cannot be left unguarded.
    let Registries { bxdfs, textures, lights, integrators } = &mut staged;
    guard_factories(bxdfs, &name, |_, m| m);
    guard_factories(textures, &name, |_, t| t);
    guard_factories(lights, &name, |_, l| l);
    guard_factories(integrators, &name, move |what, inner| {
        Box::new(GuardedIntegrator { inner, what: what.to_string(), report }) as Box<dyn Integrator>
    });
    Ok(staged)
}

fn guard_factories<T: 'static, Ctx: 'static>(
    reg: &mut Registry<T, Ctx>,
    plugin: &str,
    wrap: impl Fn(&str, T) -> T + Clone + Send + Sync + 'static,
) {
    let kind = reg.kind();
    for (name, entry) in reg.entries_mut() {
        let what = format!("{kind} '{name}' (plugin '{plugin}')");
        let inner = entry.factory.clone();
        let wrap = wrap.clone();
        entry.factory = Arc::new(move |p: &CheckedParams, ctx: &Ctx| match catch_panic(|| inner(p, ctx)) {
            Ok(made) => made.map(|t| wrap(&what, t)),
            Err(panic) => Err(Error::Invalid(format!("{what} panicked while being created: {panic}"))),
        });
    }
}

/// A plugin's integrator with its passes under `catch_unwind`.
struct GuardedIntegrator {
    inner: Box<dyn Integrator>,
    what: String,
    report: fn(&str),
}

impl Integrator for GuardedIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        match catch_panic(|| self.inner.render_pass(scene, film, ctx)) {
            Ok(stats) => stats,
            Err(p) => {
                (self.report)(&format!("{} panicked in render_pass: {p}", self.what));
                PassStats { cancelled: true, ..Default::default() }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Loading

/// A plugin that was added to registries.
#[derive(Clone, Debug)]
pub struct LoadedPlugin {
    /// What [`Plugin::name`] says.
    pub name: String,
    /// The plugin crate's package name and version (empty when linked in).
    pub package: String,
    pub version: String,
    /// The library it came from (empty when linked in).
    pub path: PathBuf,
    /// `(kind, name)` of everything it registered.
    pub registered: Vec<(&'static str, String)>,
}

/// Adds a plugin linked into this binary, through the same staging and
/// guards as a loaded one.
pub fn add_plugin(plugin: &dyn Plugin, registries: &mut Registries) -> Result<LoadedPlugin> {
    let name = catch_panic(|| plugin.name().to_string())
        .map_err(|p| Error::Invalid(format!("a plugin panicked in Plugin::name: {p}")))?;
    let staged = stage(plugin, report_panic)?;
    let registered = registries.merge(staged, &format!("plugin {name} (linked in)"))?;
    Ok(LoadedPlugin { name, package: String::new(), version: String::new(), path: PathBuf::new(), registered })
}

/// Loads the plugin library at `path` and adds what it registers to
/// `registries`. The fingerprint is checked before any plugin code runs;
/// the library is never unloaded (a copy of it is opened, see the module
/// docs), so loading the same path again after a rebuild loads the new
/// code, into registries that do not yet have its names.
pub fn load_plugin(path: &Path, registries: &mut Registries) -> Result<LoadedPlugin> {
    let shown = path.display().to_string();
    let fail = |msg: String| Error::Invalid(format!("{shown}: {msg}"));
    std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let lib = open_copy(path)?;
    // SAFETY: the symbol's type is the one `export_plugin!` defines; a
    // library that exports the name with another type is not a plugin.
    let entry =
        unsafe { lib.get::<unsafe extern "C" fn() -> *const PluginHeader>(ENTRY_SYMBOL.as_bytes()) }.map_err(|_| {
            fail(format!(
                "not a caustic plugin: it exports no `{ENTRY_SYMBOL}` (a plugin crate calls `caustic::export_plugin!`)"
            ))
        })?;
    // SAFETY: the entry returns a pointer to a static header.
    let header = unsafe { entry() };
    // SAFETY: read_header reads only the fields its version check allows.
    let info = unsafe { read_header(header) }.map_err(fail)?;
    let package = if info.package.is_empty() { package_from_file(path) } else { info.package.clone() };
    check_fingerprint(&package, &info.fingerprint, ABI_FINGERPRINT).map_err(fail)?;
    // SAFETY: same version and fingerprint, so the layout is this build's.
    let create = unsafe { (*header).create };
    let object: &'static dyn PluginObject = Box::leak(create().map_err(|e| fail(format!("plugin {package}: {e}")))?);
    let name = object.name().map_err(|e| fail(format!("plugin {package}: {e}")))?;
    let staged = object.stage(report_panic).map_err(|e| fail(format!("plugin {package}: {e}")))?;
    let registered = registries.merge(staged, &format!("plugin {name} ({shown})"))?;
    Ok(LoadedPlugin { name, package, version: info.version, path: path.to_path_buf(), registered })
}

/// Copies the library to a fresh name, opens the copy and leaks the handle.
fn open_copy(path: &Path) -> Result<&'static libloading::Library> {
    static LOADS: AtomicU64 = AtomicU64::new(0);
    let dir = std::env::temp_dir().join("caustic-plugins");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_else(|| "plugin".into());
    let copy = dir.join(format!("{}-{}-{file}", std::process::id(), LOADS.fetch_add(1, Ordering::Relaxed)));
    std::fs::copy(path, &copy).map_err(|e| Error::io(path, e))?;
    let opened = open_library(&copy);
    if cfg!(unix) {
        // The mapping outlives the name; nothing to clean up at exit.
        let _ = std::fs::remove_file(&copy);
    }
    let lib = opened.map_err(|e| Error::Invalid(format!("{}: cannot load the plugin library: {e}", path.display())))?;
    Ok(Box::leak(Box::new(lib)))
}

#[cfg(unix)]
fn open_library(p: &Path) -> Result<libloading::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: running a library's initialisers is what loading a plugin
    // means; RTLD_NOW reports missing symbols here rather than mid-render.
    unsafe { Library::open(Some(p), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

#[cfg(not(unix))]
fn open_library(p: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: as above.
    unsafe { libloading::Library::new(p) }
}

struct HeaderInfo {
    fingerprint: String,
    package: String,
    version: String,
}

/// # Safety
/// `h` is null or points to a header of some version (at least its
/// magic, version and fingerprint fields).
unsafe fn read_header(h: *const PluginHeader) -> Result<HeaderInfo, String> {
    if h.is_null() {
        return Err(format!("not a caustic plugin: `{ENTRY_SYMBOL}` returned no header"));
    }
    let magic = std::ptr::read_unaligned(std::ptr::addr_of!((*h).magic));
    if magic != PLUGIN_MAGIC {
        return Err("not a caustic plugin: its header has the wrong magic number".into());
    }
    let version = std::ptr::read(std::ptr::addr_of!((*h).header_version));
    if version != PLUGIN_HEADER_VERSION {
        return Err(format!(
            "plugin header version {version}, this caustic reads version {PLUGIN_HEADER_VERSION}: rebuild the plugin against this caustic"
        ));
    }
    let text =
        |p: *const c_char| if p.is_null() { String::new() } else { CStr::from_ptr(p).to_string_lossy().into_owned() };
    Ok(HeaderInfo {
        fingerprint: text((*h).abi_fingerprint),
        package: text((*h).package),
        version: text((*h).package_version),
    })
}

/// `liboren_nayar.so` -> `oren_nayar`.
fn package_from_file(path: &Path) -> String {
    let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = file.strip_suffix(std::env::consts::DLL_SUFFIX).unwrap_or(&file);
    stem.strip_prefix(std::env::consts::DLL_PREFIX).unwrap_or(stem).to_string()
}

fn parse_fingerprint(fp: &str) -> BTreeMap<&str, &str> {
    fp.lines().filter_map(|l| l.split_once(": ")).collect()
}

/// `Ok` when `plugin` (the fingerprint a plugin carries) equals `host`;
/// else what differs and the command that rebuilds `package`.
pub fn check_fingerprint(package: &str, plugin: &str, host: &str) -> Result<(), String> {
    if plugin == host {
        return Ok(());
    }
    let (p, h) = (parse_fingerprint(plugin), parse_fingerprint(host));
    let rustc = |m: &BTreeMap<&str, &str>| m.get("rustc").map_or("an unknown rustc".to_string(), |r| r.to_string());
    let profile = |m: &BTreeMap<&str, &str>| m.get("profile").copied().unwrap_or("unknown").to_string();
    let mut keys: Vec<&str> = p.keys().chain(h.keys()).copied().collect();
    keys.sort();
    keys.dedup();
    let differ: Vec<String> = keys
        .into_iter()
        .filter(|k| p.get(k) != h.get(k))
        .map(|k| match (k.starts_with("rustc"), p.get(k), h.get(k)) {
            (false, Some(a), Some(b)) => format!("{k} ({a} vs {b})"),
            _ => k.to_string(),
        })
        .collect();
    let release = if h.get("profile") == Some(&"release") { " --release" } else { "" };
    Err(format!(
        "plugin {package} was built with {} / profile {}; this caustic is {} / profile {}: rebuild the plugin with \
         `cargo build{release} -p {package}` (the ABI fingerprints differ in: {})",
        rustc(&p),
        profile(&p),
        rustc(&h),
        profile(&h),
        if differ.is_empty() { "formatting".to_string() } else { differ.join(", ") }
    ))
}

// ---------------------------------------------------------------------------
// Where plugins are

/// The folders whose libraries are all plugins to load at start-up, in
/// order (see the module docs). Folders that do not exist are included;
/// [`plugin_files`] of them is empty.
pub fn search_paths() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("CAUSTIC_PLUGIN_PATH")
        .map(|v| std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect())
        .unwrap_or_default();
    if let Some(exe_dir) = exe_dir() {
        dirs.push(exe_dir.join("plugins"));
    }
    if let Some(data) = data_dir() {
        dirs.push(data.join("caustic").join("plugins"));
    }
    dirs
}

fn exe_dir() -> Option<PathBuf> {
    std::env::current_exe().ok()?.parent().map(Path::to_path_buf)
}

fn data_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if cfg!(windows) {
        var("APPDATA")
    } else {
        var("XDG_DATA_HOME").or_else(|| var("HOME").map(|h| h.join(".local").join("share")))
    }
}

/// The shared libraries in `dir`, sorted; empty when it does not exist.
pub fn plugin_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.file_name().and_then(|f| f.to_str()).is_some_and(|f| {
                    f.starts_with(std::env::consts::DLL_PREFIX) && f.ends_with(std::env::consts::DLL_SUFFIX)
                })
        })
        .collect();
    files.sort();
    files
}

/// A plugin given by name (`oren_nayar`): the first `liboren_nayar.so` in
/// [`search_paths`], then in the executable's own folder.
pub fn find_plugin(name: &str) -> Option<PathBuf> {
    let file = format!("{}{name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    search_paths().into_iter().chain(exe_dir()).map(|d| d.join(&file)).find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::{
        bxdf_entry, BsdfSample, BxdfFlags, BxdfModel, DiffuseBxdf, Material, PluginMaterial, TransportMode,
    };
    use crate::error::Location;
    use crate::math::{Rgb, Vec2, Vec3};
    use crate::registry::{param, BuildContext, ParamKind, ParamValue, Params};

    const HOST: &str = "caustic-plugin-abi: 1\ncaustic: 0.1.0\nsource: 00000000000000aa\nprofile: release\nfeatures: (none)\nrustc: rustc 1.95.0 (59807616e 2026-01-01)\nrustc-release: 1.95.0\n";

    #[test]
    fn equal_fingerprints_match() {
        assert_eq!(check_fingerprint("p", HOST, HOST), Ok(()));
        assert_eq!(check_fingerprint("p", ABI_FINGERPRINT, ABI_FINGERPRINT), Ok(()));
    }

    #[test]
    fn a_mismatch_says_what_differs_and_what_to_rebuild() {
        let plugin = HOST
            .replace("profile: release", "profile: debug")
            .replace("rustc: rustc 1.95.0 (59807616e 2026-01-01)", "rustc: rustc 1.94.1 (e408947bf 2025-12-01)")
            .replace("rustc-release: 1.95.0", "rustc-release: 1.94.1")
            .replace("source: 00000000000000aa", "source: 00000000000000bb");
        let e = check_fingerprint("oren_nayar", &plugin, HOST).unwrap_err();
        assert_eq!(
            e,
            "plugin oren_nayar was built with rustc 1.94.1 (e408947bf 2025-12-01) / profile debug; this caustic is \
             rustc 1.95.0 (59807616e 2026-01-01) / profile release: rebuild the plugin with \
             `cargo build --release -p oren_nayar` (the ABI fingerprints differ in: profile (debug vs release), \
             rustc, rustc-release, source (00000000000000bb vs 00000000000000aa))"
        );
        // A debug host asks for a debug rebuild; garbage is still refused.
        let e = check_fingerprint("x", "garbage", &HOST.replace("profile: release", "profile: debug")).unwrap_err();
        assert!(
            e.contains("built with an unknown rustc / profile unknown;") && e.contains("`cargo build -p x`"),
            "{e}"
        );
    }

    #[test]
    fn this_builds_fingerprint_names_compiler_profile_and_source() {
        let fp = parse_fingerprint(ABI_FINGERPRINT);
        assert!(fp["rustc"].starts_with("rustc 1."), "{ABI_FINGERPRINT}");
        assert!(["release", "debug"].contains(&fp["profile"]), "{ABI_FINGERPRINT}");
        assert_eq!(fp["caustic"], env!("CARGO_PKG_VERSION"));
        assert_eq!(fp["source"].len(), 16);
        assert!(fp.contains_key("rustc-commit-hash") && fp.contains_key("target"), "{ABI_FINGERPRINT}");
        assert_eq!(ABI_FINGERPRINT_C.to_str().unwrap(), ABI_FINGERPRINT);
    }

    #[test]
    fn library_names_give_the_package() {
        let f = format!("{}oren_nayar{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
        assert_eq!(package_from_file(&Path::new("/x").join(f)), "oren_nayar");
    }

    /// A plugin whose behaviour the test picks.
    struct TestPlugin(&'static str);

    struct Panicky;

    impl PluginMaterial for Panicky {
        fn f(&self, _: Vec2, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
            panic!("f of a test plugin")
        }
        fn sample_f(&self, _: Vec2, _: Vec3, _: f32, _: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
            panic!("sample_f of a test plugin")
        }
        fn pdf(&self, _: Vec2, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
            panic!("pdf of a test plugin")
        }
        fn flags(&self, _: Vec2) -> BxdfFlags {
            panic!("flags of a test plugin")
        }
    }

    impl Plugin for TestPlugin {
        fn name(&self) -> &str {
            self.0
        }
        fn build(&self, r: &mut Registries) -> Result<()> {
            let lambert = |_: &CheckedParams, _: &BuildContext| {
                Ok(crate::bxdf::ConstantModel(DiffuseBxdf { r: Rgb::splat(0.5) }))
            };
            match self.0 {
                "panics in build" => panic!("build of a test plugin"),
                "clashes" => {
                    r.bxdfs.register("lambert_copy", bxdf_entry("", vec![], lambert))?;
                    r.bxdfs.register("diffuse", bxdf_entry("", vec![], lambert))
                }
                _ => {
                    r.bxdfs.register("lambert_copy", bxdf_entry("", vec![], lambert))?;
                    r.bxdfs.register(
                        "panics_in_factory",
                        bxdf_entry("", vec![param("x", ParamKind::Float, ParamValue::Float(1.0), "")], |p, _| {
                            if p.float("x") > 0.0 {
                                panic!("factory of a test plugin");
                            }
                            Ok(Panicky)
                        }),
                    )
                }
            }
        }
    }

    fn create(r: &Registries, name: &str, params: &Params) -> Result<Material> {
        r.bxdfs.create(name, params, &BuildContext::default(), &Location::default())
    }

    #[test]
    fn a_panic_in_build_is_an_error_and_registers_nothing() {
        let mut r = Registries::with_builtins();
        let e = add_plugin(&TestPlugin("panics in build"), &mut r).unwrap_err().to_string();
        assert_eq!(e, "plugin 'panics in build' panicked in build: build of a test plugin");
        assert_eq!(r.bxdfs.names().count(), Registries::with_builtins().bxdfs.names().count());
    }

    #[test]
    fn a_name_clash_registers_nothing() {
        let mut r = Registries::with_builtins();
        let e = add_plugin(&TestPlugin("clashes"), &mut r).unwrap_err().to_string();
        assert_eq!(e, "bxdf 'diffuse' is registered twice (built-in and plugin clashes (linked in))");
        assert!(r.bxdfs.get("lambert_copy").is_none());
    }

    #[test]
    fn a_panic_in_a_factory_is_an_error_and_a_panic_per_sample_is_black_and_counted() {
        let mut r = Registries::with_builtins();
        let loaded = add_plugin(&TestPlugin("test"), &mut r).unwrap();
        assert_eq!(
            loaded.registered,
            vec![("bxdf", "lambert_copy".to_string()), ("bxdf", "panics_in_factory".to_string())]
        );
        assert_eq!(r.bxdfs.get("lambert_copy").unwrap().origin, "plugin test (linked in)");

        let e = create(&r, "panics_in_factory", &Params::new()).unwrap_err().to_string();
        assert_eq!(
            e,
            "bxdf 'panics_in_factory' (plugin 'test') panicked while being created: factory of a test plugin"
        );
        assert!(create(&r, "lambert_copy", &Params::new()).is_ok(), "the process goes on");

        let m = create(&r, "panics_in_factory", &Params::new().with("x", ParamValue::Float(0.0))).unwrap();
        let b = m.bxdf(Vec2::ZERO);
        let before = plugin_panics();
        assert_eq!(b.f(Vec3::Z, Vec3::Z, TransportMode::Radiance), Rgb::BLACK);
        assert_eq!(b.pdf(Vec3::Z, Vec3::Z, TransportMode::Radiance), 0.0);
        assert!(b.sample_f(Vec3::Z, 0.5, [0.5, 0.5], TransportMode::Radiance).is_none());
        assert_eq!(b.flags(), BxdfFlags::default());
        // Other tests may panic concurrently, so at least these four.
        assert!(plugin_panics() >= before + 4);
        assert!(first_plugin_panic().is_some_and(|m| m.ends_with("of a test plugin")));
    }

    #[test]
    fn a_plugin_lambert_equals_the_built_in() {
        let mut r = Registries::with_builtins();
        add_plugin(&TestPlugin("test"), &mut r).unwrap();
        let m = create(&r, "lambert_copy", &Params::new()).unwrap();
        assert!(matches!(m, Material::Plugin(_)) && !m.uses_uv());
        let (wo, wi) = (Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.0, -0.28, 0.96));
        let (p, b) = (m.bxdf(Vec2::ZERO), DiffuseBxdf { r: Rgb::splat(0.5) });
        assert_eq!(p.f(wo, wi, TransportMode::Radiance), b.f(wo, wi, TransportMode::Radiance));
        assert_eq!(p.pdf(wo, wi, TransportMode::Radiance), b.pdf(wo, wi, TransportMode::Radiance));
        let (s, t) = (
            p.sample_f(wo, 0.3, [0.2, 0.7], TransportMode::Radiance).unwrap(),
            b.sample_f(wo, 0.3, [0.2, 0.7], TransportMode::Radiance).unwrap(),
        );
        assert_eq!((s.wi, s.f, s.pdf), (t.wi, t.f, t.pdf));
    }

    #[test]
    fn search_paths_start_with_the_environment_variable() {
        // Read only: tests run in parallel and must not set variables.
        let dirs = search_paths();
        if let Some(v) = std::env::var_os("CAUSTIC_PLUGIN_PATH") {
            let first: Vec<PathBuf> = std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect();
            assert_eq!(dirs[..first.len()], first[..]);
        }
        assert!(dirs.iter().any(|d| d.ends_with("plugins")));
        assert!(plugin_files(Path::new("/nonexistent/caustic")).is_empty());
    }
}
