//! Inputs of the ray-kernel benchmark (`cargo bench --bench rays`) and of
//! the BVH tests: meshes and three deterministic ray sets, plus the brute
//! force answer a tree must equal.
//!
//! | module | what |
//! |---|---|
//! | [`mesh`] | an OBJ's triangles as the renderer loads them; the displaced-sphere generator |
//! | [`sets`] | the three ray sets (primary, incoherent, any-hit), deterministic for a given mesh |
//! | [`brute_closest`] | the closest hit by testing every triangle |

pub mod mesh;
pub mod sets;

use caustic_core::geometry::{intersect_triangle, RayPrecomp};
use caustic_core::math::{Ray, Vec3};

/// Closest (triangle index, t) with t in (0, ray.t_max), by testing every
/// triangle in order and narrowing t_max as it goes. Between coincident
/// triangles whose t differ by an ulp the order decides, as it does in a
/// tree (see `geometry::wide`'s notes on exactness).
pub fn brute_closest(tris: &[[Vec3; 3]], ray: &Ray) -> Option<(u32, f32)> {
    let pre = RayPrecomp::new(ray.o, ray.d);
    let mut best: Option<(u32, f32)> = None;
    for (i, t) in tris.iter().enumerate() {
        if let Some(h) = intersect_triangle(&pre, t, best.map_or(ray.t_max, |b| b.1)) {
            best = Some((i as u32, h.t));
        }
    }
    best
}
