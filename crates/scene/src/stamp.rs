//! File stamps: what tells a file's versions apart without reading it.

use std::path::Path;
use std::time::SystemTime;

/// Size, modification time and (on Unix) inode, so that an editor's
/// write-temp-and-rename counts as a change even within one clock tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp {
    len: u64,
    modified: Option<SystemTime>,
    inode: u64,
}

impl Stamp {
    /// `None` when the file cannot be read (absent).
    pub fn of(path: &Path) -> Option<Stamp> {
        let m = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(&m);
        #[cfg(not(unix))]
        let inode = 0;
        Some(Stamp { len: m.len(), modified: m.modified().ok(), inode })
    }
}
