//! A plugin built "elsewhere": its header (layout version 1, as in
//! caustic's `plugin::PluginHeader`) carries the fingerprint of another
//! compiler and profile. The loader must refuse it before calling `create`,
//! which aborts the process to make any call visible.

use std::ffi::c_char;

#[repr(C)]
pub struct PluginHeader {
    magic: [u8; 8],
    header_version: u32,
    abi_fingerprint: *const c_char,
    package: *const c_char,
    package_version: *const c_char,
    create: fn() -> !,
}

unsafe impl Sync for PluginHeader {}

const FINGERPRINT: &str =
    "caustic-plugin-abi: 1\ncaustic: 0.1.0\nsource: 0123456789abcdef\ntarget: x86_64-unknown-linux-gnu\n\
profile: debug\ndebug-assertions: on\npanic: unwind\nfeatures: (none)\nrustflags: \n\
rustc: rustc 1.80.0 (051478957 2024-07-21)\nrustc-release: 1.80.0\n\0";

fn create() -> ! {
    eprintln!("test_bad_abi: create was called despite the fingerprint mismatch");
    std::process::abort()
}

static HEADER: PluginHeader = PluginHeader {
    magic: *b"caustic\0",
    header_version: 1,
    abi_fingerprint: FINGERPRINT.as_ptr() as *const c_char,
    package: c"test_bad_abi".as_ptr(),
    package_version: c"0.1.0".as_ptr(),
    create,
};

#[unsafe(no_mangle)]
pub extern "C" fn caustic_plugin_entry() -> *const PluginHeader {
    &HEADER
}
