//! caustic: a physically based renderer.
//!
//! The library is what the command line, the tests and (later) plugins
//! build against. A scene file is read into a [`scene::SceneDesc`] (plain
//! data), built into a [`scene::Scene`] (meshes, BVH, materials, lights),
//! and rendered pass by pass by an [`integrator::Integrator`] into a
//! [`film::Film`].

pub mod bench;
pub mod bxdf;
pub mod camera;
pub mod error;
pub mod film;
pub mod geometry;
pub mod image_io;
pub mod integrator;
pub mod light;
pub mod live;
pub mod math;
pub mod plugin;
pub mod registry;
pub mod reload;
pub mod render;
pub mod scene;
pub mod stress;
pub mod texture;
#[cfg(feature = "viewer")]
pub mod viewer;

pub use error::{Error, Result};
