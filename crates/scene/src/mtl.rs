//! From MTL materials to ours, with the course's conventions. The table is
//! in docs/materials.md; in short, an explicit `illum` decides, else:
//! glass is `Ni > 1` with `Ks 0`; a mirror is `Kd 0` with `Ks > 0` and
//! `Ns >= 10000`; `Ks > 0` is modified Phong; the rest is Lambert. `Tr` is
//! the glass's transmission tint and is ignored on opaque materials (the
//! course puts `Tr 1 1 1` on every one of them).

use super::obj::MtlLib;
use caustic_core::bxdf::Material;
use caustic_core::error::Result;
use caustic_core::math::Rgb;
use crate::images::TextureCache;
use caustic_core::texture::TexParam;

/// Ns at or above which a material with black Kd is a perfect mirror.
const MIRROR_NS: f32 = 10_000.0;

pub struct Converted {
    pub material: Material,
    /// `Ke`, when the MTL gives a non-black one.
    pub emission: Option<Rgb>,
}

/// Converts one MTL material; pushes any warning onto `warnings`.
pub fn convert(m: &tobj::Material, lib: &MtlLib, textures: &TextureCache, warnings: &mut Vec<String>) -> Result<Converted> {
    let name = m.name.as_str();
    let mut warn = |w: String| warnings.push(format!("material '{name}': {w}"));
    let kd = sanitize(Rgb(m.diffuse.unwrap_or([0.0; 3])), "Kd", &mut warn);
    let ks = sanitize(Rgb(m.specular.unwrap_or([0.0; 3])), "Ks", &mut warn);
    let ns = match m.shininess {
        Some(n) if n.is_finite() && n >= 0.0 => n,
        Some(n) => {
            warn(format!("Ns {n} is not a non-negative number; using 1"));
            1.0
        }
        None => 1.0,
    };
    let ni = m.optical_density.filter(|n| n.is_finite() && *n > 0.0).unwrap_or(1.0);
    let tr = m.unknown_param.get("Tr").and_then(|s| parse_rgb(s));
    let map = |file: &Option<String>| -> Result<Option<TexParam>> {
        match file {
            Some(f) => Ok(Some(TexParam::Image { tex: textures.get(&lib.dir.join(f.trim()))?, scale: Rgb::WHITE })),
            None => Ok(None),
        }
    };
    // map_Kd replaces Kd (the course's textured materials have Kd 0);
    // map_Ks modulates Ks (the MTL spec multiplies the map by Ks).
    let kd_param = map(&m.diffuse_texture)?.unwrap_or(TexParam::Const(kd));
    let ks_param = match map(&m.specular_texture)? {
        Some(TexParam::Image { tex, .. }) => TexParam::Image { tex, scale: if m.specular.is_some() { ks } else { Rgb::WHITE } },
        _ => TexParam::Const(ks),
    };
    let has_ks = !ks_param.max_value().is_black();
    let emission = m.emissive.map(Rgb).filter(|e| e.is_finite() && e.0.iter().all(|&c| (0.0..=1e20).contains(&c)) && !e.is_black());

    let glass = |tint: Option<Rgb>| Material::Dielectric { eta: ni, tint: tint.unwrap_or(Rgb::WHITE).map(|c| c.clamp(0.0, 1.0)) };
    let mirror = || Material::Mirror { reflectance: ks_param.clone() };
    let phong = |warn: &mut dyn FnMut(String)| phong(kd_param.clone(), ks_param.clone(), ns, warn);
    let diffuse = || Material::Diffuse { reflectance: kd_param.clone() };

    let material = match m.illumination_model {
        // MTL spec: 0 colour, 1 diffuse, 2 highlight, 3 reflection, 4/6/7/9
        // transparency with refraction or reflection, 5 Fresnel reflection,
        // 8 reflection without ray tracing, 10 shadow matte.
        Some(0) | Some(1) => diffuse(),
        Some(2) => {
            if has_ks {
                phong(&mut warn)
            } else {
                diffuse()
            }
        }
        Some(3) | Some(5) | Some(8) => {
            if kd_param.max_value().is_black() || !has_ks {
                mirror()
            } else {
                phong(&mut warn)
            }
        }
        Some(4) | Some(6) | Some(7) | Some(9) => {
            if ni == 1.0 {
                warn("illum asks for refraction but Ni is 1; using IOR 1.5".into());
                Material::Dielectric { eta: 1.5, tint: tr.unwrap_or(Rgb::WHITE) }
            } else {
                glass(tr)
            }
        }
        Some(i) => {
            warn(format!("illum {i} is not one of 0..=9; using the course's rules"));
            by_convention(ni, has_ks, &kd_param, ns, tr, glass, mirror, diffuse, || phong(&mut warn))
        }
        None => by_convention(ni, has_ks, &kd_param, ns, tr, glass, mirror, diffuse, || phong(&mut warn)),
    };
    if m.dissolve.is_some_and(|d| d < 1.0) && !matches!(material, Material::Dielectric { .. }) {
        warnings.push(format!("material '{name}': d (dissolve) < 1 is not supported; rendered opaque"));
    }
    Ok(Converted { material, emission })
}

#[allow(clippy::too_many_arguments)]
fn by_convention(
    ni: f32,
    has_ks: bool,
    kd: &TexParam,
    ns: f32,
    tr: Option<Rgb>,
    glass: impl Fn(Option<Rgb>) -> Material,
    mirror: impl Fn() -> Material,
    diffuse: impl Fn() -> Material,
    phong: impl FnOnce() -> Material,
) -> Material {
    if ni > 1.0 && !has_ks {
        glass(tr)
    } else if has_ks && kd.max_value().is_black() && ns >= MIRROR_NS {
        mirror()
    } else if has_ks {
        phong()
    } else {
        diffuse()
    }
}

/// Phong with kd + ks scaled to at most 1 per channel (warned once).
fn phong(kd: TexParam, ks: TexParam, ns: f32, warn: &mut dyn FnMut(String)) -> Material {
    let (m, warning) = caustic_core::bxdf::phong_material(kd, ks, TexParam::Const(Rgb::splat(ns)));
    if let Some(w) = warning {
        warn(w);
    }
    m
}

fn parse_rgb(s: &str) -> Option<Rgb> {
    let v: Vec<f32> = s.split_whitespace().map(|t| t.parse().ok()).collect::<Option<_>>()?;
    match v.as_slice() {
        [r, g, b] => Some(Rgb::new(*r, *g, *b)),
        [x] => Some(Rgb::splat(*x)),
        _ => None,
    }
}

/// Clamps reflectances to [0, 1] and replaces non-finite values with 0.
fn sanitize(c: Rgb, what: &str, warn: &mut impl FnMut(String)) -> Rgb {
    let fixed = c.map(|v| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 });
    if fixed != c {
        warn(format!("{what} {:?} is outside [0, 1]; clamped to {:?}", c.0, fixed.0));
    }
    fixed
}
