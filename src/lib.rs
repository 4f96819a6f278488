//! caustic: a physically based renderer.
//!
//! This package is the `caustic` binary (the command line and the viewer)
//! and a facade over the workspace's layers, so that tests, benches and
//! examples name everything through one crate:
//!
//! | layer | crate | here as |
//! |---|---|---|
//! | core: maths, geometry, film, BxDFs, lights, textures, integrators, registries | `caustic-core` | [`bxdf`], [`light`], [`math`], ... |
//! | the plugin ABI and loader | `caustic-plugin` | [`plugin`] |
//! | scene formats, the build and its cache, reload, the live session | `caustic-scene` | [`scene`], [`reload`], [`live`], [`image_io`] |
//! | measuring: compare, bench, stress | `caustic-bench` | [`bench`], [`stress`] |
//!
//! A scene file is read into a [`scene::SceneDesc`] (plain data), built
//! into a [`scene::Scene`] (meshes, BVH, materials, lights), and rendered
//! pass by pass by an [`integrator::Integrator`] into a [`film::Film`].

pub use caustic_bench as bench;
pub use caustic_bench::stress;
pub use caustic_core::{
    bxdf, camera, context, error, film, geometry, guard, integrator, light, light_sampler, math, medium, registries,
    registry, render, sampler, shading, texture, Error, ErrorKind, Result,
};
pub use caustic_plugin as plugin;
pub use caustic_plugin::export_plugin;
pub use caustic_scene as scene;
pub use caustic_scene::{image_io, live, reload};
#[cfg(feature = "viewer")]
pub mod viewer;
