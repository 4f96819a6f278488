//! The BVH stage: the tree over the geometry with the area lights' moves,
//! reused when both are unchanged and refitted when only the moves changed
//! (a light appeared or went away on reload).

use super::counters::BuildCounters;
use super::geometry::RawGeometry;
use caustic_core::geometry::Bvh;
use caustic_core::math::Vec3;
use std::sync::Arc;

/// The triangles the BVH was built over (area lights moved off their
/// surface) and the tree.
pub(crate) struct CachedBvh {
    pub geometry_id: u64,
    /// The triangles moved from the raw geometry, with where to.
    pub moved: Vec<(u32, [Vec3; 3])>,
    pub tris: Arc<[[Vec3; 3]]>,
    pub bvh: Arc<Bvh>,
}

#[derive(Default)]
pub(crate) struct BvhStage {
    last: Option<CachedBvh>,
}

impl BvhStage {
    /// The BVH over the geometry with the lights' moves: reused when both
    /// are unchanged, refitted when only the moves changed.
    pub fn run(
        &mut self,
        geo: &RawGeometry,
        moved: Vec<(u32, [Vec3; 3])>,
        counters: &mut BuildCounters,
    ) -> (Arc<[[Vec3; 3]]>, Arc<Bvh>) {
        if let Some(c) = &self.last {
            if c.geometry_id == geo.id && c.moved == moved {
                return (c.tris.clone(), c.bvh.clone());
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
        let (tris, bvh): (Arc<[[Vec3; 3]]>, _) = (tris.into(), Arc::new(bvh));
        self.last = Some(CachedBvh { geometry_id: geo.id, moved, tris: tris.clone(), bvh: bvh.clone() });
        (tris, bvh)
    }
}
