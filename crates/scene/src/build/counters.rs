//! How many times each stage of the scene build has run: the reload tests
//! assert on these rather than on timings, and the viewer's log says what
//! an edit rebuilt.

/// How many times each stage has run (cumulative over a cache's life).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildCounters {
    /// OBJ files parsed.
    pub obj_reads: usize,
    /// MTL libraries read without their OBJ (an MTL-only edit).
    pub mtl_reads: usize,
    /// Image files decoded.
    pub texture_reads: usize,
    /// Density grid files read (`grid` media).
    pub volume_reads: usize,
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
            volume_reads: self.volume_reads - before.volume_reads,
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
            ("volume read", self.volume_reads),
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
