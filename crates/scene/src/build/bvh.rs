//! The BVH stage: the tree over the geometry with the area lights' moves,
//! reused when both are unchanged and refitted when only the moves changed
//! (a light appeared or went away on reload).

use super::counters::BuildCounters;
use super::geometry::RawGeometry;
use caustic_core::geometry::Bvh;
use caustic_core::math::Vec3;
use std::sync::Arc;

/// The tree over the raw geometry with area lights moved off their
/// surface; it holds the moved triangles (the raw ones stay in
/// `RawGeometry` for a refit or rebuild).
pub(crate) struct CachedBvh {
    pub geometry_id: u64,
    /// The triangles moved from the raw geometry, with where to.
    pub moved: Vec<(u32, [Vec3; 3])>,
    pub bvh: Arc<Bvh>,
}

#[derive(Default)]
pub(crate) struct BvhStage {
    last: Option<CachedBvh>,
}

impl BvhStage {
    /// The BVH over the geometry with the lights' moves: reused when both
    /// are unchanged, refitted when only the moves changed. The moved soup
    /// lives only for the build: afterwards the BVH holds the only copy.
    pub fn run(&mut self, geo: &RawGeometry, moved: Vec<(u32, [Vec3; 3])>, counters: &mut BuildCounters) -> Arc<Bvh> {
        if let Some(c) = &self.last {
            if c.geometry_id == geo.id && c.moved == moved {
                return c.bvh.clone();
            }
        }
        let mut tris = geo.tris.clone();
        for (i, v) in &moved {
            tris[*i as usize] = *v;
        }
        let bvh = match &self.last {
            Some(c) if c.geometry_id == geo.id => {
                counters.bvh_refits += 1;
                c.bvh.refit(&tris)
            }
            _ => {
                counters.bvh_builds += 1;
                Bvh::build(&tris)
            }
        };
        let bvh = Arc::new(bvh);
        self.last = Some(CachedBvh { geometry_id: geo.id, moved, bvh: bvh.clone() });
        bvh
    }
}
