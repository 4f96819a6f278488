//! The Mitsuba reader: one test per mapped plugin family and per error.

use super::*;
use crate::desc::SceneDesc;
use std::path::PathBuf;

/// A folder of its own per test, with `files` written into it.
fn dir_with(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-mitsuba-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    d
}

/// A scene of `version` whose body is `body`, with a sensor unless the
/// body has one.
fn scene(version: &str, body: &str) -> String {
    let sensor = if body.contains("<sensor") {
        ""
    } else {
        r#"<sensor type="perspective"><float name="fov" value="40"/><film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="32"/></film></sensor>"#
    };
    format!("<?xml version=\"1.0\"?>\n<scene version=\"{version}\">\n{body}\n{sensor}\n</scene>\n")
}

fn read(test: &str, version: &str, body: &str) -> Result<(FileDesc, Vec<String>)> {
    let d = dir_with(test, &[("scene.xml", &scene(version, body))]);
    read_mitsuba_with_warnings(&d.join("scene.xml"), &[])
}

fn ok(test: &str, version: &str, body: &str) -> (SceneDesc, Vec<String>) {
    let (f, w) = read(test, version, body).unwrap_or_else(|e| panic!("{e}"));
    let path = std::env::temp_dir().join("x.xml");
    (f.into_scene(&path).unwrap(), w)
}

fn err(test: &str, version: &str, body: &str) -> String {
    match read(test, version, body) {
        Ok(_) => panic!("{test}: read without an error"),
        Err(e) => e.to_string(),
    }
}

fn material<'a>(d: &'a SceneDesc, name: &str) -> &'a ItemDesc {
    d.materials.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no material {name}: {:?}", d.materials))
}

fn float(m: &ItemDesc, p: &str) -> f64 {
    match m.params.get(p) {
        Some(ParamValue::Float(x)) => *x,
        v => panic!("{}.{p} = {v:?}", m.name),
    }
}

fn rgb(m: &Params, p: &str) -> [f32; 3] {
    match m.get(p) {
        Some(ParamValue::Rgb(c)) => *c,
        v => panic!("{p} = {v:?}"),
    }
}

fn string<'a>(m: &'a Params, p: &str) -> &'a str {
    match m.get(p) {
        Some(ParamValue::String(s)) => s,
        v => panic!("{p} = {v:?}"),
    }
}

#[test]
fn bsdfs_map_onto_ours_with_iors_and_dialect_defaults() {
    let body = r#"
        <bsdf type="diffuse" id="d"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf>
        <bsdf type="conductor" id="c"/>
        <bsdf type="roughconductor" id="rc"><string name="distribution" value="ggx"/><float name="alphaU" value="0.1"/><float name="alphaV" value="0.3"/><string name="material" value="Au"/></bsdf>
        <bsdf type="dielectric" id="g"><string name="intIOR" value="water"/><rgb name="specularTransmittance" value="0.5"/></bsdf>
        <bsdf type="thindielectric" id="t"><float name="intIOR" value="1.6"/><float name="extIOR" value="1.0"/></bsdf>
        <bsdf type="roughdielectric" id="rd"><float name="alpha" value="0.2"/></bsdf>
        <bsdf type="plastic" id="p"><rgb name="diffuseReflectance" value="0.3"/></bsdf>
        <bsdf type="roughplastic" id="rp"><float name="alpha" value="0.05"/><boolean name="nonlinear" value="true"/></bsdf>
        <bsdf type="twosided" id="two"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>
    "#;
    let (d, warnings) = ok("bsdfs", "0.5.0", body);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(rgb(&material(&d, "d").params, "reflectance"), [0.2, 0.4, 0.6]);
    // Mitsuba 0.5's default metal is copper.
    assert_eq!(string(&material(&d, "c").params, "material"), "Cu");
    let rc = material(&d, "rc");
    assert_eq!((rc.kind.as_str(), string(&rc.params, "material")), ("roughconductor", "Au"));
    assert_eq!((float(rc, "alpha_u"), float(rc, "alpha_v")), (0.1, 0.3));
    assert_eq!(string(&rc.params, "masking"), "separable");
    let g = material(&d, "g");
    assert!((float(g, "eta") - 1.333 / 1.000277).abs() < 1e-6, "{g:?}");
    assert_eq!(rgb(&g.params, "tint"), [0.5; 3]);
    assert!((float(material(&d, "t"), "eta") - 1.6).abs() < 1e-6);
    // Defaults: BK7 over air for dielectrics, polypropylene for plastics.
    assert!((float(material(&d, "rd"), "eta") - 1.5046 / 1.000277).abs() < 1e-6);
    assert!((float(material(&d, "p"), "eta") - 1.49 / 1.000277).abs() < 1e-6);
    assert_eq!(material(&d, "rp").params.get("nonlinear"), Some(&ParamValue::Bool(true)));
    let two = material(&d, "two");
    assert_eq!((two.kind.as_str(), rgb(&two.params, "reflectance")), ("diffuse", [0.7; 3]));
    // Mitsuba 3's default metal is none.
    let (d3, _) = ok("bsdfs3", "3.0.0", r#"<bsdf type="conductor" id="c"/>"#);
    assert_eq!(string(&material(&d3, "c").params, "material"), "none");
}

#[test]
fn principled_and_textures_keep_mitsuba_3_names() {
    let body = r#"
        <texture type="checkerboard" id="check"><rgb name="color0" value="1"/><rgb name="color1" value="0"/></texture>
        <bsdf type="principled" id="pr">
            <texture type="bitmap" name="base_color"><string name="filename" value="wood.png"/><string name="filter_type" value="bilinear"/></texture>
            <ref name="roughness" id="check"/>
            <float name="metallic" value="0.25"/>
            <float name="main_specular_sampling_rate" value="2"/>
        </bsdf>
    "#;
    let (d, w) = ok("principled", "3.0.0", body);
    assert!(w.is_empty(), "{w:?}");
    let pr = material(&d, "pr");
    assert_eq!(pr.params.get("base_color"), Some(&ParamValue::Texture { texture: "pr.base_color".into() }));
    assert_eq!(pr.params.get("roughness"), Some(&ParamValue::Texture { texture: "check".into() }));
    assert_eq!(float(pr, "metallic"), 0.25);
    assert_eq!(float(pr, "specular_sampling_rate"), 2.0);
    let tex = d.textures.iter().find(|t| t.name == "pr.base_color").unwrap();
    assert_eq!(tex.kind, "image");
    assert!(string(&tex.params, "filename").ends_with("wood.png"));
    let check = d.textures.iter().find(|t| t.name == "check").unwrap();
    assert_eq!((check.kind.as_str(), rgb(&check.params, "color0")), ("checkerboard", [1.0; 3]));
}

#[test]
fn shapes_lights_and_the_sensor() {
    let body = r#"
        <shape type="rectangle"><transform name="to_world"><scale value="2"/><translate y="1"/></transform>
            <emitter type="area"><rgb name="radiance" value="5, 4, 3"/></emitter></shape>
        <shape type="cube"><bsdf type="diffuse"/></shape>
        <shape type="sphere"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.5"/></shape>
        <shape type="obj"><string name="filename" value="m.obj"/><boolean name="face_normals" value="true"/></shape>
        <emitter type="point"><point name="position" value="0, 4, 0"/><rgb name="intensity" value="10"/></emitter>
        <emitter type="spot"><transform name="to_world"><lookat origin="0, 5, 0" target="0, 0, 0" up="0, 0, 1"/></transform><float name="cutoff_angle" value="30"/></emitter>
        <emitter type="directional"><vector name="direction" value="0, -1, 0"/><rgb name="irradiance" value="2"/></emitter>
        <emitter type="constant"><rgb name="radiance" value="0.25"/></emitter>
        <integrator type="path"><integer name="max_depth" value="3"/><integer name="rr_depth" value="8"/></integrator>
        <sensor type="thinlens">
            <float name="fov" value="60"/><string name="fov_axis" value="y"/>
            <float name="aperture_radius" value="0.1"/><float name="focus_distance" value="4"/>
            <transform name="to_world"><lookat origin="0, 1, 6" target="0, 1, 0" up="0, 1, 0"/></transform>
            <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
            <film type="hdrfilm"><integer name="width" value="80"/><integer name="height" value="40"/><rfilter type="box"/></film>
        </sensor>
    "#;
    let d =
        dir_with("shapes", &[("scene.xml", &scene("3.0.0", body)), ("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")]);
    let (f, w) = read_mitsuba_with_warnings(&d.join("scene.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(w.is_empty(), "{w:?}");
    let desc = f.into_scene(&d.join("scene.xml")).unwrap();
    // A rectangle, six cube faces, a sphere, a mesh.
    assert_eq!(desc.shapes.len(), 9);
    let ShapeDesc::Quad { material, transform, .. } = &desc.shapes[0] else { panic!("{:?}", desc.shapes[0]) };
    // scale then translate: the matrix maps (1, 1, 0) to (2, 3, 0).
    let TransformOp::Matrix(m) = transform[0] else { panic!() };
    let p = Mat4::from_cols_array_2d(&m).transpose().transform_point3(Vec3::new(1.0, 1.0, 0.0));
    assert!((p - Vec3::new(2.0, 3.0, 0.0)).length() < 1e-6, "{p}");
    // The emitting rectangle, without a bsdf, is black (Mitsuba's rule).
    assert_eq!(rgb(&material_named(&desc, material).params, "reflectance"), [0.0; 3]);
    let LightDesc::Area { material: lm, radiance, two_sided, .. } = &desc.lights[0] else { panic!() };
    assert_eq!((lm, *radiance, *two_sided), (material, Rgb::new(5.0, 4.0, 3.0), false));
    assert!(
        matches!(&desc.shapes[7], ShapeDesc::Sphere { center, radius, .. } if *center == [1.0, 2.0, 3.0] && *radius == 0.5)
    );
    assert!(matches!(&desc.shapes[8], ShapeDesc::Mesh { face_normals: true, .. }));
    let kinds: Vec<&str> = desc.lights[1..]
        .iter()
        .map(|l| match l {
            LightDesc::Named(n) => n.kind.as_str(),
            _ => "area",
        })
        .collect();
    assert_eq!(kinds, ["point", "spot", "directional", "environment"]);
    let LightDesc::Named(spot) = &desc.lights[2] else { panic!() };
    assert_eq!(rgb(&spot.params, "position"), [0.0, 5.0, 0.0]);
    let look = rgb(&spot.params, "look_at");
    assert!((Vec3::from(look) - Vec3::new(0.0, 4.0, 0.0)).length() < 1e-6, "{look:?}");
    let i = desc.integrator.as_ref().unwrap();
    assert_eq!(
        (i.params.get("max_depth"), i.params.get("rr_depth")),
        (Some(&ParamValue::Int(2)), Some(&ParamValue::Int(8)))
    );
    let c = &desc.camera;
    assert_eq!((c.width, c.height, c.fovy, c.aperture, c.focus_distance), (80, 40, 60.0, 0.1, Some(4.0)));
    // Mitsuba's lookat camera is ours with x and z negated: eye at the
    // origin, looking down -z toward the target.
    let m = Mat4::from_cols_array_2d(&c.matrix.unwrap()).transpose();
    assert!((m.transform_point3(Vec3::ZERO) - Vec3::new(0.0, 1.0, 6.0)).length() < 1e-6);
    assert!((m.transform_vector3(-Vec3::Z) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
    assert!((m.transform_vector3(Vec3::X) - Vec3::X).length() < 1e-6, "+x is to the right");
    assert_eq!(desc.render.spp, Some(16));
    assert_eq!(desc.render.sampler.as_ref().unwrap().kind, "independent");
}

fn material_named<'a>(d: &'a SceneDesc, name: &str) -> &'a ItemDesc {
    material(d, name)
}

#[test]
fn fov_axes_convert_to_our_vertical_fov() {
    // A 2:1 film: fov 90 along x is atan(0.5) * 2 vertically.
    for (axis, want) in [
        ("x", 2.0 * 0.5f64.atan()),
        ("y", std::f64::consts::FRAC_PI_2),
        ("smaller", std::f64::consts::FRAC_PI_2),
        ("larger", 2.0 * 0.5f64.atan()),
    ] {
        let body = format!(
            r#"<sensor type="perspective"><float name="fov" value="90"/><string name="fov_axis" value="{axis}"/><film type="hdrfilm"><integer name="width" value="200"/><integer name="height" value="100"/></film></sensor>"#
        );
        let (d, _) = ok(&format!("fov-{axis}"), "3.0.0", &body);
        assert!((d.camera.fovy as f64 - want.to_degrees()).abs() < 1e-4, "{axis}: {}", d.camera.fovy);
    }
}

#[test]
fn defaults_substitution_includes_and_references() {
    let lib = r#"<scene version="3.0.0"><bsdf type="diffuse" id="lib"><rgb name="reflectance" value="$albedo"/></bsdf></scene>"#;
    let body = r#"
        <default name="albedo" value="0.25"/>
        <default name="kind" value="diffuse"/>
        <include filename="lib.xml"/>
        <bsdf type="$kind" id="mine"/>
        <shape type="rectangle" id="r"><ref id="lib"/></shape>
        <shape type="rectangle" id="q"><ref name="bsdf" id="mine"/></shape>
    "#;
    let d = dir_with("include", &[("scene.xml", &scene("3.0.0", body)), ("lib.xml", lib)]);
    let (f, _) = read_mitsuba_with_warnings(&d.join("scene.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(f.include, vec![d.join("lib.xml")]);
    let desc = f.into_scene(&d.join("scene.xml")).unwrap();
    assert_eq!(rgb(&material(&desc, "lib").params, "reflectance"), [0.25; 3]);
    assert!(matches!(&desc.shapes[0], ShapeDesc::Quad { material, .. } if material == "lib"));
    assert!(matches!(&desc.shapes[1], ShapeDesc::Quad { material, .. } if material == "mine"));
    // -D wins over <default>.
    let (f, _) = read_mitsuba_with_warnings(&d.join("scene.xml"), &[("albedo".into(), "0.75".into())]).unwrap();
    assert_eq!(rgb(&f.materials.iter().find(|m| m.name == "lib").unwrap().params, "reflectance"), [0.75; 3]);
}

#[test]
fn spectra_follow_each_mitsubas_rules() {
    let body = r#"<bsdf type="diffuse" id="flat"><spectrum name="reflectance" value="400:0.5, 700:0.5"/></bsdf>
        <bsdf type="diffuse" id="one"><spectrum name="reflectance" value="0.5"/></bsdf>
        <bsdf type="diffuse" id="s"><srgb name="reflectance" value="0.5"/></bsdf>"#;
    let (old, _) = ok("spectra05", "0.5.0", body);
    let (new, _) = ok("spectra3", "3.0.0", body);
    let c05 = rgb(&material(&old, "flat").params, "reflectance");
    let c3 = rgb(&material(&new, "flat").params, "reflectance");
    // 0.5: equal-energy white (and its zero-extended ends); 3: D65-white.
    assert!(c05[0] > c05[2] * 1.2, "{c05:?}");
    assert!((c3[0] - c3[2]).abs() < 0.02 && (c3[1] - 0.5).abs() < 0.02, "{c3:?}");
    assert_eq!(rgb(&material(&old, "one").params, "reflectance"), [0.5; 3]);
    assert!((rgb(&material(&old, "s").params, "reflectance")[0] - 0.21404).abs() < 1e-4);
}

#[test]
fn unknown_plugins_name_the_closest_and_what_is_supported() {
    let e = err("unknown-bsdf", "3.0.0", r#"<bsdf type="difuse" id="x"/>"#);
    assert!(
        e.contains("scene.xml:3:") && e.contains("did you mean 'diffuse'") && e.contains("supported: diffuse"),
        "{e}"
    );
    let e = err("missing-bsdf", "3.0.0", r#"<bsdf type="blendbsdf" id="x"/>"#);
    assert!(e.contains("not supported by caustic yet"), "{e}");
    let e = err("unknown-shape", "3.0.0", r#"<shape type="sphre"/>"#);
    assert!(e.contains("did you mean 'sphere'"), "{e}");
    let e = err("sunsky", "3.0.0", r#"<emitter type="sunsky"/>"#);
    assert!(e.contains("sunsky") && e.contains("not supported by caustic yet"), "{e}");
    let e = err("envmap", "3.0.0", r#"<emitter type="envmap"/>"#);
    assert!(e.contains("emitter 'envmap' needs a filename"), "{e}");
}

#[test]
fn normalmap_and_bumpmap_put_their_map_on_the_nested_material() {
    let bitmap = |f: &str| {
        format!(
            r#"<texture type="bitmap"><string name="filename" value="{f}"/><boolean name="raw" value="true"/></texture>"#
        )
    };
    let body = format!(
        r#"
        <bsdf type="normalmap" id="n">{}<bsdf type="roughconductor"><float name="alpha" value="0.2"/></bsdf></bsdf>
        <bsdf type="bumpmap" id="b">{}<float name="scale" value="0.01"/><bsdf type="diffuse"/></bsdf>
        <bsdf type="twosided" id="tb"><bsdf type="bumpmap"><texture type="scale"><float name="scale" value="0.5"/>{}</texture><bsdf type="diffuse"/></bsdf></bsdf>
    "#,
        bitmap("normals.png"),
        bitmap("heights.png"),
        bitmap("heights.png")
    );
    let (d, warnings) = ok("perturbing", "3.0.0", &body);
    assert!(warnings.is_empty(), "{warnings:?}");
    let tex_of = |m: &ItemDesc, p: &str| match m.params.get(p) {
        Some(ParamValue::Texture { texture }) => {
            let t = d.textures.iter().find(|t| &t.name == texture).unwrap();
            (t.kind.clone(), t.params.get("raw").cloned())
        }
        v => panic!("{}.{p} = {v:?}", m.name),
    };
    let n = material(&d, "n");
    assert_eq!(n.kind, "roughconductor");
    assert_eq!(float(n, "alpha"), 0.2);
    assert_eq!(tex_of(n, "normal_map"), ("image".into(), Some(ParamValue::Bool(true))));
    let b = material(&d, "b");
    assert_eq!((b.kind.as_str(), float(b, "bump_scale")), ("diffuse", 0.01));
    assert_eq!(tex_of(b, "bump_map").0, "image");
    // Mitsuba 0.5's way: a scale texture around the bitmap.
    let tb = material(&d, "tb");
    assert_eq!((float(tb, "bump_scale"), tex_of(tb, "bump_map").0.as_str()), (0.5, "image"));

    let e = err("normalmap-no-bsdf", "3.0.0", &format!(r#"<bsdf type="normalmap" id="x">{}</bsdf>"#, bitmap("n.png")));
    assert!(e.contains("needs exactly one nested <bsdf>"), "{e}");
    let e = err("bumpmap-no-texture", "3.0.0", r#"<bsdf type="bumpmap" id="x"><bsdf type="diffuse"/></bsdf>"#);
    assert!(e.contains("needs exactly one <texture>"), "{e}");
    let e = err(
        "normalmap-scale",
        "3.0.0",
        &format!(
            r#"<bsdf type="normalmap" id="x">{}<float name="scale" value="2"/><bsdf type="diffuse"/></bsdf>"#,
            bitmap("n.png")
        ),
    );
    assert!(e.contains("scale"), "{e}");
}

#[test]
fn unknown_parameters_are_errors_in_3_and_warnings_in_05() {
    let body = r#"<bsdf type="diffuse" id="x"><rgb name="reflectanse" value="0.5"/></bsdf>"#;
    let e = err("param3", "3.0.0", body);
    assert!(
        e.contains("scene.xml:3:") && e.contains("'reflectanse'") && e.contains("did you mean 'reflectance'"),
        "{e}"
    );
    let (_, w) = ok("param05", "0.5.0", body);
    assert!(w.len() == 1 && w[0].contains("ignored, as Mitsuba 0.5 does"), "{w:?}");
    // A parameter with no effect on our render is a warning in both.
    let body = r#"<sensor type="perspective"><float name="fov" value="40"/><sampler type="stratified"><integer name="sample_count" value="4"/></sampler><film type="hdrfilm"><string name="pixel_format" value="rgb"/></film></sensor>"#;
    let (d, w) = ok("noeffect", "3.0.0", body);
    assert_eq!(d.render.sampler.unwrap().kind, "sobol");
    assert!(w.iter().any(|w| w.contains("stratified")) && w.iter().any(|w| w.contains("pixel_format")), "{w:?}");
}

#[test]
fn files_transforms_versions_and_names_that_are_wrong() {
    let e =
        err("nofile", "3.0.0", r#"<shape type="serialized"><string name="filename" value="gone.serialized"/></shape>"#);
    assert!(e.contains("gone.serialized") && e.contains("does not exist"), "{e}");
    let e = err(
        "badxf",
        "3.0.0",
        r#"<shape type="rectangle"><transform name="to_world"><rotat x="1" angle="3"/></transform></shape>"#,
    );
    assert!(e.contains("unknown transform <rotat>") && e.contains("did you mean 'rotate'"), "{e}");
    let e = err(
        "badmatrix",
        "3.0.0",
        r#"<shape type="rectangle"><transform name="to_world"><matrix value="1 2 3"/></transform></shape>"#,
    );
    assert!(e.contains("16 (or 9) numbers"), "{e}");
    let e = err("version", "1.0.0", "");
    assert!(e.contains("unsupported Mitsuba scene version \"1.0.0\""), "{e}");
    let e = err("undefined", "3.0.0", r#"<bsdf type="diffuse" id="x"><float name="reflectance" value="$rho"/></bsdf>"#);
    assert!(e.contains("$rho is not defined"), "{e}");
    let e = err("ref", "3.0.0", r#"<bsdf type="diffuse" id="wood"/><shape type="rectangle"><ref id="wod"/></shape>"#);
    assert!(e.contains("names no object") && e.contains("did you mean 'wood'"), "{e}");
    let e = err("include", "3.0.0", r#"<include filename="nope.xml"/>"#);
    assert!(e.contains("cannot include") && e.contains("nope.xml"), "{e}");
}

#[test]
fn a_serialized_shape_reads_its_part_and_is_watched() {
    let bytes = serialized::test_file(4);
    let d = dir_with(
        "serialized",
        &[(
            "scene.xml",
            &scene(
                "0.5.0",
                r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shapeIndex" value="1"/><boolean name="flipNormals" value="true"/></shape>"#,
            ),
        )],
    );
    std::fs::write(d.join("m.serialized"), bytes).unwrap();
    let desc = crate::read_desc(&d.join("scene.xml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(&desc.shapes[0], ShapeDesc::Mesh { shape_index: 1, flip_normals: true, .. }));
    let (scene, _) = crate::build_scene(&desc).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.stats.triangles, 1);
    let mut cache = crate::SceneCache::new();
    let reg = caustic_core::registries::Registries::with_builtins();
    cache.build(&desc, &reg).unwrap();
    assert!(cache.files().iter().any(|p| p.ends_with("m.serialized")), "the mesh file is watched");
}

#[test]
fn reconstruction_filters_map_to_pixel_filters() {
    use caustic_core::camera::PixelFilter;
    for (xml, want) in [
        (r#"<rfilter type="tent"><float name="radius" value="1.5"/></rfilter>"#, PixelFilter::Tent { radius: 1.5 }),
        (r#"<rfilter type="gaussian"/>"#, PixelFilter::Gaussian { stddev: 0.5 }),
        (r#"<rfilter type="box"/>"#, PixelFilter::Box),
    ] {
        let body = format!(r#"<sensor type="perspective"><film type="hdrfilm">{xml}</film></sensor>"#);
        let (d, _) = ok("rfilter", "3.0.0", &body);
        assert_eq!(d.camera.filter, want, "{xml}");
    }
    let (d, w) = ok(
        "mitchell",
        "3.0.0",
        r#"<sensor type="perspective"><film type="hdrfilm"><rfilter type="mitchell"/></film></sensor>"#,
    );
    assert_eq!(d.camera.filter, PixelFilter::Box);
    assert!(w.iter().any(|w| w.contains("negative lobes")), "{w:?}");
}

#[test]
fn disks_and_cylinders_are_tessellated_shapes() {
    let body = r#"<shape type="disk"><transform name="to_world"><scale value="2"/></transform></shape>
        <shape type="cylinder"><point name="p0" value="0, 0, 0"/><point name="p1" value="0, 2, 0"/><float name="radius" value="0.5"/></shape>"#;
    let (d, w) = ok("round", "3.0.0", body);
    assert!(w.is_empty(), "{w:?}");
    assert!(matches!(&d.shapes[0], ShapeDesc::Disk { .. }));
    assert!(matches!(&d.shapes[1], ShapeDesc::Cylinder { p1, radius, .. } if *p1 == [0.0, 2.0, 0.0] && *radius == 0.5));
    let (scene, _) = crate::build_scene(&d).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.stats.triangles, 128 + 256);
}

#[test]
fn media_map_with_their_phase_and_interfaces() {
    let body = r#"
        <integrator type="volpathmis"><integer name="max_depth" value="8"/></integrator>
        <medium type="homogeneous" id="fog">
            <float name="sigma_t" value="0.5"/><rgb name="albedo" value="0.9, 0.8, 0.7"/><float name="scale" value="2"/>
            <phase type="hg"><float name="g" value="0.6"/></phase>
        </medium>
        <shape type="sphere">
            <bsdf type="dielectric"/>
            <medium type="homogeneous" name="interior"><float name="sigma_t" value="3"/></medium>
            <ref name="exterior" id="fog"/>
        </shape>
        <shape type="rectangle"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <sensor type="perspective"><float name="fov" value="40"/><ref id="fog"/>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>"#;
    let (d, _) = ok("media", "3.0.0", body);
    let fog = d.media.iter().find(|m| m.name == "fog").expect("fog");
    assert_eq!((fog.kind.as_str(), float(fog, "sigma_t"), float(fog, "scale")), ("homogeneous", 0.5, 2.0));
    assert_eq!(rgb(&fog.params, "albedo"), [0.9, 0.8, 0.7]);
    assert_eq!((string(&fog.params, "phase"), float(fog, "g")), ("hg", 0.6));
    assert_eq!(d.media.len(), 2, "fog once, however many refer to it, and the sphere's own");
    assert_eq!(d.shapes[0].medium().exterior.as_deref(), Some("fog"));
    assert!(d.shapes[0].medium().interior.is_some());
    assert_eq!(d.shapes[1].medium().interior.as_deref(), Some("fog"));
    assert_eq!(material(&d, &material_of(&d.shapes[1])).kind, "null");
    assert_eq!(d.camera.medium.as_deref(), Some("fog"));
    let i = d.integrator.as_ref().unwrap();
    assert_eq!((i.kind.as_str(), i.params.get("max_depth")), ("volpath", Some(&ParamValue::Int(7))));
    // It builds, and the default integrator is the one it names.
    crate::build_scene(&d).unwrap_or_else(|e| panic!("{e}"));
    assert!(crate::build_integrator(&d, &caustic_core::registries::Registries::with_builtins())
        .unwrap()
        .handles_media());
    // What is not supported says so.
    let e = err("heterogeneous", "3.0.0", r#"<medium type="heterogeneous" id="m"/>"#);
    assert!(e.contains("needs a gridvolume"), "{e}");
    let e = err("homogenous", "3.0.0", r#"<medium type="homogenous" id="m"/>"#);
    assert!(e.contains("did you mean 'homogeneous'"), "{e}");
    let e = err("medium-name", "3.0.0", r#"<shape type="sphere"><medium type="homogeneous" name="inside"/></shape>"#);
    assert!(e.contains("\"interior\" or \"exterior\""), "{e}");
}

fn material_of(s: &ShapeDesc) -> String {
    match s {
        ShapeDesc::Quad { material, .. } | ShapeDesc::Sphere { material, .. } => material.clone(),
        _ => panic!("{s:?}"),
    }
}

#[test]
fn heterogeneous_media_map_to_grids() {
    let vol = dir_with("heterogeneous-vol", &[]).join("smoke.vol");
    crate::volume::write_vol(&vol, [2, 2, 2], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], Vec3::ZERO, Vec3::ONE)
        .unwrap();
    let body = format!(
        r#"<medium type="heterogeneous" id="smoke">
            <volume name="sigma_t" type="gridvolume"><string name="filename" value="{}"/>
                <transform name="to_world"><scale value="2"/><translate x="-1"/></transform></volume>
            <float name="albedo" value="0.8"/><float name="scale" value="3"/>
        </medium>
        <shape type="sphere"><bsdf type="null"/><ref name="interior" id="smoke"/></shape>"#,
        vol.display()
    );
    let (d, _) = ok("heterogeneous", "3.0.0", &body);
    let m = &d.media[0];
    assert_eq!((m.kind.as_str(), float(m, "scale")), ("grid", 3.0));
    assert_eq!((rgb(&m.params, "min"), rgb(&m.params, "max")), ([-1.0, 0.0, 0.0], [1.0, 2.0, 2.0]));
    crate::build_scene(&d).unwrap_or_else(|e| panic!("{e}"));
    // A turned grid: our box and rotation take each point of the unit
    // cube where Mitsuba's to_world does.
    let turned = r#"<scale x="2" y="0.5" z="1.5"/><rotate x="1" y="2" z="0.5" angle="40"/><translate x="3" y="-1"/>"#;
    let (d, _) = ok("rotated-grid", "3.0.0", &body.replace(r#"<scale value="2"/><translate x="-1"/>"#, turned));
    let m = &d.media[0];
    let axis = Vec3::from_array(rgb(&m.params, "rotate_axis"));
    let rotation = glam::Quat::from_axis_angle(axis.normalize(), (float(m, "rotate_degrees") as f32).to_radians());
    let to_unit = caustic_core::medium::box_to_unit(
        Vec3::from_array(rgb(&m.params, "min")),
        Vec3::from_array(rgb(&m.params, "max")),
        rotation,
    );
    let to_world = Mat4::from_translation(Vec3::new(3.0, -1.0, 0.0))
        * Mat4::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 40f32.to_radians())
        * Mat4::from_scale(Vec3::new(2.0, 0.5, 1.5));
    for u in [Vec3::ZERO, Vec3::ONE, Vec3::new(0.2, 0.9, 0.4), Vec3::new(1.0, 0.0, 0.5)] {
        let back = to_unit.transform_point3(to_world.transform_point3(u));
        assert!((back - u).length() < 1e-4, "{u} -> {back}");
    }
    crate::build_scene(&d).unwrap_or_else(|e| panic!("{e}"));
    let sheared = r#"<matrix value="1 0.5 0 0  0 1 0 0  0 0 1 0  0 0 0 1"/>"#;
    let e = err("sheared-grid", "3.0.0", &body.replace(r#"<scale value="2"/><translate x="-1"/>"#, sheared));
    assert!(e.contains("shears the box"), "{e}");
    // An albedo grid over the same box; over another, an error.
    let albedo = dir_with("heterogeneous-albedo", &[]).join("albedo.vol");
    let rgb8: Vec<f32> = (0..24).map(|i| (i % 4) as f32 / 4.0).collect();
    crate::volume::write_vol(&albedo, [2, 2, 2], &rgb8, Vec3::ZERO, Vec3::ONE).unwrap();
    let with_albedo = |xf: &str| {
        body.replace(
            r#"<float name="albedo" value="0.8"/>"#,
            &format!(
                r#"<volume name="albedo" type="gridvolume"><string name="filename" value="{}"/>
                    <transform name="to_world">{xf}</transform></volume>"#,
                albedo.display()
            ),
        )
    };
    let (d, _) = ok("albedo-grid", "3.0.0", &with_albedo(r#"<scale value="2"/><translate x="-1"/>"#));
    assert_eq!(string(&d.media[0].params, "albedo_filename"), albedo.to_string_lossy());
    crate::build_scene(&d).unwrap_or_else(|e| panic!("{e}"));
    let e = err("albedo-elsewhere", "3.0.0", &with_albedo(r#"<scale value="3"/>"#));
    assert!(e.contains("same to_world"), "{e}");
}
