//! From MTL materials to ours, with the course's conventions (see
//! docs/materials.md for the table).

use super::obj::ObjMesh;
use crate::bxdf::Material;
use crate::error::Result;
use crate::math::Rgb;
use crate::texture::{TexParam, TextureCache};

/// Converts one MTL material; pushes any warning onto `warnings`.
pub fn convert(m: &tobj::Material, mesh: &ObjMesh, textures: &TextureCache, warnings: &mut Vec<String>) -> Result<Material> {
    let name = &m.name;
    let kd = rgb(m.diffuse).unwrap_or(Rgb::splat(0.0));
    let ks = rgb(m.specular).unwrap_or(Rgb::BLACK);
    let reflectance = match &m.diffuse_texture {
        Some(file) => {
            let path = mesh.mtl_dir.join(file.trim());
            TexParam::Image { tex: textures.get(&path)?, scale: Rgb::WHITE }
        }
        None => TexParam::Const(sanitize(kd, name, "Kd", warnings)),
    };
    let glass = m.optical_density.is_some_and(|n| n > 1.0) && ks.is_black();
    if !ks.is_black() || glass {
        warnings.push(format!(
            "material '{name}' is {}: only Lambert diffuse is implemented yet; rendered as diffuse Kd",
            if glass { "glass (Ni > 1, Ks 0)" } else { "glossy (Ks > 0)" }
        ));
    }
    Ok(Material::Diffuse { reflectance })
}

fn rgb(c: Option<[f32; 3]>) -> Option<Rgb> {
    c.map(Rgb)
}

/// Clamps reflectances to [0, 1] and replaces non-finite values with 0.
fn sanitize(c: Rgb, material: &str, what: &str, warnings: &mut Vec<String>) -> Rgb {
    let fixed = c.map(|v| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 });
    if fixed != c {
        warnings.push(format!("material '{material}': {what} {:?} is outside [0, 1]; clamped to {:?}", c.0, fixed.0));
    }
    fixed
}
