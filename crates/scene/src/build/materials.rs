//! The material stage: scene materials and every OBJ's MTL materials,
//! made through the registries, and which material each geometry slot
//! uses; kept while the descriptions, the MTL libraries and the image files
//! are unchanged.
//!
//! Material names: a scene material (RON `materials`, XML `<material>`)
//! replaces the MTL material of the same name in every OBJ, and an OBJ's
//! `materials` map (XML `<override mtl= material=>`) points MTL names at
//! scene materials for that OBJ only.

use super::counters::BuildCounters;
use super::geometry::RawGeometry;
use super::objs::ObjStage;
use crate::desc::{ItemDesc, SceneDesc, ShapeDesc};
use crate::images::TextureCache;
use crate::mtl;
use crate::obj::MtlLib;
use crate::stamp::Stamp;
use caustic_core::bxdf::{DiffuseMaterial, Material};
use caustic_core::context::BuildContext;
use caustic_core::error::{suggest, Error, ErrorKind, Location, Result};
use caustic_core::math::Rgb;
use caustic_core::registries::Registries;
use caustic_core::registry::{ParamValue, Params};
use caustic_core::scene::NONE;
use caustic_core::shading::{self, FrameRule, Perturbation};
use caustic_core::texture::{TexParam, TextureContext};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What the materials depend on besides the files behind `lib_id`s and
/// textures (checked by stamp).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MaterialKey {
    pub textures: Vec<ItemDesc>,
    pub materials: Vec<ItemDesc>,
    pub shapes: Vec<ShapeMaterials>,
    pub geometry_id: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ShapeMaterials {
    Obj { lib_id: u64, overrides: BTreeMap<String, String> },
    Named(String),
}

pub(crate) struct BuiltMaterials {
    pub list: Vec<Material>,
    /// How each material makes its shading frame, as `list`.
    pub frames: Vec<FrameRule>,
    pub names: Vec<String>,
    /// Slot -> material.
    pub slot_material: Vec<u32>,
    /// MTL `Ke`: materials that emit by themselves.
    pub mtl_emission: Vec<(u32, Rgb)>,
    /// Named textures, for the lights' factories.
    pub textures: BTreeMap<String, TexParam>,
    /// Image files read, with their stamps then.
    pub files: Vec<(PathBuf, Option<Stamp>)>,
    pub warnings: Vec<String>,
}

#[derive(Default)]
pub(crate) struct MaterialStage {
    last: Option<(MaterialKey, Arc<BuiltMaterials>)>,
}

impl MaterialStage {
    /// Scene and MTL materials, and which material each slot uses.
    // Each input is named, so what the stage's cache key covers is visible.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        desc: &SceneDesc,
        registries: &Registries,
        geo: &RawGeometry,
        objs: &ObjStage,
        cache: &TextureCache,
        counters: &mut BuildCounters,
        fresh_warnings: &mut Vec<String>,
    ) -> Result<Arc<BuiltMaterials>> {
        let key = MaterialKey {
            textures: desc.textures.clone(),
            materials: desc.materials.clone(),
            shapes: desc
                .shapes
                .iter()
                .map(|s| match s {
                    ShapeDesc::Obj { path, materials, .. } => {
                        ShapeMaterials::Obj { lib_id: objs.objs[path].lib_id, overrides: materials.clone() }
                    }
                    ShapeDesc::Sphere { material, .. }
                    | ShapeDesc::Quad { material, .. }
                    | ShapeDesc::Disk { material, .. }
                    | ShapeDesc::Cylinder { material, .. }
                    | ShapeDesc::Mesh { material, .. } => ShapeMaterials::Named(material.clone()),
                })
                .collect(),
            geometry_id: geo.id,
        };
        if let Some((k, m)) = &self.last {
            if *k == key && m.files.iter().all(|(p, s)| Stamp::still(s, p)) {
                return Ok(m.clone());
            }
        }
        cache.take_used();
        let mut warnings = Vec::new();
        // Readers make texture file names absolute, so one context serves
        // all; its cache loads each image once, for MTL maps too.
        let tctx = TextureContext { base_dir: PathBuf::new(), images: Arc::new(cache.clone()) };
        let textures = build_textures(&desc.textures, registries, &tctx)?;
        let ctx = BuildContext::new(textures);
        let mut mats =
            Materials { list: Vec::new(), frames: Vec::new(), names: Vec::new(), scene_defined: HashMap::new() };
        for m in &desc.materials {
            let at = m.origin.location();
            let mut params = m.params.clone();
            let frame = shading::take_frame_params(&mut params);
            let made = registries
                .bxdfs
                .create(&m.kind, &params, &ctx, &at)
                .map_err(|e| e.context(format!("material '{}'", m.name)))?;
            let perturbation =
                shading::perturbation(&frame, &ctx, &at).map_err(|e| e.context(format!("material '{}'", m.name)))?;
            let rule = FrameRule::new(perturbation, made.anisotropic());
            warnings.extend(
                ctx.take_warnings().into_iter().map(|w| format!("{}material '{}': {w}", m.origin.prefix(), m.name)),
            );
            let id = mats.add(&m.name, made, rule);
            mats.scene_defined.insert(m.name.clone(), id);
        }
        let mut slot_material = vec![NONE; geo.slot_used.len()];
        let mut mtl_emission: Vec<(u32, Rgb)> = Vec::new();
        let mut default_material: Option<u32> = None;
        for (si, shape) in desc.shapes.iter().enumerate() {
            let base = geo.shape_slots[si] as usize;
            match shape {
                ShapeDesc::Obj { path, materials: overrides, .. } => {
                    let obj = &objs.objs[path];
                    let lib = &obj.lib;
                    if let Some(e) = &lib.error {
                        warnings.push(format!(
                            "{}: cannot read its MTL ({e}); every triangle is grey diffuse",
                            path.display()
                        ));
                    }
                    for mtl_name in overrides.keys() {
                        if !lib.materials.iter().any(|m| &m.name == mtl_name) {
                            warnings.push(format!(
                                "{}: override of MTL material '{mtl_name}', which it does not define{}",
                                path.display(),
                                suggest(mtl_name, lib.materials.iter().map(|m| m.name.as_str()))
                            ));
                        }
                    }
                    for (k, m) in lib.materials.iter().enumerate() {
                        slot_material[base + k] = if let Some(target) = overrides.get(&m.name) {
                            mats.scene_material(target, &format!("{}: override of '{}'", path.display(), m.name))?
                        } else if let Some(&id) = mats.scene_defined.get(&m.name) {
                            id
                        } else {
                            let (material, rule, emission) =
                                mtl_material(m, lib, registries, &ctx, &tctx, path, &mut warnings)?;
                            let id = mats.add(&m.name, material, rule);
                            if let Some(e) = emission {
                                mtl_emission.push((id, e));
                            }
                            id
                        };
                    }
                    let none_slot = base + obj.mesh.material_names.len();
                    if geo.slot_used[none_slot] {
                        let grey =
                            || Material::Diffuse(DiffuseMaterial { reflectance: TexParam::constant(Rgb::splat(0.5)) });
                        slot_material[none_slot] = *default_material
                            .get_or_insert_with(|| mats.add("(default)", grey(), FrameRule::default()));
                    }
                }
                ShapeDesc::Sphere { material, .. } => slot_material[base] = mats.scene_material(material, "sphere")?,
                ShapeDesc::Quad { material, .. } => slot_material[base] = mats.scene_material(material, "quad")?,
                ShapeDesc::Disk { material, .. } => slot_material[base] = mats.scene_material(material, "disk")?,
                ShapeDesc::Cylinder { material, .. } => {
                    slot_material[base] = mats.scene_material(material, "cylinder")?
                }
                ShapeDesc::Mesh { material, path, .. } => {
                    slot_material[base] = mats.scene_material(material, &format!("mesh {}", path.display()))?
                }
            }
        }
        counters.material_builds += 1;
        fresh_warnings.extend(warnings.iter().cloned());
        let built = Arc::new(BuiltMaterials {
            list: mats.list,
            frames: mats.frames,
            names: mats.names,
            slot_material,
            mtl_emission,
            textures: ctx.textures,
            files: cache.take_used(),
            warnings,
        });
        self.last = Some((key, built.clone()));
        Ok(built)
    }
}

/// Scene materials by name, growing as MTL materials are added.
struct Materials {
    list: Vec<Material>,
    frames: Vec<FrameRule>,
    names: Vec<String>,
    /// From scene `materials`: replace MTL materials of the same name.
    scene_defined: HashMap<String, u32>,
}

impl Materials {
    fn add(&mut self, name: &str, m: Material, frame: FrameRule) -> u32 {
        self.list.push(m);
        self.frames.push(frame);
        self.names.push(name.to_string());
        (self.list.len() - 1) as u32
    }

    fn scene_material(&self, name: &str, what: &str) -> Result<u32> {
        self.scene_defined.get(name).copied().ok_or_else(|| {
            let msg = format!(
                "{what} names material '{name}', which the scene does not define{}",
                suggest(name, self.scene_defined.keys().map(String::as_str))
            );
            Error::new(ErrorKind::UnknownName, msg)
        })
    }
}

/// An MTL material through the registries, with its frame rule (normal
/// maps) and its emission (`Ke`).
fn mtl_material(
    m: &tobj::Material,
    lib: &MtlLib,
    registries: &Registries,
    scene: &BuildContext,
    tctx: &TextureContext,
    obj: &Path,
    warnings: &mut Vec<String>,
) -> Result<(Material, FrameRule, Option<Rgb>)> {
    let at = Location::file(obj);
    let mut image = |file: &Path, scale: Rgb, raw: bool| {
        let p = Params::new()
            .with("filename", ParamValue::String(file.to_string_lossy().into_owned()))
            .with("scale", ParamValue::Rgb(scale.0))
            .with("raw", ParamValue::Bool(raw));
        registries.textures.create("image", &p, tctx, &at)
    };
    let c = mtl::convert(m, lib, &mut image, warnings)?;
    let mut ctx = scene.clone();
    ctx.textures.extend(c.textures);
    let made = registries
        .bxdfs
        .create(c.kind, &c.params, &ctx, &at)
        .map_err(|e| e.context(format!("MTL material '{}'", m.name)))?;
    warnings.extend(ctx.take_warnings().into_iter().map(|w| format!("material '{}': {w}", m.name)));
    let rule = FrameRule::new(c.perturbation.unwrap_or(Perturbation::None), made.anisotropic());
    Ok((made, rule, c.emission))
}

fn build_textures(
    items: &[ItemDesc],
    registries: &Registries,
    tctx: &TextureContext,
) -> Result<BTreeMap<String, TexParam>> {
    let mut out = BTreeMap::new();
    for t in items {
        let tex = registries
            .textures
            .create(&t.kind, &t.params, tctx, &t.origin.location())
            .map_err(|e| e.context(format!("texture '{}'", t.name)))?;
        if out.insert(t.name.clone(), tex).is_some() {
            let e = Error::new(ErrorKind::Duplicate, format!("texture '{}' is defined twice", t.name));
            return Err(e.or_at(t.origin.location()));
        }
    }
    Ok(out)
}
