//! The scene DSL (RON) and the XML reader produce the same descriptions,
//! and every error names its file, line and column.

mod common;

use caustic::scene::{build_scene, read_desc};
use common::repo;
use std::path::PathBuf;

fn tmp(name: &str, text: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_same_scene_in_ron_and_xml_gives_identical_descriptions() {
    for name in ["cornell-box", "cornell-override"] {
        let ron = read_desc(&repo(&format!("scenes/{name}.ron"))).unwrap();
        let xml = read_desc(&repo(&format!("scenes/{name}.xml"))).unwrap();
        assert_eq!(ron, xml, "{name}");
    }
    // And the native Cornell box is the default scene's description.
    let native = read_desc(&repo("scenes/cornell-box.xml")).unwrap();
    let homework = read_desc(&repo("datasets/cornell-box/cornell-box.xml")).unwrap();
    assert_eq!(native.camera, homework.camera);
    assert_eq!(native.lights, homework.lights);
}

#[test]
fn every_scene_under_scenes_builds() {
    for e in std::fs::read_dir(repo("scenes")).unwrap() {
        let p = e.unwrap().path();
        // Meshes beside the scenes are read through them.
        if !p.extension().is_some_and(|x| x == "ron" || x == "xml") {
            continue;
        }
        let desc = read_desc(&p).unwrap_or_else(|e| panic!("{e}"));
        let (scene, _) = build_scene(&desc).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(scene.stats.triangles > 0 && scene.has_lights(), "{}", p.display());
        caustic::scene::build_integrator(&desc, &caustic::registries::Registries::with_builtins()).unwrap();
    }
}

const CAM: &str = "camera: (eye: (0.0, 0.0, 5.0), look_at: (0.0, 0.0, 0.0), fovy: 40.0, width: 8, height: 8),";

#[test]
fn unknown_names_and_parameters_are_located_and_suggested() {
    let p = tmp(
        "typo.ron",
        &format!("(\n    {CAM}\n    materials: [\n        (name: \"m\", type: \"phong\", params: {{\"exponnent\": 5.0}}),\n    ],\n)\n"),
    );
    let e = build_scene(&read_desc(&p).unwrap()).err().unwrap().to_string();
    assert!(
        e.contains("typo.ron:4:45")
            && e.contains("unknown parameter 'exponnent' for bxdf 'phong'; did you mean 'exponent'?"),
        "{e}"
    );

    let p = tmp("badtype.ron", &format!("(\n    {CAM}\n    materials: [(name: \"m\", type: \"difuse\")],\n)\n"));
    let e = build_scene(&read_desc(&p).unwrap()).err().unwrap().to_string();
    assert!(
        e.contains("badtype.ron:3:")
            && e.contains("unknown bxdf 'difuse'; did you mean 'diffuse'?")
            && e.contains("registered: conductor, dielectric, diffuse"),
        "{e}"
    );

    let p = tmp("wrongtype.xml", "<camera width=\"8\" height=\"8\" fovy=\"40\"><eye x=\"0\" y=\"0\" z=\"5\"/><lookat x=\"0\" y=\"0\" z=\"0\"/><up x=\"0\" y=\"1\" z=\"0\"/></camera>\n<material name=\"g\" type=\"dielectric\">\n  <string name=\"eta\" value=\"high\"/>\n</material>\n<shape type=\"sphere\" material=\"g\"/>\n");
    let e = build_scene(&read_desc(&p).unwrap()).err().unwrap().to_string();
    assert!(
        e.contains("wrongtype.xml:3:3")
            && e.contains("parameter 'eta' of bxdf 'dielectric' is string \"high\": expected float"),
        "{e}"
    );

    let p = tmp("integ.ron", &format!("(\n    {CAM}\n    integrator: (type: \"pathh\"),\n)\n"));
    let e =
        caustic::scene::build_integrator(&read_desc(&p).unwrap(), &caustic::registries::Registries::with_builtins())
            .err()
            .unwrap()
            .to_string();
    assert!(e.contains("integ.ron:3:5") && e.contains("did you mean 'path'?"), "{e}");
}

#[test]
fn syntax_errors_missing_files_and_include_cycles() {
    let p = tmp("syntax.ron", &format!("(\n    {CAM}\n    render: (spp: \"many\"),\n)\n"));
    let e = read_desc(&p).err().unwrap().to_string();
    assert!(e.contains("syntax.ron:3:") && e.to_lowercase().contains("expected"), "{e}");

    let p = tmp("missing.ron", &format!("(\n    {CAM}\n    shapes: [Obj(path: \"nowhere.obj\")],\n)\n"));
    let e = build_scene(&read_desc(&p).unwrap()).err().unwrap().to_string();
    assert!(e.contains("nowhere.obj") && e.contains("not found"), "{e}");

    tmp("a.ron", &format!("(\n    {CAM}\n    include: [\"b.ron\"],\n)\n"));
    let b = tmp("b.ron", "(include: [\"a.ron\"])\n");
    let e = read_desc(&b.with_file_name("a.ron")).err().unwrap().to_string();
    assert!(e.contains("include cycle") && e.contains("a.ron -> ") && e.contains("b.ron -> "), "{e}");

    let p = tmp("unknownfield.ron", &format!("(\n    {CAM}\n    lihgts: [],\n)\n"));
    let e = read_desc(&p).err().unwrap().to_string();
    assert!(e.contains("unknownfield.ron:3:") && e.contains("lihgts"), "{e}");
}

/// The readers' hard limits (caustic_scene::limits): each is an error
/// naming the file (and the line, where there is one), before the work it
/// bounds; none of these inputs may overflow the stack or allocate what the
/// file claims.
#[test]
fn nesting_file_sizes_and_mesh_headers_have_hard_limits() {
    let deep = |n: usize| "<a>".repeat(n) + &"</a>".repeat(n);
    // 100,000 levels overflow the XML parser's stack without the check.
    for (name, text) in [
        ("deep-native.xml", format!("<camera>\n{}</camera>\n", deep(100_000))),
        ("deep-mitsuba.xml", format!("<scene version=\"3.0.0\">\n{}</scene>\n", deep(100_000))),
    ] {
        let e = read_desc(&tmp(name, &text)).err().unwrap().to_string();
        assert!(e.contains(&format!("{name}:2:")) && e.contains("nested more than 256 deep"), "{e}");
    }
    let ron = format!(
        "(\n    {CAM}\n    integrator: (type: \"path\", params: {{\"x\": {}{}}}),\n)\n",
        "[".repeat(5000),
        "]".repeat(5000)
    );
    let e = read_desc(&tmp("deep.ron", &ron)).err().unwrap().to_string();
    assert!(e.contains("deep.ron:3:") && e.contains("nested more than 256 deep"), "{e}");

    // A sparse 300 MB scene file: refused from its size, not read.
    let big = tmp("big.ron", "");
    std::fs::File::options().write(true).open(&big).unwrap().set_len(300 << 20).unwrap();
    let e = read_desc(&big).err().unwrap().to_string();
    assert!(e.contains("big.ron") && e.contains("too large for a scene file"), "{e}");
    std::fs::remove_file(&big).unwrap();

    // A PLY whose header claims 4e9 vertices in 200 bytes (the PLY reader
    // reserves what the header says: 288 GB).
    let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n\
               property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let ply_path = tmp("huge.ply", ply);
    let scene = tmp(
        "huge-ply.xml",
        &format!("<scene version=\"3.0.0\">\n<sensor type=\"perspective\"/>\n<shape type=\"ply\"><string name=\"filename\" value=\"{}\"/></shape>\n</scene>\n", ply_path.display()),
    );
    let e = build_scene(&read_desc(&scene).unwrap()).err().unwrap().to_string();
    assert!(e.contains("huge.ply") && e.contains("4000000000 'vertex' elements"), "{e}");
}

#[test]
fn includes_merge_materials_from_another_file() {
    let lib = tmp(
        "lib.xml",
        "<material name=\"red\" type=\"diffuse\"><rgb name=\"reflectance\" value=\"0.8 0.1 0.1\"/></material>\n",
    );
    let main = tmp(
        "main.ron",
        &format!("(\n    {CAM}\n    include: [\"lib.xml\"],\n    shapes: [Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, material: \"red\")],\n    lights: [Named((type: \"environment\"))],\n)\n"),
    );
    let desc = read_desc(&main).unwrap();
    assert_eq!(desc.materials.len(), 1);
    assert_eq!(desc.include, vec![lib]);
    let (scene, _) = build_scene(&desc).unwrap();
    assert_eq!(scene.infinite_lights.len(), 1);
}

#[test]
fn scalar_material_parameters_can_be_textures() {
    // A Phong exponent from a checkerboard: two exponents across the UVs.
    let p = tmp(
        "tex-exponent.ron",
        &format!("(\n    {CAM}\n    textures: [(name: \"n\", type: \"checkerboard\", params: {{\"color0\": 10.0, \"color1\": 1000.0, \"scale\": 2.0}})],\n    materials: [(name: \"m\", type: \"phong\", params: {{\"exponent\": (texture: \"n\")}})],\n    shapes: [Quad(material: \"m\")],\n    lights: [Named((type: \"environment\"))],\n)\n"),
    );
    let (scene, _) = build_scene(&read_desc(&p).unwrap()).unwrap();
    let m = &scene.materials[0];
    assert!(m.uses_uv());
    let n_at = |u: f32, v: f32| match m.bxdf(caustic::math::Vec2::new(u, v)) {
        caustic::bxdf::Bxdf::Phong(b) => b.n,
        other => panic!("{other:?}"),
    };
    assert_eq!((n_at(0.1, 0.1), n_at(0.6, 0.1)), (10.0, 1000.0));
}

/// An OBJ (with its MTL) alone in a course-layout XML scene, loaded.
fn load_obj_scene(xml_name: &str, obj: &std::path::Path) -> (caustic::scene::Scene, Vec<String>) {
    let xml = tmp(
        xml_name,
        &format!(
            "<camera width=\"8\" height=\"8\" fovy=\"40\"><eye x=\"0\" y=\"0\" z=\"5\"/><lookat x=\"0\" y=\"0\" z=\"0\"/><up x=\"0\" y=\"1\" z=\"0\"/></camera>\n<shape type=\"obj\" filename=\"{}\"/>\n",
            obj.display()
        ),
    );
    caustic::scene::load_scene(&xml).unwrap()
}

#[test]
fn mtl_pbr_keys_make_a_principled_and_the_courses_plates_stay_phong() {
    // A 2x1 texture: roughness data, read raw (128/255, not sRGB-decoded).
    let png = tmp("pbr-rough.png", "");
    image::RgbImage::from_pixel(2, 1, image::Rgb([128, 0, 0])).save(&png).unwrap();
    let tri = |m: &str| format!("usemtl {m}\nf 1/1 2/2 3/3\n");
    let obj = format!(
        "mtllib pbr.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n{}{}{}{}",
        tri("Plate"),
        tri("Metal"),
        tri("Textured"),
        tri("Glass")
    );
    let obj = tmp("pbr.obj", &obj);
    tmp(
        "pbr.mtl",
        "newmtl Plate\nKd 0.1 0.15 0.4\nKs 0.8 0.8 1\nNs 5000\nNi 2.1\nPr 0.1\n\
         newmtl Metal\nKd 0.9 0.6 0.3\nKs 0.5 0.5 0.5\nNs 250\nPr 0.3\nPm 1\n\
         newmtl Textured\nKd 0.5 0.5 0.5\nPm 0\nmap_Pr pbr-rough.png\nPc 0.5\nPcr 0.2\n\
         newmtl Glass\nillum 7\nNi 1.5\nKd 1 1 1\nPr 0.2\nPm 0\n",
    );
    let (scene, warnings) = load_obj_scene("pbr.xml", &obj);
    let kinds: Vec<&str> = scene.materials.iter().map(|m| m.kind()).collect();
    // A lone Pr beside Ks/Ns is the course's glossy plate: Phong. Pm (or any
    // other PBR key) makes a principled, whatever the illum.
    assert_eq!(kinds, ["phong", "principled", "principled", "principled"], "{warnings:?}");
    let textured = &scene.materials[2];
    assert!(textured.uses_uv(), "map_Pr is a texture");
    // The roughness texel is read raw: 128/255, so alpha = 0.502^2; a pure
    // metal is built as a rough conductor.
    match textured.bxdf(caustic::math::Vec2::new(0.25, 0.5)) {
        caustic::bxdf::Bxdf::Principled(caustic::bxdf::PrincipledHit::Full(b)) => {
            assert!((b.params.roughness - 128.0 / 255.0).abs() < 1e-3, "{}", b.params.roughness);
            assert_eq!(b.params.clearcoat, 0.5);
            assert!((b.params.clearcoat_gloss - 0.8).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        scene.materials[1].bxdf(caustic::math::Vec2::ZERO),
        caustic::bxdf::Bxdf::Principled(caustic::bxdf::PrincipledHit::Metal(_))
    ));
}

#[test]
fn mtl_normal_and_bump_maps_become_frame_rules() {
    use caustic::shading::Perturbation;
    let colour = tmp("mtl-normal.png", "");
    image::RgbImage::from_pixel(2, 2, image::Rgb([128, 150, 240])).save(&colour).unwrap();
    let grey = tmp("mtl-height.png", "");
    image::RgbImage::from_fn(2, 2, |x, _| image::Rgb([x as u8 * 200; 3])).save(&grey).unwrap();
    let tri = |m: &str| format!("usemtl {m}\nf 1/1 2/2 3/3\n");
    let obj = format!(
        "mtllib maps.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n{}{}{}{}",
        tri("Norm"),
        tri("BlenderBump"),
        tri("Height"),
        tri("Plain")
    );
    let obj = tmp("maps.obj", &obj);
    tmp(
        "maps.mtl",
        "newmtl Norm\nKd 0.5 0.5 0.5\nnorm mtl-normal.png\n\
         newmtl BlenderBump\nKd 0.5 0.5 0.5\nPr 0.4\nmap_Bump -bm 1.0 mtl-normal.png\n\
         newmtl Height\nKd 0.5 0.5 0.5\nbump -bm 0.25 mtl-height.png\n\
         newmtl Plain\nKd 0.5 0.5 0.5\n",
    );
    let (scene, warnings) = load_obj_scene("maps.xml", &obj);
    assert!(warnings.is_empty(), "{warnings:?}");
    let rule = |name: &str| {
        let i = scene.material_names.iter().position(|n| n == name).unwrap();
        &scene.frame_rules[i]
    };
    // A colour image is a normal map, read raw (128/255, not sRGB-decoded).
    match &rule("Norm").perturbation {
        Perturbation::NormalMap(t) => {
            assert!((t.eval(caustic::math::Vec2::splat(0.5)).0[0] - 128.0 / 255.0).abs() < 1e-6)
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(rule("BlenderBump").perturbation, Perturbation::NormalMap(_)));
    match &rule("Height").perturbation {
        Perturbation::BumpMap { scale, .. } => assert_eq!(*scale, 0.25),
        other => panic!("{other:?}"),
    }
    assert!(matches!(rule("Plain").perturbation, Perturbation::None) && !rule("Plain").uv_tangent);
    assert!(rule("Norm").uv_tangent);
}

/// `caustic convert`: every scene we read, written as RON, reads back as
/// the same description (so it renders the same image), and renders the
/// same pixels here.
#[test]
fn converted_scenes_read_back_as_the_same_description() {
    use caustic::scene::ron::write_ron;
    let mut scenes: Vec<PathBuf> = [
        "scenes/cornell-box.ron",
        "scenes/cornell-override.xml",
        "scenes/microfacet.ron",
        "datasets/cornell-box/cornell-box.xml",
    ]
    .iter()
    .map(|s| repo(s))
    .collect();
    scenes.extend(common::dataset_scenes());
    if let Some(refs) = common::shared("references") {
        for name in [
            "cornellbox",
            "cornellbox-mixed",
            "cornellbox-water",
            "cornellbox-spectral",
            "furnace-light-sampling",
            "veach-mis",
        ] {
            scenes.push(refs.join(name).join(format!("{name}.xml")));
        }
    }
    for (i, p) in scenes.iter().enumerate() {
        let desc = read_desc(p).unwrap_or_else(|e| panic!("{e}"));
        let text = write_ron(&desc).unwrap();
        let back = read_desc(&tmp(&format!("converted-{i}.ron"), &text))
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", p.display()));
        let original = caustic::scene::SceneDesc { include: Vec::new(), ..desc };
        assert_eq!(back, original, "{}", p.display());
    }
    // One render of each side, pixel for pixel.
    let mixed = scenes.last().unwrap();
    let mut a = read_desc(mixed).unwrap();
    let mut b = read_desc(&tmp("converted-last.ron", &write_ron(&a).unwrap())).unwrap();
    for d in [&mut a, &mut b] {
        d.camera.width = 24;
        d.camera.height = 24;
    }
    let img = |d: &caustic::scene::SceneDesc| common::render_path(&build_scene(d).unwrap().0, 4, 9).image.pixels;
    assert!(img(&a) == img(&b), "the converted scene renders other pixels");
}
