//! Writes the plugin ABI fingerprint (`caustic::plugin::ABI_FINGERPRINT`).
//!
//! Rust has no stable ABI: a plugin and the host agree on the layout of
//! every type they share only when both were compiled by the same rustc,
//! for the same target, from the same caustic source, with the same
//! profile settings and features. The fingerprint records all of that, one
//! `key: value` per line; a plugin carries the fingerprint of the caustic it
//! was compiled against (this script runs again for that build), and the
//! loader compares it with its own before calling into the plugin.
//!
//! The source is identified by a hash of everything a plugin sees: the
//! sources and manifests of caustic-core and of this crate, this file, and
//! the workspace's `Cargo.lock` (the dependency versions), so a plugin built
//! before an edit of the core, or against other dependency versions, is
//! refused rather than run against struct layouts that may have moved.

use std::env;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Bumped when the fingerprint's format changes.
const FORMAT: u32 = 1;

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let var = |k: &str| env::var(k).unwrap_or_default();

    // crates/plugin -> the workspace root.
    let root =
        manifest.parent().and_then(Path::parent).expect("crates/plugin sits two levels below the workspace root");
    let core = root.join("crates").join("core");
    let lock = root.join("Cargo.lock");
    let mut sources = vec![manifest.join("Cargo.toml"), manifest.join("build.rs"), core.join("Cargo.toml"), lock];
    collect_sources(&manifest.join("src"), &mut sources);
    collect_sources(&core.join("src"), &mut sources);
    sources.sort();
    let mut hash = Fnv::new();
    for p in &sources {
        println!("cargo:rerun-if-changed={}", p.display());
        let rel = p.strip_prefix(root).unwrap_or(p);
        hash.write(rel.to_string_lossy().replace('\\', "/").as_bytes());
        hash.write(&[0]);
        hash.write(&fs::read(p).unwrap_or_default());
        hash.write(&[0]);
    }
    println!("cargo:rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");

    let rustc = env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let version = Command::new(&rustc)
        .arg("-vV")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_else(|| "unknown".into());

    // This crate's features (it has none but `default` today); the viewer
    // and the tools are other crates, which a plugin does not see.
    const ABI_NEUTRAL: [&str; 1] = ["default"];
    let mut features: Vec<String> = env::vars()
        .filter_map(|(k, _)| k.strip_prefix("CARGO_FEATURE_").map(|f| f.to_ascii_lowercase().replace('_', "-")))
        .filter(|f| !ABI_NEUTRAL.contains(&f.as_str()))
        .collect();
    features.sort();

    let mut fp = String::new();
    let mut line = |k: &str, v: &str| writeln!(fp, "{k}: {}", v.trim()).unwrap();
    line("caustic-plugin-abi", &FORMAT.to_string());
    line("caustic", &var("CARGO_PKG_VERSION"));
    line("source", &format!("{:016x}", hash.0));
    line("target", &var("TARGET"));
    line("profile", &var("PROFILE"));
    line("debug-assertions", if env::var_os("CARGO_CFG_DEBUG_ASSERTIONS").is_some() { "on" } else { "off" });
    line("panic", &var("CARGO_CFG_PANIC"));
    line("features", &if features.is_empty() { "(none)".to_string() } else { features.join(",") });
    line("rustflags", &var("CARGO_ENCODED_RUSTFLAGS").replace('\x1f', " "));
    // `rustc -vV`: "rustc 1.95.0 (hash date)" then "key: value" lines.
    for (i, l) in version.lines().filter(|l| !l.trim().is_empty()).enumerate() {
        match l.split_once(": ") {
            Some((k, v)) if i > 0 => line(&format!("rustc-{}", k.trim().replace(' ', "-").to_ascii_lowercase()), v),
            _ => line("rustc", l),
        }
    }

    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let code = format!(
        "/// The ABI fingerprint of this build (see `build.rs`).\n\
         pub const ABI_FINGERPRINT: &str = {fp:?};\n\
         /// [`ABI_FINGERPRINT`], NUL-terminated, as plugin headers carry it.\n\
         pub const ABI_FINGERPRINT_C: &std::ffi::CStr = c{fp:?};\n"
    );
    fs::write(out.join("abi_fingerprint.rs"), code).expect("write OUT_DIR/abi_fingerprint.rs");
}

fn collect_sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect_sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// FNV-1a, 64 bits: stable across Rust versions (unlike `DefaultHasher`).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}
