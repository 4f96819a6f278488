//! From MTL materials to registry entries, with the course's conventions.
//! The table is in docs/materials.md; in short, an explicit `illum`
//! decides, else: glass is `Ni > 1` with `Ks 0`; a mirror is `Kd 0` with
//! `Ks > 0` and `Ns >= 10000`; `Ks > 0` is modified Phong; the rest is
//! Lambert. `Tr` is the glass's transmission tint and is ignored on opaque
//! materials (the course puts `Tr 1 1 1` on every one of them).
//!
//! The PBR keys Blender's OBJ exporter writes (`Pr`, `Pm`, `Ps`, `Pc`,
//! `Pcr`, `aniso`, `anisor`, `map_Pr`, `map_Pm`, `map_Ps`, `norm`) make a
//! `principled` material whatever the `illum`, except a lone `Pr` beside a
//! Phong `Ks`/`Ns` pair: the course's glossy plates carry exactly that and
//! stay Phong (docs/materials.md).
//!
//! A conversion is a registry name with parameters, and the image textures
//! those parameters name: the scene build makes both through the
//! registries, like any scene material.

use super::obj::MtlLib;
use caustic_core::error::Result;
use caustic_core::math::Rgb;
use caustic_core::registry::{ParamValue, Params};
use caustic_core::shading::Perturbation;
use caustic_core::texture::TexParam;

/// Ns at or above which a material with black Kd is a perfect mirror.
const MIRROR_NS: f32 = 10_000.0;
/// The registry's ranges for what MTL files may exceed.
const NS_MAX: f32 = 1e5;
const NI_RANGE: (f32, f32) = (0.25, 4.0);

pub struct Converted {
    /// The BxDF's registry name and parameters.
    pub kind: &'static str,
    pub params: Params,
    /// The textures `params` names, by the names used there.
    pub textures: Vec<(String, TexParam)>,
    /// `Ke`, when the MTL gives a non-black one.
    pub emission: Option<Rgb>,
    /// A normal or bump map (`norm`, `map_Bump`, `bump`).
    pub perturbation: Option<Perturbation>,
}

/// The PBR keys (Blender's exporter's), any of which makes a principled.
const PBR_KEYS: [&str; 11] = ["Pr", "Pm", "Ps", "Pc", "Pcr", "aniso", "anisor", "map_Pr", "map_Pm", "map_Ps", "norm"];

/// Converts one MTL material; `image(file, scale, raw)` makes an image
/// texture (through the texture registry; `raw` for data, not colour);
/// pushes any warning onto `warnings`.
pub fn convert(
    m: &tobj::Material,
    lib: &MtlLib,
    image: &mut dyn FnMut(&std::path::Path, Rgb, bool) -> Result<TexParam>,
    warnings: &mut Vec<String>,
) -> Result<Converted> {
    let name = m.name.as_str();
    let mut warn = |w: String| warnings.push(format!("material '{name}': {w}"));
    let kd = sanitize(Rgb(m.diffuse.unwrap_or([0.0; 3])), "Kd", &mut warn);
    let ks = sanitize(Rgb(m.specular.unwrap_or([0.0; 3])), "Ks", &mut warn);
    let ns = match m.shininess {
        Some(n) if n.is_finite() && (0.0..=NS_MAX).contains(&n) => n,
        Some(n) if n > NS_MAX => {
            warn(format!("Ns {n} is above {NS_MAX}; using {NS_MAX}"));
            NS_MAX
        }
        Some(n) => {
            warn(format!("Ns {n} is not a non-negative number; using 1"));
            1.0
        }
        None => 1.0,
    };
    let ni = m.optical_density.filter(|n| n.is_finite() && *n > 0.0).unwrap_or(1.0);
    let tr = m.unknown_param.get("Tr").and_then(|s| parse_rgb(s));
    let mut textures = Vec::new();
    let mut map = |file: &Option<String>, key: &str, scale: Rgb, raw: bool| -> Result<Option<(ParamValue, TexParam)>> {
        let Some(f) = file else { return Ok(None) };
        let tex = image(&lib.dir.join(f.trim()), scale, raw)?;
        let tex_name = format!("{name}:{key}");
        textures.push((tex_name.clone(), tex.clone()));
        Ok(Some((ParamValue::Texture { texture: tex_name }, tex)))
    };
    // map_Kd replaces Kd (the course's textured materials have Kd 0);
    // map_Ks modulates Ks (the MTL spec multiplies the map by Ks).
    let (kd_value, kd_tex) = match map(&m.diffuse_texture, "map_Kd", Rgb::WHITE, false)? {
        Some(t) => t,
        None => (ParamValue::Rgb(kd.0), TexParam::constant(kd)),
    };
    let ks_scale = if m.specular.is_some() { ks } else { Rgb::WHITE };
    let (ks_value, ks_tex) = match map(&m.specular_texture, "map_Ks", ks_scale, false)? {
        Some(t) => t,
        None => (ParamValue::Rgb(ks.0), TexParam::constant(ks)),
    };
    let has_ks = !ks_tex.max_value().is_black();
    let kd_black = kd_tex.max_value().is_black();
    let emission = m
        .emissive
        .map(Rgb)
        .filter(|e| e.is_finite() && e.0.iter().all(|&c| (0.0..=1e20).contains(&c)) && !e.is_black());

    let glass = |eta: f32, tint: Option<Rgb>, warn: &mut dyn FnMut(String)| {
        let clamped = eta.clamp(NI_RANGE.0, NI_RANGE.1);
        if clamped != eta {
            warn(format!("Ni {eta} is outside [{}, {}]; using {clamped}", NI_RANGE.0, NI_RANGE.1));
        }
        let tint = tint.unwrap_or(Rgb::WHITE);
        let clamped_tint = tint.map(|c| if c.is_finite() { c.clamp(0.0, 1.0) } else { 1.0 });
        if clamped_tint != tint {
            warn(format!("Tr {:?} is outside [0, 1]; using {:?}", tint.0, clamped_tint.0));
        }
        let tint = clamped_tint;
        ("dielectric", vec![("eta", ParamValue::Float(clamped as f64)), ("tint", ParamValue::Rgb(tint.0))])
    };
    let mirror = || ("mirror", vec![("reflectance", ks_value.clone())]);
    let phong = || {
        ("phong", vec![("kd", kd_value.clone()), ("ks", ks_value.clone()), ("exponent", ParamValue::Float(ns as f64))])
    };
    let diffuse = || ("diffuse", vec![("reflectance", kd_value.clone())]);
    // The course's rules where no illum decides.
    let by_convention = |warn: &mut dyn FnMut(String)| {
        if ni > 1.0 && !has_ks {
            glass(ni, tr, warn)
        } else if has_ks && kd_black && ns >= MIRROR_NS {
            mirror()
        } else if has_ks {
            phong()
        } else {
            diffuse()
        }
    };

    // The PBR keys, unless only `Pr` stands beside a Phong Ks/Ns pair.
    let pbr: Vec<&str> = PBR_KEYS.iter().copied().filter(|k| m.unknown_param.contains_key(*k)).collect();
    let course_glossy = pbr == ["Pr"] && has_ks && m.shininess.is_some();
    let mut principled = Vec::new();
    if !pbr.is_empty() && !course_glossy {
        principled.push(("base_color", kd_value.clone()));
        let unit = |key: &str, warn: &mut dyn FnMut(String)| -> Option<f64> {
            let s = m.unknown_param.get(key)?;
            match s.trim().parse::<f32>() {
                Ok(x) if x.is_finite() => {
                    let c = x.clamp(0.0, 1.0);
                    if c != x {
                        warn(format!("{key} {x} is outside [0, 1]; using {c}"));
                    }
                    Some(c as f64)
                }
                _ => {
                    warn(format!("{key} '{s}' is not a number; ignored"));
                    None
                }
            }
        };
        // (MTL key, its map, principled parameter).
        for (key, map_key, param) in
            [("Pr", "map_Pr", "roughness"), ("Pm", "map_Pm", "metallic"), ("Ps", "map_Ps", "sheen")]
        {
            let file = m.unknown_param.get(map_key).cloned();
            if let Some(t) = map(&file, map_key, Rgb::WHITE, true)? {
                principled.push((param, t.0));
            } else if let Some(x) = unit(key, &mut warn) {
                principled.push((param, ParamValue::Float(x)));
            } else if param == "roughness" {
                // Blender writes Pr always; without it, a rough default.
                principled.push((param, ParamValue::Float(0.5)));
            }
        }
        if let Some(x) = unit("Pc", &mut warn) {
            principled.push(("clearcoat", ParamValue::Float(x)));
        }
        if let Some(x) = unit("Pcr", &mut warn) {
            principled.push(("clearcoat_gloss", ParamValue::Float(1.0 - x)));
        }
        if let Some(x) = unit("aniso", &mut warn) {
            principled.push(("anisotropic", ParamValue::Float(x)));
        }
        if unit("anisor", &mut warn).is_some_and(|r| r != 0.0) {
            warn("anisor (the anisotropy's rotation) is not supported; the tangent frame is unrotated".into());
        }
        if m.optical_density.is_some_and(|n| n > 1.0) {
            let eta = ni.clamp(1.0, NI_RANGE.1);
            principled.push(("eta", ParamValue::Float(eta as f64)));
        }
    }
    let perturbation = perturbation(m, lib, image, &mut warn)?;

    let (kind, values) = match m.illumination_model {
        _ if !principled.is_empty() => ("principled", principled),
        // MTL spec: 0 colour, 1 diffuse, 2 highlight, 3 reflection, 4/6/7/9
        // transparency with refraction or reflection, 5 Fresnel reflection,
        // 8 reflection without ray tracing, 10 shadow matte.
        Some(0) | Some(1) => diffuse(),
        Some(2) if has_ks => phong(),
        Some(2) => diffuse(),
        Some(3) | Some(5) | Some(8) if kd_black || !has_ks => mirror(),
        Some(3) | Some(5) | Some(8) => phong(),
        Some(4) | Some(6) | Some(7) | Some(9) if ni == 1.0 => {
            warn("illum asks for refraction but Ni is 1; using IOR 1.5".into());
            glass(1.5, tr, &mut warn)
        }
        Some(4) | Some(6) | Some(7) | Some(9) => glass(ni, tr, &mut warn),
        Some(i) => {
            warn(format!("illum {i} is not one of 0..=9; using the course's rules"));
            by_convention(&mut warn)
        }
        None => by_convention(&mut warn),
    };
    if m.dissolve.is_some_and(|d| d < 1.0) && kind != "dielectric" {
        warnings.push(format!("material '{name}': d (dissolve) < 1 is not supported; rendered opaque"));
    }
    let params = values.into_iter().fold(Params::new(), |p, (n, v)| p.with(n, v));
    // Only the textures the chosen model names.
    textures
        .retain(|(t, _)| params.values.values().any(|v| matches!(v, ParamValue::Texture { texture } if texture == t)));
    Ok(Converted { kind, params, textures, emission, perturbation })
}

/// `norm FILE` is a tangent-space normal map. `map_Bump` / `bump
/// [-bm s] FILE` is one too, as Blender's exporter writes it, unless the
/// image is grey: a grey image is a height field (the MTL spec's bump
/// map), displacing by s (default 1) scene units per unit of height. Both
/// are data (`raw`). `norm` wins over `map_Bump` when both are given.
fn perturbation(
    m: &tobj::Material,
    lib: &MtlLib,
    image: &mut dyn FnMut(&std::path::Path, Rgb, bool) -> Result<TexParam>,
    warn: &mut dyn FnMut(String),
) -> Result<Option<Perturbation>> {
    if let Some(line) = m.unknown_param.get("norm") {
        let (file, _) = bump_options(line, "norm", warn);
        if m.normal_texture.is_some() {
            warn("both norm and map_Bump/bump are given; using norm".into());
        }
        return Ok(Some(Perturbation::NormalMap(image(&lib.dir.join(file), Rgb::WHITE, true)?)));
    }
    let Some(line) = &m.normal_texture else { return Ok(None) };
    let (file, bm) = bump_options(line, "map_Bump", warn);
    let tex = image(&lib.dir.join(file), Rgb::WHITE, true)?;
    let grey = matches!(&tex, TexParam::Image(t) if t.image.is_grey());
    Ok(Some(if grey {
        Perturbation::BumpMap { height: tex, scale: bm.unwrap_or(1.0) }
    } else {
        if bm.is_some_and(|s| s != 1.0) {
            warn("map_Bump -bm on a normal map (a colour image) is ignored".into());
        }
        Perturbation::NormalMap(tex)
    }))
}

/// The file name of a `map_Bump` / `norm` line and its `-bm` value; other
/// options are skipped with a warning.
fn bump_options<'a>(line: &'a str, key: &str, warn: &mut dyn FnMut(String)) -> (&'a str, Option<f32>) {
    let mut rest = line.trim();
    let mut bm = None;
    while let Some(opt) = rest.strip_prefix('-') {
        let mut it = opt.splitn(2, char::is_whitespace);
        let name = it.next().unwrap_or("");
        let after = it.next().unwrap_or("").trim_start();
        let (value, tail) = after.split_once(char::is_whitespace).unwrap_or((after, ""));
        if name == "bm" {
            match value.parse::<f32>() {
                Ok(v) if v.is_finite() => bm = Some(v),
                _ => warn(format!("{key} -bm '{value}' is not a number; ignored")),
            }
        } else {
            warn(format!("{key} option -{name} is not supported; ignored"));
        }
        rest = tail.trim_start();
    }
    (rest, bm)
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
