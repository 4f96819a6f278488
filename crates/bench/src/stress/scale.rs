//! Scale invariance: the same box scene at scale 1, 1e-3 and 1e3, and
//! moved far from the origin, must render the same image within noise
//! (DESIGN.md: ray origins are offset robustly, so a scene renders the same
//! at 1e-3 and 1e3 scale). Geometry and camera are scaled; the radiance is
//! not (radiance does not depend on scale).
//!
//! The scene is a small Cornell-like box: coloured side walls, a ceiling
//! with a hole that a light quad fills, an axis-aligned tall block and a
//! rotated cube standing on the floor: contact edges, corners and shadows
//! are where self-intersection and light leaks would show first.

use super::files::{CameraSpec, ObjWriter, SceneFiles, P3};
use super::stats::agreement;
use super::{render_files, Check, Rendered, Row, Settings};

/// Where the scene is put: every position p becomes p * scale + offset *
/// scale * (1, 1, 1), so `offset` is in units of the scene's size.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub scale: f64,
    pub offset: f64,
}

impl Placement {
    fn apply(&self, p: P3) -> P3 {
        p.map(|c| (c + self.offset) * self.scale)
    }

    fn label(&self) -> String {
        let mut s = format!("box at scale {}", sci(self.scale));
        if self.offset != 0.0 {
            s += &format!(", moved by {} (x, y, z)", sci(self.offset * self.scale));
        }
        s
    }
}

fn sci(x: f64) -> String {
    if x == 1.0 {
        "1".into()
    } else {
        format!("{x:e}")
    }
}

const MTL: &str = "newmtl White\nKd 0.7 0.7 0.7\n\nnewmtl Red\nKd 0.63 0.065 0.05\n\nnewmtl Green\nKd 0.14 0.45 0.09\n\nnewmtl Light\nKd 0 0 0\n";

/// The box scene placed by `at`, `size` x `size` pixels.
pub fn box_scene(at: Placement, size: u32) -> SceneFiles {
    let p = |x: f64, y: f64, z: f64| at.apply([x, y, z]);
    let mut o = ObjWriter::default();
    // Box: x in [-1, 1], y in [0, 2], z in [-1, 1], open toward +z.
    o.usemtl("White");
    o.quad(p(-1.0, 0.0, -1.0), p(1.0, 0.0, -1.0), p(1.0, 0.0, 1.0), p(-1.0, 0.0, 1.0));
    o.quad(p(-1.0, 0.0, -1.0), p(1.0, 0.0, -1.0), p(1.0, 2.0, -1.0), p(-1.0, 2.0, -1.0));
    // Ceiling around a hole |x|, |z| < 0.3, which the light fills.
    let h = 0.3;
    o.quad(p(-1.0, 2.0, -1.0), p(1.0, 2.0, -1.0), p(1.0, 2.0, -h), p(-1.0, 2.0, -h));
    o.quad(p(-1.0, 2.0, h), p(1.0, 2.0, h), p(1.0, 2.0, 1.0), p(-1.0, 2.0, 1.0));
    o.quad(p(-1.0, 2.0, -h), p(-h, 2.0, -h), p(-h, 2.0, h), p(-1.0, 2.0, h));
    o.quad(p(h, 2.0, -h), p(1.0, 2.0, -h), p(1.0, 2.0, h), p(h, 2.0, h));
    o.usemtl("Red");
    o.quad(p(-1.0, 0.0, -1.0), p(-1.0, 0.0, 1.0), p(-1.0, 2.0, 1.0), p(-1.0, 2.0, -1.0));
    o.usemtl("Green");
    o.quad(p(1.0, 0.0, -1.0), p(1.0, 0.0, 1.0), p(1.0, 2.0, 1.0), p(1.0, 2.0, -1.0));
    o.usemtl("White");
    o.closed_box(p(-0.65, 0.0, -0.6), p(-0.15, 1.2, -0.1), false);
    // A cube of side 0.7 rotated 30 degrees about y, on the floor.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let corners: [P3; 8] = std::array::from_fn(|i| {
        let (x, y, z) = (
            if i & 1 == 0 { -0.35 } else { 0.35 },
            if i & 2 == 0 { 0.0 } else { 0.7 },
            if i & 4 == 0 { -0.35 } else { 0.35 },
        );
        p(0.45 + c * x + s * z, y, 0.3 - s * x + c * z)
    });
    o.hexahedron(corners, false);
    // The light faces down (its winding's normal is -y).
    o.usemtl("Light");
    o.quad(p(-h, 2.0, -h), p(h, 2.0, -h), p(h, 2.0, h), p(-h, 2.0, h));
    let cam = CameraSpec {
        eye: p(0.0, 1.0, 3.6),
        look_at: p(0.0, 1.0, 0.0),
        up: [0.0, 1.0, 0.0],
        fovy: 40.0,
        width: size,
        height: size,
    };
    SceneFiles::new("box", &cam, &[("Light", "12, 12, 12")], &o, MTL)
}

/// The placements compared against scale 1: the two scales, and moved
/// 1e4 scene sizes away (where an f32 coordinate still resolves 1/2000 of
/// the scene). `more` adds shorter moves, to show where trouble starts,
/// and the far move at the other scales.
pub fn placements(more: bool) -> Vec<Placement> {
    let at = |scale, offset| Placement { scale, offset };
    let mut v = vec![at(1e-3, 0.0), at(1e3, 0.0), at(1.0, 1e4)];
    if more {
        v.extend([at(1.0, 1e2), at(1.0, 1e3), at(1e-3, 1e4), at(1e3, 1e4)]);
    }
    v
}

/// Two renders of the box at `at` with the given seeds.
pub fn render_box(at: Placement, size: u32, spp: u32, seeds: [u64; 2]) -> Result<[Rendered; 2], String> {
    render_files(&box_scene(at, size), None, spp, seeds)
}

pub fn run(s: &Settings, sink: &mut dyn FnMut(Row)) {
    let one = Placement { scale: 1.0, offset: 0.0 };
    let reference = match render_box(one, s.scale_size, s.scale_spp, [1, 2]) {
        Ok(r) => r,
        Err(e) => return sink(Row::error(Check::Scale, one.label(), e)),
    };
    for &at in &s.scale_placements {
        sink(compare_to(&reference, at, s));
    }
}

fn compare_to(reference: &[Rendered; 2], at: Placement, s: &Settings) -> Row {
    let other = match render_box(at, s.scale_size, s.scale_spp, [3, 4]) {
        Ok(r) => r,
        Err(e) => return Row::error(Check::Scale, at.label(), e),
    };
    let g = match agreement(
        [&reference[0].image, &reference[1].image],
        [&other[0].image, &other[1].image],
        s.scale_block,
    ) {
        Ok(g) => g,
        Err(e) => return Row::error(Check::Scale, at.label(), e),
    };
    let nonfinite: u64 = other.iter().chain(reference.iter()).map(|r| r.nonfinite).sum();
    let mut msg = format!("against scale 1: {}", g.message());
    if nonfinite > 0 {
        msg += &format!("; FAIL: {nonfinite} NaN/Inf samples");
    }
    Row::new(Check::Scale, at.label(), g.passes() && nonfinite == 0, g.measured_text(), g.bound_text(), msg)
}
