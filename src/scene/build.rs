//! SceneDesc -> Scene: loads meshes and textures, converts materials,
//! makes area lights of the triangles the lights name, builds the BVH.

use super::desc::{LightDesc, SceneDesc, ShapeDesc};
use super::obj::{load_obj, NONE};
use super::{mtl, Prim, Scene, SceneStats};
use crate::bxdf::Material;
use crate::camera::Camera;
use crate::error::{Error, Location, Result};
use crate::geometry::Bvh;
use crate::light::{AreaLight, PowerLightSampler};
use crate::math::Rgb;
use crate::texture::{TexParam, TextureCache};
use std::collections::HashMap;
use std::path::Path;

/// Reads a scene file by its extension.
pub fn read_desc(path: &Path) -> Result<SceneDesc> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("xml") => super::xml::read_xml_file(path),
        _ => Err(Error::at(Location::file(path), "unknown scene format: expected a .xml file")),
    }
}

/// Reads and builds a scene; returns it with the warnings met on the way
/// (also logged).
pub fn load_scene(path: &Path) -> Result<(Scene, Vec<String>)> {
    build_scene(&read_desc(path)?)
}

pub fn build_scene(desc: &SceneDesc) -> Result<(Scene, Vec<String>)> {
    let mut warnings = Vec::new();
    let textures = TextureCache::default();
    let mut stats = SceneStats::default();
    let mut tris = Vec::new();
    let mut prims = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut material_names: Vec<String> = Vec::new();
    let mut default_material: Option<u32> = None;
    // (material, Ke) from the MTL files; an XML <light> for the same
    // material takes precedence.
    let mut mtl_emission: Vec<(u32, Rgb)> = Vec::new();

    for shape in &desc.shapes {
        let ShapeDesc::Obj { path } = shape;
        let mesh = load_obj(path)?;
        if let Some(e) = &mesh.mtl_error {
            warnings.push(format!("{}: cannot read its MTL ({e}); every triangle is grey diffuse", path.display()));
        }
        stats.dropped_degenerate += mesh.dropped_degenerate;
        stats.dropped_non_finite += mesh.dropped_non_finite;
        let base = materials.len() as u32;
        for m in &mesh.materials {
            let c = mtl::convert(m, &mesh, &textures, &mut warnings)?;
            if let Some(e) = c.emission {
                mtl_emission.push((materials.len() as u32, e));
            }
            materials.push(c.material);
            material_names.push(m.name.clone());
        }
        let (nbase, uvbase) = (normals.len() as u32, uvs.len() as u32);
        for i in 0..mesh.tris.len() {
            let material = if mesh.material_ids[i] == NONE {
                *default_material.get_or_insert_with(|| {
                    materials.push(Material::Diffuse { reflectance: TexParam::Const(Rgb::splat(0.5)) });
                    material_names.push("(default)".into());
                    (materials.len() - 1) as u32
                })
            } else {
                base + mesh.material_ids[i]
            };
            let off = |id: u32, b: u32| if id == NONE { NONE } else { id + b };
            prims.push(Prim { material, light: NONE, normals: off(mesh.normal_ids[i], nbase), uvs: off(mesh.uv_ids[i], uvbase) });
        }
        tris.extend_from_slice(&mesh.tris);
        normals.extend_from_slice(&mesh.normals);
        uvs.extend_from_slice(&mesh.uvs);
    }
    let dropped = stats.dropped_degenerate + stats.dropped_non_finite;
    if dropped > 0 {
        warnings.push(format!(
            "dropped {dropped} triangles ({} of zero area, {} with non-finite vertices)",
            stats.dropped_degenerate, stats.dropped_non_finite
        ));
    }

    // Area lights: by material name.
    let mut emitting: HashMap<u32, (Rgb, bool)> = mtl_emission.iter().map(|&(id, e)| (id, (e, false))).collect();
    for l in &desc.lights {
        let LightDesc::Area { material, radiance, two_sided, origin } = l;
        let ids: Vec<u32> = material_names.iter().enumerate().filter(|(_, n)| *n == material).map(|(i, _)| i as u32).collect();
        let loc = origin.as_ref().map(|o| format!("{o}: ")).unwrap_or_default();
        if ids.is_empty() {
            warnings.push(format!(
                "{loc}light names material '{material}', which no OBJ defines{}",
                crate::error::suggest(material, material_names.iter().map(String::as_str))
            ));
        }
        for id in ids {
            emitting.insert(id, (*radiance, *two_sided));
        }
    }
    let mut lights = Vec::new();
    let mut used = vec![false; materials.len()];
    // One-sided lights move off the surface they may lie in by a hair
    // (1e-5 of the scene's size), toward the side they light: a light quad
    // in the ceiling's plane (cornell-box-walls) must be what rays see, not
    // the ceiling, or BSDF-sampled paths miss it at random.
    let extent = tris.iter().flatten().fold(crate::geometry::Aabb::EMPTY, |b, &p| b.grow(p));
    let nudge = 1e-5 * extent.diagonal();
    for (i, prim) in prims.iter_mut().enumerate() {
        let Some(&(radiance, two_sided)) = emitting.get(&prim.material) else { continue };
        used[prim.material as usize] = true;
        if radiance.is_black() {
            continue;
        }
        let mut v = tris[i];
        // Emit on the side the vertex normals face (the winding's where
        // there are none).
        let mut n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        if prim.normals != NONE {
            let ns = normals[prim.normals as usize];
            if (ns[0] + ns[1] + ns[2]).dot(n) < 0.0 {
                n = -n;
            }
        }
        if !two_sided {
            v = v.map(|p| p + n * nudge.max(64.0 * ulp(p.abs().max_element())));
            tris[i] = v;
        }
        prim.light = lights.len() as u32;
        lights.push(AreaLight::new(v, n, radiance, two_sided));
    }
    for (id, _) in emitting.iter().filter(|(id, _)| !used[**id as usize]) {
        warnings.push(format!("light material '{}' is defined but no triangle uses it", material_names[*id as usize]));
    }
    stats.triangles = tris.len();
    stats.emissive_triangles = lights.len();

    let bvh = Bvh::build(&tris);
    let light_sampler = PowerLightSampler::new(&lights);
    let cam = &desc.camera;
    let camera = Camera::new(cam, cam.width, cam.height);
    for w in &warnings {
        log::warn!("{w}");
    }
    let scene = Scene {
        camera,
        max_depth: desc.render.max_depth.unwrap_or(5),
        spp: desc.render.spp.unwrap_or(64),
        seed: desc.render.seed.unwrap_or(0),
        bvh,
        tris,
        prims,
        normals,
        uvs,
        materials,
        material_names,
        lights,
        light_sampler,
        stats,
    };
    Ok((scene, warnings))
}

/// Spacing of f32 values around `x` (x >= 0).
fn ulp(x: f32) -> f32 {
    f32::from_bits(x.to_bits() + 1) - x
}
