//! `SceneDesc`: the plain-data description every scene format produces
//! (RON and XML). Nothing downstream knows which format a description came
//! from. Heavy resources (meshes, textures) are named here by path, not
//! loaded, so re-reading a scene file never re-reads its meshes by itself.
//!
//! Paths in a description are resolved against the folder of the file that
//! wrote them by the readers, so a description is self-contained.

use caustic_core::camera::{CameraParams, CameraPose, PixelFilter};
use caustic_core::error::Origin;
use caustic_core::math::Rgb;
use caustic_core::registry::Params;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default)]
    pub render: RenderDesc,
    /// The integrator by registry name; `path` when absent.
    #[serde(default)]
    pub integrator: Option<NamedDesc>,
    #[serde(default)]
    pub textures: Vec<ItemDesc>,
    #[serde(default)]
    pub materials: Vec<ItemDesc>,
    /// Participating media by name (`medium` registry); shapes and the
    /// camera name them.
    #[serde(default)]
    pub media: Vec<ItemDesc>,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// Other scene files merged into this one (their items first). Readers
    /// resolve and merge includes; after reading this lists what was
    /// included, for watching.
    #[serde(default)]
    pub include: Vec<PathBuf>,
}

impl SceneDesc {
    /// The integrator used when the scene and the command line name none:
    /// `volpath` where there are participating media, else `path`.
    pub fn default_integrator(&self) -> &'static str {
        if self.uses_media() {
            "volpath"
        } else {
            "path"
        }
    }

    /// Whether anything is in a participating medium: a shape names one on
    /// a side, the camera sits in one, or a `subsurface` material makes one.
    pub fn uses_media(&self) -> bool {
        self.camera.medium.is_some()
            || self.shapes.iter().any(|s| s.medium().is_boundary())
            || self.materials.iter().any(|m| {
                m.kind == "subsurface"
                    || (m.kind == "principled"
                        && m.params.get("subsurface").is_some_and(|v| {
                            !matches!(v, caustic_core::registry::ParamValue::Float(x) if *x == 0.0)
                                && !matches!(v, caustic_core::registry::ParamValue::Int(0))
                        }))
            })
    }
}

/// Perspective camera. `fovy` is the full vertical field of view in
/// degrees; the look-at frame is right-handed (right = forward x up). A
/// `matrix` (camera to world, row-major, camera looking down -z with +y up)
/// replaces eye/look_at/up. `aperture` > 0 makes a thin lens of that radius
/// focused at `focus_distance` (default: the look-at distance).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    #[serde(default)]
    pub eye: [f32; 3],
    #[serde(default = "default_look_at")]
    pub look_at: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    #[serde(default)]
    pub matrix: Option<[[f32; 4]; 4]>,
    pub fovy: f32,
    pub width: u32,
    pub height: u32,
    #[serde(default)]
    pub aperture: f32,
    #[serde(default)]
    pub focus_distance: Option<f32>,
    /// The pixel filter: `Box` (default), `Tent(radius: 1)`,
    /// `Gaussian(stddev: 0.5)`.
    #[serde(default)]
    pub filter: PixelFilter,
    /// The medium the camera sits in (a name in `media`); none: vacuum.
    #[serde(default)]
    pub medium: Option<String>,
}

impl CameraDesc {
    /// The camera's parameters for `Camera::new` (the film size apart).
    pub fn params(&self) -> CameraParams {
        let pose = match self.matrix {
            Some(m) => CameraPose::Matrix(m),
            None => CameraPose::LookAt { eye: self.eye.into(), look_at: self.look_at.into(), up: self.up.into() },
        };
        CameraParams {
            pose,
            fovy: self.fovy,
            aperture: self.aperture,
            focus_distance: self.focus_distance,
            filter: self.filter,
        }
    }
}

fn default_look_at() -> [f32; 3] {
    [0.0, 0.0, -1.0]
}
fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

/// Render settings a scene may carry; the command line overrides them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    #[serde(default)]
    pub spp: Option<u32>,
    #[serde(default)]
    pub max_depth: Option<u32>,
    #[serde(default)]
    pub seed: Option<u64>,
    /// Stop after this many seconds (whole passes), whatever spp says.
    #[serde(default)]
    pub max_time: Option<f32>,
    /// The sampler by registry name; `sobol` when absent.
    #[serde(default)]
    pub sampler: Option<NamedDesc>,
    /// Next-event estimation's light sampler by registry name; `bvh`
    /// when absent.
    #[serde(default)]
    pub light_sampler: Option<NamedDesc>,
}

/// A registry type name with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedDesc {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub params: Params,
    #[serde(skip)]
    pub origin: Origin,
}

/// A named texture or material: `name` is how the scene refers to it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ItemDesc {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub params: Params,
    #[serde(skip)]
    pub origin: Origin,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TransformOp {
    Translate([f32; 3]),
    /// Degrees about an axis through the origin (right-handed).
    Rotate {
        axis: [f32; 3],
        degrees: f32,
    },
    Scale([f32; 3]),
    /// Row-major 4x4.
    Matrix([[f32; 4]; 4]),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeDesc {
    /// A Wavefront OBJ with its MTL materials. `materials` replaces MTL
    /// materials by name with scene materials (MTL name -> material name).
    Obj {
        path: PathBuf,
        #[serde(default)]
        materials: BTreeMap<String, String>,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
    /// A sphere, tessellated finely with exact normals.
    Sphere {
        center: [f32; 3],
        radius: f32,
        material: String,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
    /// The square [-1, 1]^2 in the z = 0 plane, normal +z, moved by
    /// `transform` (Mitsuba's rectangle).
    Quad {
        material: String,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
    /// The unit disk in the z = 0 plane, normal +z, moved by `transform`
    /// (Mitsuba's disk), tessellated with 128 segments.
    Disk {
        material: String,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
    /// The side of the cylinder of `radius` from `p0` to `p1` (no caps,
    /// normals outward; Mitsuba's cylinder), tessellated with 128
    /// segments and exact normals.
    Cylinder {
        p0: [f32; 3],
        p1: [f32; 3],
        radius: f32,
        material: String,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
    /// A triangle mesh file with one material for all of it, by its
    /// extension: `.serialized` (Mitsuba's; shape `shape_index` of the
    /// file), `.ply` or `.obj` (its MTL ignored). Without normals in the file the
    /// mesh gets smooth vertex normals, unless `face_normals`;
    /// `flip_normals` turns it inside out (Mitsuba's shapes).
    Mesh {
        path: PathBuf,
        material: String,
        #[serde(default)]
        shape_index: u32,
        #[serde(default)]
        face_normals: bool,
        #[serde(default)]
        flip_normals: bool,
        #[serde(default)]
        transform: Vec<TransformOp>,
        #[serde(default)]
        medium: MediumInterfaceDesc,
    },
}

/// The media on the two sides of a shape's surface (names in the scene's
/// `media`; none: vacuum). `exterior` is the side the surface's normal
/// points to (Mitsuba's and pbrt's convention). A shape that names neither
/// is no boundary: a ray crossing it stays in the medium it was in.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MediumInterfaceDesc {
    #[serde(default)]
    pub interior: Option<String>,
    #[serde(default)]
    pub exterior: Option<String>,
}

impl MediumInterfaceDesc {
    /// Whether the shape changes media (it names either side).
    pub fn is_boundary(&self) -> bool {
        self.interior.is_some() || self.exterior.is_some()
    }
}

impl ShapeDesc {
    /// The variant's name, for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            ShapeDesc::Obj { .. } => "obj",
            ShapeDesc::Sphere { .. } => "sphere",
            ShapeDesc::Quad { .. } => "quad",
            ShapeDesc::Disk { .. } => "disk",
            ShapeDesc::Cylinder { .. } => "cylinder",
            ShapeDesc::Mesh { .. } => "mesh",
        }
    }

    /// The shape's medium interface.
    pub fn medium(&self) -> &MediumInterfaceDesc {
        match self {
            ShapeDesc::Obj { medium, .. }
            | ShapeDesc::Sphere { medium, .. }
            | ShapeDesc::Quad { medium, .. }
            | ShapeDesc::Disk { medium, .. }
            | ShapeDesc::Cylinder { medium, .. }
            | ShapeDesc::Mesh { medium, .. } => medium,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightDesc {
    /// Every triangle whose material is `material` (an MTL name, or a scene
    /// material name) emits `radiance` (W sr^-1 m^-2 per channel, linear
    /// RGB) on the side its normal faces, or on both sides when `two_sided`.
    Area {
        material: String,
        radiance: Rgb,
        #[serde(default)]
        two_sided: bool,
        /// Where the light was declared, for messages.
        #[serde(skip)]
        origin: Origin,
    },
    /// A light from the light registry (point, spot, directional,
    /// environment, or a plugin's).
    Named(NamedDesc),
}

/// What one file holds before includes are merged: like `SceneDesc`, but a
/// file that is only included (a material library) may have no camera.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileDesc {
    #[serde(default)]
    pub camera: Option<CameraDesc>,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub integrator: Option<NamedDesc>,
    #[serde(default)]
    pub textures: Vec<ItemDesc>,
    #[serde(default)]
    pub materials: Vec<ItemDesc>,
    #[serde(default)]
    pub media: Vec<ItemDesc>,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub include: Vec<PathBuf>,
}

impl FileDesc {
    /// Merges an included file: its items come first; this file's camera,
    /// render settings and integrator win where both have them.
    pub fn merge_included(&mut self, inc: FileDesc) {
        let take = |mine: &mut Vec<ItemDesc>, theirs: Vec<ItemDesc>| {
            let own = std::mem::take(mine);
            *mine = theirs;
            mine.extend(own);
        };
        take(&mut self.textures, inc.textures);
        take(&mut self.materials, inc.materials);
        take(&mut self.media, inc.media);
        let own = std::mem::take(&mut self.shapes);
        self.shapes = inc.shapes;
        self.shapes.extend(own);
        let own = std::mem::take(&mut self.lights);
        self.lights = inc.lights;
        self.lights.extend(own);
        if self.camera.is_none() {
            self.camera = inc.camera;
        }
        if self.integrator.is_none() {
            self.integrator = inc.integrator;
        }
        let r = &mut self.render;
        r.spp = r.spp.or(inc.render.spp);
        r.max_depth = r.max_depth.or(inc.render.max_depth);
        r.seed = r.seed.or(inc.render.seed);
        r.max_time = r.max_time.or(inc.render.max_time);
        r.sampler = r.sampler.take().or(inc.render.sampler);
        r.light_sampler = r.light_sampler.take().or(inc.render.light_sampler);
        let own = std::mem::take(&mut self.include);
        self.include = inc.include;
        self.include.extend(own);
    }

    pub fn into_scene(self, file: &std::path::Path) -> caustic_core::Result<SceneDesc> {
        let camera = self.camera.ok_or_else(|| {
            caustic_core::Error::at(
                caustic_core::error::Location::file(file),
                "no camera: a scene needs one (in this file or an included one)",
            )
        })?;
        Ok(SceneDesc {
            camera,
            render: self.render,
            integrator: self.integrator,
            textures: self.textures,
            materials: self.materials,
            media: self.media,
            shapes: self.shapes,
            lights: self.lights,
            include: self.include,
        })
    }
}
