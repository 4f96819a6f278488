//! Loading plugins: linked in ([`add_plugin`]) or from a shared library
//! ([`load_plugin`]), both through the same staging and guards.

use crate::abi::{
    check_fingerprint, PluginHeader, PluginObject, ABI_FINGERPRINT, ENTRY_SYMBOL, PLUGIN_HEADER_VERSION, PLUGIN_MAGIC,
};
use crate::stage::stage;
use crate::Plugin;
use caustic_core::error::{Error, Result};
use caustic_core::guard::{catch_panic, report_panic};
use caustic_core::registries::Registries;
use std::ffi::{c_char, CStr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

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
        .map_err(|p| Error::invalid(format!("a plugin panicked in Plugin::name: {p}")))?;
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
    let fail = |msg: String| Error::invalid(format!("{shown}: {msg}"));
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
    let lib = opened.map_err(|e| Error::invalid(format!("{}: cannot load the plugin library: {e}", path.display())))?;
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
pub(crate) fn package_from_file(path: &Path) -> String {
    let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = file.strip_suffix(std::env::consts::DLL_SUFFIX).unwrap_or(&file);
    stem.strip_prefix(std::env::consts::DLL_PREFIX).unwrap_or(stem).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::bxdf::{
        bxdf_entry, BsdfSample, BxdfFlags, BxdfModel, DiffuseBxdf, Material, PluginMaterial, TransportMode,
    };
    use caustic_core::context::BuildContext;
    use caustic_core::error::Location;
    use caustic_core::guard::{first_plugin_panic, plugin_panics};
    use caustic_core::math::{Rgb, Vec2, Vec3};
    use caustic_core::registry::{param, CheckedParams, ParamKind, ParamValue, Params};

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
                Ok(caustic_core::bxdf::ConstantModel(DiffuseBxdf { r: Rgb::splat(0.5) }))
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
}
