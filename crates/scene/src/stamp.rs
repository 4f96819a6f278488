//! File stamps: what tells a file's versions apart without reading it.
//!
//! Size, modification time and inode tell versions apart unless two saves
//! fall in one tick of the file system's clock (a jiffy on Linux, up to 2 s
//! on FAT and some network file systems) and keep the size: then the
//! stamps of the two are equal. This is git's "racy clean" problem, and the
//! cure is the same: a file modified less than [`RACY`] before it was
//! stamped may still change within its tick, so its stamp keeps a hash of
//! the contents too, and [`Stamp::still`] compares the contents for it.
//! (Linux 6.13 and later give ext4 and others fine-grained times when they
//! are looked at, so two saves there always differ; older kernels, FAT,
//! HFS+ and NFS do not.)

use std::hash::Hasher;
use std::io::Read;
use std::path::Path;
use std::time::{Duration, SystemTime};

/// A file modified this recently when stamped may change again without a
/// new stamp.
pub const RACY: Duration = Duration::from_secs(2);

/// Size, modification time and (on Unix) inode, so that an editor's
/// write-temp-and-rename counts as a change even within one clock tick;
/// for a file stamped within [`RACY`] of its modification, a hash of its
/// contents. Compare with [`Stamp::still`].
#[derive(Clone, Copy, Debug)]
pub struct Stamp {
    len: u64,
    modified: Option<SystemTime>,
    inode: u64,
    contents: Option<u64>,
}

impl Stamp {
    /// `None` when the file cannot be read (absent).
    pub fn of(path: &Path) -> Option<Stamp> {
        let mut s = Stamp::metadata(path)?;
        let racy = match s.modified {
            // A time in the future (a skewed clock) is racy too.
            Some(m) => SystemTime::now().duration_since(m).map_or(true, |age| age < RACY),
            None => true,
        };
        if racy {
            s.contents = Some(hash_file(path)?);
        }
        Some(s)
    }

    fn metadata(path: &Path) -> Option<Stamp> {
        let m = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(&m);
        #[cfg(not(unix))]
        let inode = 0;
        Some(Stamp { len: m.len(), modified: m.modified().ok(), inode, contents: None })
    }

    /// Whether `path` is still the file `old` was taken of (`None`: absent
    /// then, and still absent).
    pub fn still(old: &Option<Stamp>, path: &Path) -> bool {
        match (old, Stamp::metadata(path)) {
            (None, None) => true,
            (Some(o), Some(n)) => {
                o.len == n.len
                    && o.modified == n.modified
                    && o.inode == n.inode
                    && o.contents.is_none_or(|h| hash_file(path) == Some(h))
            }
            _ => false,
        }
    }
}

/// A hash of the file's bytes (not cryptographic: it tells a file's
/// versions apart).
fn hash_file(path: &Path) -> Option<u64> {
    let mut f = std::fs::File::open(path).ok()?;
    let mut h = std::hash::DefaultHasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        match f.read(&mut buf) {
            Ok(0) => return Some(h.finish()),
            Ok(n) => h.write(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two saves of one size within one clock tick: the second must not be
    /// taken for the first. The tick is made by setting the modification
    /// time back (this machine's clock may be finer than a tick).
    #[test]
    fn a_save_within_the_same_tick_and_size_is_a_change() {
        let dir = std::env::temp_dir().join(format!("caustic-stamp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.mtl");
        std::fs::write(&p, "Kd 0.25 0.5 0.75\n").unwrap();
        let stamp = Stamp::of(&p);
        assert!(Stamp::still(&stamp, &p), "an untouched file must match its stamp");
        let tick = std::fs::metadata(&p).unwrap().modified().unwrap();
        let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
        use std::io::Write;
        (&f).write_all(b"Kd 0.75 0.5 0.25\n").unwrap();
        f.set_modified(tick).unwrap();
        drop(f);
        assert_eq!(std::fs::metadata(&p).unwrap().modified().unwrap(), tick);
        assert!(!Stamp::still(&stamp, &p), "same size, same time, new contents: a change");
        // An old file (outside the racy window) is judged by its metadata.
        let old = SystemTime::now() - 2 * RACY;
        std::fs::File::options().write(true).open(&p).unwrap().set_modified(old).unwrap();
        let stamp = Stamp::of(&p).unwrap();
        assert!(stamp.contents.is_none(), "a file modified long ago needs no hash");
        assert!(Stamp::still(&Some(stamp), &p));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
