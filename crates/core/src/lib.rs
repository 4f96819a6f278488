//! caustic-core: what every other layer builds on, and what plugins see.
//!
//! Maths and sampling ([`math`]), triangles and the BVH ([`geometry`]), the
//! built scene the integrators trace against ([`scene`]), the film and the
//! render loop, and the four kinds of named objects with their traits and
//! built-ins: BxDFs ([`bxdf`]), lights ([`light`]), textures ([`texture`])
//! and integrators ([`integrator`]), registered by name in [`registry`],
//! and the samplers they draw from ([`sampler`]).
//!
//! Nothing here reads files or knows a scene format: that is the scene
//! layer's job (`caustic-scene`), which builds a [`scene::Scene`] through
//! the registries.

pub mod bxdf;
pub mod camera;
pub mod context;
pub mod error;
pub mod film;
pub mod geometry;
pub mod guard;
pub mod integrator;
pub mod light;
pub mod light_sampler;
pub mod math;
pub mod medium;
pub mod registries;
pub mod registry;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod shading;
pub mod texture;

pub use error::{Error, ErrorKind, Result};
