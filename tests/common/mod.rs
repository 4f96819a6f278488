//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod furnace;

use caustic::film::Film;
use caustic::image_io::RgbImage;
use caustic::integrator::{Integrator, PathIntegrator};
use caustic::render::{render, RenderSettings};
use caustic::scene::{build_scene, read_desc, Scene};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// `../shared/<sub>` when present. Absent: a printed notice and None, except
/// under CI=true, where the data must be there and its absence fails.
pub fn shared(sub: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("shared").join(sub);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{} is missing, and CI=true requires it", p.display());
    }
    eprintln!("SKIPPED: {} is absent (tests that need the shared data skip outside CI)", p.display());
    None
}

pub fn repo(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(sub)
}

/// Loads a scene file at a given film size.
pub fn load(path: &Path, size: Option<(u32, u32)>) -> Scene {
    let mut desc = read_desc(path).unwrap_or_else(|e| panic!("{e}"));
    if let Some((w, h)) = size {
        desc.camera.width = w;
        desc.camera.height = h;
    }
    build_scene(&desc).unwrap_or_else(|e| panic!("{e}")).0
}

pub struct Rendered {
    pub image: RgbImage,
    pub film: Film,
    pub nonfinite: u64,
    pub samples: u64,
}

pub fn render_with(scene: &Scene, integrator: &dyn Integrator, spp: u32, seed: u64) -> Rendered {
    let settings = RenderSettings { spp, seed, pass_spp: spp.min(4) };
    let out = render(scene, integrator, &settings, &AtomicBool::new(false), &|_| {});
    assert!(!out.cancelled);
    let image = RgbImage { width: out.film.width, height: out.film.height, pixels: out.film.image() };
    Rendered { image, film: out.film, nonfinite: out.stats.nonfinite, samples: out.stats.samples }
}

pub fn render_path(scene: &Scene, spp: u32, seed: u64) -> Rendered {
    render_with(scene, &PathIntegrator { max_depth: scene.max_depth, ..Default::default() }, spp, seed)
}

fn pixels(r: &Rendered) -> Vec<f64> {
    r.image.pixels.iter().flat_map(|p| p.0).map(|c| c as f64).collect()
}

/// Whether `test` (a scene, an integrator, its spp) converges to
/// `reference`'s image: the 8x8 block relMSE of a test render against a
/// reference render, and the bound that the two renderers' own noise at
/// these spp explains: each one's variance from the difference of two of
/// its renders (half their relMSE), which holds with the heavy tails of
/// caustics a path tracer finds by chance, where a scaling from another spp
/// would not. The error estimates the sum of the two; the bound is 3x it.
pub fn converges_to(reference: (&Scene, &dyn Integrator, u32), test: (&Scene, &dyn Integrator, u32)) -> (f64, f64) {
    let (rs, ri, rspp) = reference;
    let (ts, ti, tspp) = test;
    let r = pixels(&render_with(rs, ri, rspp, 1));
    let r_b = pixels(&render_with(rs, ri, rspp, 2));
    let (a, b) = (render_with(ts, ti, tspp, 3), render_with(ts, ti, tspp, 4));
    assert_eq!(a.nonfinite, 0, "the test render made NaN or Inf samples");
    let (a, b) = (pixels(&a), pixels(&b));
    let w = ts.camera.width as usize;
    let k = 8;
    let e = block_relmse(&a, &r, w, k);
    let reference_noise = 0.5 * block_relmse(&r_b, &r, w, k);
    let own = 0.5 * block_relmse(&a, &b, w, k);
    (e, 3.0 * (own + reference_noise) + 1e-6)
}

/// Every scene we ship (`scenes/*.ron|xml`, the default Cornell box) and
/// every course dataset, except scenes with participating media, which
/// only `volpath` renders (`tests/media.rs` covers them).
pub fn shipped_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo("scenes"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron" || x == "xml"))
        .filter(|p| read_desc(p).map_or(true, |d| !d.uses_media()))
        .collect();
    v.push(repo("datasets/cornell-box/cornell-box.xml"));
    v.extend(dataset_scenes());
    v.sort();
    v
}

/// Every scene folder of ../shared/datasets with its XML.
pub fn dataset_scenes() -> Vec<PathBuf> {
    let Some(dir) = shared("datasets") else { return Vec::new() };
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && !p.file_name().unwrap().to_string_lossy().starts_with('_'))
        .flat_map(|d| {
            std::fs::read_dir(d)
                .unwrap()
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "xml"))
                .collect::<Vec<_>>()
        })
        .collect();
    v.sort();
    v
}

/// relMSE of k x k-pixel block means.
pub fn block_relmse(a: &[f64], b: &[f64], w: usize, k: usize) -> f64 {
    let h = a.len() / 3 / w;
    let mut sum = 0.0;
    let mut n = 0.0;
    for by in 0..h / k {
        for bx in 0..w / k {
            for c in 0..3 {
                let mean = |img: &[f64]| {
                    (0..k)
                        .flat_map(|y| (0..k).map(move |x| (x, y)))
                        .map(|(x, y)| img[3 * ((by * k + y) * w + bx * k + x) + c])
                        .sum::<f64>()
                        / (k * k) as f64
                };
                let (x, r) = (mean(a), mean(b));
                sum += (x - r).powi(2) / (r * r + 0.01);
                n += 1.0;
            }
        }
    }
    sum / n
}

/// Point, spot and directional lights (deltas: only light sampling and
/// light tracing reach them), a sky, glossy and diffuse surfaces, and a
/// thin-lens camera (light tracing must find the lens point and pixel).
pub const DELTA_LIGHTS: &str = r#"(
    camera: (eye: (0.0, 2.0, 5.0), look_at: (0.0, 0.5, 0.0), fovy: 40.0, width: 32, height: 24, aperture: 0.15, focus_distance: Some(5.0)),
    render: (max_depth: 4),
    materials: [
        (name: "floor", type: "diffuse", params: {"reflectance": 0.6}),
        (name: "glossy", type: "phong", params: {"kd": 0.4, "ks": 0.4, "exponent": 20.0}),
        (name: "red", type: "diffuse", params: {"reflectance": (0.7, 0.2, 0.1)}),
    ],
    shapes: [
        Quad(material: "floor", transform: [Rotate(axis: (1.0, 0.0, 0.0), degrees: -90.0), Scale((3.0, 1.0, 3.0))]),
        Sphere(center: (-0.8, 0.6, 0.0), radius: 0.6, material: "glossy"),
        Sphere(center: (0.9, 0.5, 0.4), radius: 0.5, material: "red"),
    ],
    lights: [
        Named((type: "point", params: {"position": (1.0, 2.5, 1.0), "intensity": (6.0, 6.0, 5.0)})),
        Named((type: "spot", params: {"position": (-1.5, 3.0, 1.0), "look_at": (-0.6, 0.0, -0.5), "intensity": (20.0, 15.0, 10.0), "cutoff": 30.0, "falloff_start": 20.0})),
        Named((type: "directional", params: {"direction": (-0.3, -1.0, -0.5), "irradiance": (0.8, 0.8, 1.0)})),
        Named((type: "environment", params: {"radiance": (0.1, 0.12, 0.15)})),
    ],
)"#;

pub fn delta_light_scene() -> Scene {
    let dir = std::env::temp_dir().join(format!(
        "caustic-delta-{}-{}",
        std::process::id(),
        std::thread::current().name().unwrap_or("main").replace('/', "_")
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("delta.ron");
    std::fs::write(&file, DELTA_LIGHTS).unwrap();
    build_scene(&read_desc(&file).unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}")).0
}

/// The live session (the viewer's) on the delta-light scene naming
/// `integrator` (registered by `plugin`) at 8 spp: it renders in several
/// passes, and ends with the image `render_with` makes of `make(scene)`
/// at the same seed.
pub fn live_session_matches_render(
    plugin: &dyn caustic::plugin::Plugin,
    integrator: &str,
    make: &dyn Fn(&Scene) -> Box<dyn Integrator>,
) {
    use caustic::live::{wait_for, Event, Session, SessionOptions};
    use caustic::registries::Registries;
    use caustic::reload::Overrides;
    use std::sync::Arc;
    use std::time::Duration;
    let dir = std::env::temp_dir().join(format!("caustic-{integrator}-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("live.ron");
    let text = DELTA_LIGHTS.replacen(
        "render: (max_depth: 4),",
        &format!("render: (max_depth: 4, spp: 8, seed: 3),\n    integrator: (type: \"{integrator}\"),"),
        1,
    );
    std::fs::write(&file, text).unwrap();
    let mut registries = Registries::with_builtins();
    caustic::plugin::add_plugin(plugin, &mut registries).unwrap_or_else(|e| panic!("{e}"));
    let opts = SessionOptions {
        registries: Arc::new(registries),
        overrides: Overrides::default(),
        watch: false,
        preview: true,
    };
    let s = Session::start(Some(&file), opts, Arc::new(|| {})).unwrap();
    let mut passes = 0;
    let done = wait_for(&s, Duration::from_secs(60), |e| {
        passes += matches!(e, Event::Pass { preview: false, .. }) as u32;
        matches!(e, Event::Failed { .. }) || s.snapshot().is_some_and(|snap| snap.done)
    });
    assert!(done.is_some(), "the session did not finish");
    let snap = s.snapshot().unwrap();
    assert!(snap.done && snap.spp == 8 && snap.integrator == integrator, "{snap:?}");
    assert!(passes >= 2, "{passes} passes: not progressive");
    let scene = build_scene(&read_desc(&file).unwrap()).unwrap().0;
    let direct = render_with(&scene, &*make(&scene), 8, 3);
    assert!(direct.image.pixels.iter().any(|p| p.luminance() > 0.0));
    // The same samples (and splats) in other passes: equal up to the order
    // of the film's f64 sums.
    for (a, b) in snap.pixels.iter().zip(&direct.image.pixels) {
        for c in 0..3 {
            assert!((a.0[c] - b.0[c]).abs() <= 1e-5 * b.0[c].abs().max(1e-3), "{a:?} vs {b:?}");
        }
    }
}
