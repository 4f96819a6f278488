//! References: given images, or renders the harness makes once with the
//! MIS path tracer and caches in the output folder under a name that
//! covers the scene and its description.

use crate::progress::{Progress, ProgressEvent};
use caustic_core::error::Result;
use caustic_core::integrator::PathIntegrator;
use caustic_core::render::{render, RenderSettings};
use caustic_scene::image_io::{write_exr, RgbImage};
use caustic_scene::{Scene, SceneDesc};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub(crate) enum ReferenceSource {
    Given(PathBuf),
    Cached(PathBuf),
    ToRender(PathBuf),
}

impl ReferenceSource {
    pub fn path(&self) -> &Path {
        match self {
            ReferenceSource::Given(p) | ReferenceSource::Cached(p) | ReferenceSource::ToRender(p) => p,
        }
    }
}

/// `reference-STEM-HASH-WxH-Nspp.exr`; HASH (FNV-1a, stable across runs
/// and platforms) covers the canonical scene path and its description.
pub fn reference_file_name(scene_path: &Path, desc: &SceneDesc, spp: u32) -> String {
    let canonical = scene_path.canonicalize().unwrap_or_else(|_| scene_path.to_path_buf());
    let key = format!("{}\n{desc:?}", canonical.display());
    let stem = scene_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let stem: String =
        stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    format!("reference-{stem}-{:016x}-{}x{}-{spp}spp.exr", fnv1a(key.as_bytes()), desc.camera.width, desc.camera.height)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Decorrelates the reference from the ladders, which use the scene's seed.
const REFERENCE_SEED_SALT: u64 = 0x7265_6665_7265_6e63;

pub(crate) fn render_reference(
    scene: &Scene,
    spp: u32,
    path: &Path,
    cancel: &AtomicBool,
    progress: Progress,
) -> Result<Option<RgbImage>> {
    let integrator = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
    let seed = caustic_core::math::hash_u64(scene.seed ^ REFERENCE_SEED_SALT);
    let settings = RenderSettings { spp, seed, pass_spp: 1 };
    let out = render(scene, &integrator, &settings, cancel, &|n| progress(ProgressEvent::Advance(n)));
    if out.cancelled {
        return Ok(None);
    }
    let img = RgbImage { width: scene.camera.width, height: scene.camera.height, pixels: out.film.image() };
    let comment =
        format!("caustic bench reference: path tracer (MIS), {spp} spp, seed {seed}, max_depth {}", scene.max_depth);
    write_exr(path, &img, &comment)?;
    Ok(Some(img))
}
