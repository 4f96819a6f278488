//! Plugins built in the test run and loaded from their shared libraries:
//! the example `plugins/oren_nayar` (conformance suite, formula, render),
//! and the fixtures `plugins/test_bad_abi` (a foreign fingerprint) and
//! `plugins/test_panic` (panics in a factory and in a BxDF).
//!
//! The first test to need a library runs `cargo build [--release] -p ...`
//! with the cargo that runs the tests, into the same target folder, with
//! the profile this test binary's caustic was built with (read from its
//! fingerprint), so the fingerprints match. That build takes minutes the
//! first time: it links caustic into each cdylib. The fingerprint holds a
//! hash of caustic's source, so an edit of `src/` between the build of this
//! test binary and the plugins' build makes every load fail with a
//! mismatch (the loader is right to refuse); the failure says so.

use caustic::bxdf::conformance::{check_all, check_entry};
use caustic::bxdf::{BxdfModel, Material, TransportMode};
use caustic::context::BuildContext;
use caustic::error::Location;
use caustic::guard::{plugin_bad_values, plugin_panics};
use caustic::integrator::PathIntegrator;
use caustic::math::{Rgb, Vec2, Vec3};
use caustic::plugin::{load_plugin, LoadedPlugin, ABI_FINGERPRINT};
use caustic::registries::Registries;
use caustic::registry::{ParamValue, Params};
use caustic::render::{render, RenderOutput, RenderSettings};
use caustic::scene::{build_scene, read_desc, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

const MODE: TransportMode = TransportMode::Radiance;

/// The cargo profile this test binary was built with: the name of the
/// folder above `deps/` (`release`, `debug`, or a custom one such as
/// `dev-opt`), so the plugins are built the same way.
fn host_profile() -> String {
    let exe = std::env::current_exe().expect("the test binary has a path");
    let dir = exe.parent().and_then(Path::parent).and_then(Path::file_name);
    dir.map(|d| d.to_string_lossy().into_owned()).unwrap_or_else(|| "release".into())
}

/// Builds the plugin crates once and returns their folder.
fn plugin_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let target = match std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from) {
            Some(t) if t.is_relative() => root.join(t),
            Some(t) => t,
            None => root.join("target"),
        };
        let mut cargo = Command::new(env!("CARGO"));
        cargo.current_dir(root).args([
            "build",
            "-p",
            "oren_nayar",
            "-p",
            "noise_texture",
            "-p",
            "gradient_sky",
            "-p",
            "bdpt",
            "-p",
            "mlt",
            "-p",
            "restir",
            "-p",
            "test_panic",
            "-p",
            "test_bad_abi",
        ]);
        cargo.arg("--target-dir").arg(&target);
        let profile = host_profile();
        cargo.arg("--profile").arg(if profile == "debug" { "dev" } else { &profile });
        eprintln!("building the test plugins: {cargo:?}");
        let out = cargo.output().expect("cannot run cargo");
        assert!(out.status.success(), "building the plugins failed:\n{}", String::from_utf8_lossy(&out.stderr));
        target.join(profile)
    })
}

fn library(package: &str) -> PathBuf {
    plugin_dir().join(format!("{}{package}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX))
}

/// Loads `package`'s library into `r`, or panics with the error.
fn load(package: &str, r: &mut Registries) -> LoadedPlugin {
    load_plugin(&library(package), r).unwrap_or_else(|e| {
        let e = e.to_string();
        let only_source =
            e.rsplit_once("differ in: ").is_some_and(|(_, d)| d.starts_with("source (") && !d.contains(", "));
        let hint = if only_source {
            "\n(only the source differs: caustic's source changed between the build of this test binary and the \
             plugins' build, e.g. an edit during the test run; run the tests again)"
        } else {
            ""
        };
        panic!("{e}{hint}")
    })
}

/// Built-ins plus the plugin from `package`'s library.
fn registries_with(package: &str) -> Registries {
    let mut r = Registries::with_builtins();
    load(package, &mut r);
    r
}

fn bxdf(r: &Registries, name: &str, params: &Params) -> caustic::Result<Material> {
    r.bxdfs.create(name, params, &BuildContext::default(), &Location::default())
}

fn oren_nayar(r: &Registries, reflectance: [f32; 3], sigma: f64) -> Material {
    let p = Params::new().with("reflectance", ParamValue::Rgb(reflectance)).with("sigma", ParamValue::Float(sigma));
    bxdf(r, "oren_nayar", &p).unwrap_or_else(|e| panic!("{e}"))
}

/// The Cornell box at `size`, with material `name` replaced by `m`.
fn cornell_with(size: u32, name: &str, m: Option<Material>) -> Scene {
    let xml = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/cornell-box/cornell-box.xml");
    let mut desc = read_desc(&xml).unwrap_or_else(|e| panic!("{e}"));
    desc.camera.width = size;
    desc.camera.height = size;
    let mut scene = build_scene(&desc).unwrap_or_else(|e| panic!("{e}")).0;
    if let Some(m) = m {
        let i = scene.material_id(name).unwrap_or_else(|| panic!("no material {name}: {:?}", scene.material_names));
        scene.materials[i as usize] = m;
    }
    scene
}

fn render_path(scene: &Scene, spp: u32) -> RenderOutput {
    let settings = RenderSettings { spp, seed: 7, pass_spp: spp };
    render(scene, &PathIntegrator::default(), &settings, &AtomicBool::new(false), &|_| {})
}

#[test]
fn oren_nayar_from_its_library_passes_the_conformance_suite() {
    let mut r = Registries::with_builtins();
    let loaded = load("oren_nayar", &mut r);
    assert_eq!(
        (loaded.name.as_str(), loaded.package.as_str(), loaded.version.as_str()),
        ("oren_nayar", "oren_nayar", "0.1.0")
    );
    assert_eq!(loaded.registered, vec![("bxdf", "oren_nayar".to_string())]);
    let entry = r.bxdfs.get("oren_nayar").unwrap();
    assert_eq!(entry.origin, format!("plugin oren_nayar ({})", library("oren_nayar").display()));
    assert_eq!(entry.params.iter().map(|s| s.name).collect::<Vec<_>>(), ["reflectance", "sigma"]);

    // Every case the entry declares (its defaults, the ends of its
    // ranges, two more), through its factory in the library.
    assert!(matches!(oren_nayar(&r, [0.8; 3], 20.0), Material::Plugin(_)));
    let failures = check_entry(&r.bxdfs, "oren_nayar");
    assert!(failures.is_empty(), "oren_nayar fails:\n{}", failures.join("\n"));
}

#[test]
fn the_conformance_suite_sees_the_models_energy_gain_at_grazing_incidence() {
    // The qualitative Oren-Nayar model reflects ~1.4% more than it receives
    // at grazing incidence for sigma near 10 degrees (its plugin docs say
    // so): the furnace must catch exactly that, and nothing else may fail.
    let r = registries_with("oren_nayar");
    let failures = check_all("oren_nayar white sigma=10", &oren_nayar(&r, [1.0; 3], 10.0).bxdf(Vec2::ZERO), false);
    assert_eq!(failures.len(), 1, "{failures:#?}");
    assert_eq!((failures[0].check, failures[0].at.as_str()), ("furnace", "oren_nayar white sigma=10 @ grazing"));
    assert!(failures[0].why.starts_with("creates energy (allowed up to 1): albedo = [1.01"), "{}", failures[0].why);
}

#[test]
fn oren_nayar_evaluates_the_published_formula() {
    let r = registries_with("oren_nayar");
    let dir = |theta: f32, phi: f32| Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
    let (wo, wi) = (dir(1.0, 0.3), dir(0.4, 1.1));
    let refl = [0.9, 0.5, 0.2];

    // sigma = 0 is Lambert.
    let f = oren_nayar(&r, refl, 0.0).bxdf(Vec2::ZERO).f(wo, wi, MODE);
    for (got, r) in f.0.iter().zip(refl) {
        assert!((got - r / std::f32::consts::PI).abs() < 1e-6, "{f:?}");
    }

    // sigma = 30 degrees, from the angles: alpha = theta_o = 1, beta = theta_i = 0.4.
    let s2 = 30f64.to_radians().powi(2);
    let (a, b) = (1.0 - s2 / (2.0 * (s2 + 0.33)), 0.45 * s2 / (s2 + 0.09));
    let want = (a + b * (1.1f64 - 0.3).cos() * 1f64.sin() * 0.4f64.tan()) / std::f64::consts::PI;
    let m = oren_nayar(&r, refl, 30.0);
    let f = m.bxdf(Vec2::ZERO).f(wo, wi, MODE);
    for (got, r) in f.0.iter().zip(refl) {
        let want = r as f64 * want;
        assert!((*got as f64 - want).abs() < 1e-5 * want, "{f:?}: {got} vs {want}");
    }
    // Back faces scatter nothing.
    assert_eq!(m.bxdf(Vec2::ZERO).f(wo, Vec3::new(wi.x, wi.y, -wi.z), MODE), Rgb::BLACK);
}

#[test]
fn oren_nayar_parameters_are_checked() {
    let r = registries_with("oren_nayar");
    let e = bxdf(&r, "oren_nayar", &Params::new().with("sigma", ParamValue::Float(120.0))).unwrap_err().to_string();
    // The range the plugin declares is checked by the host's loader.
    assert_eq!(e, "parameter 'sigma' of bxdf 'oren_nayar': 120 is outside [0, 90]");
    let e = bxdf(&r, "oren_nayar", &Params::new().with("sigm", ParamValue::Float(20.0))).unwrap_err().to_string();
    assert_eq!(e, "unknown parameter 'sigm' for bxdf 'oren_nayar'; did you mean 'sigma'?");
}

#[test]
fn oren_nayar_renders_the_cornell_box_without_nan() {
    let r = registries_with("oren_nayar");
    let size = 32;
    let with_plugin = render_path(&cornell_with(size, "TallBlock", Some(oren_nayar(&r, [0.8; 3], 20.0))), 8);
    let built_in = render_path(&cornell_with(size, "TallBlock", None), 8);
    assert_eq!(with_plugin.stats.samples, (size * size * 8) as u64);
    assert_eq!(with_plugin.stats.nonfinite, 0);
    let image = with_plugin.film.image();
    assert!(image.iter().all(|p| p.is_finite() && p.0.iter().all(|&c| c >= 0.0)));
    let mean = image.iter().map(|p| p.0.iter().sum::<f32>()).sum::<f32>() / (3 * image.len()) as f32;
    assert!(mean > 0.01, "mean {mean}");
    // Same seed, same paths until they meet the block: the plugin changed
    // the pixels that see it.
    let block = cornell_with(size, "TallBlock", None).material_id("TallBlock").unwrap();
    let sees_block: Vec<bool> =
        cornell_with(size, "TallBlock", None).materials_at_pixel_centres().iter().map(|&m| m == block).collect();
    let differ = image.iter().zip(built_in.film.image()).zip(&sees_block).filter(|((a, b), &s)| s && **a != *b).count();
    let seen = sees_block.iter().filter(|&&s| s).count();
    assert!(seen > 20 && differ == seen, "{differ} of the {seen} pixels that see the block differ");
}

#[test]
fn a_mismatched_fingerprint_is_refused_before_any_plugin_code_runs() {
    let mut r = Registries::with_builtins();
    let before: Vec<String> = r.bxdfs.names().map(String::from).collect();
    let path = library("test_bad_abi");
    let e = load_plugin(&path, &mut r).unwrap_err().to_string();
    let host_rustc = ABI_FINGERPRINT.lines().find_map(|l| l.strip_prefix("rustc: ")).unwrap();
    let release = ABI_FINGERPRINT.lines().any(|l| l == "profile: release");
    let (profile, flag) = if release { ("release", " --release") } else { ("debug", "") };
    let want = format!(
        "{}: plugin test_bad_abi was built with rustc 1.80.0 (051478957 2024-07-21) / profile debug; this caustic is \
         {host_rustc} / profile {profile}: rebuild the plugin with `cargo build{flag} -p test_bad_abi` (the ABI \
         fingerprints differ in: ",
        path.display()
    );
    assert!(e.starts_with(&want), "\n got: {e}\nwant: {want}...");
    assert!(e.contains("source (0123456789abcdef vs "), "{e}");
    // Its `create` aborts the process: reaching this line shows it never ran.
    assert_eq!(r.bxdfs.names().map(String::from).collect::<Vec<_>>(), before);
}

#[test]
fn a_panic_in_a_plugin_factory_is_an_error_and_the_process_goes_on() {
    let r = registries_with("test_panic");
    for _ in 0..2 {
        let e = bxdf(&r, "panics_in_factory", &Params::new()).unwrap_err().to_string();
        assert_eq!(
            e,
            "bxdf 'panics_in_factory' (plugin 'test_panic') panicked while being created: test_panic: deliberate panic in a factory"
        );
    }
    assert!(bxdf(&r, "panics_when_sampled", &Params::new()).is_ok());
    assert!(bxdf(&r, "diffuse", &Params::new()).is_ok());
}

#[test]
fn a_panicking_plugin_bxdf_is_black_and_counted() {
    let r = registries_with("test_panic");
    let m = bxdf(&r, "panics_when_sampled", &Params::new()).unwrap();
    let b = m.bxdf(Vec2::ZERO);
    let before = plugin_panics();
    assert_eq!(b.f(Vec3::Z, Vec3::Z, MODE), Rgb::BLACK);
    assert_eq!(b.pdf(Vec3::Z, Vec3::Z, MODE), 0.0);
    assert!(b.sample_f(Vec3::Z, 0.5, [0.5, 0.5], MODE).is_none());
    assert!(!b.flags().reflection && !b.flags().transmission);
    assert!(plugin_panics() >= before + 4, "{} -> {}", before, plugin_panics());

    // A whole render with it: finishes, no NaN, the panics counted.
    let before = plugin_panics();
    let out = render_path(&cornell_with(16, "TallBlock", Some(m.clone())), 1);
    assert!(!out.cancelled && out.stats.nonfinite == 0);
    assert!(out.film.image().iter().all(|p| p.is_finite()));
    assert!(plugin_panics() > before);
}

#[test]
fn a_plugin_bxdf_returning_nan_or_negative_values_never_reaches_the_film() {
    let r = registries_with("test_panic");
    let m = bxdf(&r, "bad_values", &Params::new()).unwrap();
    let b = m.bxdf(Vec2::ZERO);
    let before = plugin_bad_values();
    let (wo, wi) = (Vec3::new(0.3, 0.0, 0.95).normalize(), Vec3::new(-0.3, 0.0, 0.95).normalize());
    assert_eq!(b.f(wo, wi, MODE), Rgb::BLACK, "NaN channel");
    assert_eq!(b.f(-wi * Vec3::new(1.0, 1.0, -1.0), wi, MODE), Rgb::BLACK, "negative and infinite channels");
    assert_eq!(b.pdf(wo, wi, MODE), 0.0, "negative pdf");
    assert!(b.sample_f(wo, 0.2, [0.5, 0.5], MODE).is_none(), "zero pdf");
    assert!(b.sample_f(wo, 0.8, [0.5, 0.5], MODE).is_none(), "NaN value");
    assert_eq!(plugin_bad_values(), before + 5);

    // A whole render with it on the tall block: finishes, every pixel
    // finite and non-negative, nothing for the film to discard.
    let before = plugin_bad_values();
    let out = render_path(&cornell_with(16, "TallBlock", Some(m.clone())), 2);
    assert!(!out.cancelled && out.stats.nonfinite == 0, "{:?}", out.stats);
    assert!(out.film.image().iter().all(|p| p.is_finite() && p.0.iter().all(|c| *c >= 0.0)));
    assert!(plugin_bad_values() > before);
}

#[test]
fn every_load_is_a_fresh_copy_and_names_stay_unique() {
    let path = library("oren_nayar");
    let (mut a, mut b) = (Registries::with_builtins(), Registries::with_builtins());
    load("oren_nayar", &mut a);
    load("oren_nayar", &mut b);
    // Two loaded copies, each with its own code, both usable.
    assert!(oren_nayar(&a, [0.5; 3], 20.0).bxdf(Vec2::ZERO).f(Vec3::Z, Vec3::Z, MODE).0[0] > 0.0);
    assert!(oren_nayar(&b, [0.5; 3], 20.0).bxdf(Vec2::ZERO).f(Vec3::Z, Vec3::Z, MODE).0[0] > 0.0);
    let e = load_plugin(&path, &mut a).unwrap_err().to_string();
    let origin = format!("plugin oren_nayar ({})", path.display());
    assert_eq!(e, format!("bxdf 'oren_nayar' is registered twice ({origin} and {origin})"));
}

#[test]
fn missing_files_and_libraries_that_are_not_plugins_are_errors() {
    let mut r = Registries::with_builtins();
    let e = load_plugin(Path::new("/nonexistent/liboren_nayar.so"), &mut r).unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/liboren_nayar.so: "), "{e}");
    let libm = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
        "/lib64/libm.so.6",
        "/usr/lib/libm.so.6",
    ]
    .iter()
    .map(Path::new)
    .find(|p| p.is_file());
    match libm {
        Some(p) => {
            let e = load_plugin(p, &mut r).unwrap_err().to_string();
            assert_eq!(
                e,
                format!("{}: not a caustic plugin: it exports no `caustic_plugin_entry` (a plugin crate calls `caustic::export_plugin!`)", p.display())
            );
        }
        None => eprintln!("SKIPPED: no libm found to stand for a library that is not a plugin"),
    }
}

#[test]
fn the_example_texture_and_light_pass_their_suites_from_their_libraries() {
    let mut r = Registries::with_builtins();
    assert_eq!(load("noise_texture", &mut r).registered, vec![("texture", "noise".to_string())]);
    assert_eq!(load("gradient_sky", &mut r).registered, vec![("light", "gradient_sky".to_string())]);
    let mut failures = caustic::texture::conformance::check_entry(&r.textures, "noise");
    failures.extend(caustic::light::conformance::check_entry(&r.lights, "gradient_sky"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_white_sphere_under_a_uniform_plugin_sky_renders_exactly_one() {
    // A constant sky of radiance 1 (zenith = horizon = ground) around a
    // white diffuse sphere textured by the noise plugin between 1 and 1:
    // the furnace, through a plugin light (MIS on escaped rays) and a
    // plugin texture. Every pixel converges to 1.
    let mut r = Registries::with_builtins();
    load("noise_texture", &mut r);
    load("gradient_sky", &mut r);
    let dir = std::env::temp_dir().join(format!("caustic-plugin-sky-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("sky.ron");
    std::fs::write(
        &scene,
        r#"(
    camera: (eye: (0.0, 0.0, 4.0), look_at: (0.0, 0.0, 0.0), fovy: 30.0, width: 24, height: 24),
    textures: [(name: "white", type: "noise", params: {"color0": 1.0, "color1": 1.0})],
    materials: [(name: "white", type: "diffuse", params: {"reflectance": (texture: "white")})],
    shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: "white")],
    lights: [Named((type: "gradient_sky", params: {"zenith": 1.0, "horizon": 1.0, "ground": 1.0}))],
)"#,
    )
    .unwrap();
    let desc = read_desc(&scene).unwrap_or_else(|e| panic!("{e}"));
    let built = caustic::scene::build_scene_with(&desc, &r).unwrap_or_else(|e| panic!("{e}")).0;
    let settings = RenderSettings { spp: 64, seed: 7, pass_spp: 64 };
    let out = render(
        &built,
        &PathIntegrator { max_depth: 64, ..Default::default() },
        &settings,
        &AtomicBool::new(false),
        &|_| {},
    );
    let v: Vec<f64> = out.film.image().iter().map(|p| p.average() as f64).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    let worst = v.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max);
    // Background pixels are exactly 1; on the sphere each is 1 within noise.
    assert!((mean - 1.0).abs() < 4.0 * se + 1e-4 && worst < 0.25, "mean {mean} ± {se}, worst pixel off by {worst}");
}

/// `package`'s library registers integrator `name` and renders the Cornell
/// box bit for bit as the same code linked in (`plugin`) does, with one
/// light path or chain step per camera sample counted for the splats.
fn library_renders_as_linked(package: &str, name: &str, plugin: &dyn caustic::plugin::Plugin) {
    let mut r = Registries::with_builtins();
    let loaded = load(package, &mut r);
    assert_eq!(loaded.registered, vec![("integrator", name.to_string())]);
    let mut linked = Registries::with_builtins();
    caustic::plugin::add_plugin(plugin, &mut linked).unwrap_or_else(|e| panic!("{e}"));
    let scene = cornell_with(24, "", None);
    let settings = RenderSettings { spp: 4, seed: 3, pass_spp: 2 };
    let ctx = Default::default();
    let params = Params::new().with("bootstrap_samples", ParamValue::Int(2000));
    let params = if name == "mlt" { params } else { Params::new() };
    let images: Vec<_> = [&r, &linked]
        .iter()
        .map(|r| {
            let i = r.integrators.create(name, &params, &ctx, &Location::default()).unwrap_or_else(|e| panic!("{e}"));
            let out = render(&scene, &*i, &settings, &AtomicBool::new(false), &|_| {});
            // Integrators that splat count a light path per sample.
            let splats = name != "restir";
            assert_eq!(out.film.light_paths(), if splats { 24 * 24 * 4 } else { 0 });
            out.film.image()
        })
        .collect();
    assert!(images[0].iter().any(|p| p.luminance() > 0.0));
    assert_eq!(images[0], images[1], "the library's {name} and the linked one differ");
}

#[test]
fn bdpt_from_its_library_renders_what_the_linked_plugin_renders() {
    library_renders_as_linked("bdpt", "bdpt", &bidir::BdptPlugin);
}

#[test]
fn mlt_from_its_library_renders_what_the_linked_plugin_renders() {
    library_renders_as_linked("mlt", "mlt", &bidir::MltPlugin);
}

#[test]
fn restir_from_its_library_renders_what_the_linked_plugin_renders() {
    library_renders_as_linked("restir", "restir", &restir::RestirPlugin);
}

#[test]
fn caustic_plugins_lists_restir_with_its_parameters_from_the_library() {
    let out = Command::new(env!("CARGO_BIN_EXE_caustic"))
        .arg("plugins")
        .arg("--plugin")
        .arg(library("restir"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let at = text.find("  restir ").unwrap_or_else(|| panic!("no restir in:\n{text}"));
    for p in [
        "max_depth",
        "candidates",
        "bsdf_candidates",
        "temporal_cap",
        "spatial_neighbors",
        "spatial_iterations",
        "radius",
        "biased",
        "visibility_reuse",
    ] {
        assert!(text[at..].contains(p), "restir's parameter {p} is not listed:\n{}", &text[at..]);
    }
}

#[test]
fn caustic_plugins_lists_bdpt_with_its_parameters_from_the_library() {
    let out = Command::new(env!("CARGO_BIN_EXE_caustic"))
        .arg("plugins")
        .arg("--plugin")
        .arg(library("bdpt"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let at = text.find("  bdpt ").unwrap_or_else(|| panic!("no bdpt in:\n{text}"));
    for p in ["max_depth", "rr_depth", "mis", "light_tracing", "debug_strategies", "debug_unweighted"] {
        assert!(text[at..].contains(p), "bdpt's parameter {p} is not listed:\n{}", &text[at..]);
    }
}
