//! What a scene build keeps for the next one (hot reload): meshes by file,
//! images by file, and the built stages (geometry, BVH, materials) by what
//! they were built from. `SceneCache::build` (build.rs) reuses a stage when
//! its inputs are unchanged, so a camera edit rebuilds nothing heavy, a
//! material or light edit keeps the meshes and the BVH, and an edit to one
//! OBJ re-reads that OBJ only. The counters say what was redone; tests
//! assert on them rather than on timings.

use super::desc::{ItemDesc, ShapeDesc, TransformOp};
use super::obj::{MtlLib, ObjMesh};
use caustic_core::bxdf::Material;
use caustic_core::geometry::{Aabb, Bvh};
use caustic_core::math::{Rgb, Vec2, Vec3};
use crate::images::TextureCache;
use caustic_core::texture::TexParam;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

/// What tells a file's versions apart without reading it: size,
/// modification time and (on Unix) inode, so that an editor's
/// write-temp-and-rename counts as a change even within one clock tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp {
    len: u64,
    modified: Option<SystemTime>,
    inode: u64,
}

impl Stamp {
    /// `None` when the file cannot be read (absent).
    pub fn of(path: &Path) -> Option<Stamp> {
        let m = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(&m);
        #[cfg(not(unix))]
        let inode = 0;
        Some(Stamp { len: m.len(), modified: m.modified().ok(), inode })
    }
}

/// How many times each stage has run (cumulative over a cache's life).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildCounters {
    /// OBJ files parsed.
    pub obj_reads: usize,
    /// MTL libraries read without their OBJ (an MTL-only edit).
    pub mtl_reads: usize,
    /// Image files decoded.
    pub texture_reads: usize,
    /// World-space triangle sets assembled from the shapes.
    pub geometry_builds: usize,
    pub bvh_builds: usize,
    /// BVHs refitted to moved triangles (a light nudged off a surface
    /// appeared or went away) instead of rebuilt.
    pub bvh_refits: usize,
    pub material_builds: usize,
    /// Scenes assembled (every successful build).
    pub scene_builds: usize,
}

impl BuildCounters {
    /// What happened between `before` and `self`.
    pub fn since(&self, before: &BuildCounters) -> BuildCounters {
        BuildCounters {
            obj_reads: self.obj_reads - before.obj_reads,
            mtl_reads: self.mtl_reads - before.mtl_reads,
            texture_reads: self.texture_reads - before.texture_reads,
            geometry_builds: self.geometry_builds - before.geometry_builds,
            bvh_builds: self.bvh_builds - before.bvh_builds,
            bvh_refits: self.bvh_refits - before.bvh_refits,
            material_builds: self.material_builds - before.material_builds,
            scene_builds: self.scene_builds - before.scene_builds,
        }
    }
}

impl std::fmt::Display for BuildCounters {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let parts: Vec<String> = [
            ("OBJ read", self.obj_reads),
            ("MTL read", self.mtl_reads),
            ("texture read", self.texture_reads),
            ("geometry", self.geometry_builds),
            ("BVH build", self.bvh_builds),
            ("BVH refit", self.bvh_refits),
            ("materials", self.material_builds),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(what, n)| format!("{what} x{n}"))
        .collect();
        if parts.is_empty() {
            f.write_str("nothing rebuilt")
        } else {
            f.write_str(&parts.join(", "))
        }
    }
}

/// An OBJ as last read, with its MTL libraries.
pub(crate) struct CachedObj {
    pub stamp: Option<Stamp>,
    /// Changes whenever the mesh is re-read (keys the geometry stage).
    pub mesh_id: u64,
    pub mesh: Arc<ObjMesh>,
    pub mtl_stamps: Vec<Option<Stamp>>,
    /// Changes whenever the MTL is re-read (keys the material stage).
    pub lib_id: u64,
    pub lib: Arc<MtlLib>,
}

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
    pub extent: Aabb,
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
}

impl ShapeKey {
    pub fn new(s: &ShapeDesc, objs: &HashMap<PathBuf, CachedObj>) -> ShapeKey {
        match s {
            ShapeDesc::Obj { path, transform, .. } => {
                let o = &objs[path];
                ShapeKey::Obj { mesh_id: o.mesh_id, slots: o.mesh.material_names.len(), transform: transform.clone() }
            }
            ShapeDesc::Sphere { center, radius, transform, .. } => ShapeKey::Sphere { center: *center, radius: *radius, transform: transform.clone() },
            ShapeDesc::Quad { transform, .. } => ShapeKey::Quad { transform: transform.clone() },
        }
    }
}

/// The triangles the BVH was built over (area lights moved off their
/// surface) and the tree.
pub(crate) struct CachedBvh {
    pub geometry_id: u64,
    /// The triangles moved from the raw geometry, with where to.
    pub moved: Vec<(u32, [Vec3; 3])>,
    pub tris: Arc<[[Vec3; 3]]>,
    pub bvh: Arc<Bvh>,
}

/// What the materials depend on besides the files behind `lib_id`s and
/// textures (checked by stamp).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MaterialKey {
    pub textures: Vec<ItemDesc>,
    pub materials: Vec<ItemDesc>,
    pub shapes: Vec<ShapeMaterials>,
    pub geometry_id: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ShapeMaterials {
    Obj { lib_id: u64, overrides: BTreeMap<String, String> },
    Named(String),
}

pub(crate) struct BuiltMaterials {
    pub list: Vec<Material>,
    pub names: Vec<String>,
    /// Slot -> material.
    pub slot_material: Vec<u32>,
    /// MTL `Ke`: materials that emit by themselves.
    pub mtl_emission: Vec<(u32, Rgb)>,
    /// Named textures, for the lights' factories.
    pub textures: BTreeMap<String, TexParam>,
    /// Image files read, with their stamps then.
    pub files: Vec<(PathBuf, Option<Stamp>)>,
    pub warnings: Vec<String>,
}

/// Everything one scene build leaves for the next. `Default` is empty: the
/// first build does all the work.
#[derive(Default)]
pub struct SceneCache {
    pub(crate) objs: HashMap<PathBuf, CachedObj>,
    pub(crate) textures: TextureCache,
    pub(crate) geometry: Option<(Vec<ShapeKey>, Arc<RawGeometry>)>,
    pub(crate) bvh: Option<CachedBvh>,
    pub(crate) materials: Option<(MaterialKey, Arc<BuiltMaterials>)>,
    pub(crate) counters: BuildCounters,
    pub(crate) next_id: u64,
    /// Files the last good build read besides the scene file and
    /// includes, with their stamps from before they were read.
    pub(crate) files: Vec<(PathBuf, Option<Stamp>)>,
    /// Files a failed build after it tried to read.
    pub(crate) failed_files: Vec<PathBuf>,
}

impl SceneCache {
    pub fn new() -> SceneCache {
        SceneCache::default()
    }

    pub fn counters(&self) -> BuildCounters {
        BuildCounters { texture_reads: self.textures.loads(), ..self.counters }
    }

    /// The OBJ, MTL and image files to watch: those the last good build
    /// read, and those a failed build after it tried to (the scene file
    /// and its includes are in the description).
    pub fn files(&self) -> Vec<PathBuf> {
        self.files.iter().map(|(p, _)| p.clone()).chain(self.failed_files.iter().cloned()).collect()
    }

    /// The files the last good build read, with their stamps from before
    /// they were read: a save during a build counts as a change later.
    pub fn file_stamps(&self) -> &[(PathBuf, Option<Stamp>)] {
        &self.files
    }

    pub(crate) fn fresh_id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id
    }
}
