//! `SceneDesc`: the plain-data description every scene format produces.
//! Nothing downstream knows which file format a description came from.
//! Heavy resources (meshes, textures) are named here by path, not loaded:
//! re-reading a scene file never re-reads its meshes by itself.

use crate::error::Location;
use crate::math::Rgb;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

/// Perspective pinhole camera. `fovy` is the full vertical field of view in
/// degrees; the look-at frame is right-handed (right = forward x up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraDesc {
    pub eye: [f32; 3],
    pub look_at: [f32; 3],
    pub up: [f32; 3],
    pub fovy: f32,
    pub width: u32,
    pub height: u32,
}

/// Render settings a scene may carry; the command line overrides them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RenderDesc {
    pub spp: Option<u32>,
    pub max_depth: Option<u32>,
    pub seed: Option<u64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeDesc {
    /// A Wavefront OBJ with its MTL materials; `path` is absolute or relative
    /// to the scene file's folder (already resolved by the reader).
    Obj { path: PathBuf },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightDesc {
    /// Every triangle whose MTL material is `material` emits `radiance`
    /// (W sr^-1 m^-2 per channel, linear RGB) on the side its normal faces,
    /// or on both sides when `two_sided`.
    Area {
        material: String,
        radiance: Rgb,
        #[serde(default)]
        two_sided: bool,
        /// Where the light was declared, for messages.
        #[serde(skip)]
        origin: Option<Location>,
    },
}
