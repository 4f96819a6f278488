//! Lights: area lights from the triangles whose materials emit (a light
//! description naming the material, or MTL `Ke`), and the lights the scene
//! names from the registry. Rebuilt on every build: they are cheap, and the
//! BVH depends on which triangles emit (one-sided lights lying in another
//! surface move off it).

use super::geometry::RawGeometry;
use super::materials::BuiltMaterials;
use crate::desc::{LightDesc, NamedDesc, SceneDesc};
use caustic_core::context::BuildContext;
use caustic_core::error::{suggest, Error, ErrorKind, Result};
use caustic_core::geometry::Bvh;
use caustic_core::light::{AreaLight, Light, LightModel};
use caustic_core::math::{Ray, Rgb, Vec3};
use caustic_core::registries::Registries;
use caustic_core::scene::{Prim, NONE};
use std::collections::HashMap;

/// Radiance beyond this would overflow f32 once multiplied by path
/// throughputs and divided by pdfs.
const MAX_RADIANCE: f32 = 1e20;

/// Area lights for the materials the description's area lights name (and
/// MTL `Ke`), with the triangles one-sided lights move off the surface
/// they lie in (`raw` is the tree over `geo`, which finds those surfaces);
/// returns them with the named (registry) lights still to make.
#[allow(clippy::type_complexity)]
pub(crate) fn area_lights<'d>(
    desc: &'d SceneDesc,
    mats: &BuiltMaterials,
    geo: &RawGeometry,
    raw: &Bvh,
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
    // A one-sided light lying in another surface moves off it by a hair
    // (1e-5 of the scene's size), toward the side it lights: a light quad
    // in the ceiling's plane (cornell-box-walls) must be what rays see, not
    // the ceiling, or BSDF-sampled paths miss it at random. Lights clear of
    // every surface stay where the scene put them: moving cornell-box-cg21's
    // lamp, 2 cm below its ceiling, shifted its edge by 0.004 pixels, a bias
    // that was 15% of a 256-spp render's relMSE against Mitsuba's reference.
    // A light material moves as a whole when any of its triangles lies in a
    // surface, so a quad half over a surface does not split in two.
    let nudge = 1e-5 * geo.extent.diagonal();
    let emits = |i: usize, prim: &Prim| -> Option<(Rgb, bool, Vec3)> {
        let &(radiance, two_sided) = emitting.get(&prim.material)?;
        let v = &geo.tris[i];
        // Emit on the side the vertex normals face (the winding's where
        // there are none).
        let mut n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        if prim.normals != NONE {
            let ns = geo.normals[prim.normals as usize];
            if (ns[0] + ns[1] + ns[2]).dot(n) < 0.0 {
                n = -n;
            }
        }
        Some((radiance, two_sided, n))
    };
    let mut in_a_surface = std::collections::HashSet::new();
    for (i, prim) in prims.iter().enumerate() {
        let Some((radiance, two_sided, n)) = emits(i, prim) else { continue };
        if two_sided || radiance.is_black() || in_a_surface.contains(&prim.material) {
            continue;
        }
        let v = &geo.tris[i];
        let step = nudge.max(8.0 * ulp(v.iter().map(|p| p.abs().max_element()).fold(0.0, f32::max)));
        if lies_in_another_surface(raw, i as u32, v, n, step) {
            in_a_surface.insert(prim.material);
        }
    }
    for (i, prim) in prims.iter_mut().enumerate() {
        let Some((radiance, two_sided, n)) = emits(i, prim) else { continue };
        used[prim.material as usize] = true;
        if radiance.is_black() {
            continue;
        }
        let mut v = geo.tris[i];
        if !two_sided && in_a_surface.contains(&prim.material) {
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

/// Whether a surface other than triangle `i` (vertices `v`, unit normal
/// `n`) passes within `reach` of its plane inside it: probed along the
/// normal through its centroid and through the points halfway and 90% of
/// the way from there to each vertex and each edge's midpoint (13 probes:
/// a surface under the centre, near a corner or under an edge's middle is
/// found; one under only a thin sliver elsewhere can be missed).
fn lies_in_another_surface(raw: &Bvh, i: u32, v: &[Vec3; 3], n: Vec3, reach: f32) -> bool {
    let c = (v[0] + v[1] + v[2]) / 3.0;
    let towards = [v[0], v[1], v[2], (v[0] + v[1]) * 0.5, (v[1] + v[2]) * 0.5, (v[2] + v[0]) * 0.5];
    let probes = towards.into_iter().flat_map(|q| [c + (q - c) * 0.5, c + (q - c) * 0.9]);
    std::iter::once(c).chain(probes).any(|p| {
        let probe = Ray { o: p + n * reach, d: -n, t_max: 2.0 * reach };
        raw.occluded_except(&probe, i)
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square in the plane y = `y` (two triangles, normal -y: the
    /// way a ceiling lamp faces).
    fn square(y: f32, half: f32) -> [[Vec3; 3]; 2] {
        let p = |x: f32, z: f32| Vec3::new(x * half, y, z * half);
        [[p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0)], [p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)]]
    }

    #[test]
    fn only_lights_lying_in_another_surface_are_found() {
        // A ceiling at y = 2, a lamp 2 cm below it, and a patch in its plane.
        let [c0, c1] = square(2.0, 1.0);
        let [l0, l1] = square(1.98, 0.2);
        let [p0, p1] = square(2.0, 0.1).map(|t| t.map(|v| v + Vec3::new(0.5, 0.0, 0.5)));
        let tris = [c0, c1, l0, l1, p0, p1];
        let bvh = Bvh::build(&tris);
        let down = -Vec3::Y;
        let reach = 1e-5 * 3.0;
        for (i, want) in [(2, false), (3, false), (4, true), (5, true)] {
            assert_eq!(lies_in_another_surface(&bvh, i, &tris[i as usize], down, reach), want, "triangle {i}");
        }
        // The lamp a hair under the ceiling's plane still lies in it; the
        // two halves of one quad do not count each other.
        let [h0, _] = square(2.0 - 1e-5, 0.2);
        let bvh = Bvh::build(&[c0, c1, h0]);
        assert!(lies_in_another_surface(&bvh, 2, &h0, down, reach));
        let bvh = Bvh::build(&[l0, l1]);
        assert!(!lies_in_another_surface(&bvh, 0, &l0, down, reach));
        // A surface under a corner of the light only (away from its centre
        // and the halfway points) is found too.
        let [k0, k1] = square(2.0, 0.1).map(|t| t.map(|v| v + Vec3::new(0.85, 0.0, -0.85)));
        let bvh = Bvh::build(&[c0, k0, k1]);
        assert!(lies_in_another_surface(&bvh, 0, &c0, down, reach));
    }
}
