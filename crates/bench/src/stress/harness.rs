//! Loading and rendering for the checks: every load and render goes
//! through the library's public path and runs under `catch_unwind`, so a
//! panic is an error message, not an aborted suite.

use super::files::{SceneFiles, TempDir};
use caustic_core::integrator::{Integrator, PathIntegrator};
use caustic_core::render::{render, RenderSettings};
use caustic_scene::image_io::RgbImage;
use caustic_scene::{build_scene, read_desc, Scene};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Runs `f`, turning a panic into an error with the panic's message.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".into());
        format!("panicked: {msg}")
    })
}

/// One render's image and sample accounting.
pub struct Rendered {
    pub image: RgbImage,
    pub nonfinite: u64,
    pub samples: u64,
}

/// Reads and builds a scene file, optionally at another film size. Returns
/// the scene and its warnings, or the error's message.
pub fn load(xml: &Path, size: Option<(u32, u32)>) -> Result<(Scene, Vec<String>), String> {
    let mut desc = read_desc(xml).map_err(|e| e.to_string())?;
    if let Some((w, h)) = size {
        desc.camera.width = w;
        desc.camera.height = h;
    }
    build_scene(&desc).map_err(|e| e.to_string())
}

/// The film size with the scene's aspect ratio and `long` pixels on the
/// longer side.
pub fn fit(width: u32, height: u32, long: u32) -> (u32, u32) {
    let s = long as f64 / width.max(height) as f64;
    (((width as f64 * s).round() as u32).max(1), ((height as f64 * s).round() as u32).max(1))
}

pub fn render_scene(scene: &Scene, integrator: &dyn Integrator, spp: u32, seed: u64) -> Rendered {
    let settings = RenderSettings { spp, seed, pass_spp: spp };
    let out = render(scene, integrator, &settings, &AtomicBool::new(false), &|_| {});
    Rendered {
        image: RgbImage { width: out.film.width, height: out.film.height, pixels: out.film.image() },
        nonfinite: out.stats.nonfinite,
        samples: out.stats.samples,
    }
}

/// Writes `files` into a temporary folder and renders the scene once per
/// seed (at `film` size, else the XML's), under `catch_unwind`.
pub fn render_files<const N: usize>(
    files: &SceneFiles,
    film: Option<(u32, u32)>,
    spp: u32,
    seeds: [u64; N],
) -> Result<[Rendered; N], String> {
    let dir = TempDir::new(&files.name).map_err(|e| e.to_string())?;
    let xml = files.write(dir.path()).map_err(|e| e.to_string())?;
    guarded(|| {
        let (scene, _) = load(&xml, film)?;
        let pt = path_tracer(&scene);
        Ok(seeds.map(|seed| render_scene(&scene, &pt, spp, seed)))
    })?
}

/// The path tracer with the scene's depth.
pub fn path_tracer(scene: &Scene) -> PathIntegrator {
    PathIntegrator { max_depth: scene.max_depth, ..Default::default() }
}

/// Pixels that are NaN, infinite or negative (radiance never is).
pub fn bad_pixels(img: &RgbImage) -> usize {
    img.pixels.iter().filter(|p| !p.is_finite() || p.0.iter().any(|&c| c < 0.0)).count()
}
