//! Density grids for the `grid` medium: Mitsuba's `.vol` format (version
//! 3: "VOL", 3, encoding 1 = float32, x/y/z resolution, channels, the
//! bounding box as 6 float32, then the values x fastest, every channel of a
//! voxel together; a density is the first channel, an albedo grid has one
//! or three) and raw little-endian float32 (`.raw`, x fastest, with a
//! resolution given beside it). The files read are recorded with their
//! stamps, for watching, and kept while their stamps are unchanged: a
//! rebuild for an edit elsewhere does not read a grid again.

use crate::stamp::Stamp;
use caustic_core::error::{Error, ErrorKind, Location, Result};
use caustic_core::math::Vec3;
use caustic_core::medium::{DensityGrid, VolumeLoader};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

type Loaded = (DensityGrid, Option<(Vec3, Vec3)>);
/// Grids read, by file and resolution, with the file's stamp then.
type Kept = std::collections::HashMap<(PathBuf, [usize; 3]), (Option<Stamp>, Loaded)>;

/// Reads grids, keeps them by file stamp, and remembers which files a
/// build used.
#[derive(Default)]
pub struct VolumeFiles {
    read: Mutex<Vec<(PathBuf, Option<Stamp>)>>,
    kept: Mutex<Kept>,
    reads: std::sync::atomic::AtomicUsize,
}

impl VolumeFiles {
    /// The files read so far, with their stamps from before the read.
    pub fn take(&self) -> Vec<(PathBuf, Option<Stamp>)> {
        std::mem::take(&mut *self.read.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// How many times a file was read (not served from what was kept).
    pub fn reads(&self) -> usize {
        self.reads.load(std::sync::atomic::Ordering::Relaxed)
    }
}

fn bad(path: &Path, why: impl std::fmt::Display) -> Error {
    Error::new(ErrorKind::Invalid, format!("{}: {why}", path.display())).or_at(Location::file(path))
}

/// Parses a Mitsuba `.vol` file.
pub fn parse_vol(bytes: &[u8], path: &Path) -> Result<(DensityGrid, (Vec3, Vec3))> {
    let i32_at = |o: usize| bytes.get(o..o + 4).map(|b| i32::from_le_bytes(b.try_into().unwrap()));
    let f32_at = |o: usize| bytes.get(o..o + 4).map(|b| f32::from_le_bytes(b.try_into().unwrap()));
    if bytes.len() < 48 || &bytes[..3] != b"VOL" {
        return Err(bad(path, "not a Mitsuba .vol grid (no \"VOL\" header)"));
    }
    if bytes[3] != 3 {
        return Err(bad(path, format!(".vol version {}: expected 3", bytes[3])));
    }
    let encoding = i32_at(4).unwrap();
    if encoding != 1 {
        return Err(bad(path, format!(".vol encoding {encoding}: only 1 (float32) is supported")));
    }
    let dims = [i32_at(8).unwrap(), i32_at(12).unwrap(), i32_at(16).unwrap()];
    let channels = i32_at(20).unwrap();
    if dims.iter().any(|&d| d <= 0) || channels <= 0 {
        return Err(bad(path, format!("resolution {dims:?} with {channels} channels")));
    }
    let b: Vec<f32> = (0..6).map(|k| f32_at(24 + 4 * k).unwrap()).collect();
    let res = dims.map(|d| d as usize);
    let ch = channels as usize;
    let n = res.iter().try_fold(1usize, |a, &r| a.checked_mul(r)).unwrap_or(usize::MAX);
    let need = n.checked_mul(ch).and_then(|v| v.checked_mul(4)).and_then(|v| v.checked_add(48)).unwrap_or(usize::MAX);
    if bytes.len() < need {
        return Err(bad(path, format!("{} bytes: a {res:?} grid of {ch} channels needs {need}", bytes.len())));
    }
    let data = (0..n * ch).map(|i| f32_at(48 + 4 * i).unwrap()).collect();
    let grid = DensityGrid::new(res, ch, data).map_err(|e| bad(path, e))?;
    Ok((grid, (Vec3::new(b[0], b[1], b[2]), Vec3::new(b[3], b[4], b[5]))))
}

impl VolumeLoader for VolumeFiles {
    fn load(&self, path: &Path, resolution: [usize; 3]) -> Result<Loaded> {
        let key = (path.to_path_buf(), resolution);
        if let Some((s, loaded)) = self.kept.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            if s.is_some() && Stamp::still(s, path) {
                self.read.lock().unwrap_or_else(|e| e.into_inner()).push((path.to_path_buf(), *s));
                return Ok(loaded.clone());
            }
        }
        let stamp = Stamp::of(path);
        self.read.lock().unwrap_or_else(|e| e.into_inner()).push((path.to_path_buf(), stamp));
        let loaded = read_grid(path, resolution)?;
        self.reads.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.kept.lock().unwrap_or_else(|e| e.into_inner()).insert(key, (stamp, loaded.clone()));
        Ok(loaded)
    }
}

fn read_grid(path: &Path, resolution: [usize; 3]) -> Result<Loaded> {
    {
        crate::limits::check_size(path, crate::limits::MAX_MESH_BYTES, "volume grid")?;
        let bytes = std::fs::read(path).map_err(|e| bad(path, e))?;
        if path.extension().is_some_and(|e| e == "raw") {
            if bytes.len() % 4 != 0 {
                return Err(bad(path, "a .raw grid is float32: its size is not a multiple of 4"));
            }
            let data: Vec<f32> = bytes.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
            // One value per voxel, or three (an RGB albedo grid).
            let n = resolution.iter().try_fold(1usize, |a, &r| a.checked_mul(r)).unwrap_or(usize::MAX);
            let channels = if n.checked_mul(3) == Some(data.len()) { 3 } else { 1 };
            let grid = DensityGrid::new(resolution, channels, data).map_err(|e| bad(path, e))?;
            return Ok((grid, None));
        }
        let (grid, bounds) = parse_vol(&bytes, path)?;
        Ok((grid, Some(bounds)))
    }
}

/// Writes a grid as a Mitsuba `.vol` file (tests, and scenes made by
/// tools), atomically; `data` holds one or more channels per voxel (its
/// length over the voxel count).
pub fn write_vol(path: &Path, res: [usize; 3], data: &[f32], min: Vec3, max: Vec3) -> Result<()> {
    let channels = data.len() / res.iter().product::<usize>().max(1);
    let mut out = Vec::with_capacity(48 + 4 * data.len());
    out.extend_from_slice(b"VOL");
    out.push(3);
    for v in [1i32, res[0] as i32, res[1] as i32, res[2] as i32, channels as i32] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [min.x, min.y, min.z, max.x, max.y, max.z].iter().chain(data) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    crate::image_io::write_atomic(path, |tmp| std::fs::write(tmp, &out).map_err(|e| Error::io(tmp, e)))
}
