//! The BVH stage: the tree over the raw geometry (which the lights stage
//! probes for lights lying in another surface), and the tree with the area
//! lights' moves. The raw tree is reused while the geometry is unchanged;
//! the moved one is the raw tree itself when nothing moved, and a refit of
//! it otherwise (a light appeared or went away on reload).

use super::counters::BuildCounters;
use super::geometry::RawGeometry;
use caustic_core::geometry::Bvh;
use caustic_core::math::Vec3;
use std::sync::Arc;

/// The tree over the raw geometry with area lights moved off their
/// surface (the raw triangles stay in `RawGeometry` for a refit).
pub(crate) struct CachedBvh {
    pub geometry_id: u64,
    /// The triangles moved from the raw geometry, with where to.
    pub moved: Vec<(u32, [Vec3; 3])>,
    pub bvh: Arc<Bvh>,
}

#[derive(Default)]
pub(crate) struct BvhStage {
    raw: Option<(u64, Arc<Bvh>)>,
    last: Option<CachedBvh>,
}

impl BvhStage {
    /// The tree over the geometry as read, reused while it is unchanged.
    pub fn raw(&mut self, geo: &RawGeometry, counters: &mut BuildCounters) -> Arc<Bvh> {
        match &self.raw {
            Some((id, bvh)) if *id == geo.id => bvh.clone(),
            _ => {
                counters.bvh_builds += 1;
                let bvh = Arc::new(Bvh::build(&geo.tris));
                self.raw = Some((geo.id, bvh.clone()));
                bvh
            }
        }
    }

    /// The tree with the lights' moves: reused when they are unchanged,
    /// the raw tree when there are none, else the raw tree refitted (a
    /// scene with moved lights keeps both; the moved soup lives only for
    /// the refit).
    pub fn run(&mut self, geo: &RawGeometry, moved: Vec<(u32, [Vec3; 3])>, counters: &mut BuildCounters) -> Arc<Bvh> {
        if let Some(c) = &self.last {
            if c.geometry_id == geo.id && c.moved == moved {
                return c.bvh.clone();
            }
        }
        let raw = self.raw(geo, counters);
        let bvh = if moved.is_empty() {
            raw
        } else {
            let mut tris = geo.tris.clone();
            for (i, v) in &moved {
                tris[*i as usize] = *v;
            }
            counters.bvh_refits += 1;
            Arc::new(raw.refit(&tris))
        };
        self.last = Some(CachedBvh { geometry_id: geo.id, moved, bvh: bvh.clone() });
        bvh
    }
}
