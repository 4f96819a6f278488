//! Lights: area lights from the triangles whose materials emit (a light
//! description naming the material, or MTL `Ke`), and the lights the scene
//! names from the registry. Rebuilt on every build: they are cheap, and the
//! BVH depends on which triangles emit (one-sided lights move off their
//! surface).

use super::geometry::RawGeometry;
use super::materials::BuiltMaterials;
use crate::desc::{LightDesc, NamedDesc, SceneDesc};
use caustic_core::context::BuildContext;
use caustic_core::error::{suggest, Error, ErrorKind, Result};
use caustic_core::light::{AreaLight, Light, LightModel};
use caustic_core::math::{Rgb, Vec3};
use caustic_core::registries::Registries;
use caustic_core::scene::{Prim, NONE};
use std::collections::HashMap;

/// Radiance beyond this would overflow f32 once multiplied by path
/// throughputs and divided by pdfs.
const MAX_RADIANCE: f32 = 1e20;

/// Area lights for the materials the description's area lights name (and
/// MTL `Ke`), with the triangles one-sided lights move off their surface;
/// returns them with the named (registry) lights still to make.
#[allow(clippy::type_complexity)]
pub(crate) fn area_lights<'d>(
    desc: &'d SceneDesc,
    mats: &BuiltMaterials,
    geo: &RawGeometry,
    prims: &mut [Prim],
    warnings: &mut Vec<String>,
) -> Result<(Vec<Light>, Vec<(u32, [Vec3; 3])>, Vec<&'d NamedDesc>)> {
    let mut emitting: HashMap<u32, (Rgb, bool)> = mats.mtl_emission.iter().map(|&(id, e)| (id, (e, false))).collect();
    let mut named = Vec::new();
    for l in &desc.lights {
        match l {
            LightDesc::Area { material, radiance, two_sided, origin } => {
                if !radiance.is_finite() || radiance.0.iter().any(|&c| !(0.0..=MAX_RADIANCE).contains(&c)) {
                    let msg = format!(
                        "light '{material}': radiance {:?} must be finite, non-negative and at most {MAX_RADIANCE:e}",
                        radiance.0
                    );
                    return Err(Error::new(ErrorKind::BadValue, msg).or_at(origin.location()));
                }
                let ids: Vec<u32> =
                    mats.names.iter().enumerate().filter(|(_, n)| *n == material).map(|(i, _)| i as u32).collect();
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
        let mut area = AreaLight::new(v, n, radiance, two_sided);
        area.prim = Some(i as u32);
        lights.push(Light::Area(area));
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

/// The lights the description names from the registry, appended to
/// `lights`; returns the indices of those at infinity.
pub(crate) fn named_lights(
    named: &[&NamedDesc],
    registries: &Registries,
    ctx: &BuildContext,
    lights: &mut Vec<Light>,
) -> Result<Vec<u32>> {
    let mut infinite = Vec::new();
    for n in named {
        let l = registries
            .lights
            .create(&n.kind, &n.params, ctx, &n.origin.location())
            .map_err(|e| e.context(format!("light '{}'", n.kind)))?;
        if l.flags().infinite {
            infinite.push(lights.len() as u32);
        }
        lights.push(l);
    }
    Ok(infinite)
}
