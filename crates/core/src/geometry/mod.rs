//! Triangles, bounding boxes and the BVH over them.
//!
//! The BVH knows nothing about materials: it stores positions in leaf order
//! and answers closest-hit and any-hit queries with a primitive index and
//! barycentrics. The scene owns everything else about a triangle.

mod aabb;
mod bvh;
mod triangle;
/// The wide SIMD BVH that is to replace [`Bvh`] (see its module doc).
pub mod wide;

pub use aabb::Aabb;
pub use bvh::{Bvh, BvhStats, Hit};
pub use triangle::{intersect_triangle, RayPrecomp, TriHit};
