//! Triangles, bounding boxes and the BVH over them.
//!
//! The BVH knows nothing about materials: it answers closest-hit and
//! any-hit queries with a primitive index and barycentrics, and holds the
//! only copy of the scene's vertex positions ([`Bvh::triangle`]). The
//! scene owns everything else about a triangle.
//!
//! | type | what | used by |
//! |---|---|---|
//! | [`Bvh`] | the wide SIMD tree ([`wide::WideBvhN`] with 8-wide nodes and 4-triangle leaf groups) | the scene, every integrator |
//! | [`BinaryBvh`] | the previous binary tree, unchanged | benches and tests that compare against it |
//! | [`Aabb`], [`intersect_triangle`] | boxes and the watertight triangle test both trees share | |

mod aabb;
pub mod binary;
mod triangle;
pub mod wide;

pub use aabb::Aabb;
pub use binary::Bvh as BinaryBvh;
pub use triangle::{barycentric_point, intersect_triangle, intersect_triangle_a, RayPrecomp, TriHit};
pub use wide::{Hit, Isa, WideBvh as Bvh, WideBvhN, WideStats as BvhStats};
