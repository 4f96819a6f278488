//! The OBJ stage: each OBJ (and its MTL libraries) read once and kept by
//! file stamp. An MTL edit that keeps the material names is re-read
//! without its OBJ.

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

#[derive(Default)]
pub(crate) struct ObjStage {
    pub objs: HashMap<PathBuf, CachedObj>,
}

impl ObjStage {
    /// Reads the OBJs (and their MTLs) whose files changed since they were
    /// last read; forgets OBJs the description no longer names.
    pub fn read(&mut self, desc: &SceneDesc, ids: &mut Ids, counters: &mut BuildCounters) -> Result<()> {
        let paths: Vec<&PathBuf> = obj_paths(desc).collect();
        self.objs.retain(|p, _| paths.contains(&p));
        for path in paths {
            let stamp = Stamp::of(path);
            if let Some(c) = self.objs.get_mut(path) {
                if c.stamp.is_some() && c.stamp == stamp {
                    let now: Vec<Option<Stamp>> = c.mesh.mtllibs.iter().map(|f| Stamp::of(f)).collect();
                    if now == c.mtl_stamps {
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
        obj_paths(desc).flat_map(move |p| {
            let c = &self.objs[p];
            std::iter::once((p.clone(), c.stamp))
                .chain(c.mesh.mtllibs.iter().cloned().zip(c.mtl_stamps.iter().copied()))
        })
    }

    /// The files a failed build tried to read (OBJs, and the MTLs of those
    /// that were read), to watch until they are fixed.
    pub fn tried<'a>(&'a self, desc: &'a SceneDesc) -> impl Iterator<Item = PathBuf> + 'a {
        obj_paths(desc).flat_map(move |p| {
            std::iter::once(p.clone()).chain(self.objs.get(p).into_iter().flat_map(|c| c.mesh.mtllibs.clone()))
        })
    }
}

pub(crate) fn obj_paths(desc: &SceneDesc) -> impl Iterator<Item = &PathBuf> {
    desc.shapes.iter().filter_map(|s| match s {
        ShapeDesc::Obj { path, .. } => Some(path),
        _ => None,
    })
}
