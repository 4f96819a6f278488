//! The OBJ stage: each OBJ (and its MTL libraries) read once and kept by
//! file stamp. An MTL edit that keeps the material names is re-read
//! without its OBJ. Single-material mesh shapes (`ShapeDesc::Mesh`:
//! Mitsuba's serialized and obj shapes) are kept the same way, per file,
//! part and normal mode.

use super::counters::BuildCounters;
use super::Ids;
use crate::desc::{SceneDesc, ShapeDesc};
use crate::obj::{load_mtllibs, load_obj, MtlLib, ObjMesh};
use crate::stamp::Stamp;
use caustic_core::Result;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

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

/// A mesh shape's triangles as last read.
pub(crate) struct CachedMesh {
    pub stamp: Option<Stamp>,
    /// Changes whenever the mesh is re-read (keys the geometry stage).
    pub mesh_id: u64,
    pub mesh: Arc<ObjMesh>,
}

/// What a mesh shape reads: the file, which shape in it, and whether it
/// keeps its normals.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct MeshKey {
    pub path: PathBuf,
    pub shape_index: u32,
    pub face_normals: bool,
}

impl MeshKey {
    pub fn of(s: &ShapeDesc) -> Option<MeshKey> {
        match s {
            ShapeDesc::Mesh { path, shape_index, face_normals, .. } => {
                Some(MeshKey { path: path.clone(), shape_index: *shape_index, face_normals: *face_normals })
            }
            _ => None,
        }
    }
}

#[derive(Default)]
pub(crate) struct ObjStage {
    pub objs: HashMap<PathBuf, CachedObj>,
    pub meshes: HashMap<MeshKey, CachedMesh>,
}

/// Reads a mesh shape's file by its extension.
fn load_mesh(key: &MeshKey) -> Result<ObjMesh> {
    let ext = key.path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("serialized") => crate::mitsuba::serialized::load_serialized(&key.path, key.shape_index, key.face_normals),
        Some("ply") => crate::mitsuba::ply::load_ply(&key.path, key.face_normals),
        Some("obj") => {
            let (mut mesh, _) = load_obj(&key.path)?;
            if key.face_normals {
                mesh.normals.clear();
                mesh.normal_ids.iter_mut().for_each(|n| *n = caustic_core::scene::NONE);
            }
            mesh.material_ids.iter_mut().for_each(|m| *m = caustic_core::scene::NONE);
            mesh.material_names.clear();
            Ok(mesh)
        }
        _ => Err(caustic_core::Error::at(
            caustic_core::error::Location::file(&key.path),
            "unknown mesh format: expected a .serialized, .ply or .obj file",
        )),
    }
}

impl ObjStage {
    /// Reads the OBJs (and their MTLs) whose files changed since they were
    /// last read; forgets OBJs the description no longer names.
    pub fn read(&mut self, desc: &SceneDesc, ids: &mut Ids, counters: &mut BuildCounters) -> Result<()> {
        let keys: Vec<MeshKey> = desc.shapes.iter().filter_map(MeshKey::of).collect();
        self.meshes.retain(|k, _| keys.contains(k));
        for key in keys {
            if self.meshes.get(&key).is_some_and(|c| c.stamp.is_some() && Stamp::still(&c.stamp, &key.path)) {
                continue;
            }
            // Taken before the read, so that a save during it shows next time
            // (and only here: a racy file's stamp hashes its contents).
            let stamp = Stamp::of(&key.path);
            let mesh = load_mesh(&key)?;
            counters.obj_reads += 1;
            self.meshes.insert(key, CachedMesh { stamp, mesh_id: ids.fresh(), mesh: Arc::new(mesh) });
        }
        let paths: Vec<&PathBuf> = obj_paths(desc).collect();
        self.objs.retain(|p, _| paths.contains(&p));
        for path in paths {
            if let Some(c) = self.objs.get_mut(path) {
                if c.stamp.is_some() && Stamp::still(&c.stamp, path) {
                    let libs = &c.mesh.mtllibs;
                    if libs.len() == c.mtl_stamps.len()
                        && libs.iter().zip(&c.mtl_stamps).all(|(f, s)| Stamp::still(s, f))
                    {
                        continue;
                    }
                    // Only the MTL changed: keep the mesh if the material
                    // names (which its faces refer to) are the same.
                    let dir = path.parent().unwrap_or(Path::new(""));
                    let lib = load_mtllibs(&c.mesh.mtllibs, dir);
                    counters.mtl_reads += 1;
                    if lib.names() == c.mesh.material_names {
                        c.lib_id = ids.fresh();
                        c.mtl_stamps = lib.stamps.clone();
                        c.lib = Arc::new(lib);
                        continue;
                    }
                }
            }
            let stamp = Stamp::of(path);
            let (mesh, lib) = load_obj(path)?;
            counters.obj_reads += 1;
            let mtl_stamps = lib.stamps.clone();
            let (mesh_id, lib_id) = (ids.fresh(), ids.fresh());
            self.objs.insert(
                path.clone(),
                CachedObj { stamp, mesh_id, mesh: Arc::new(mesh), mtl_stamps, lib_id, lib: Arc::new(lib) },
            );
        }
        Ok(())
    }

    /// The OBJ and MTL files of `desc` with the stamps they had when read.
    pub fn files<'a>(&'a self, desc: &'a SceneDesc) -> impl Iterator<Item = (PathBuf, Option<Stamp>)> + 'a {
        let meshes = desc.shapes.iter().filter_map(MeshKey::of).map(|k| {
            let stamp = self.meshes[&k].stamp;
            (k.path, stamp)
        });
        obj_paths(desc)
            .flat_map(move |p| {
                let c = &self.objs[p];
                std::iter::once((p.clone(), c.stamp))
                    .chain(c.mesh.mtllibs.iter().cloned().zip(c.mtl_stamps.iter().copied()))
            })
            .chain(meshes)
    }

    /// The files a failed build tried to read (OBJs, and the MTLs of those
    /// that were read), to watch until they are fixed.
    pub fn tried<'a>(&'a self, desc: &'a SceneDesc) -> impl Iterator<Item = PathBuf> + 'a {
        obj_paths(desc)
            .flat_map(move |p| {
                std::iter::once(p.clone()).chain(self.objs.get(p).into_iter().flat_map(|c| c.mesh.mtllibs.clone()))
            })
            .chain(desc.shapes.iter().filter_map(MeshKey::of).map(|k| k.path))
    }
}

pub(crate) fn obj_paths(desc: &SceneDesc) -> impl Iterator<Item = &PathBuf> {
    desc.shapes.iter().filter_map(|s| match s {
        ShapeDesc::Obj { path, .. } => Some(path),
        _ => None,
    })
}
