//! Light leaks: a closed box around a bright light, seen from outside
//! beside a floor and a back wall that nothing else lights. Every path
//! that reaches the outside has crossed a wall, so the image must be black
//! to the last bit: the measured value is the brightest pixel, and the
//! bound is exactly 0.
//!
//! The double-walled variants put a second box 1e-4 or 1e-6 outside the
//! first (a thin wall with two faces; 1e-6 is 8 ULPs of the coordinate 1):
//! a ray origin offset larger than the gap, or a crack along a shared
//! edge, lets light through. [`LeakScene::hole`] opens
//! the back face of both walls (the one facing the back wall), for showing
//! that the check can fail.

use super::files::{box_corners, icosphere, CameraSpec, ObjWriter, SceneFiles, TempDir};
use super::{bad_pixels, guarded, load, path_tracer, render_scene, Check, Row, Settings};

#[derive(Clone, Debug)]
pub struct LeakScene {
    pub label: String,
    /// 1: one box; 2: a second box `gap` outside the first.
    pub walls: u32,
    pub gap: f64,
    /// Added to every position (distance from the origin costs precision).
    pub offset: f64,
    /// A two-sided light quad `gap` below the inner ceiling instead of a
    /// light sphere in the middle: light on both sides of a thin gap.
    pub flush_light: bool,
    /// Leave out the back face of both walls (a leaky box, on purpose).
    pub hole: bool,
}

impl LeakScene {
    pub fn new(label: &str, walls: u32, gap: f64) -> LeakScene {
        LeakScene { label: label.into(), walls, gap, offset: 0.0, flush_light: false, hole: false }
    }

    /// The scene's files, `size` x `size` pixels.
    pub fn files(&self, size: u32) -> SceneFiles {
        let t = |p: [f64; 3]| p.map(|c| c + self.offset);
        let mut o = ObjWriter::default();
        let skip = self.hole.then_some(4); // the -z face
        o.usemtl("Wall");
        // The inner box faces its inside, the outer one its outside (the
        // winding of opaque surfaces does not matter for shading; it keeps
        // the file plausible).
        o.hexahedron_without(box_corners(t([-1.0; 3]), t([1.0; 3])), true, skip);
        if self.walls >= 2 {
            let g = 1.0 + self.gap;
            o.hexahedron_without(box_corners(t([-g; 3]), t([g; 3])), false, skip);
        }
        let bottom = -1.0 - if self.walls >= 2 { self.gap } else { 0.0 };
        o.usemtl("Outside");
        o.quad(t([-8.0, bottom, -4.0]), t([8.0, bottom, -4.0]), t([8.0, bottom, 8.0]), t([-8.0, bottom, 8.0]));
        o.quad(t([-8.0, bottom, -4.0]), t([8.0, bottom, -4.0]), t([8.0, 8.0, -4.0]), t([-8.0, 8.0, -4.0]));
        o.usemtl("Light");
        let two_sided = if self.flush_light {
            let (y, h) = (1.0 - self.gap, 0.5);
            o.quad(t([-h, y, -h]), t([h, y, -h]), t([h, y, h]), t([-h, y, h]));
            "true"
        } else {
            // Wound outward: it emits toward the walls.
            o.tris(&icosphere(2, 0.25, t([0.0; 3])));
            "false"
        };
        let cam = CameraSpec {
            eye: t([2.8, 2.2, 5.5]),
            look_at: t([0.0, -0.3, -1.0]),
            up: [0.0, 1.0, 0.0],
            fovy: 50.0,
            width: size,
            height: size,
        };
        let mut f = SceneFiles::new(
            "leak",
            &cam,
            &[],
            &o,
            "newmtl Wall\nKd 0.8 0.8 0.8\n\nnewmtl Outside\nKd 0.8 0.8 0.8\n\nnewmtl Light\nKd 0 0 0\n",
        );
        f.xml += &format!("<light mtlname=\"Light\" radiance=\"1000, 1000, 1000\" two_sided=\"{two_sided}\"/>\n");
        f
    }
}

/// The variants the suite runs.
pub fn scenes() -> Vec<LeakScene> {
    vec![
        LeakScene::new("one wall", 1, 0.0),
        LeakScene::new("two walls 1e-4 apart", 2, 1e-4),
        LeakScene { offset: 1e3, ..LeakScene::new("two walls 1e-4 apart, 1e3 from the origin", 2, 1e-4) },
        LeakScene {
            flush_light: true,
            ..LeakScene::new("two walls 1e-4 apart, two-sided light 1e-4 under the ceiling", 2, 1e-4)
        },
        // A two-sided light 1e-6 under the ceiling is not here: a shadow ray
        // from 5 units away must then end within 1e-6 of the ceiling, about
        // one f32 ULP of its length, and a few in a hundred thousand leak.
        LeakScene::new("two walls 1e-6 apart", 2, 1e-6),
    ]
}

/// Renders `scene` and measures its brightest pixel.
pub fn check(scene: &LeakScene, size: u32, spp: u32) -> Row {
    let r = (|| -> Result<Row, String> {
        let dir = TempDir::new("leak").map_err(|e| e.to_string())?;
        let xml = scene.files(size).write(dir.path()).map_err(|e| e.to_string())?;
        guarded(|| {
            let (s, _) = load(&xml, None)?;
            let r = render_scene(&s, &path_tracer(&s), spp, 1);
            let max = r.image.pixels.iter().map(|p| p.max_component()).fold(0.0f32, f32::max);
            let lit = r.image.pixels.iter().filter(|p| !p.is_black()).count();
            let bad = bad_pixels(&r.image);
            let pass = max == 0.0 && r.nonfinite == 0 && bad == 0;
            let mut msg = format!("{lit} of {} pixels lit ({} samples)", r.image.pixels.len(), r.samples);
            if r.nonfinite > 0 || bad > 0 {
                msg += &format!("; {} NaN/Inf samples, {bad} bad pixels", r.nonfinite);
            }
            Ok(Row::new(Check::Leak, scene.label.clone(), pass, format!("max {max:.3e}"), "== 0", msg))
        })?
    })();
    r.unwrap_or_else(|e| Row::error(Check::Leak, scene.label.clone(), e))
}

pub fn run(s: &Settings, sink: &mut dyn FnMut(Row)) {
    for scene in scenes() {
        sink(check(&scene, s.leak_size, s.leak_spp));
    }
}
