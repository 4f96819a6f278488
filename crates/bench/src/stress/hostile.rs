//! Degenerate and hostile input. Each case is a small valid scene with one
//! thing broken in one file. A case passes when the scene is either
//! - **rendered**: no NaN/Inf sample, and every pixel finite and
//!   non-negative; or
//! - **rejected** with an error message that names the file at fault;
//!
//! and fails on a panic (caught), a NaN, or an error that does not say
//! where. Which of the two is right is the reader's choice (a NaN radiance
//! is rejected, a NaN vertex drops its triangle); the suite only asks that
//! the choice is safe and says so.

use super::files::{checker_png, CameraSpec, ObjWriter, SceneFiles, TempDir};
use super::{bad_pixels, guarded, load, path_tracer, render_scene, Check, Row, Settings};

/// The file a case breaks; a rejection must name it.
#[derive(Clone, Debug)]
pub enum Culprit {
    Xml,
    Obj,
    Mtl,
    /// Another file, by file name (a texture).
    File(String),
}

pub struct Case {
    pub label: String,
    pub culprit: Culprit,
    pub files: SceneFiles,
    /// Render at the XML's own film size (cases about the size itself).
    pub keep_size: bool,
}

const NAME: &str = "hostile";
const MTL: &str = "newmtl Floor\nKd 0.5 0.5 0.5\n\nnewmtl Box\nKd 0.6 0.3 0.2\n\nnewmtl Light\nKd 0 0 0\n";

fn camera(size: u32) -> CameraSpec {
    CameraSpec {
        eye: [0.0, 1.5, 4.0],
        look_at: [0.0, 0.5, 0.0],
        up: [0.0, 1.0, 0.0],
        fovy: 45.0,
        width: size,
        height: size,
    }
}

/// The valid scene every case starts from: a floor with UVs, a box on it,
/// a light quad above facing down. `extra` adds OBJ lines (hostile
/// geometry) after it.
fn base_obj(extra: &str) -> ObjWriter {
    let mut o = ObjWriter::default();
    o.usemtl("Floor");
    o.quad_uv([-2.0, 0.0, -2.0], [-2.0, 0.0, 2.0], [2.0, 0.0, 2.0], [2.0, 0.0, -2.0]);
    o.usemtl("Box");
    o.closed_box([-0.5, 0.0, -0.5], [0.5, 1.0, 0.5], false);
    o.usemtl("Light");
    o.quad([-0.5, 2.5, -0.5], [0.5, 2.5, -0.5], [0.5, 2.5, 0.5], [-0.5, 2.5, 0.5]);
    if !extra.is_empty() {
        // Under the box's material unless the lines choose one (else they
        // would be part of the light).
        if !extra.starts_with("usemtl") {
            o.usemtl("Box");
        }
        o.raw(extra);
    }
    o
}

fn scene(obj: &ObjWriter, mtl: &str, radiance: &str) -> SceneFiles {
    SceneFiles::new(NAME, &camera(16), &[("Light", radiance)], obj, mtl)
}

fn case(label: &str, culprit: Culprit, files: SceneFiles) -> Case {
    Case { label: label.into(), culprit, files, keep_size: false }
}

/// Triangles on new vertices: `verts` are OBJ `v` lines' coordinates, each
/// consecutive three make a face. Relative indices keep them independent
/// of what came before.
fn faces(verts: &[&str]) -> String {
    let mut s = String::new();
    for t in verts.chunks(3) {
        for v in t {
            s += &format!("v {v}\n");
        }
        s += "f -3 -2 -1\n";
    }
    s
}

/// The box's faces again, with every corner given the normal `vn`.
fn box_with_normal(vn: &str) -> String {
    let mut s = format!("vn {vn}\n");
    for [a, b, c] in
        [[[-0.4, 1.0, -0.4], [0.4, 1.0, -0.4], [0.4, 1.0, 0.4]], [[-0.4, 1.0, -0.4], [0.4, 1.0, 0.4], [-0.4, 1.0, 0.4]]]
    {
        for p in [a, b, c] {
            s += &format!("v {} {} {}\n", p[0], p[1] + 0.2, p[2]);
        }
        s += "f -3//-1 -2//-1 -1//-1\n";
    }
    s
}

/// The floor re-textured with `map_Kd` (its quad has UVs).
fn textured(map: &str) -> String {
    MTL.replace("newmtl Floor\nKd 0.5 0.5 0.5\n", &format!("newmtl Floor\nKd 0 0 0\nmap_Kd {map}\n"))
}

fn with_material(body: &str) -> String {
    MTL.replace("newmtl Box\nKd 0.6 0.3 0.2\n", &format!("newmtl Box\n{body}\n"))
}

fn xml_camera(eye: &str, look_at: &str, up: &str, attrs: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<camera type=\"perspective\" {attrs}>\n\t<eye {eye}/>\n\t<lookat {look_at}/>\n\t<up {up}/>\n</camera>\n<light mtlname=\"Light\" radiance=\"5, 5, 5\"/>\n")
}

/// Every case the suite runs.
pub fn cases() -> Vec<Case> {
    use Culprit::*;
    let ok = || scene(&base_obj(""), MTL, "5, 5, 5");
    let geo = |label: &str, extra: &str| case(label, Obj, scene(&base_obj(extra), MTL, "5, 5, 5"));
    let rad = |label: &str, r: &str| case(label, Xml, scene(&base_obj(""), MTL, r));
    let mat = |label: &str, body: &str| case(label, Mtl, scene(&base_obj(""), &with_material(body), "5, 5, 5"));
    let xml = |label: &str, text: String| {
        let mut f = ok();
        f.xml = text;
        case(label, Xml, f)
    };
    let cam = |label: &str, eye: &str, attrs: &str| {
        xml(label, xml_camera(eye, "x=\"0\" y=\"0.5\" z=\"0\"", "x=\"0\" y=\"1\" z=\"0\"", attrs))
    };
    let size = "width=\"16\" height=\"16\" fovy=\"45\"";
    let eye = "x=\"0\" y=\"1.5\" z=\"4\"";
    let tex = |label: &str, file: &str, bytes: Vec<u8>, uv_lines: &str| {
        let mut f = scene(&base_obj(uv_lines), &textured(file), "5, 5, 5");
        f.extra.push((file.to_string(), bytes));
        case(label, File(file.to_string()), f)
    };

    let mut v = vec![
        // Geometry (OBJ).
        geo("obj: NaN vertex", &faces(&["nan nan nan", "0 2 0", "1 2 0"])),
        geo("obj: Inf vertex", &faces(&["inf 0 0", "0 2 0", "1 2 0", "-inf 1 1", "0 1 1", "1e39 1 1"])),
        geo("obj: huge coordinates (1e30)", &faces(&["1e30 0 0", "0 1e30 0", "0 0 1e30", "-3e38 -3e38 -3e38", "3e38 -3e38 -3e38", "0 3e38 -3e38"])),
        geo("obj: tiny coordinates (1e-30, subnormal)", &faces(&["1e-30 0 0", "0 1e-30 0", "0 0 1e-30", "1e-44 0 0", "0 1e-44 0", "0 0 0"])),
        geo("obj: zero-area triangles", &faces(&["0 2 0", "0 2 0", "1 2 0", "0 2 0", "1 2 0", "2 2 0", "1 1 1", "1 1 1", "1 1 1"])),
        geo("obj: 1000 coincident triangles", &faces(&["0.3 1.5 0.2", "0.9 1.5 0.2", "0.6 1.9 0.2"].repeat(1000))),
        geo("obj: zero-length normals (vn 0 0 0)", &box_with_normal("0 0 0")),
        geo("obj: NaN normals (vn nan nan nan)", &box_with_normal("nan nan nan")),
        geo("obj: Inf normals (vn inf 0 0)", &box_with_normal("inf 0 0")),
        geo("obj: tiny normals (vn 1e-30 0 0)", &box_with_normal("1e-30 0 0")),
        geo("obj: 12-corner non-planar polygon", "v 0 2 0\nv 1 2.1 0\nv 1.5 2.5 0.3\nv 1.7 3 0\nv 1.5 3.5 -0.3\nv 1 3.9 0\nv 0 4 0\nv -1 3.9 0\nv -1.5 3.5 0.3\nv -1.7 3 0\nv -1.5 2.5 -0.3\nv -1 2.1 0\nf -12 -11 -10 -9 -8 -7 -6 -5 -4 -3 -2 -1\n"),
        geo("obj: points and lines only", "v 0 2 0\nv 1 2 0\np -1\nl -2 -1\n"),
        geo("obj: face index out of range", "f 1 2 99999\n"),
        geo("obj: malformed number", "v 0 x 0\n"),
        case("obj: no faces (empty scene)", Obj, {
            let mut f = ok();
            f.obj = format!("mtllib {NAME}.mtl\nv 0 0 0\nv 1 0 0\n");
            f
        }),
        case("obj: empty file", Obj, {
            let mut f = ok();
            f.obj = String::new();
            f
        }),
        case("obj: missing MTL file", Obj, {
            let mut f = ok();
            f.obj = f.obj.replace(&format!("mtllib {NAME}.mtl"), "mtllib nowhere.mtl");
            f
        }),
        case("obj: usemtl of an undefined material", Obj, {
            let mut f = ok();
            f.obj = f.obj.replace("usemtl Box", "usemtl NoSuchMaterial");
            f
        }),
        // Radiance (XML).
        rad("xml: NaN radiance", "nan, 1, 1"),
        rad("xml: Inf radiance", "inf, inf, inf"),
        rad("xml: radiance overflowing f32 (1e39)", "1e39, 1e39, 1e39"),
        rad("xml: negative radiance", "-1, 1, 1"),
        rad("xml: huge radiance (1e30)", "1e30, 1e30, 1e30"),
        rad("xml: radiance near f32 max (3e38)", "3e38, 3e38, 3e38"),
        rad("xml: black radiance", "0, 0, 0"),
        rad("xml: radiance that is not a number", "bright"),
        case("xml: light material no triangle uses", Xml, {
            let mut f = scene(&base_obj(""), &format!("{MTL}\nnewmtl Unused\nKd 0 0 0\n"), "5, 5, 5");
            f.xml += "<light mtlname=\"Unused\" radiance=\"5, 5, 5\"/>\n";
            f
        }),
        case("xml: light naming no material", Xml, {
            let mut f = ok();
            f.xml += "<light mtlname=\"Ligth\" radiance=\"5, 5, 5\"/>\n";
            f
        }),
        case("xml: scene with no light", Xml, {
            let mut f = ok();
            f.xml = f.xml.lines().filter(|l| !l.starts_with("<light")).collect::<Vec<_>>().join("\n");
            f
        }),
        // Camera (XML).
        case("xml: camera inside a closed box", Xml, {
            let mut f = ok();
            f.xml = xml_camera("x=\"0\" y=\"0.5\" z=\"0\"", "x=\"0\" y=\"0.5\" z=\"-1\"", "x=\"0\" y=\"1\" z=\"0\"", size);
            f
        }),
        cam("xml: eye equals lookat", "x=\"0\" y=\"0.5\" z=\"0\"", size),
        xml("xml: up parallel to the view", xml_camera(eye, "x=\"0\" y=\"0.5\" z=\"0\"", "x=\"0\" y=\"-1\" z=\"-4\"", size)),
        cam("xml: NaN eye", "x=\"nan\" y=\"1\" z=\"4\"", size),
        cam("xml: eye 1e30 away", "x=\"0\" y=\"1\" z=\"1e30\"", size),
        cam("xml: fovy 0", eye, "width=\"16\" height=\"16\" fovy=\"0\""),
        cam("xml: fovy NaN", eye, "width=\"16\" height=\"16\" fovy=\"nan\""),
        cam("xml: fovy 1e-6 degrees", eye, "width=\"16\" height=\"16\" fovy=\"1e-6\""),
        cam("xml: fovy 179.999 degrees", eye, "width=\"16\" height=\"16\" fovy=\"179.999\""),
        cam("xml: width 0", eye, "width=\"0\" height=\"16\" fovy=\"45\""),
        xml("xml: malformed XML", "<camera width=\"16\"><eye x=\"0\"/>\n".into()),
        // 100,000 levels overflow the XML parser's stack without a limit.
        xml("xml: elements nested 100000 deep", "<a>".repeat(100_000) + &"</a>".repeat(100_000)),
        xml("xml: no camera", "<light mtlname=\"Light\" radiance=\"5, 5, 5\"/>\n".into()),
        // Colours and other material values (MTL).
        mat("mtl: NaN Kd", "Kd nan nan nan"),
        mat("mtl: negative Kd", "Kd -1 -0.5 -1e30"),
        mat("mtl: Kd > 1", "Kd 2 5 1e30"),
        mat("mtl: NaN Ks (Phong)", "Kd 0.3 0.3 0.3\nKs nan nan nan\nNs 50"),
        mat("mtl: negative Ks, Kd + Ks > 1", "Kd 0.9 0.9 0.9\nKs -1 2 0.9\nNs 50"),
        mat("mtl: NaN Ns", "Kd 0.3 0.3 0.3\nKs 0.5 0.5 0.5\nNs nan"),
        mat("mtl: negative Ns", "Kd 0.3 0.3 0.3\nKs 0.5 0.5 0.5\nNs -5"),
        mat("mtl: huge Ns (1e30)", "Kd 0.3 0.3 0.3\nKs 0.5 0.5 0.5\nNs 1e30"),
        mat("mtl: NaN Ni (glass?)", "Kd 0 0 0\nKs 0 0 0\nNi nan"),
        mat("mtl: Ni 0", "Kd 0 0 0\nKs 0 0 0\nNi 0"),
        mat("mtl: huge Ni (1e30 glass)", "Kd 0 0 0\nKs 0 0 0\nNi 1e30"),
        mat("mtl: glass with NaN Tr", "Kd 0 0 0\nKs 0 0 0\nNi 1.5\nTr nan nan nan"),
        mat("mtl: glass with Tr > 1 (illum 7, Ni 1)", "Kd 0 0 0\nKs 0 0 0\nNi 1\nTr 5 5 5\nillum 7"),
        mat("mtl: glass with negative Tr (illum 4, Ni 1)", "Kd 0 0 0\nKs 0 0 0\nNi 1\nTr -1 -1 -1\nillum 4"),
        mat("mtl: NaN Ke", "Kd 0.5 0.5 0.5\nKe nan nan nan"),
        mat("mtl: negative Ke", "Kd 0.5 0.5 0.5\nKe -1 -1 -1"),
        mat("mtl: huge Ke (1e30)", "Kd 0.5 0.5 0.5\nKe 1e30 1e30 1e30"),
        mat("mtl: illum 99", "Kd 0.5 0.5 0.5\nillum 99"),
        mat("mtl: dissolve 0.5", "Kd 0.5 0.5 0.5\nd 0.5"),
        // Textures.
        tex("texture: huge (2048x2048)", "huge.png", checker_png(2048, 2048), ""),
        tex("texture: tiny (1x1)", "tiny.png", checker_png(1, 1), ""),
        tex("texture: NaN and Inf UVs", "nan-uv.png", checker_png(4, 4), "usemtl Floor\nvt nan nan\nvt inf -inf\nv 0 2 0\nv 1 2 0\nv 0 3 0\nf -3/-2 -2/-1 -1/-2\n"),
        tex("texture: huge UVs (1e30)", "huge-uv.png", checker_png(4, 4), "usemtl Floor\nvt 1e30 -1e30\nvt 3e38 0\nv 0 2 0\nv 1 2 0\nv 0 3 0\nf -3/-2 -2/-1 -1/-2\n"),
        tex("texture: not an image", "broken.png", b"this is not a PNG".to_vec(), ""),
        tex("texture: header claims 100000x100000", "giant.png", png_header_only(100_000, 100_000), ""),
        case("texture: missing file", File("missing.png".into()), scene(&base_obj(""), &textured("missing.png"), "5, 5, 5")),
    ];
    for (label, w, h) in [("xml: 1x1 image", 1, 1), ("xml: 1000x1 image", 1000, 1)] {
        let mut c = cam(label, eye, &format!("width=\"{w}\" height=\"{h}\" fovy=\"45\""));
        c.keep_size = true;
        v.push(c);
    }
    v
}

fn culprit_name(c: &Culprit) -> String {
    match c {
        Culprit::Xml => format!("{NAME}.xml"),
        Culprit::Obj => format!("{NAME}.obj"),
        Culprit::Mtl => format!("{NAME}.mtl"),
        Culprit::File(f) => f.clone(),
    }
}

/// Cuts a message to one table line.
fn short(s: &str, n: usize) -> String {
    let s = s.replace('\n', " ");
    if s.chars().count() <= n {
        s
    } else {
        s.chars().take(n).collect::<String>() + "..."
    }
}

pub fn check(c: &Case, size: u32, spp: u32) -> Row {
    let bound = format!("no panic; no NaN, or an error naming {}", culprit_name(&c.culprit));
    let dir = match TempDir::new("hostile") {
        Ok(d) => d,
        Err(e) => return Row::error(Check::Hostile, c.label.clone(), e.to_string()),
    };
    let xml = match c.files.write(dir.path()) {
        Ok(x) => x,
        Err(e) => return Row::error(Check::Hostile, c.label.clone(), e.to_string()),
    };
    let film = if c.keep_size { None } else { Some((size, size)) };
    let outcome = guarded(|| {
        load(&xml, film).map(|(scene, warnings)| {
            let r = render_scene(&scene, &path_tracer(&scene), spp, 1);
            (r, warnings)
        })
    });
    match outcome {
        Err(panic) => Row::new(Check::Hostile, c.label.clone(), false, "panic", bound, panic),
        Ok(Err(msg)) => {
            // Rejected: the message must say which file (the path it prints
            // is the temporary one; its file name is what a user needs).
            let name = culprit_name(&c.culprit);
            let pass = !msg.trim().is_empty() && msg.contains(&name);
            let mut m = short(&msg.replace(&format!("{}/", dir.path().display()), ""), 140);
            if !pass {
                m = format!("FAIL: the error does not name {name}: {m}");
            }
            Row::new(Check::Hostile, c.label.clone(), pass, "rejected", bound, m)
        }
        Ok(Ok((r, warnings))) => {
            let bad = bad_pixels(&r.image);
            let pass = r.nonfinite == 0 && bad == 0;
            let mut m = if warnings.is_empty() { "no warning".to_string() } else { short(&warnings.join("; "), 140) };
            if !pass {
                let neg = r.image.pixels.iter().filter(|p| p.0.iter().any(|&x| x < 0.0)).count();
                m = format!(
                    "FAIL: {} of {} samples NaN/Inf, {bad} bad pixels ({neg} negative); warnings: {m}",
                    r.nonfinite, r.samples
                );
            }
            Row::new(Check::Hostile, c.label.clone(), pass, format!("rendered, {} NaN", r.nonfinite), bound, m)
        }
    }
}

pub fn run(s: &Settings, sink: &mut dyn FnMut(Row)) {
    for c in cases() {
        sink(check(&c, s.hostile_size, s.hostile_spp));
    }
}

/// A PNG that is a signature, an IHDR claiming `w` x `h` 8-bit RGB pixels,
/// an empty IDAT and an IEND: what a reader must reject without
/// allocating.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let chunk = |kind: &[u8; 4], data: &[u8]| {
        let mut v = (data.len() as u32).to_be_bytes().to_vec();
        let body: Vec<u8> = kind.iter().chain(data).copied().collect();
        v.extend(&body);
        v.extend(crc32(&body).to_be_bytes());
        v
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    // An empty zlib stream: the pixels a decoder would then ask for.
    png.extend(chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]));
    png.extend(chunk(b"IEND", &[]));
    png
}
