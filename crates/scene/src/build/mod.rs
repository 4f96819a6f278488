//! SceneDesc -> Scene: resolves every name through the registries, loads
//! meshes and textures, makes area lights of the triangles the lights name,
//! builds the BVH.
//!
//! A [`SceneCache`] runs the build in stages and keeps what each made for
//! the next build (hot reload), reusing a stage when its inputs are
//! unchanged (files by stamp): a camera edit rebuilds nothing heavy, a
//! material or light edit keeps the meshes and the BVH, and an edit to one
//! OBJ re-reads that OBJ only. The counters say what was redone; tests
//! assert on them rather than on timings.
//!
//! | stage | file | kept by |
//! |---|---|---|
//! | OBJ and MTL files | [`objs`] | file stamps |
//! | world-space geometry | [`geometry`] | the shapes and their meshes |
//! | materials and textures | [`materials`] | descriptions, MTL libraries, image stamps |
//! | lights | [`lights`] | (every build) |
//! | BVH | [`bvh`] | the geometry and the lights' moves (refit when only those moved) |

mod bvh;
mod counters;
mod geometry;
mod lights;
mod materials;
mod media;
mod objs;
mod shapes;

pub use counters::BuildCounters;

use crate::desc::{FileDesc, SceneDesc};
use crate::images::TextureCache;
pub use crate::include::ReadOptions;
use crate::stamp::Stamp;
use caustic_core::camera::Camera;
use caustic_core::context::BuildContext;
use caustic_core::error::{Location, Result};
use caustic_core::integrator::{Integrator, IntegratorContext};
use caustic_core::light::{Light, SceneSphere};
use caustic_core::light_sampler::{LightSampler, LightSamplerKind, PowerLightSampler};
use caustic_core::math::Vec3;
use caustic_core::registries::Registries;
use caustic_core::registry::Params;
use caustic_core::sampler::{self, Sampler};
use caustic_core::scene::{Prim, Scene, SceneStats, NONE};
use std::path::{Path, PathBuf};

/// Reads a scene file (.xml or .ron) with its includes merged.
pub fn read_desc(path: &Path) -> Result<SceneDesc> {
    read_desc_with(path, &ReadOptions::default())
}

/// Reads a scene file with `options`.
pub fn read_desc_with(path: &Path, options: &ReadOptions) -> Result<SceneDesc> {
    let file: FileDesc = crate::include::read_file_with(path, &mut Vec::new(), options)?;
    file.into_scene(path)
}

/// Reads and builds a scene with the built-in registries; returns it with
/// the warnings met on the way (also logged).
pub fn load_scene(path: &Path) -> Result<(Scene, Vec<String>)> {
    build_scene(&read_desc(path)?)
}

/// Builds with the built-in registries.
pub fn build_scene(desc: &SceneDesc) -> Result<(Scene, Vec<String>)> {
    build_scene_with(desc, &Registries::with_builtins())
}

/// Builds through a fresh cache.
pub fn build_scene_with(desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
    SceneCache::new().build(desc, registries)
}

/// The light sampler kind a description names; `None` when it names
/// none (the scene's light count decides: [`LightSamplerKind::default_for`]).
pub fn light_sampler_kind(desc: &SceneDesc, registries: &Registries) -> Result<Option<LightSamplerKind>> {
    desc.render
        .light_sampler
        .as_ref()
        .map(|s| registries.light_samplers.create(&s.kind, &s.params, &(), &s.origin.location()))
        .transpose()
}

/// The sampler a description names (`sobol` when it names none); its
/// seed is the render's, set per pass.
pub fn build_sampler(desc: &SceneDesc, registries: &Registries) -> Result<Sampler> {
    match &desc.render.sampler {
        Some(s) => registries.samplers.create(&s.kind, &s.params, &(), &s.origin.location()),
        None => registries.samplers.create(sampler::DEFAULT, &Params::new(), &(), &Location::default()),
    }
}

/// The integrator a description names (when it names none: `volpath` if
/// the scene has participating media, else `path`), with the scene's
/// max_depth as its default. An integrator that does not render media is
/// refused a scene that has them (it would render them as vacuum).
pub fn build_integrator(desc: &SceneDesc, registries: &Registries) -> Result<Box<dyn Integrator>> {
    let ctx = IntegratorContext { max_depth: desc.render.max_depth };
    let integrator = match &desc.integrator {
        Some(i) => registries.integrators.create(&i.kind, &i.params, &ctx, &i.origin.location())?,
        None => registries.integrators.create(desc.default_integrator(), &Params::new(), &ctx, &Location::default())?,
    };
    check_media(desc, integrator.as_ref())?;
    Ok(integrator)
}

/// Refuses an integrator that does not render participating media for a
/// scene that has them.
pub fn check_media(desc: &SceneDesc, integrator: &dyn Integrator) -> Result<()> {
    if !desc.uses_media() || integrator.handles_media() {
        return Ok(());
    }
    let name = desc.integrator.as_ref().map_or(desc.default_integrator(), |i| i.kind.as_str());
    let loc = desc.integrator.as_ref().map(|i| i.origin.location()).unwrap_or_default();
    Err(caustic_core::Error::new(
        caustic_core::ErrorKind::BadValue,
        format!(
            "integrator '{name}' does not render participating media, and the scene has them (shapes or the camera \
             name a medium): use volpath (--integrator volpath)"
        ),
    )
    .or_at(loc))
}

/// Identifiers of what a stage made, so later stages can tell when an
/// input was remade.
#[derive(Default)]
pub(crate) struct Ids(u64);

impl Ids {
    pub fn fresh(&mut self) -> u64 {
        self.0 += 1;
        self.0
    }
}

/// Everything one scene build leaves for the next. `Default` is empty: the
/// first build does all the work.
#[derive(Default)]
pub struct SceneCache {
    objs: objs::ObjStage,
    textures: TextureCache,
    geometry: geometry::GeometryStage,
    materials: materials::MaterialStage,
    bvh: bvh::BvhStage,
    counters: BuildCounters,
    ids: Ids,
    /// Files the last good build read besides the scene file and
    /// includes, with their stamps from before they were read.
    files: Vec<(PathBuf, Option<Stamp>)>,
    /// Files a failed build after it tried to read.
    failed_files: Vec<PathBuf>,
    /// Volume grids the last build tried to read when its media failed.
    failed_volumes: Vec<PathBuf>,
    /// Density grids, kept by file stamp.
    volumes: std::sync::Arc<crate::volume::VolumeFiles>,
}

impl SceneCache {
    pub fn new() -> SceneCache {
        SceneCache::default()
    }

    pub fn counters(&self) -> BuildCounters {
        BuildCounters { texture_reads: self.textures.loads(), volume_reads: self.volumes.reads(), ..self.counters }
    }

    /// The OBJ, MTL and image files to watch: those the last good build
    /// read, and those a failed build after it tried to (the scene file
    /// and its includes are in the description).
    pub fn files(&self) -> Vec<PathBuf> {
        self.files.iter().map(|(p, _)| p.clone()).chain(self.failed_files.iter().cloned()).collect()
    }

    /// The files the last good build read, with their stamps from before
    /// they were read: a save during a build counts as a change later.
    pub fn file_stamps(&self) -> &[(PathBuf, Option<Stamp>)] {
        &self.files
    }

    /// Builds `desc`, reusing what the previous builds through this cache
    /// made where its inputs are unchanged (files by stamp). Returns the
    /// scene with every warning that applies to it; only warnings of the
    /// stages that ran are logged. On an error the cache stays valid.
    pub fn build(&mut self, desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
        let r = self.try_build(desc, registries);
        if r.is_err() {
            // Files that failed to load (absent, or saved half-written) are
            // watched too, so that fixing them is seen.
            self.failed_files = self
                .objs
                .tried(desc)
                .chain(self.textures.take_used().into_iter().map(|(p, _)| p))
                .chain(std::mem::take(&mut self.failed_volumes))
                .collect();
        }
        r
    }

    fn try_build(&mut self, desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
        let sampler = build_sampler(desc, registries)?;
        let light_sampler_kind = light_sampler_kind(desc, registries)?;
        let mut fresh_warnings = Vec::new();
        self.objs.read(desc, &mut self.ids, &mut self.counters)?;
        let geo = self.geometry.run(desc, &self.objs, &mut self.ids, &mut self.counters, &mut fresh_warnings)?;
        let mats = self.materials.run(
            desc,
            registries,
            &geo,
            &self.objs,
            &self.textures,
            &mut self.counters,
            &mut fresh_warnings,
        )?;

        let media = media::build(desc, registries, &geo, &self.volumes);
        let volume_files = self.volumes.take();
        if media.is_err() {
            self.failed_volumes = volume_files.iter().map(|(p, _)| p.clone()).collect();
        }
        let mut media = media?;
        media.add_subsurface(&mats.list, &mats.names);
        let mut warnings: Vec<String> = geo.warnings.iter().chain(&mats.warnings).cloned().collect();
        let mut light_warnings = Vec::new();
        // A hit on a material that reads no texture skips the UV
        // interpolation (the material ignores the coordinate).
        let reads_uv: Vec<bool> =
            mats.list.iter().zip(&mats.frames).map(|(m, f)| m.uses_uv() || !f.is_plain()).collect();
        let mut prims: Vec<Prim> = (0..geo.tris.len())
            .map(|i| {
                let material = mats.slot_material[geo.prim_slot[i] as usize];
                let uvs = if reads_uv.get(material as usize).copied().unwrap_or(true) { geo.prim_uvs[i] } else { NONE };
                let interface = media.of_slot(&geo, geo.prim_slot[i], material);
                Prim { material, light: NONE, normals: geo.prim_normals[i], uvs, interface }
            })
            .collect();
        let raw_bvh = self.bvh.raw(&geo, &mut self.counters);
        let (mut lights, moved, named) =
            lights::area_lights(desc, &mats, &geo, &raw_bvh, &mut prims, &mut light_warnings)?;
        drop(raw_bvh);
        let emissive_triangles = lights.len();
        let ctx = BuildContext::new(mats.textures.clone());
        let first_named = lights.len();
        let infinite_lights = lights::named_lights(&named, registries, &ctx, &mut lights)?;
        // Named lights are made in world space; the scene is in render space.
        for l in &mut lights[first_named..] {
            l.translate(-geo.origin);
        }
        light_warnings.extend(ctx.take_warnings());
        // Lights' textures are not a material-stage input.
        self.textures.take_used();
        let bvh = self.bvh.run(&geo, moved, &mut self.counters);

        let null_surfaces = prims.iter().any(|p| mats.list.get(p.material as usize).is_some_and(|m| m.is_null()));
        let stats = SceneStats {
            triangles: bvh.len(),
            dropped_degenerate: geo.dropped_degenerate,
            dropped_non_finite: geo.dropped_non_finite,
            emissive_triangles,
        };
        let b = bvh.bounds();
        let sphere = if b.is_empty() {
            SceneSphere { center: Vec3::ZERO, radius: 1.0 }
        } else {
            SceneSphere { center: b.center(), radius: (0.5 * b.diagonal()).max(1e-6) }
        };
        let light_sampler_kind = light_sampler_kind.unwrap_or_else(|| LightSamplerKind::default_for(lights.len()));
        let light_sampler = LightSampler::build(light_sampler_kind, &lights, &sphere);
        let emission_sampler = PowerLightSampler::new(&lights, &sphere);
        let cam = &desc.camera;
        let mut camera = Camera::new(&cam.params(), cam.width, cam.height);
        camera.eye -= geo.origin;
        fresh_warnings.extend(light_warnings.iter().cloned());
        warnings.extend(light_warnings);
        for w in &fresh_warnings {
            log::warn!("{w}");
        }
        // With the stamps they had when they were read.
        self.files = self.objs.files(desc).chain(mats.files.iter().cloned()).chain(volume_files).collect();
        self.failed_files.clear();
        self.counters.scene_builds += 1;
        debug_assert!(lights[..emissive_triangles].iter().all(|l| matches!(l, Light::Area(_))));
        let scene = Scene {
            camera,
            max_depth: desc.render.max_depth.unwrap_or(5),
            spp: desc.render.spp.unwrap_or(64),
            seed: desc.render.seed.unwrap_or(0),
            sampler,
            bvh,
            prims,
            normals: geo.normals.clone(),
            uvs: geo.uvs.clone(),
            materials: mats.list.clone(),
            material_names: mats.names.clone(),
            frame_rules: mats.frames.clone(),
            lights,
            light_sampler,
            emission_sampler,
            infinite_lights,
            sphere,
            media: media.list,
            medium_names: media.names,
            interfaces: media.interfaces,
            camera_medium: media.camera,
            null_surfaces,
            stats,
            origin: geo.origin,
        };
        Ok((scene, warnings))
    }
}
