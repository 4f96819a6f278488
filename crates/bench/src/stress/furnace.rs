//! Analytic furnaces: inside a closed sphere that emits radiance 1 toward
//! its inside (and reflects nothing), every direction an object's surface
//! can scatter into sees radiance 1, so a convex object shows exactly its
//! albedo: a diffuse sphere of Kd 0.5 shows 0.5, a mirror of Ks 0.9 shows
//! 0.9, and lossless glass is invisible (1.0). The mean over the object's
//! centre must match within 4 standard errors plus a small epsilon for
//! float rounding.

use super::files::{flipped, icosphere, CameraSpec, ObjWriter, SceneFiles, TempDir};
use super::{guarded, load, render_scene, Check, Row, Settings};
use caustic_core::integrator::PathIntegrator;

pub struct Furnace {
    pub label: &'static str,
    /// The MTL body of the object's material.
    pub mtl: &'static str,
    /// Per-corner normals pointing out of the sphere (else flat facets).
    pub smooth: bool,
    pub max_depth: u32,
    pub expected: f64,
}

const EPSILON: f64 = 2e-3;

pub fn furnaces() -> Vec<Furnace> {
    vec![
        Furnace {
            label: "diffuse Kd 0.5",
            mtl: "Kd 0.5 0.5 0.5\nKs 0 0 0\nNs 1\nNi 1",
            smooth: true,
            max_depth: 5,
            expected: 0.5,
        },
        Furnace {
            label: "mirror Ks 0.9",
            mtl: "Kd 0 0 0\nKs 0.9 0.9 0.9\nNs 10000\nNi 1",
            smooth: true,
            max_depth: 5,
            expected: 0.9,
        },
        // Flat facets: faceted glass is as lossless as smooth glass, and its
        // shading normal is the geometric one, so no path is cut short.
        // Paths bounce inside the sphere: a deep max_depth keeps the
        // truncation loss below the epsilon.
        Furnace {
            label: "glass Ni 1.5 (max_depth 64)",
            mtl: "Kd 0 0 0\nKs 0 0 0\nTr 1 1 1\nNs 1\nNi 1.5",
            smooth: false,
            max_depth: 64,
            expected: 1.0,
        },
    ]
}

/// A sphere of radius 1 at the origin inside an emitting sphere of radius
/// 10; the camera at z = 4 sees the object fill the image's middle.
pub fn files(f: &Furnace, size: u32) -> SceneFiles {
    let mut o = ObjWriter::default();
    o.usemtl("Enclosure");
    // Wound and shaded inward: the enclosure emits toward its inside.
    o.smooth_tris(&flipped(icosphere(3, 10.0, [0.0; 3])), |p| p.map(|c| -c));
    o.usemtl("Object");
    let sphere = icosphere(4, 1.0, [0.0; 3]);
    if f.smooth {
        o.smooth_tris(&sphere, |p| p);
    } else {
        o.tris(&sphere);
    }
    let cam = CameraSpec {
        eye: [0.0, 0.0, 4.0],
        look_at: [0.0; 3],
        up: [0.0, 1.0, 0.0],
        fovy: 30.0,
        width: size,
        height: size,
    };
    SceneFiles::new(
        "furnace",
        &cam,
        &[("Enclosure", "1, 1, 1")],
        &o,
        &format!("newmtl Enclosure\nKd 0 0 0\n\nnewmtl Object\n{}\n", f.mtl),
    )
}

pub fn check(f: &Furnace, size: u32, spp: u32) -> Row {
    let r = (|| -> Result<Row, String> {
        let dir = TempDir::new("furnace").map_err(|e| e.to_string())?;
        let xml = files(f, size).write(dir.path()).map_err(|e| e.to_string())?;
        guarded(|| {
            let (scene, _) = load(&xml, None)?;
            let img = render_scene(&scene, &PathIntegrator { max_depth: f.max_depth, ..Default::default() }, spp, 5);
            // The centre square, 3/8 of the side: well inside the sphere's
            // image (radius ~0.48 of the side).
            let (a, b) = (size * 5 / 16, size * 11 / 16);
            let v: Vec<f64> = (a..b)
                .flat_map(|y| (a..b).map(move |x| (x, y)))
                .map(|(x, y)| img.image.get(x, y).average() as f64)
                .collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
            let se = (var / n).sqrt();
            let tol = 4.0 * se + EPSILON;
            let pass = (mean - f.expected).abs() <= tol && img.nonfinite == 0;
            let mut msg = format!("mean of {} centre pixels, standard error {se:.2e}", v.len());
            if img.nonfinite > 0 {
                msg += &format!("; {} NaN/Inf samples", img.nonfinite);
            }
            Ok(Row::new(
                Check::Furnace,
                f.label,
                pass,
                format!("{mean:.5}"),
                format!("{} +- {tol:.4}", f.expected),
                msg,
            ))
        })?
    })();
    r.unwrap_or_else(|e| Row::error(Check::Furnace, f.label, e))
}

pub fn run(s: &Settings, sink: &mut dyn FnMut(Row)) {
    for f in furnaces() {
        sink(check(&f, s.furnace_size, s.furnace_spp));
    }
}
