//! The plugin ABI: the one C symbol a plugin library exports, the
//! `#[repr(C)]` header it returns, the ABI fingerprint in it, and the
//! [`export_plugin!`](crate::export_plugin) macro that makes both. See the
//! crate docs for the rules.

use crate::stage::stage;
use crate::Plugin;
use caustic_core::error::{Error, Result};
use caustic_core::guard::catch_panic;
use caustic_core::registries::Registries;
use std::collections::BTreeMap;
use std::ffi::{c_char, CStr};
use std::sync::atomic::{AtomicU64, Ordering};

include!(concat!(env!("OUT_DIR"), "/abi_fingerprint.rs"));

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
        pub extern "C" fn caustic_plugin_entry() -> *const $crate::PluginHeader {
            fn create() -> $crate::Result<::std::boxed::Box<dyn $crate::PluginObject>> {
                $crate::guarded_create(|| $plugin)
            }
            static HEADER: $crate::PluginHeader = $crate::PluginHeader::new(
                $crate::c_str(concat!(env!("CARGO_PKG_NAME"), "\0")),
                $crate::c_str(concat!(env!("CARGO_PKG_VERSION"), "\0")),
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
        catch_panic(|| self.0.name().to_string()).map_err(|p| Error::invalid(format!("panicked in Plugin::name: {p}")))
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
        Err(p) => Err(Error::invalid(format!("panicked while being created: {p}"))),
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

pub(crate) fn parse_fingerprint(fp: &str) -> BTreeMap<&str, &str> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
