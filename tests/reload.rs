//! Hot reload: what a reload rebuilds (counted by the cache, not timed),
//! that a reloaded scene renders exactly as a fresh build of the same
//! description, that every way editors save gives one reload, and that a
//! broken or vanished file keeps the last good scene and recovers.

use caustic::film::Film;
use caustic::integrator::{Integrator, PassContext, PathIntegrator};
use caustic::live::{wait_for, Command, Event, Session, SessionOptions};
use caustic::registries::Registries;
use caustic::reload::{Overrides, Reloader};
use caustic::scene::{build_scene, read_desc, BuildCounters, Scene};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

/// A scene folder in the temp dir: a RON scene naming two OBJs (a room
/// with a lamp, and a block), an MTL and a texture.
struct Fixture {
    dir: PathBuf,
}

struct SceneParams {
    eye_z: f32,
    paint: f32,
    radiance: f32,
    lamp: &'static str,
}

const BASE: SceneParams = SceneParams { eye_z: 3.0, paint: 0.5, radiance: 8.0, lamp: "Lamp" };

const ROOM_OBJ: &str = "mtllib room.mtl
v -1 0 -1
v 1 0 -1
v 1 0 1
v -1 0 1
v -0.3 1.99 -0.3
v 0.3 1.99 -0.3
v 0.3 1.99 0.3
v -0.3 1.99 0.3
v -1 2 -1
v 1 2 -1
v 1 2 1
v -1 2 1
v 0.2 2 -0.2
v 0.4 2 -0.2
v 0.4 2 -0.4
v 0.2 2 -0.4
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl Floor
f 1/1 4/4 3/3 2/2
usemtl Lamp
f 5 6 7 8
usemtl Ceiling
f 9 10 11 12
usemtl Patch
f 16 15 14 13
";

const ROOM_MTL: &str =
    "newmtl Floor\nKd 0.7 0.7 0.7\nmap_Kd floor.png\nnewmtl Lamp\nKd 0 0 0\nnewmtl Ceiling\nKd 0.6 0.6 0.6\nnewmtl Patch\nKd 0.6 0.6 0.6\n";

fn block_obj(height: f32) -> String {
    format!("v -0.2 0 -0.2\nv 0.2 0 -0.2\nv 0.2 {height} 0\nv -0.2 {height} 0\nf 1 2 3 4\n")
}

impl Fixture {
    fn new(name: &str) -> Fixture {
        let dir = std::env::temp_dir().join(format!("caustic-reload-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let f = Fixture { dir };
        std::fs::write(f.path("room.obj"), ROOM_OBJ).unwrap();
        std::fs::write(f.path("room.mtl"), ROOM_MTL).unwrap();
        std::fs::write(f.path("block.obj"), block_obj(0.8)).unwrap();
        f.texture([200, 100, 50]);
        f.write_scene(&BASE);
        f
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn scene(&self) -> PathBuf {
        self.path("scene.ron")
    }

    fn scene_text(p: &SceneParams) -> String {
        format!(
            r#"(
    camera: (eye: (0.0, 1.0, {}), look_at: (0.0, 1.0, 0.0), fovy: 50.0, width: 24, height: 16),
    render: (spp: 4, max_depth: 3),
    materials: [(name: "paint", type: "diffuse", params: {{"reflectance": ({}, {}, {})}})],
    shapes: [
        Obj(path: "room.obj"),
        Obj(path: "block.obj"),
        Quad(material: "paint", transform: [Scale((0.3, 0.3, 1.0)), Translate((0.5, 0.5, -0.9))]),
    ],
    lights: [Area(material: "{}", radiance: ({}, {}, {}))],
)
"#,
            p.eye_z, p.paint, p.paint, p.paint, p.lamp, p.radiance, p.radiance, p.radiance
        )
    }

    fn write_scene(&self, p: &SceneParams) {
        std::fs::write(self.scene(), Self::scene_text(p)).unwrap();
    }

    fn texture(&self, rgb: [u8; 3]) {
        let img = image::RgbImage::from_pixel(4, 4, image::Rgb(rgb));
        img.save(self.path("floor.png")).unwrap();
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn render_pixels(scene: &Scene) -> Vec<[f32; 3]> {
    let mut film = Film::new(scene.camera.width, scene.camera.height);
    let cancel = AtomicBool::new(false);
    let ctx = PassContext::new(0, 2, 7, &cancel, &|_| {});
    PathIntegrator::default().render_pass(scene, &mut film, &ctx);
    film.image().iter().map(|p| p.0).collect()
}

/// The reloaded scene must render bit for bit like a fresh build.
fn assert_same_as_fresh(r: &Reloader, path: &Path) {
    let fresh = build_scene(&{
        let mut d = read_desc(path).unwrap();
        Overrides::default().apply(&mut d);
        d
    })
    .unwrap()
    .0;
    let a = render_pixels(r.scene().unwrap());
    let b = render_pixels(&fresh);
    assert_eq!(a, b, "a reloaded scene renders differently from a fresh build");
    assert!(a.iter().any(|p| p[0] > 0.0), "the fixture should not be black");
}

fn reload(r: &mut Reloader) -> BuildCounters {
    let l = r.reload(&Overrides::default(), false).unwrap_or_else(|e| panic!("{e}")).expect("the edit should reload");
    l.rebuilt
}

fn only_scene(c: BuildCounters) -> BuildCounters {
    BuildCounters { scene_builds: 1, ..c }
}

#[test]
fn each_edit_rebuilds_only_what_it_changed() {
    let f = Fixture::new("diff");
    let mut r = Reloader::new(&f.scene(), Arc::new(Registries::with_builtins()));
    let first = reload(&mut r);
    assert_eq!(
        (first.obj_reads, first.texture_reads, first.bvh_builds, first.material_builds),
        (2, 1, 1, 1),
        "{first:?}"
    );
    assert_same_as_fresh(&r, &f.scene());

    // Camera: nothing heavy is redone.
    f.write_scene(&SceneParams { eye_z: 2.5, ..BASE });
    let c = reload(&mut r);
    assert_eq!(c, only_scene(BuildCounters::default()), "camera edit: {c}");
    assert_same_as_fresh(&r, &f.scene());

    // A scene material: materials only.
    f.write_scene(&SceneParams { eye_z: 2.5, paint: 0.9, ..BASE });
    let c = reload(&mut r);
    assert_eq!(c, only_scene(BuildCounters { material_builds: 1, ..Default::default() }), "material edit: {c}");
    assert_same_as_fresh(&r, &f.scene());

    // A light's radiance: lights are rebuilt every time, nothing else.
    f.write_scene(&SceneParams { eye_z: 2.5, paint: 0.9, radiance: 20.0, ..BASE });
    let c = reload(&mut r);
    assert_eq!(c, only_scene(BuildCounters::default()), "radiance edit: {c}");
    assert_same_as_fresh(&r, &f.scene());

    // Another triangle set emits, a patch in the ceiling's plane: its
    // triangles move off the ceiling, and the BVH is refitted, not rebuilt.
    f.write_scene(&SceneParams { eye_z: 2.5, paint: 0.9, radiance: 20.0, lamp: "Patch" });
    let c = reload(&mut r);
    assert_eq!(c, only_scene(BuildCounters { bvh_refits: 1, ..Default::default() }), "light material edit: {c}");
    assert_same_as_fresh(&r, &f.scene());
    f.write_scene(&SceneParams { eye_z: 2.5, paint: 0.9, radiance: 20.0, ..BASE });
    reload(&mut r);

    // The MTL alone: re-read without its OBJ.
    std::fs::write(f.path("room.mtl"), ROOM_MTL.replace("Kd 0.6 0.6 0.6", "Kd 0.2 0.3 0.9")).unwrap();
    let c = reload(&mut r);
    assert_eq!(
        c,
        only_scene(BuildCounters { mtl_reads: 1, material_builds: 1, ..Default::default() }),
        "MTL edit: {c}"
    );
    assert_same_as_fresh(&r, &f.scene());

    // One OBJ: that OBJ is re-read, the other is not.
    std::fs::write(f.path("block.obj"), block_obj(1.2)).unwrap();
    let c = reload(&mut r);
    assert_eq!(
        (c.obj_reads, c.mtl_reads, c.geometry_builds, c.bvh_builds, c.texture_reads),
        (1, 0, 1, 1, 0),
        "OBJ edit: {c}"
    );
    assert_same_as_fresh(&r, &f.scene());

    // A texture: decoded again, materials rebuilt, geometry kept.
    f.texture([10, 220, 30]);
    let c = reload(&mut r);
    assert_eq!(
        c,
        only_scene(BuildCounters { texture_reads: 1, material_builds: 1, ..Default::default() }),
        "texture edit: {c}"
    );
    assert_same_as_fresh(&r, &f.scene());

    // Saving without a change is not a reload.
    f.write_scene(&SceneParams { eye_z: 2.5, paint: 0.9, radiance: 20.0, ..BASE });
    assert!(r.reload(&Overrides::default(), false).unwrap().is_none(), "an unchanged save must not reload");
}

#[test]
fn a_broken_edit_keeps_the_last_good_scene_and_the_next_good_edit_recovers() {
    let f = Fixture::new("broken");
    let mut r = Reloader::new(&f.scene(), Arc::new(Registries::with_builtins()));
    reload(&mut r);
    let good = r.scene().unwrap().clone();
    // A RON syntax error on line 3.
    let text = Fixture::scene_text(&BASE).replace("render: (spp: 4", "render: (spp: 4,,");
    std::fs::write(f.scene(), text).unwrap();
    let e = r.reload(&Overrides::default(), false).err().expect("a broken file must fail").to_string();
    assert!(e.contains("scene.ron:3:"), "the error must point at the line: {e}");
    assert!(Arc::ptr_eq(r.scene().unwrap(), &good), "the last good scene must stay");
    // An unknown material type: file, line and a suggestion.
    std::fs::write(f.scene(), Fixture::scene_text(&BASE).replace("type: \"diffuse\"", "type: \"difuse\"")).unwrap();
    let e = r.reload(&Overrides::default(), false).err().unwrap().to_string();
    assert!(e.contains("scene.ron:4:") && e.contains("did you mean 'diffuse'"), "{e}");
    assert!(Arc::ptr_eq(r.scene().unwrap(), &good));
    // Fixed: reloads, and the geometry built before is reused.
    f.write_scene(&SceneParams { eye_z: 2.0, ..BASE });
    let c = reload(&mut r);
    assert_eq!((c.obj_reads, c.bvh_builds), (0, 0), "{c}");
    assert_same_as_fresh(&r, &f.scene());
}

fn session(f: &Fixture) -> Session {
    let opts = SessionOptions {
        registries: Arc::new(Registries::with_builtins()),
        overrides: Overrides::default(),
        watch: true,
        preview: false,
    };
    let s = Session::start(Some(&f.scene()), opts, Arc::new(|| {})).unwrap();
    let e = wait_for(&s, Duration::from_secs(20), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. }))
        .expect("no first load");
    assert!(matches!(e, Event::Loaded { .. }), "first load failed: {e:?}");
    s
}

/// Waits for one reload, then makes sure no other load (good or failed)
/// follows.
fn expect_one_reload(s: &Session, what: &str) {
    let e = wait_for(s, Duration::from_secs(10), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. }));
    match e {
        Some(Event::Loaded { .. }) => {}
        other => panic!("{what}: expected a reload, got {other:?}"),
    }
    let extra = wait_for(s, Duration::from_millis(600), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. }));
    assert!(extra.is_none(), "{what}: one save gave a second load: {extra:?}");
}

#[test]
fn every_editor_save_pattern_gives_exactly_one_reload() {
    use std::io::Write;
    let f = Fixture::new("save");
    let s = session(&f);
    let mut z = 3.0;
    let mut next = || {
        z -= 0.05;
        Fixture::scene_text(&SceneParams { eye_z: z, ..BASE })
    };

    // Write in place: no truncation, then cut to length.
    let text = next();
    let mut file = std::fs::OpenOptions::new().write(true).open(f.scene()).unwrap();
    file.write_all(text.as_bytes()).unwrap();
    file.set_len(text.len() as u64).unwrap();
    drop(file);
    expect_one_reload(&s, "write in place");

    // Truncate, then write in two pieces a moment apart.
    let text = next();
    let mut file = std::fs::File::create(f.scene()).unwrap();
    file.flush().unwrap();
    std::thread::sleep(Duration::from_millis(5));
    let (a, b) = text.split_at(text.len() / 2);
    file.write_all(a.as_bytes()).unwrap();
    std::thread::sleep(Duration::from_millis(5));
    file.write_all(b.as_bytes()).unwrap();
    drop(file);
    expect_one_reload(&s, "truncate then write");

    // Write a temporary file and rename it over the scene (vim, VS Code).
    let tmp = f.path(".scene.ron.swp");
    std::fs::write(&tmp, next()).unwrap();
    std::fs::rename(&tmp, f.scene()).unwrap();
    expect_one_reload(&s, "write temp + rename");

    // Delete and create again.
    std::fs::remove_file(f.scene()).unwrap();
    std::thread::sleep(Duration::from_millis(10));
    std::fs::write(f.scene(), next()).unwrap();
    expect_one_reload(&s, "delete + create");

    // A dependency saved the same ways.
    std::fs::write(f.path("block.obj"), block_obj(1.0)).unwrap();
    expect_one_reload(&s, "OBJ write");
    std::fs::write(f.path(".room.mtl.tmp"), ROOM_MTL.replace("Kd 0.7", "Kd 0.4")).unwrap();
    std::fs::rename(f.path(".room.mtl.tmp"), f.path("room.mtl")).unwrap();
    expect_one_reload(&s, "MTL temp + rename");

    // Saving the scene file with the same text changes nothing (files it
    // loads are compared by stamp, so a touched OBJ does reload).
    let same = std::fs::read(f.scene()).unwrap();
    std::fs::write(f.scene(), same).unwrap();
    let e = wait_for(&s, Duration::from_secs(5), |e| {
        matches!(e, Event::Loaded { .. } | Event::Failed { .. } | Event::Unchanged)
    });
    assert!(matches!(e, Some(Event::Unchanged)), "an unchanged save must not reload: {e:?}");
}

#[test]
fn broken_and_vanished_files_keep_the_last_image_and_recover() {
    let f = Fixture::new("vanish");
    let s = session(&f);
    wait_for(&s, Duration::from_secs(20), |e| matches!(e, Event::Finished { .. }))
        .expect("the first render should finish");
    let before = s.snapshot().unwrap();

    // A broken edit: the error names the place; the image stays.
    std::fs::write(f.scene(), Fixture::scene_text(&BASE).replace("fovy: 50.0", "fovy: fifty")).unwrap();
    match wait_for(&s, Duration::from_secs(10), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. })) {
        Some(Event::Failed { error, .. }) => assert!(error.contains("scene.ron:2:"), "{error}"),
        other => panic!("expected a failure, got {other:?}"),
    }
    std::thread::sleep(Duration::from_millis(100));
    let after = s.snapshot().unwrap();
    assert_eq!(
        (after.generation, after.spp),
        (before.generation, before.spp),
        "a failed reload must keep the last image"
    );
    f.write_scene(&SceneParams { paint: 0.3, ..BASE });
    expect_one_reload(&s, "fix after a broken edit");

    // A mesh that vanishes for longer than an editor's save: a failure,
    // then recovery when it is back.
    let block = std::fs::read(f.path("block.obj")).unwrap();
    std::fs::remove_file(f.path("block.obj")).unwrap();
    match wait_for(&s, Duration::from_secs(10), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. })) {
        Some(Event::Failed { error, .. }) => assert!(error.contains("block.obj"), "{error}"),
        other => panic!("expected a failure, got {other:?}"),
    }
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(f.path("block.obj"), &block).unwrap();
    expect_one_reload(&s, "restored OBJ");

    // The scene file itself, gone for longer than the grace period.
    let text = std::fs::read(f.scene()).unwrap();
    std::fs::remove_file(f.scene()).unwrap();
    match wait_for(&s, Duration::from_secs(10), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. })) {
        Some(Event::Failed { error, .. }) => assert!(error.contains("scene.ron"), "{error}"),
        other => panic!("expected a failure, got {other:?}"),
    }
    std::fs::write(f.scene(), &text).unwrap();
    // Restoring the same text is a reload: the last attempt failed.
    expect_one_reload(&s, "restored scene file");
    s.send(Command::Quit);
}

#[test]
fn an_included_file_is_watched_and_its_edit_rebuilds_materials_only() {
    let f = Fixture::new("include");
    std::fs::write(
        f.path("lib.ron"),
        "(materials: [(name: \"paint\", type: \"diffuse\", params: {\"reflectance\": (0.5, 0.5, 0.5)})])\n",
    )
    .unwrap();
    let text = Fixture::scene_text(&BASE).replace(
        "    materials: [(name: \"paint\", type: \"diffuse\", params: {\"reflectance\": (0.5, 0.5, 0.5)})],\n",
        "    include: [\"lib.ron\"],\n",
    );
    assert!(text.contains("include"));
    std::fs::write(f.scene(), text).unwrap();
    let mut r = Reloader::new(&f.scene(), Arc::new(Registries::with_builtins()));
    reload(&mut r);
    assert!(r.files().iter().any(|p| p.ends_with("lib.ron")), "the include must be watched: {:?}", r.files());
    assert!(r.files().iter().any(|p| p.ends_with("room.mtl")) && r.files().iter().any(|p| p.ends_with("floor.png")));
    std::fs::write(
        f.path("lib.ron"),
        "(materials: [(name: \"paint\", type: \"diffuse\", params: {\"reflectance\": (0.1, 0.8, 0.1)})])\n",
    )
    .unwrap();
    let c = reload(&mut r);
    assert_eq!(c, only_scene(BuildCounters { material_builds: 1, ..Default::default() }), "include edit: {c}");
    assert_same_as_fresh(&r, &f.scene());
}

#[test]
fn a_file_missing_at_the_first_load_is_watched_and_paths_with_dotdot_match() {
    let f = Fixture::new("missing");
    std::fs::create_dir_all(f.path("sub")).unwrap();
    // block.obj through "sub/..", the other files by plain names; and an
    // OBJ that does not exist yet.
    let text = Fixture::scene_text(&BASE)
        .replace("Obj(path: \"block.obj\")", "Obj(path: \"sub/../block.obj\"),\n        Obj(path: \"later.obj\")");
    std::fs::write(f.scene(), text).unwrap();
    let opts = SessionOptions {
        registries: Arc::new(Registries::with_builtins()),
        overrides: Overrides::default(),
        watch: true,
        preview: false,
    };
    let s = Session::start(Some(&f.scene()), opts, Arc::new(|| {})).unwrap();
    match wait_for(&s, Duration::from_secs(20), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. })) {
        Some(Event::Failed { error, .. }) => assert!(error.contains("later.obj"), "{error}"),
        other => panic!("expected the missing OBJ to fail the load, got {other:?}"),
    }
    std::fs::write(f.path("later.obj"), block_obj(0.3)).unwrap();
    expect_one_reload(&s, "the missing OBJ appearing");
    std::fs::write(f.path("block.obj"), block_obj(0.6)).unwrap();
    expect_one_reload(&s, "an OBJ named through sub/..");
}

/// `--max-depth` (and the viewer's one depth control) is the render
/// setting for every integrator: it clears an integrator's own `max_depth`,
/// and an explicit `--set max_depth=..` still wins over it.
#[test]
fn a_max_depth_override_applies_to_every_integrator() {
    use caustic::registry::{ParamValue, Params};
    use caustic::scene::desc::NamedDesc;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.ron");
    for kind in ["path", "direct", "some_plugin_integrator"] {
        let mut d = read_desc(&path).unwrap();
        let params = Params::new().with("max_depth", ParamValue::Int(3));
        d.integrator = Some(NamedDesc { kind: kind.into(), params, origin: Default::default() });
        let o = Overrides { max_depth: Some(7), ..Default::default() };
        o.apply(&mut d);
        assert_eq!(d.render.max_depth, Some(7), "{kind}");
        assert_eq!(
            d.integrator.as_ref().unwrap().params.get("max_depth"),
            None,
            "{kind}: its own max_depth shadows the override"
        );

        let o =
            Overrides { max_depth: Some(7), set: vec![("max_depth".into(), ParamValue::Int(2))], ..Default::default() };
        o.apply(&mut d);
        assert_eq!(
            d.integrator.as_ref().unwrap().params.get("max_depth"),
            Some(&ParamValue::Int(2)),
            "{kind}: --set wins"
        );
    }
}

/// A Mitsuba scene is watched like ours: its includes and meshes, and a
/// `-D` value survives reloads.
#[test]
fn a_mitsuba_scenes_includes_and_meshes_are_watched() {
    let f = Fixture::new("mitsuba");
    let lib = |rho: f32| {
        format!("<scene version=\"3.0.0\"><bsdf type=\"diffuse\" id=\"paint\"><rgb name=\"reflectance\" value=\"{rho}\"/></bsdf></scene>\n")
    };
    std::fs::write(f.path("lib.xml"), lib(0.5)).unwrap();
    std::fs::write(f.path("block.obj"), block_obj(0.5)).unwrap();
    let scene = r#"<scene version="3.0.0">
  <default name="light" value="4"/>
  <include filename="lib.xml"/>
  <shape type="obj"><string name="filename" value="block.obj"/><ref id="paint"/></shape>
  <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><translate y="3"/></transform>
    <emitter type="area"><rgb name="radiance" value="$light"/></emitter></shape>
  <sensor type="perspective"><float name="fov" value="60"/>
    <transform name="to_world"><lookat origin="0, 1, 5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film></sensor>
</scene>
"#;
    let path = f.path("scene.xml");
    std::fs::write(&path, scene).unwrap();
    let mut r = Reloader::new(&path, Arc::new(Registries::with_builtins()));
    let ov = Overrides {
        read: caustic::scene::ReadOptions { defines: vec![("light".into(), "7".into())] },
        ..Default::default()
    };
    let first = r.reload(&ov, false).unwrap_or_else(|e| panic!("{e}")).expect("first load");
    assert!(first.rebuilt.obj_reads == 1, "{}", first.rebuilt);
    for file in ["lib.xml", "block.obj"] {
        assert!(r.files().iter().any(|p| p.ends_with(file)), "{file} must be watched: {:?}", r.files());
    }
    use caustic::light::{LightModel, SceneSphere};
    let sphere = SceneSphere { center: Default::default(), radius: 1.0 };
    let radiance = |r: &Reloader| r.scene().unwrap().lights.iter().map(|l| l.power(&sphere)).sum::<f32>();
    // A 2 x 2 rectangle emitting 7 (the -D value, not the default 4): pi A L.
    let bright = radiance(&r);
    assert!((bright - std::f32::consts::PI * 4.0 * 7.0).abs() < 1e-2 * bright, "power {bright}");
    std::fs::write(f.path("lib.xml"), lib(0.1)).unwrap();
    let c = r.reload(&ov, false).unwrap().expect("the include's edit reloads").rebuilt;
    assert_eq!(c, only_scene(BuildCounters { material_builds: 1, ..Default::default() }), "include edit: {c}");
    assert_eq!(radiance(&r), bright, "-D light=7 still applies after the reload");
    std::fs::write(f.path("block.obj"), block_obj(0.8)).unwrap();
    let c = r.reload(&ov, false).unwrap().expect("the mesh's edit reloads").rebuilt;
    assert_eq!(c.obj_reads, 1, "mesh edit: {c}");
}
