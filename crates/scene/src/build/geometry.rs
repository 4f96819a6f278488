//! The geometry stage: every shape's triangles in world space with their
//! normals, UVs and material slots, kept while the shapes and their meshes
//! are unchanged. Triangles name material *slots* (per OBJ one per MTL
//! material name plus one for faces with none, per sphere or quad one), so
//! materials are not an input of this stage.

use super::counters::BuildCounters;
use super::objs::{MeshKey, ObjStage};
use super::shapes::{tessellate_cylinder, tessellate_sphere, unit_disk, unit_quad, Xform};
use super::Ids;
use crate::desc::{SceneDesc, ShapeDesc, TransformOp};
use caustic_core::geometry::Aabb;
use caustic_core::math::{Vec2, Vec3};
use caustic_core::scene::NONE;
use std::sync::Arc;

/// The triangles of all shapes in world space, before lights. Each
/// triangle names a material slot: per OBJ one per MTL material name plus
/// one for faces with none, per sphere or quad one. The material stage
/// maps slots to materials, so the geometry does not depend on them.
pub(crate) struct RawGeometry {
    pub id: u64,
    pub tris: Vec<[Vec3; 3]>,
    pub normals: Arc<[[Vec3; 3]]>,
    pub uvs: Arc<[[Vec2; 3]]>,
    pub prim_normals: Vec<u32>,
    pub prim_uvs: Vec<u32>,
    pub prim_slot: Vec<u32>,
    /// Per shape, its first slot.
    pub shape_slots: Vec<u32>,
    pub slot_used: Vec<bool>,
    /// Bounds of `tris` (render space).
    pub extent: Aabb,
    /// Where render space's zero is in the world: `tris` are the world's
    /// triangles minus `origin` ([`render_origin`]).
    pub origin: Vec3,
    pub dropped_degenerate: usize,
    pub dropped_non_finite: usize,
    pub warnings: Vec<String>,
}

/// What the geometry depends on: per shape its kind, placement and mesh.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ShapeKey {
    Obj { mesh_id: u64, slots: usize, transform: Vec<TransformOp> },
    Sphere { center: [f32; 3], radius: f32, transform: Vec<TransformOp> },
    Quad { transform: Vec<TransformOp> },
    Mesh { mesh_id: u64, flip_normals: bool, transform: Vec<TransformOp> },
    Disk { transform: Vec<TransformOp> },
    Cylinder { p0: [f32; 3], p1: [f32; 3], radius: f32, transform: Vec<TransformOp> },
}

impl ShapeKey {
    pub fn new(s: &ShapeDesc, objs: &ObjStage) -> ShapeKey {
        match s {
            ShapeDesc::Mesh { flip_normals, transform, .. } => ShapeKey::Mesh {
                mesh_id: objs.meshes[&MeshKey::of(s).unwrap()].mesh_id,
                flip_normals: *flip_normals,
                transform: transform.clone(),
            },
            ShapeDesc::Obj { path, transform, .. } => {
                let o = &objs.objs[path];
                ShapeKey::Obj { mesh_id: o.mesh_id, slots: o.mesh.material_names.len(), transform: transform.clone() }
            }
            ShapeDesc::Sphere { center, radius, transform, .. } => {
                ShapeKey::Sphere { center: *center, radius: *radius, transform: transform.clone() }
            }
            ShapeDesc::Quad { transform, .. } => ShapeKey::Quad { transform: transform.clone() },
            ShapeDesc::Disk { transform, .. } => ShapeKey::Disk { transform: transform.clone() },
            ShapeDesc::Cylinder { p0, p1, radius, transform, .. } => {
                ShapeKey::Cylinder { p0: *p0, p1: *p1, radius: *radius, transform: transform.clone() }
            }
        }
    }
}

#[derive(Default)]
pub(crate) struct GeometryStage {
    last: Option<(Vec<ShapeKey>, Arc<RawGeometry>)>,
}

impl GeometryStage {
    /// World-space triangles of every shape, with material slots.
    pub fn run(
        &mut self,
        desc: &SceneDesc,
        objs: &ObjStage,
        ids: &mut Ids,
        counters: &mut BuildCounters,
        fresh_warnings: &mut Vec<String>,
    ) -> caustic_core::Result<Arc<RawGeometry>> {
        let key: Vec<ShapeKey> = desc.shapes.iter().map(|s| ShapeKey::new(s, objs)).collect();
        if let Some((k, g)) = &self.last {
            if *k == key {
                return Ok(g.clone());
            }
        }
        // Meshes are counted before anything is gathered; analytic shapes
        // are a few thousand triangles each.
        let meshes: usize = desc
            .shapes
            .iter()
            .map(|s| match s {
                ShapeDesc::Obj { path, .. } => objs.objs[path].mesh.tris.len(),
                ShapeDesc::Mesh { .. } => objs.meshes[&MeshKey::of(s).unwrap()].mesh.tris.len(),
                _ => 0,
            })
            .sum();
        crate::limits::check_triangles(meshes)?;
        counters.geometry_builds += 1;
        let mut geo = Geometry::default();
        let mut shape_slots = Vec::with_capacity(desc.shapes.len());
        let mut nslots = 0u32;
        let (mut dropped_degenerate, mut dropped_non_finite) = (0, 0);
        for shape in &desc.shapes {
            shape_slots.push(nslots);
            match shape {
                ShapeDesc::Obj { path, transform, .. } => {
                    let mesh = &objs.objs[path].mesh;
                    dropped_degenerate += mesh.dropped_degenerate;
                    dropped_non_finite += mesh.dropped_non_finite;
                    let none_slot = mesh.material_names.len() as u32;
                    let xf = Xform::new(transform);
                    for i in 0..mesh.tris.len() {
                        let slot = nslots + if mesh.material_ids[i] == NONE { none_slot } else { mesh.material_ids[i] };
                        let n =
                            (mesh.normal_ids[i] != NONE).then(|| xf.normals(mesh.normals[mesh.normal_ids[i] as usize]));
                        let uv = (mesh.uv_ids[i] != NONE).then(|| mesh.uvs[mesh.uv_ids[i] as usize]);
                        geo.push(xf.points(mesh.tris[i]), n, uv, slot);
                    }
                    nslots += none_slot + 1;
                }
                ShapeDesc::Mesh { flip_normals, transform, .. } => {
                    let mesh = &objs.meshes[&MeshKey::of(shape).unwrap()].mesh;
                    dropped_degenerate += mesh.dropped_degenerate;
                    dropped_non_finite += mesh.dropped_non_finite;
                    let xf = Xform::new(transform);
                    for i in 0..mesh.tris.len() {
                        let n =
                            (mesh.normal_ids[i] != NONE).then(|| xf.normals(mesh.normals[mesh.normal_ids[i] as usize]));
                        let uv = (mesh.uv_ids[i] != NONE).then(|| mesh.uvs[mesh.uv_ids[i] as usize]);
                        let v = xf.points(mesh.tris[i]);
                        if *flip_normals {
                            // The other winding flips the geometric normal.
                            let swap = |[a, b, c]: [Vec3; 3]| [a, c, b];
                            geo.push(swap(v), n.map(|n| swap(n.map(|x| -x))), uv.map(|[a, b, c]| [a, c, b]), nslots);
                        } else {
                            geo.push(v, n, uv, nslots);
                        }
                    }
                    nslots += 1;
                }
                ShapeDesc::Sphere { center, radius, transform, .. } => {
                    let xf = Xform::new(transform);
                    for (v, n, uv) in tessellate_sphere(Vec3::from(*center), *radius) {
                        geo.push(xf.points(v), Some(xf.normals(n)), Some(uv), nslots);
                    }
                    nslots += 1;
                }
                ShapeDesc::Quad { transform, .. }
                | ShapeDesc::Disk { transform, .. }
                | ShapeDesc::Cylinder { transform, .. } => {
                    let xf = Xform::new(transform);
                    let tris = match shape {
                        ShapeDesc::Quad { .. } => unit_quad().to_vec(),
                        ShapeDesc::Disk { .. } => unit_disk(),
                        ShapeDesc::Cylinder { p0, p1, radius, .. } => {
                            tessellate_cylinder(Vec3::from(*p0), Vec3::from(*p1), *radius)
                        }
                        _ => unreachable!("matched above"),
                    };
                    for (v, n, uv) in tris {
                        geo.push(xf.points(v), Some(xf.normals(n)), Some(uv), nslots);
                    }
                    nslots += 1;
                }
            }
        }
        // Transforms can make triangles degenerate (a zero scale).
        let before = geo.tris.len();
        drop_degenerate(&mut geo);
        dropped_degenerate += before - geo.tris.len();
        let mut warnings = Vec::new();
        let dropped = dropped_degenerate + dropped_non_finite;
        if dropped > 0 {
            warnings.push(format!("dropped {dropped} triangles ({dropped_degenerate} of zero area, {dropped_non_finite} with non-finite vertices)"));
        }
        fresh_warnings.extend(warnings.iter().cloned());
        let mut slot_used = vec![false; nslots as usize];
        for &s in &geo.slots {
            slot_used[s as usize] = true;
        }
        let world = geo.tris.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p));
        let origin = render_origin(&world);
        if origin != Vec3::ZERO {
            for t in &mut geo.tris {
                *t = t.map(|p| p - origin);
            }
        }
        let extent = world.translated(-origin);
        let g = Arc::new(RawGeometry {
            id: ids.fresh(),
            tris: geo.tris,
            normals: geo.normals.into(),
            uvs: geo.uvs.into(),
            prim_normals: geo.prim_normals,
            prim_uvs: geo.prim_uvs,
            prim_slot: geo.slots,
            shape_slots,
            slot_used,
            extent,
            origin,
            dropped_degenerate,
            dropped_non_finite,
            warnings,
        });
        self.last = Some((key, g.clone()));
        Ok(g)
    }
}

/// The triangles of all shapes with their attributes, before lights and
/// the BVH.
#[derive(Default)]
struct Geometry {
    tris: Vec<[Vec3; 3]>,
    slots: Vec<u32>,
    prim_normals: Vec<u32>,
    prim_uvs: Vec<u32>,
    normals: Vec<[Vec3; 3]>,
    uvs: Vec<[Vec2; 3]>,
}

impl Geometry {
    fn push(&mut self, v: [Vec3; 3], n: Option<[Vec3; 3]>, uv: Option<[Vec2; 3]>, slot: u32) {
        let normals = n.filter(|n| !is_flat(&v, n)).map_or(NONE, |n| {
            self.normals.push(n);
            (self.normals.len() - 1) as u32
        });
        let uvs = uv.map_or(NONE, |t| {
            self.uvs.push(t);
            (self.uvs.len() - 1) as u32
        });
        self.tris.push(v);
        self.slots.push(slot);
        self.prim_normals.push(normals);
        self.prim_uvs.push(uvs);
    }
}

/// Vertex normals that all equal the winding's normal (to 1e-6) shade as
/// none at all, so that a hit skips their interpolation (a quad's, a
/// wall's in an OBJ).
fn is_flat(v: &[Vec3; 3], n: &[Vec3; 3]) -> bool {
    let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
    ng != Vec3::ZERO && n.iter().all(|n| (n.normalize_or_zero() - ng).length_squared() <= 1e-12)
}

fn drop_degenerate(geo: &mut Geometry) {
    let keep: Vec<bool> = geo
        .tris
        .iter()
        .map(|v| {
            let c = (v[1] - v[0]).cross(v[2] - v[0]);
            c.length_squared() > 0.0 && c.is_finite()
        })
        .collect();
    if keep.iter().all(|&k| k) {
        return;
    }
    let mut k = keep.iter();
    geo.tris.retain(|_| *k.next().unwrap());
    for list in [&mut geo.slots, &mut geo.prim_normals, &mut geo.prim_uvs] {
        let mut k = keep.iter();
        list.retain(|_| *k.next().unwrap());
    }
}

/// The translation from world to render space for geometry with world
/// bounds `b`: per axis, a float `c` such that `v - c` is exact for every
/// coordinate `v` of that axis (Sterbenz: `c / 2 <= v <= 2 c`), and as
/// near the centre as that allows; 0 where no such `c` exists (the bounds
/// reach zero, or span more than a factor of 4). Nothing is rounded, so the
/// triangles are the world's, but a scene far from the origin gets small
/// coordinates: hit points, their error bounds and the ray offsets are
/// then as tight as at the origin (pbrt-v4 renders in a camera-relative
/// space for the same reason; a bounds-relative one keeps the geometry
/// when the camera moves, so a camera edit rebuilds no BVH).
pub(crate) fn render_origin(b: &Aabb) -> Vec3 {
    if b.is_empty() || !b.min.is_finite() || !b.max.is_finite() {
        return Vec3::ZERO;
    }
    let axis = |lo: f32, hi: f32| -> f32 {
        if lo > 0.0 && hi <= 4.0 * lo {
            exact_shift(lo, hi)
        } else if hi < 0.0 && lo >= 4.0 * hi {
            -exact_shift(-hi, -lo)
        } else {
            0.0
        }
    };
    Vec3::new(axis(b.min.x, b.max.x), axis(b.min.y, b.max.y), axis(b.min.z, b.max.z))
}

/// For 0 < lo <= hi <= 4 lo: the value nearest the midpoint in
/// [hi / 2, 2 lo], where subtracting it from any value of [lo, hi] is exact.
fn exact_shift(lo: f32, hi: f32) -> f32 {
    let c = (0.5 * lo + 0.5 * hi).clamp(0.5 * hi, 2.0 * lo);
    // Halving and doubling are exact, so the check is the condition itself.
    if 0.5 * c <= lo && hi <= 2.0 * c {
        c
    } else {
        0.0
    }
}

#[cfg(test)]
mod render_space_tests {
    use super::*;

    #[test]
    fn the_shift_is_exact_and_only_where_it_can_be() {
        let b = Aabb { min: Vec3::new(1e6 - 1.0, -1.0, -2e6 - 3.0), max: Vec3::new(1e6 + 2.0, 1.0, -2e6 + 1.0) };
        let o = render_origin(&b);
        assert_eq!(o.y, 0.0, "an axis through zero is not moved");
        assert!((o.x - (1e6 + 0.5)).abs() <= 0.5 && (o.z + 2e6 + 1.0).abs() <= 1.0, "{o:?}");
        for v in [1e6 - 1.0, 1e6 - 0.9375, 1e6 + 1.0625, 1e6 + 2.0] {
            let d = v - o.x;
            assert_eq!(d + o.x, v, "{v} - {} rounded", o.x);
        }
        let wide = Aabb { min: Vec3::splat(1.0), max: Vec3::splat(5.0) };
        assert_eq!(render_origin(&wide), Vec3::ZERO, "a span over 4x cannot be shifted exactly");
        assert_eq!(render_origin(&Aabb::EMPTY), Vec3::ZERO);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_equal_to_the_winding_s_are_dropped_and_no_others() {
        let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let mut g = Geometry::default();
        g.push(v, Some([Vec3::Z; 3]), None, 0);
        g.push(v, Some([Vec3::new(0.0, 0.0, 2.0); 3]), None, 0);
        // Flipped (it turns the surface's inside out), and one corner off by 1e-3.
        g.push(v, Some([-Vec3::Z; 3]), None, 0);
        g.push(v, Some([Vec3::Z, Vec3::Z, Vec3::new(1e-3, 0.0, 1.0)]), None, 0);
        g.push(v, None, None, 0);
        assert_eq!(g.prim_normals, [NONE, NONE, 0, 1, NONE]);
        assert_eq!(g.normals.len(), 2);
    }
}
