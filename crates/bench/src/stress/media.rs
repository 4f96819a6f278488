//! Participating media under `volpath`: volume white furnaces (a sphere of
//! albedo-1 medium behind a null boundary, in a sky of radiance 1, shows 1)
//! for a thin medium, a dense one, one far from the origin and a chromatic
//! one; emitting spheres whose emission balances the sky (1) or, opaque,
//! shows its own radiance; and a very dense absorbing sphere that must
//! show exactly 0 with no NaN.

use super::files::TempDir;
use super::{guarded, load, render_scene, Check, Row, Settings};
use caustic_core::integrator::VolPathIntegrator;

struct Case {
    label: &'static str,
    /// The medium's RON parameters.
    medium: &'static str,
    radius: f64,
    /// Where the sphere is.
    at: f64,
    /// What the centre pixels show.
    expected: f64,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            label: "thin medium (sigma_t 1e-3, albedo 1)",
            medium: r#"{"sigma_t": 0.001, "albedo": 1.0}"#,
            radius: 1.0,
            at: 0.0,
            expected: 1.0,
        },
        Case {
            label: "dense medium (sigma_t 1e3, albedo 1, r 1e-2)",
            medium: r#"{"sigma_t": 1000.0, "albedo": 1.0}"#,
            radius: 1e-2,
            at: 0.0,
            expected: 1.0,
        },
        Case {
            label: "medium 1e5 from the origin (sigma_t 2)",
            medium: r#"{"sigma_t": 2.0, "albedo": 1.0}"#,
            radius: 1.0,
            at: 1e5,
            expected: 1.0,
        },
        Case {
            label: "chromatic medium (sigma_s 0.1, 2, 8)",
            medium: r#"{"sigma_a": 0.0, "sigma_s": (0.1, 2.0, 8.0)}"#,
            radius: 1.0,
            at: 0.0,
            expected: 1.0,
        },
        Case {
            label: "emission balancing the sky (sigma_t (5, 20, 80), albedo 0.3, radiance 1)",
            medium: r#"{"sigma_t": (5.0, 20.0, 80.0), "albedo": 0.3, "radiance": 1.0}"#,
            radius: 1.0,
            at: 0.0,
            expected: 1.0,
        },
        Case {
            label: "opaque emitter (sigma_t 1e5, albedo 0, radiance 2)",
            medium: r#"{"sigma_t": 100000.0, "albedo": 0.0, "radiance": 2.0}"#,
            radius: 1.0,
            at: 0.0,
            expected: 2.0,
        },
        Case {
            label: "opaque absorber (sigma_t 1e5, albedo 0)",
            medium: r#"{"sigma_t": 100000.0, "albedo": 0.0}"#,
            radius: 1.0,
            at: 0.0,
            expected: 0.0,
        },
    ]
}

fn scene(c: &Case, size: u32) -> String {
    let (r, at) = (c.radius, c.at);
    format!(
        r#"(
    camera: (eye: ({at}, {at}, {eye}), look_at: ({at}, {at}, {at}), fovy: 32.0, width: {size}, height: {size}),
    materials: [(name: "boundary", type: "null", params: {{}})],
    media: [(name: "m", type: "homogeneous", params: {medium})],
    shapes: [Sphere(center: ({at}, {at}, {at}), radius: {r}, material: "boundary", medium: (interior: "m"))],
    lights: [Named((type: "environment", params: {{"radiance": 1.0}}))],
)"#,
        eye = at + 4.0 * r,
        medium = c.medium
    )
}

fn check(c: &Case, size: u32, spp: u32) -> Row {
    let r = (|| -> Result<Row, String> {
        let dir = TempDir::new("media").map_err(|e| e.to_string())?;
        let file = dir.path().join("media.ron");
        std::fs::write(&file, scene(c, size)).map_err(|e| e.to_string())?;
        guarded(|| {
            let (s, _) = load(&file, None)?;
            let img = render_scene(&s, &VolPathIntegrator { max_depth: 100_000, rr_depth: 100_000 }, spp, 5);
            // The centre square, 3/8 of the side: inside the sphere's image.
            let (a, b) = (size * 5 / 16, size * 11 / 16);
            let v: Vec<f64> = (a..b)
                .flat_map(|y| (a..b).map(move |x| (x, y)))
                .flat_map(|(x, y)| img.image.get(x, y).0)
                .map(f64::from)
                .collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
            let se = (var / n).sqrt();
            let tol = 5.0 * se + 2e-3;
            let pass = (mean - c.expected).abs() <= tol && img.nonfinite == 0;
            let mut msg = format!("mean of {} centre pixel channels, standard error {se:.2e}", v.len());
            if img.nonfinite > 0 {
                msg += &format!("; {} NaN/Inf samples", img.nonfinite);
            }
            Ok(Row::new(Check::Media, c.label, pass, format!("{mean:.5}"), format!("{} +- {tol:.4}", c.expected), msg))
        })?
    })();
    r.unwrap_or_else(|e| Row::error(Check::Media, c.label, e))
}

pub fn run(s: &Settings, sink: &mut dyn FnMut(Row)) {
    for c in cases() {
        sink(check(&c, s.furnace_size, s.furnace_spp));
    }
}
