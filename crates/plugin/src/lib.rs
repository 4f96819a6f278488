//! caustic-plugin: the plugin ABI. A plugin is a crate that adds BxDFs,
//! textures, lights or integrators to the registries, linked in or loaded
//! at run time from a shared library; it depends on this crate only (the
//! core's modules are re-exported here), so a plugin build compiles the
//! core and this, not the scene layer, the tools or the viewer.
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
//!    [`PluginMaterial`](caustic_core::bxdf::PluginMaterial), instantiated for the
//!    plugin's type), and an integrator's `render_pass`. A panic in `build`,
//!    `create` or a factory becomes an [`Error`]; a panicking BxDF call
//!    counts in [`plugin_panics`] and returns black (no sample, `f` = 0,
//!    `pdf` = 0, no lobes); a panicking integrator pass is logged, counted
//!    and ends the render as cancelled. Not covered: `Drop` of a plugin's
//!    objects (it must not panic), and host callbacks a plugin calls.
//! 4. **Keys are strings, values a closed enum.** Registries are keyed by
//!    name and parameters are [`ParamValue`](caustic_core::registry::ParamValue);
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
//! # Writing a plugin
//!
//! One crate, one file and one macro call: `docs/plugins.md` is the
//! tutorial, and `plugins/oren_nayar` is its example (the doc's code is
//! that plugin's source, checked by a test).

mod abi;
mod load;
mod search;
mod stage;

pub use abi::{
    c_str, check_fingerprint, guarded_create, CreateFn, PluginHeader, PluginObject, ABI_FINGERPRINT, ABI_FINGERPRINT_C,
    ENTRY_SYMBOL, PLUGIN_HEADER_VERSION, PLUGIN_MAGIC,
};
pub use load::{add_plugin, load_plugin, LoadedPlugin};
pub use search::{find_plugin, plugin_files, search_paths};

/// The core, as a plugin sees it: `caustic_plugin::bxdf::BxdfModel`, ...
pub use caustic_core::*;

use caustic_core::registries::Registries;

/// A plugin: registers what it adds. `build` gets empty registries; what it
/// registered is merged into the host's when it returns, all or nothing (a
/// name the host already has is an error, and then nothing is added).
pub trait Plugin: Send + Sync {
    fn name(&self) -> &str;
    fn build(&self, registries: &mut Registries) -> Result<()>;
}
