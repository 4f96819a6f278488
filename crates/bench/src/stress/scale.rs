//! Scale invariance: the same box scene at scale 1, 1e-3 and 1e3, and
//! moved far from the origin, must render the same image within noise
//! (DESIGN.md: ray origins are offset robustly, so a scene renders the same
//! at 1e-3 and 1e3 scale). Geometry and camera are scaled; the radiance is
//! not (radiance does not depend on scale).
//!
//! The scene is a small Cornell-like box: coloured side walls, a ceiling
//! with a hole that a light quad fills, an axis-aligned tall block and a
//! rotated cube standing on the floor: contact edges, corners and shadows
//! are where self-intersection and light leaks would show first. Every
//! coordinate is a multiple of 1/16 (the cube is turned by the 3-4-5
//! angle), so the files describe exactly the same triangles at every
//! placement up to 1e6 from the origin (an f32 there resolves 1/16): what
//! the rows measure is the renderer's arithmetic, not the input's
//! rounding.
//!
//! Two more rows: the box seen from 1e6 away on the axis of its opening,
//! with a field of view that frames it, against the same from 1e3 (both
//! nearly orthographic); and rays leaving a flat tessellated surface at
//! elevations down to 1e-6 rad, at scales 1e-5 to 1e5 and up to 1e6 scene
//! sizes from the origin, counting those that hit the surface again.

use super::files::{CameraSpec, ObjWriter, SceneFiles, P3};
use super::stats::agreement;
use super::{render_files, Check, Rendered, Row, Settings};
use caustic_core::geometry::{barycentric_point, Bvh};
use caustic_core::math::{offset_ray_origin, warp, Frame, Pcg32, Ray, Vec3};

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
    let cam = CameraSpec {
        eye: at.apply([0.0, 1.0, 3.625]),
        look_at: at.apply([0.0, 1.0, 0.0]),
        up: [0.0, 1.0, 0.0],
        fovy: 40.0,
        width: size,
        height: size,
    };
    box_files(at, &cam)
}

/// The box at scale 1 seen from `distance` away along +z (the axis of its
/// opening), framed as from 3.6 away with 40 degrees. The eye is level
/// with the ceiling, so the light (which faces down) is never seen
/// directly: from below, its apparent height (2 / distance of a unit) would
/// differ between the two distances compared, a real perspective change
/// that a light of radiance 12 makes visible.
pub fn far_camera_scene(distance: f64, size: u32) -> SceneFiles {
    let half = 3.625 * 20f64.to_radians().tan();
    let cam = CameraSpec {
        eye: [0.0, 2.0, distance],
        look_at: [0.0, 1.0, 0.0],
        up: [0.0, 1.0, 0.0],
        fovy: 2.0 * (half / distance).atan().to_degrees(),
        width: size,
        height: size,
    };
    box_files(Placement { scale: 1.0, offset: 0.0 }, &cam)
}

fn box_files(at: Placement, cam: &CameraSpec) -> SceneFiles {
    let p = |x: f64, y: f64, z: f64| at.apply([x, y, z]);
    let mut o = ObjWriter::default();
    // Box: x in [-1, 1], y in [0, 2], z in [-1, 1], open toward +z.
    o.usemtl("White");
    o.quad(p(-1.0, 0.0, -1.0), p(1.0, 0.0, -1.0), p(1.0, 0.0, 1.0), p(-1.0, 0.0, 1.0));
    o.quad(p(-1.0, 0.0, -1.0), p(1.0, 0.0, -1.0), p(1.0, 2.0, -1.0), p(-1.0, 2.0, -1.0));
    // Ceiling around a hole |x|, |z| < 5/16, which the light fills.
    let h = 0.3125;
    o.quad(p(-1.0, 2.0, -1.0), p(1.0, 2.0, -1.0), p(1.0, 2.0, -h), p(-1.0, 2.0, -h));
    o.quad(p(-1.0, 2.0, h), p(1.0, 2.0, h), p(1.0, 2.0, 1.0), p(-1.0, 2.0, 1.0));
    o.quad(p(-1.0, 2.0, -h), p(-h, 2.0, -h), p(-h, 2.0, h), p(-1.0, 2.0, h));
    o.quad(p(h, 2.0, -h), p(1.0, 2.0, -h), p(1.0, 2.0, h), p(h, 2.0, h));
    o.usemtl("Red");
    o.quad(p(-1.0, 0.0, -1.0), p(-1.0, 0.0, 1.0), p(-1.0, 2.0, 1.0), p(-1.0, 2.0, -1.0));
    o.usemtl("Green");
    o.quad(p(1.0, 0.0, -1.0), p(1.0, 0.0, 1.0), p(1.0, 2.0, 1.0), p(1.0, 2.0, -1.0));
    o.usemtl("White");
    o.closed_box(p(-0.625, 0.0, -0.625), p(-0.125, 1.25, -0.125), false);
    // A cube of side 5/8 turned by atan(3/4) about y (cos 0.8, sin 0.6:
    // its corners stay on the 1/16 grid), on the floor.
    let (c, s) = (0.8, 0.6);
    let corners: [P3; 8] = std::array::from_fn(|i| {
        let (x, y, z) = (
            if i & 1 == 0 { -0.3125 } else { 0.3125 },
            if i & 2 == 0 { 0.0 } else { 0.625 },
            if i & 4 == 0 { -0.3125 } else { 0.3125 },
        );
        p(0.4375 + c * x + s * z, y, 0.3125 - s * x + c * z)
    });
    o.hexahedron(corners, false);
    // The light faces down (its winding's normal is -y).
    o.usemtl("Light");
    o.quad(p(-h, 2.0, -h), p(h, 2.0, -h), p(h, 2.0, h), p(-h, 2.0, h));
    SceneFiles::new("box", cam, &[("Light", "12, 12, 12")], &o, MTL)
}

/// The placements compared against scale 1: scales 1e-5 to 1e5, and
/// moved 1e4 and 1e6 scene sizes away (where an f32 resolves 1/16 of the
/// scene; the render space keeps such a scene's coordinates small). `more`
/// adds shorter moves, 1e5, and the far moves at the other scales.
pub fn placements(more: bool) -> Vec<Placement> {
    let at = |scale, offset| Placement { scale, offset };
    let mut v = vec![at(1e-3, 0.0), at(1e3, 0.0), at(1e-5, 0.0), at(1e5, 0.0), at(1.0, 1e4), at(1.0, 1e6)];
    if more {
        // Powers of two, so that the far moves stay exact in the files.
        v.extend([at(1.0, 1e2), at(1.0, 1e3), at(1.0, 1e5), at(1.0 / 1024.0, 1e4), at(1024.0, 1e4)]);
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
    sink(far_camera_row(s));
    sink(grazing_row());
}

/// The box from 1e6 away against the same from 1e3.
fn far_camera_row(s: &Settings) -> Row {
    let label = "camera 1e6 from a unit box (against 1e4)";
    let near = render_files(&far_camera_scene(1e4, s.scale_size), None, s.scale_spp, [1, 2]);
    let far = render_files(&far_camera_scene(1e6, s.scale_size), None, s.scale_spp, [3, 4]);
    let (near, far) = match (near, far) {
        (Ok(n), Ok(f)) => (n, f),
        (Err(e), _) | (_, Err(e)) => return Row::error(Check::Scale, label, e),
    };
    agreement_row(label, &near, &far, s.scale_block, "against the camera 1e4 away")
}

/// Rays leaving a flat surface at grazing elevations: the count that hit
/// it again, over scales and distances from the origin.
fn grazing_row() -> Row {
    let label = "rays leaving a surface at 1.5 to 1e-6 rad";
    let (mut tested, mut hits) = (0, 0);
    for scale in [1e-5f32, 1e-3, 1.0, 1e3, 1e5] {
        for far in [0.0, 1e4, 1e6] {
            for tilted in [true, false] {
                let (t, h) = grazing_rehits(scale, far, 2000, tilted);
                tested += t;
                hits += h;
            }
        }
    }
    let msg = format!(
        "{tested} rays from hit points on 8x8-cell grids (tilted, and in y = 0), scales 1e-5 to 1e5, 0 to 1e6 from the origin"
    );
    Row::new(Check::Scale, label, hits == 0 && tested > 0, format!("{hits} re-hits"), "== 0", msg)
}

/// A flat n x n grid of triangles (2 per cell) spanning `size` around
/// `centre`, tilted off the axes or in the plane y = centre.y, and its
/// unit normal.
pub fn flat_grid(n: usize, size: f32, centre: Vec3, tilted: bool) -> (Vec<[Vec3; 3]>, Vec3) {
    let (u, v) = if tilted {
        let u = Vec3::new(1.0, 0.1, 0.0).normalize();
        let v = Vec3::new(0.2, 1.0, 0.3);
        (u, (v - u * u.dot(v)).normalize())
    } else {
        (Vec3::X, Vec3::Z)
    };
    let at = |i: usize, j: usize| centre + (u * (i as f32 / n as f32 - 0.5) + v * (j as f32 / n as f32 - 0.5)) * size;
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (tris, u.cross(v).normalize())
}

/// Casts `rays` rays at a flat grid of size `scale` placed `far` scene
/// sizes from the origin, alternately from either side; from each hit, a
/// ray leaves on the side it came from, offset by the hit point's error
/// bound (`offset_ray_origin`), at an elevation cycling through 1.5, 0.3,
/// 1e-2, 1e-4 and 1e-6 rad. Returns (rays that left, rays that hit the grid
/// again): a flat surface cannot be hit again by a ray leaving it. The
/// grid is tilted off the axes, or (`tilted` false) lies in the plane
/// y = 0, where hit points have an exact y and a zero error bound along
/// the normal: only the triangle test's own bound on t keeps rays leaving
/// it from hitting it again.
pub fn grazing_rehits(scale: f32, far: f32, rays: usize, tilted: bool) -> (usize, usize) {
    let centre = if tilted {
        Vec3::new(0.37, -0.21, 0.13) * scale + Vec3::splat(far * scale)
    } else {
        Vec3::new(0.37 * scale + far * scale, 0.0, 0.13 * scale + far * scale)
    };
    let (tris, n) = flat_grid(8, scale, centre, tilted);
    let bvh = Bvh::build(&tris);
    let frame = Frame::from_z(n);
    let mut rng = Pcg32::new(1, 2);
    let (mut tested, mut hits) = (0, 0);
    for i in 0..rays {
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        let target = centre + (frame.x * (rng.next_f32() - 0.5) + frame.y * (rng.next_f32() - 0.5)) * (0.9 * scale);
        let from = target + (warp::uniform_sphere(rng.next_f32(), rng.next_f32()) + n * 2.0 * side) * scale;
        let Some(h) = bvh.intersect(&Ray::new(from, (target - from).normalize())) else { continue };
        let (p, p_err) = barycentric_point(&tris[h.prim as usize], h.b1, h.b2);
        let elevation: f32 = [1.5, 0.3, 1e-2, 1e-4, 1e-6][i % 5];
        let phi = rng.next_f32() * std::f32::consts::TAU;
        let local = Vec3::new(elevation.cos() * phi.cos(), elevation.cos() * phi.sin(), elevation.sin());
        let ray = Ray::new(offset_ray_origin(p, p_err, n * side), frame.to_world(local) * side);
        tested += 1;
        if bvh.intersect(&ray).is_some() || bvh.occluded(&ray) {
            hits += 1;
        }
    }
    (tested, hits)
}

fn compare_to(reference: &[Rendered; 2], at: Placement, s: &Settings) -> Row {
    let other = match render_box(at, s.scale_size, s.scale_spp, [3, 4]) {
        Ok(r) => r,
        Err(e) => return Row::error(Check::Scale, at.label(), e),
    };
    agreement_row(&at.label(), reference, &other, s.scale_block, "against scale 1")
}

/// Whether two pairs of renders agree within their noise (and have no
/// NaN/Inf sample).
fn agreement_row(label: &str, reference: &[Rendered; 2], other: &[Rendered; 2], block: u32, what: &str) -> Row {
    let g = match agreement([&reference[0].image, &reference[1].image], [&other[0].image, &other[1].image], block) {
        Ok(g) => g,
        Err(e) => return Row::error(Check::Scale, label, e),
    };
    let nonfinite: u64 = other.iter().chain(reference.iter()).map(|r| r.nonfinite).sum();
    let mut msg = format!("{what}: {}", g.message());
    if nonfinite > 0 {
        msg += &format!("; FAIL: {nonfinite} NaN/Inf samples");
    }
    Row::new(Check::Scale, label, g.passes() && nonfinite == 0, g.measured_text(), g.bound_text(), msg)
}
