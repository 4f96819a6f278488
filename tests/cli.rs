//! The command line: bad input gets a clear error and a non-zero exit, never
//! a panic; outputs are written atomically; Ctrl-C keeps what was rendered.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-errors-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CAMERA: &str = "<?xml version=\"1.0\"?>\n<camera type=\"perspective\" width=\"8\" height=\"8\" fovy=\"40\">\n<eye x=\"0\" y=\"0\" z=\"5\"/>\n<lookat x=\"0\" y=\"0\" z=\"0\"/>\n<up x=\"0\" y=\"1\" z=\"0\"/>\n</camera>\n";

fn caustic(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_caustic")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

#[test]
fn missing_obj_is_an_error_naming_what_was_expected() {
    let d = tmp_dir("noobj");
    let xml = d.join("scene.xml");
    std::fs::write(&xml, CAMERA).unwrap();
    let (code, err) =
        caustic(&["render", xml.to_str().unwrap(), "--spp", "1", "--out", d.join("o.png").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("scene.xml") && err.contains("expected") && err.contains("scene.obj"), "{err}");
}

#[test]
fn light_naming_an_unknown_material_warns_with_suggestion() {
    let d = tmp_dir("badlight");
    std::fs::write(d.join("s.obj"), "mtllib s.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl Lamp\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("s.mtl"), "newmtl Lamp\nKd 0 0 0\n").unwrap();
    std::fs::write(d.join("s.xml"), format!("{CAMERA}<light mtlname=\"Lmap\" radiance=\"1, 1, 1\"/>\n")).unwrap();
    let (_, warnings) = caustic::scene::load_scene(&d.join("s.xml")).unwrap();
    assert!(
        warnings.iter().any(|w| w.contains("s.xml:7:1") && w.contains("'Lmap'") && w.contains("did you mean 'Lamp'")),
        "{warnings:?}"
    );
}

#[test]
fn bad_numbers_and_bad_flags_exit_non_zero_with_position() {
    let d = tmp_dir("badnum");
    std::fs::write(d.join("s.obj"), "v 0 0 0\n").unwrap();
    std::fs::write(d.join("s.xml"), CAMERA.replace("fovy=\"40\"", "fovy=\"4O\"")).unwrap();
    let (code, err) = caustic(&["render", d.join("s.xml").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("s.xml:2:") && err.contains("fovy=\"4O\" is not a valid number"), "{err}");
    let (code, err) = caustic(&["render", d.join("s.xml").to_str().unwrap(), "--size", "12by4"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected WxH"), "{err}");
}

#[test]
fn render_writes_png_and_exr_atomically() {
    let scene = common::repo("datasets/cornell-box/cornell-box.xml");
    let d = tmp_dir("out");
    let (code, err) = caustic(&[
        "render",
        scene.to_str().unwrap(),
        "--spp",
        "2",
        "--size",
        "16x16",
        "--out",
        d.join("c.png").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let exr = caustic::image_io::read_exr(&d.join("c.exr")).unwrap();
    assert_eq!((exr.width, exr.height), (16, 16));
    assert!(d.join("c.png").is_file());
    let leftovers = std::fs::read_dir(&d)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains("tmp"))
        .count();
    assert_eq!(leftovers, 0);
}

#[test]
fn interrupt_writes_what_was_rendered_and_says_how_much() {
    let scene = common::repo("datasets/cornell-box/cornell-box.xml");
    let d = tmp_dir("sigint");
    let out = d.join("c.exr");
    let child = Command::new(env!("CARGO_BIN_EXE_caustic"))
        .args(["render", scene.to_str().unwrap(), "--spp", "100000", "--size", "64x64", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let res = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert_eq!(res.status.code(), Some(130), "{stdout} {}", String::from_utf8_lossy(&res.stderr));
    assert!(stdout.contains("interrupted, 100000 requested"), "{stdout}");
    let img = caustic::image_io::read_exr(&out).unwrap();
    assert!(caustic::bench::metrics::mean(&img) > 0.01, "the partial image must hold the finished passes");
    // The EXR's header records the spp reached.
    let meta = exr::meta::MetaData::read_from_file(&out, false).unwrap();
    let comment = meta.headers[0].own_attributes.comments.as_ref().unwrap().to_string();
    assert!(comment.contains("(interrupted) of 100000 requested"), "{comment}");
    // And what sampled it: the default sampler, and power for the box's
    // two-triangle light.
    assert!(comment.ends_with("integrator path, sampler sobol, light sampler power"), "{comment}");
}

/// The help's defaults are written by hand; they must say what the code does.
#[test]
fn render_help_states_the_default_sampler_and_light_sampler_rule() {
    let out = Command::new(env!("CARGO_BIN_EXE_caustic")).args(["render", "--help"]).output().unwrap();
    assert!(out.status.success());
    // clap re-wraps the doc comment, so compare with whitespace collapsed.
    let help = String::from_utf8_lossy(&out.stdout).split_whitespace().collect::<Vec<_>>().join(" ");
    let rule = caustic::light_sampler::LightSamplerKind::default_rule();
    assert!(help.contains(&format!("else {rule}]")), "help does not say '{rule}':\n{help}");
    assert!(help.contains(&format!("else {}]", caustic::sampler::DEFAULT)), "{help}");
}

/// A reader that goes away (`caustic plugins | head -1`) ends the process
/// as it ends any Unix filter, not with a panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_caustic"))
        .arg("plugins")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}
