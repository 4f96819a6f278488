//! caustic-scene: everything between a scene file and a built
//! [`Scene`](caustic_core::scene::Scene).
//!
//! | module | what |
//! |---|---|
//! | [`desc`] | `SceneDesc`, the plain data every format is read into |
//! | [`xml`], [`ron`], [`include`] | the readers (course XML, native XML tags, RON) and includes |
//! | [`mitsuba`] | Mitsuba 0.5 and 3 scenes, unchanged, with their `.serialized` meshes |
//! | [`obj`], [`mtl`] | Wavefront OBJ through tobj, and the MTL rules |
//! | [`images`] | image textures from files, decoded once and cached |
//! | [`image_io`] | PNG, EXR and PFM in and out, tone mapping |
//! | [`limits`] | hard limits on file sizes, nesting and triangle counts |
//! | [`build`] | SceneDesc -> Scene through the registries, in stages that keep what did not change |
//! | [`reload`], [`live`] | file watching, the reload diff, and the live render session |

pub mod build;
pub mod desc;
pub mod image_io;
pub mod images;
pub mod include;
pub mod limits;
pub mod live;
pub mod mitsuba;
pub mod mtl;
pub mod obj;
pub mod partial;
pub mod reload;
pub mod ron;
pub mod stamp;
pub mod volume;
pub mod xml;

pub use build::{
    build_integrator, build_sampler, build_scene, build_scene_with, check_media, load_scene, read_desc, read_desc_with,
    BuildCounters, ReadOptions, SceneCache,
};
pub use caustic_core::scene::{Prim, Scene, SceneStats, SurfaceHit, NONE};
pub use desc::SceneDesc;
pub use stamp::Stamp;
