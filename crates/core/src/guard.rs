//! Panics of plugin code, caught where they happen.
//!
//! A plugin's shared library links its own copy of std, and a panic thrown
//! by that copy cannot be caught by the host's `catch_unwind` (the host
//! aborts with "Rust cannot catch foreign exceptions"). So every call from
//! the host into plugin code goes through [`catch_panic`] *compiled into the
//! plugin*: the `guarded_*` default methods of the plugin traits
//! ([`crate::bxdf::PluginMaterial`] and its light and texture twins) are
//! instantiated for the plugin's type, in the plugin. A caught panic is
//! counted in the host's counter ([`record_panic`] / [`report_panic`]) and
//! the call returns what a black, inert object would.

use std::any::Any;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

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
/// that the plugin compiled.
#[inline]
pub fn catch_panic<R>(f: impl FnOnce() -> R) -> Result<R, PluginPanic> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => Ok(r),
        Err(payload) => Err(PluginPanic::from_payload(payload)),
    }
}

static PANICS: AtomicU64 = AtomicU64::new(0);
static FIRST_PANIC: OnceLock<String> = OnceLock::new();

/// Plugin calls that panicked since start-up (per-sample calls and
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

/// The host's panic sink. Plugins get it as a function pointer so that the
/// count lands in the host's static, not in the plugin's copy of it.
pub fn report_panic(msg: &str) {
    PANICS.fetch_add(1, Ordering::Relaxed);
    if FIRST_PANIC.set(msg.to_string()).is_ok() {
        log::error!(
            "a plugin panicked: {msg}; the call counts as black (no light), and later plugin panics are only counted"
        );
    }
}

static BAD_VALUES: AtomicU64 = AtomicU64::new(0);
static WARNED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Plugin answers discarded since start-up (NaN, infinite or negative
/// values and pdfs, samples with a zero pdf), for the render summary.
pub fn plugin_bad_values() -> u64 {
    BAD_VALUES.load(Ordering::Relaxed)
}

/// Counts a discarded plugin answer; each plugin type is named once in a
/// warning.
#[cold]
#[inline(never)]
pub fn report_bad_value(plugin: &str, what: &str) {
    BAD_VALUES.fetch_add(1, Ordering::Relaxed);
    let mut warned = WARNED.lock().unwrap_or_else(|e| e.into_inner());
    if !warned.iter().any(|w| w == plugin) {
        warned.push(plugin.to_string());
        log::warn!(
            "plugin {plugin} returned {what}: discarded (black); later values it returns like that are only counted"
        );
    }
}
