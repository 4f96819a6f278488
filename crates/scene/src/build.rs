//! SceneDesc -> Scene: resolves every name through the registries, loads
//! meshes and textures, makes area lights of the triangles the lights name,
//! builds the BVH.
//!
//! Material names: a scene material (RON `materials`, XML `<material>`)
//! replaces the MTL material of the same name in every OBJ, and an OBJ's
//! `materials` map (XML `<override mtl= material=>`) points MTL names at
//! scene materials for that OBJ only.

use super::cache::{BuiltMaterials, CachedBvh, CachedObj, MaterialKey, RawGeometry, SceneCache, ShapeKey, ShapeMaterials, Stamp};
use super::desc::{FileDesc, ItemDesc, LightDesc, SceneDesc, ShapeDesc, TransformOp};
use super::obj::{load_mtllibs, load_obj, NONE};
use super::{mtl, Prim, Scene, SceneStats};
use caustic_core::bxdf::Material;
use caustic_core::camera::Camera;
use caustic_core::error::{suggest, Error, Location, Result};
use caustic_core::geometry::{Aabb, Bvh};
use caustic_core::integrator::Integrator;
use caustic_core::light::{AreaLight, Light, PowerLightSampler, SceneSphere};
use caustic_core::math::{Rgb, Vec2, Vec3};
use caustic_core::registry::{BuildContext, IntegratorContext, Params, Registries, TextureContext};
use caustic_core::texture::TexParam;
use glam::{Mat3, Mat4};
use std::sync::Arc;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Reads a scene file (.xml or .ron) with its includes merged.
pub fn read_desc(path: &Path) -> Result<SceneDesc> {
    let file: FileDesc = super::include::read_file(path, &mut Vec::new())?;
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

/// The integrator a description names (`path` when it names none), with
/// the scene's max_depth as its default.
pub fn build_integrator(desc: &SceneDesc, registries: &Registries) -> Result<Box<dyn Integrator>> {
    let ctx = IntegratorContext { max_depth: desc.render.max_depth };
    match &desc.integrator {
        Some(i) => registries.integrators.create(&i.kind, &i.params, &ctx, &i.origin.location()),
        None => registries.integrators.create("path", &Params::new(), &ctx, &Location::default()),
    }
}

/// The triangles of all shapes with their attributes, before lights and
/// the BVH.
#[derive(Default)]
struct Geometry {
    tris: Vec<[Vec3; 3]>,
    slots: Vec<u32>,
    prim_normals: Vec<u32>,
    prim_uvs: Vec<u32>,
    normals: Vec<[Vec3; 3]>,
    uvs: Vec<[Vec2; 3]>,
}

impl Geometry {
    fn push(&mut self, v: [Vec3; 3], n: Option<[Vec3; 3]>, uv: Option<[Vec2; 3]>, slot: u32) {
        let normals = n.map_or(NONE, |n| {
            self.normals.push(n);
            (self.normals.len() - 1) as u32
        });
        let uvs = uv.map_or(NONE, |t| {
            self.uvs.push(t);
            (self.uvs.len() - 1) as u32
        });
        self.tris.push(v);
        self.slots.push(slot);
        self.prim_normals.push(normals);
        self.prim_uvs.push(uvs);
    }
}

/// Scene materials by name, growing as MTL materials are added.
struct Materials {
    list: Vec<Material>,
    names: Vec<String>,
    /// From scene `materials`: replace MTL materials of the same name.
    scene_defined: HashMap<String, u32>,
}

impl Materials {
    fn add(&mut self, name: &str, m: Material) -> u32 {
        self.list.push(m);
        self.names.push(name.to_string());
        (self.list.len() - 1) as u32
    }

    fn scene_material(&self, name: &str, what: &str) -> Result<u32> {
        self.scene_defined.get(name).copied().ok_or_else(|| {
            Error::Invalid(format!(
                "{what} names material '{name}', which the scene does not define{}",
                suggest(name, self.scene_defined.keys().map(String::as_str))
            ))
        })
    }
}

pub fn build_scene_with(desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
    SceneCache::new().build(desc, registries)
}

impl SceneCache {
    /// Builds `desc`, reusing what the previous builds through this cache
    /// made where its inputs are unchanged (files by stamp). Returns the
    /// scene with every warning that applies to it; only warnings of the
    /// stages that ran are logged. On an error the cache stays valid.
    pub fn build(&mut self, desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
        let r = self.try_build(desc, registries);
        if r.is_err() {
            // Files that failed to load (absent, or saved half-written) are
            // watched too, so that fixing them is seen.
            self.failed_files = obj_paths(desc)
                .flat_map(|p| std::iter::once(p.clone()).chain(self.objs.get(p).into_iter().flat_map(|c| c.mesh.mtllibs.clone())))
                .chain(self.textures.take_used().into_iter().map(|(p, _)| p))
                .collect();
        }
        r
    }

    fn try_build(&mut self, desc: &SceneDesc, registries: &Registries) -> Result<(Scene, Vec<String>)> {
        let mut fresh_warnings = Vec::new();
        self.read_objs(desc)?;
        let geo = self.geometry_stage(desc, &mut fresh_warnings);
        let mats = self.material_stage(desc, registries, &geo, &mut fresh_warnings)?;

        // Lights, every build: they are cheap, and the BVH depends on
        // which triangles emit (one-sided lights move off their surface).
        let mut warnings: Vec<String> = geo.warnings.iter().chain(&mats.warnings).cloned().collect();
        let mut light_warnings = Vec::new();
        let mut prims: Vec<Prim> = (0..geo.tris.len())
            .map(|i| Prim { material: mats.slot_material[geo.prim_slot[i] as usize], light: NONE, normals: geo.prim_normals[i], uvs: geo.prim_uvs[i] })
            .collect();
        let (mut lights, moved, named) = area_lights(desc, &mats, &geo, &mut prims, &mut light_warnings)?;
        let ctx = BuildContext { textures: mats.textures.clone() };
        let mut environment = None;
        for n in named {
            let l = registries.lights.create(&n.kind, &n.params, &ctx, &n.origin.location()).map_err(|e| prefix(e, &n.origin.prefix(), "light", &n.kind))?;
            if matches!(l, Light::Environment(_)) {
                if environment.is_some() {
                    return Err(Error::Invalid(format!("{}a second environment light: a scene has at most one", n.origin.prefix())));
                }
                environment = Some(lights.len() as u32);
            }
            lights.push(l);
        }
        // Lights' textures are not a material-stage input.
        self.textures.take_used();
        let (tris, bvh) = self.bvh_stage(&geo, moved);

        let stats = SceneStats {
            triangles: tris.len(),
            dropped_degenerate: geo.dropped_degenerate,
            dropped_non_finite: geo.dropped_non_finite,
            emissive_triangles: lights.iter().filter(|l| matches!(l, Light::Area(_))).count(),
        };
        let b = bvh.bounds();
        let sphere = if b.is_empty() {
            SceneSphere { center: Vec3::ZERO, radius: 1.0 }
        } else {
            SceneSphere { center: b.center(), radius: (0.5 * b.diagonal()).max(1e-6) }
        };
        let light_sampler = PowerLightSampler::new(&lights, &sphere);
        let cam = &desc.camera;
        let camera = Camera::new(&cam.params(), cam.width, cam.height);
        fresh_warnings.extend(light_warnings.iter().cloned());
        warnings.extend(light_warnings);
        for w in &fresh_warnings {
            log::warn!("{w}");
        }
        // With the stamps they had when they were read.
        self.files = obj_paths(desc)
            .flat_map(|p| {
                let c = &self.objs[p];
                std::iter::once((p.clone(), c.stamp)).chain(c.mesh.mtllibs.iter().cloned().zip(c.mtl_stamps.iter().copied()))
            })
            .chain(mats.files.iter().cloned())
            .collect();
        self.failed_files.clear();
        self.counters.scene_builds += 1;
        let scene = Scene {
            camera,
            max_depth: desc.render.max_depth.unwrap_or(5),
            spp: desc.render.spp.unwrap_or(64),
            seed: desc.render.seed.unwrap_or(0),
            bvh,
            tris,
            prims,
            normals: geo.normals.clone(),
            uvs: geo.uvs.clone(),
            materials: mats.list.clone(),
            material_names: mats.names.clone(),
            lights,
            light_sampler,
            environment,
            sphere,
            stats,
        };
        Ok((scene, warnings))
    }

    /// Reads the OBJs (and their MTLs) whose files changed since they were
    /// last read; forgets OBJs the description no longer names.
    fn read_objs(&mut self, desc: &SceneDesc) -> Result<()> {
        let paths: Vec<&PathBuf> = obj_paths(desc).collect();
        self.objs.retain(|p, _| paths.contains(&p));
        for path in paths {
            let stamp = Stamp::of(path);
            if let Some(c) = self.objs.get_mut(path) {
                if c.stamp.is_some() && c.stamp == stamp {
                    let now: Vec<Option<Stamp>> = c.mesh.mtllibs.iter().map(|f| Stamp::of(f)).collect();
                    if now == c.mtl_stamps {
                        continue;
                    }
                    // Only the MTL changed: keep the mesh if the material
                    // names (which its faces refer to) are the same.
                    let dir = path.parent().unwrap_or(Path::new(""));
                    let lib = load_mtllibs(&c.mesh.mtllibs, dir);
                    self.counters.mtl_reads += 1;
                    if lib.names() == c.mesh.material_names {
                        self.next_id += 1;
                        c.lib_id = self.next_id;
                        c.mtl_stamps = lib.stamps.clone();
                        c.lib = Arc::new(lib);
                        continue;
                    }
                }
            }
            let (mesh, lib) = load_obj(path)?;
            self.counters.obj_reads += 1;
            let mtl_stamps = lib.stamps.clone();
            let (mesh_id, lib_id) = (self.fresh_id(), self.fresh_id());
            self.objs.insert(path.clone(), CachedObj { stamp, mesh_id, mesh: Arc::new(mesh), mtl_stamps, lib_id, lib: Arc::new(lib) });
        }
        Ok(())
    }

    /// World-space triangles of every shape, with material slots.
    fn geometry_stage(&mut self, desc: &SceneDesc, fresh_warnings: &mut Vec<String>) -> Arc<RawGeometry> {
        let key: Vec<ShapeKey> = desc.shapes.iter().map(|s| ShapeKey::new(s, &self.objs)).collect();
        if let Some((k, g)) = &self.geometry {
            if *k == key {
                return g.clone();
            }
        }
        self.counters.geometry_builds += 1;
        let mut geo = Geometry::default();
        let mut shape_slots = Vec::with_capacity(desc.shapes.len());
        let mut nslots = 0u32;
        let (mut dropped_degenerate, mut dropped_non_finite) = (0, 0);
        for shape in &desc.shapes {
            shape_slots.push(nslots);
            match shape {
                ShapeDesc::Obj { path, transform, .. } => {
                    let mesh = &self.objs[path].mesh;
                    dropped_degenerate += mesh.dropped_degenerate;
                    dropped_non_finite += mesh.dropped_non_finite;
                    let none_slot = mesh.material_names.len() as u32;
                    let xf = Xform::new(transform);
                    for i in 0..mesh.tris.len() {
                        let slot = nslots + if mesh.material_ids[i] == NONE { none_slot } else { mesh.material_ids[i] };
                        let n = (mesh.normal_ids[i] != NONE).then(|| xf.normals(mesh.normals[mesh.normal_ids[i] as usize]));
                        let uv = (mesh.uv_ids[i] != NONE).then(|| mesh.uvs[mesh.uv_ids[i] as usize]);
                        geo.push(xf.points(mesh.tris[i]), n, uv, slot);
                    }
                    nslots += none_slot + 1;
                }
                ShapeDesc::Sphere { center, radius, transform, .. } => {
                    let xf = Xform::new(transform);
                    for (v, n, uv) in tessellate_sphere(Vec3::from(*center), *radius) {
                        geo.push(xf.points(v), Some(xf.normals(n)), Some(uv), nslots);
                    }
                    nslots += 1;
                }
                ShapeDesc::Quad { transform, .. } => {
                    let xf = Xform::new(transform);
                    let p = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)];
                    let t = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
                    let n = xf.normals([Vec3::Z; 3]);
                    geo.push(xf.points([p[0], p[1], p[2]]), Some(n), Some([t[0], t[1], t[2]]), nslots);
                    geo.push(xf.points([p[0], p[2], p[3]]), Some(n), Some([t[0], t[2], t[3]]), nslots);
                    nslots += 1;
                }
            }
        }
        // Transforms can make triangles degenerate (a zero scale).
        let before = geo.tris.len();
        drop_degenerate(&mut geo);
        dropped_degenerate += before - geo.tris.len();
        let mut warnings = Vec::new();
        let dropped = dropped_degenerate + dropped_non_finite;
        if dropped > 0 {
            warnings.push(format!("dropped {dropped} triangles ({dropped_degenerate} of zero area, {dropped_non_finite} with non-finite vertices)"));
        }
        fresh_warnings.extend(warnings.iter().cloned());
        let mut slot_used = vec![false; nslots as usize];
        for &s in &geo.slots {
            slot_used[s as usize] = true;
        }
        let extent = geo.tris.iter().flatten().fold(Aabb::EMPTY, |b, &p| b.grow(p));
        let g = Arc::new(RawGeometry {
            id: self.fresh_id(),
            tris: geo.tris,
            normals: geo.normals.into(),
            uvs: geo.uvs.into(),
            prim_normals: geo.prim_normals,
            prim_uvs: geo.prim_uvs,
            prim_slot: geo.slots,
            shape_slots,
            slot_used,
            extent,
            dropped_degenerate,
            dropped_non_finite,
            warnings,
        });
        self.geometry = Some((key, g.clone()));
        g
    }

    /// Scene and MTL materials, and which material each slot uses.
    fn material_stage(
        &mut self,
        desc: &SceneDesc,
        registries: &Registries,
        geo: &RawGeometry,
        fresh_warnings: &mut Vec<String>,
    ) -> Result<Arc<BuiltMaterials>> {
        let key = MaterialKey {
            textures: desc.textures.clone(),
            materials: desc.materials.clone(),
            shapes: desc
                .shapes
                .iter()
                .map(|s| match s {
                    ShapeDesc::Obj { path, materials, .. } => ShapeMaterials::Obj { lib_id: self.objs[path].lib_id, overrides: materials.clone() },
                    ShapeDesc::Sphere { material, .. } | ShapeDesc::Quad { material, .. } => ShapeMaterials::Named(material.clone()),
                })
                .collect(),
            geometry_id: geo.id,
        };
        if let Some((k, m)) = &self.materials {
            if *k == key && m.files.iter().all(|(p, s)| Stamp::of(p) == *s) {
                return Ok(m.clone());
            }
        }
        self.textures.take_used();
        let mut warnings = Vec::new();
        // Readers make texture file names absolute, so one context serves
        // all; its cache loads each image once, for MTL maps too.
        let cache = &self.textures.clone();
        let tctx = TextureContext { base_dir: PathBuf::new(), images: Arc::new(cache.clone()) };
        let textures = build_textures(&desc.textures, registries, &tctx)?;
        let ctx = BuildContext { textures };
        let mut mats = Materials { list: Vec::new(), names: Vec::new(), scene_defined: HashMap::new() };
        for m in &desc.materials {
            let made = registries.bxdfs.create(&m.kind, &m.params, &ctx, &m.origin.location()).map_err(|e| prefix(e, &m.origin.prefix(), "material", &m.name))?;
            let id = mats.add(&m.name, made);
            mats.scene_defined.insert(m.name.clone(), id);
        }
        let mut slot_material = vec![NONE; geo.slot_used.len()];
        let mut mtl_emission: Vec<(u32, Rgb)> = Vec::new();
        let mut default_material: Option<u32> = None;
        for (si, shape) in desc.shapes.iter().enumerate() {
            let base = geo.shape_slots[si] as usize;
            match shape {
                ShapeDesc::Obj { path, materials: overrides, .. } => {
                    let obj = &self.objs[path];
                    let lib = &obj.lib;
                    if let Some(e) = &lib.error {
                        warnings.push(format!("{}: cannot read its MTL ({e}); every triangle is grey diffuse", path.display()));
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
                            let c = mtl::convert(m, lib, cache, &mut warnings)?;
                            let id = mats.add(&m.name, c.material);
                            if let Some(e) = c.emission {
                                mtl_emission.push((id, e));
                            }
                            id
                        };
                    }
                    let none_slot = base + obj.mesh.material_names.len();
                    if geo.slot_used[none_slot] {
                        slot_material[none_slot] =
                            *default_material.get_or_insert_with(|| mats.add("(default)", Material::Diffuse { reflectance: TexParam::Const(Rgb::splat(0.5)) }));
                    }
                }
                ShapeDesc::Sphere { material, .. } => slot_material[base] = mats.scene_material(material, "sphere")?,
                ShapeDesc::Quad { material, .. } => slot_material[base] = mats.scene_material(material, "quad")?,
            }
        }
        self.counters.material_builds += 1;
        fresh_warnings.extend(warnings.iter().cloned());
        let built = Arc::new(BuiltMaterials {
            list: mats.list,
            names: mats.names,
            slot_material,
            mtl_emission,
            textures: ctx.textures,
            files: self.textures.take_used(),
            warnings,
        });
        self.materials = Some((key, built.clone()));
        Ok(built)
    }

    /// The BVH over the geometry with the lights' moves: reused when both
    /// are unchanged, refitted when only the moves changed.
    fn bvh_stage(&mut self, geo: &RawGeometry, moved: Vec<(u32, [Vec3; 3])>) -> (Arc<[[Vec3; 3]]>, Arc<Bvh>) {
        if let Some(c) = &self.bvh {
            if c.geometry_id == geo.id && c.moved == moved {
                return (c.tris.clone(), c.bvh.clone());
            }
        }
        let mut tris = geo.tris.clone();
        for (i, v) in &moved {
            tris[*i as usize] = *v;
        }
        let bvh = match &self.bvh {
            Some(c) if c.geometry_id == geo.id => {
                self.counters.bvh_refits += 1;
                c.bvh.refit(&tris)
            }
            _ => {
                self.counters.bvh_builds += 1;
                Bvh::build(&tris)
            }
        };
        let (tris, bvh): (Arc<[[Vec3; 3]]>, _) = (tris.into(), Arc::new(bvh));
        self.bvh = Some(CachedBvh { geometry_id: geo.id, moved, tris: tris.clone(), bvh: bvh.clone() });
        (tris, bvh)
    }
}

fn obj_paths(desc: &SceneDesc) -> impl Iterator<Item = &PathBuf> {
    desc.shapes.iter().filter_map(|s| match s {
        ShapeDesc::Obj { path, .. } => Some(path),
        _ => None,
    })
}

/// "file:line:col: material 'x': " in front of a registry error.
fn prefix(e: Error, at: &str, what: &str, name: &str) -> Error {
    let msg = e.to_string();
    if msg.starts_with(at) && !at.is_empty() {
        Error::Invalid(msg)
    } else {
        Error::Invalid(format!("{at}{what} '{name}': {msg}"))
    }
}

fn build_textures(items: &[ItemDesc], registries: &Registries, tctx: &TextureContext) -> Result<BTreeMap<String, TexParam>> {
    let mut out = BTreeMap::new();
    for t in items {
        let tex = registries.textures.create(&t.kind, &t.params, tctx, &t.origin.location()).map_err(|e| prefix(e, &t.origin.prefix(), "texture", &t.name))?;
        if out.insert(t.name.clone(), tex).is_some() {
            return Err(Error::Invalid(format!("{}texture '{}' is defined twice", t.origin.prefix(), t.name)));
        }
    }
    Ok(out)
}

/// Radiance beyond this would overflow f32 once multiplied by path
/// throughputs and divided by pdfs.
const MAX_RADIANCE: f32 = 1e20;

/// Area lights for the materials the description's area lights name (and
/// MTL `Ke`), with the triangles one-sided lights move off their surface;
/// returns them with the named (registry) lights still to make.
#[allow(clippy::type_complexity)]
fn area_lights<'d>(
    desc: &'d SceneDesc,
    mats: &BuiltMaterials,
    geo: &RawGeometry,
    prims: &mut [Prim],
    warnings: &mut Vec<String>,
) -> Result<(Vec<Light>, Vec<(u32, [Vec3; 3])>, Vec<&'d crate::desc::NamedDesc>)> {
    let mut emitting: HashMap<u32, (Rgb, bool)> = mats.mtl_emission.iter().map(|&(id, e)| (id, (e, false))).collect();
    let mut named = Vec::new();
    for l in &desc.lights {
        match l {
            LightDesc::Area { material, radiance, two_sided, origin } => {
                if !radiance.is_finite() || radiance.0.iter().any(|&c| !(0.0..=MAX_RADIANCE).contains(&c)) {
                    return Err(Error::Invalid(format!(
                        "{}light '{material}': radiance {:?} must be finite, non-negative and at most {MAX_RADIANCE:e}",
                        origin.prefix(),
                        radiance.0
                    )));
                }
                let ids: Vec<u32> = mats.names.iter().enumerate().filter(|(_, n)| *n == material).map(|(i, _)| i as u32).collect();
                if ids.is_empty() {
                    warnings.push(format!(
                        "{}light names material '{material}', which no OBJ or scene defines{}",
                        origin.prefix(),
                        suggest(material, mats.names.iter().map(String::as_str))
                    ));
                }
                for id in ids {
                    emitting.insert(id, (*radiance, *two_sided));
                }
            }
            LightDesc::Named(n) => named.push(n),
        }
    }
    let mut lights = Vec::new();
    let mut moved = Vec::new();
    let mut used = vec![false; mats.list.len()];
    // One-sided lights move off the surface they may lie in by a hair
    // (1e-5 of the scene's size), toward the side they light: a light quad
    // in the ceiling's plane (cornell-box-walls) must be what rays see, not
    // the ceiling, or BSDF-sampled paths miss it at random.
    let nudge = 1e-5 * geo.extent.diagonal();
    for (i, prim) in prims.iter_mut().enumerate() {
        let Some(&(radiance, two_sided)) = emitting.get(&prim.material) else { continue };
        used[prim.material as usize] = true;
        if radiance.is_black() {
            continue;
        }
        let mut v = geo.tris[i];
        // Emit on the side the vertex normals face (the winding's where
        // there are none).
        let mut n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        if prim.normals != NONE {
            let ns = geo.normals[prim.normals as usize];
            if (ns[0] + ns[1] + ns[2]).dot(n) < 0.0 {
                n = -n;
            }
        }
        if !two_sided {
            v = v.map(|p| p + n * nudge.max(8.0 * ulp(p.abs().max_element())));
            moved.push((i as u32, v));
        }
        prim.light = lights.len() as u32;
        lights.push(Light::Area(AreaLight::new(v, n, radiance, two_sided)));
    }
    for (id, _) in emitting.iter().filter(|(id, _)| !used[**id as usize]) {
        warnings.push(format!("light material '{}' is defined but no triangle uses it", mats.names[*id as usize]));
    }
    Ok((lights, moved, named))
}

/// Spacing of f32 values around `x` (x >= 0).
fn ulp(x: f32) -> f32 {
    f32::from_bits(x.to_bits() + 1) - x
}

fn drop_degenerate(geo: &mut Geometry) {
    let keep: Vec<bool> = geo
        .tris
        .iter()
        .map(|v| {
            let c = (v[1] - v[0]).cross(v[2] - v[0]);
            c.length_squared() > 0.0 && c.is_finite()
        })
        .collect();
    if keep.iter().all(|&k| k) {
        return;
    }
    let mut k = keep.iter();
    geo.tris.retain(|_| *k.next().unwrap());
    for list in [&mut geo.slots, &mut geo.prim_normals, &mut geo.prim_uvs] {
        let mut k = keep.iter();
        list.retain(|_| *k.next().unwrap());
    }
}

/// A shape's transform: points by the matrix, normals by its inverse
/// transpose.
struct Xform {
    m: Mat4,
    n: Mat3,
    identity: bool,
}

impl Xform {
    fn new(ops: &[TransformOp]) -> Xform {
        let mut m = Mat4::IDENTITY;
        // Ops apply in order: the first is applied to the object first.
        for op in ops {
            let t = match op {
                TransformOp::Translate(v) => Mat4::from_translation(Vec3::from(*v)),
                TransformOp::Scale(v) => Mat4::from_scale(Vec3::from(*v)),
                TransformOp::Rotate { axis, degrees } => Mat4::from_axis_angle(Vec3::from(*axis).normalize_or_zero(), degrees.to_radians()),
                TransformOp::Matrix(r) => Mat4::from_cols_array_2d(r).transpose(),
            };
            m = t * m;
        }
        let n = Mat3::from_mat4(m).inverse().transpose();
        Xform { m, n, identity: ops.is_empty() }
    }

    fn points(&self, v: [Vec3; 3]) -> [Vec3; 3] {
        if self.identity {
            v
        } else {
            v.map(|p| self.m.transform_point3(p))
        }
    }

    fn normals(&self, n: [Vec3; 3]) -> [Vec3; 3] {
        if self.identity {
            n
        } else {
            n.map(|x| (self.n * x).normalize_or_zero())
        }
    }
}

/// A UV sphere: 64 segments around, 32 from pole to pole, exact normals,
/// u along the longitude and v from the south pole (0) to the north (1).
fn tessellate_sphere(c: Vec3, r: f32) -> Vec<([Vec3; 3], [Vec3; 3], [Vec2; 3])> {
    const SEG: u32 = 64;
    const RINGS: u32 = 32;
    let dir = |i: u32, j: u32| {
        let phi = 2.0 * caustic_core::math::PI * i as f32 / SEG as f32;
        let theta = caustic_core::math::PI * j as f32 / RINGS as f32;
        Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin())
    };
    let uv = |i: u32, j: u32| Vec2::new(i as f32 / SEG as f32, 1.0 - j as f32 / RINGS as f32);
    let mut out = Vec::new();
    for j in 0..RINGS {
        for i in 0..SEG {
            let corners = [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)];
            for tri in [[0, 1, 2], [0, 2, 3]] {
                let d = tri.map(|k| dir(corners[k].0, corners[k].1));
                let t = tri.map(|k| uv(corners[k].0, corners[k].1));
                out.push((d.map(|d| c + d * r), d, t));
            }
        }
    }
    out
}
