//! The native scene DSL: RON (Rusty Object Notation) read by serde straight
//! into the description types (docs/scene-dsl.md has the reference).
//!
//! Relative paths (OBJ files, image textures' `filename`, includes) are
//! resolved against the folder of the file that names them. RON reports
//! syntax errors with a line and column; the names that registries check
//! later (types, parameters) are located by searching the text, so those
//! messages point at the right line too.

use super::desc::{FileDesc, LightDesc, ShapeDesc};
use caustic_core::error::{Error, Location, Origin, Result};
use std::path::{Path, PathBuf};

pub fn read_ron_file(path: &Path) -> Result<FileDesc> {
    let text = crate::limits::read_text(path, "a scene file")?;
    parse_ron(&text, path)
}

/// Parses RON text of a scene file. Includes are listed, not read (see
/// [`crate::include`]).
pub fn parse_ron(text: &str, path: &Path) -> Result<FileDesc> {
    let mut desc: FileDesc = ron::Options::default()
        .with_default_extension(
            ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_NEWTYPES,
        )
        .with_recursion_limit(crate::limits::MAX_NESTING)
        .from_str(text)
        .map_err(|e| {
            let what = match e.code {
                ron::Error::ExceededRecursionLimit => {
                    format!("values are nested more than {} deep here", crate::limits::MAX_NESTING)
                }
                code => format!("{code}"),
            };
            Error::at(Location::new(path, e.position.line as u32, e.position.col as u32), what)
        })?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    locate_items(&mut desc, text, path);
    resolve_paths(&mut desc, &dir);
    Ok(desc)
}

/// A scene description as RON text that [`parse_ron`] reads back into the
/// same description (`caustic convert`). Includes are already merged into
/// it, so none are written; paths stay as the readers resolved them
/// (absolute).
pub fn write_ron(desc: &crate::desc::SceneDesc) -> Result<String> {
    let desc = crate::desc::SceneDesc { include: Vec::new(), ..desc.clone() };
    let config = ron::ser::PrettyConfig::new().depth_limit(4).indentor("  ".to_string()).struct_names(false);
    ron::Options::default()
        .with_default_extension(
            ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_NEWTYPES,
        )
        .to_string_pretty(&desc, config)
        .map_err(|e| {
            caustic_core::Error::new(caustic_core::ErrorKind::Invalid, format!("cannot write the scene as RON: {e}"))
        })
}

/// Makes relative paths absolute against `dir`.
pub fn resolve_paths(desc: &mut FileDesc, dir: &Path) {
    let fix = |p: &mut PathBuf| {
        if p.is_relative() {
            *p = dir.join(&*p);
        }
    };
    for s in &mut desc.shapes {
        if let ShapeDesc::Obj { path, .. } | ShapeDesc::Mesh { path, .. } = s {
            fix(path);
        }
    }
    for inc in &mut desc.include {
        fix(inc);
    }
    for t in desc.textures.iter_mut().chain(desc.media.iter_mut()) {
        for key in ["filename", "albedo_filename"] {
            if let Some(caustic_core::registry::ParamValue::String(f)) = t.params.values.get_mut(key) {
                if !f.is_empty() {
                    let p = dir.join(&*f);
                    *f = p.to_string_lossy().into_owned();
                }
            }
        }
    }
}

/// Line and column of the first occurrence of `needle` at or after byte
/// `from`.
fn find(text: &str, needle: &str, from: usize, path: &Path) -> Option<(usize, Location)> {
    let i = from + text.get(from..)?.find(needle)?;
    let before = &text[..i];
    let line = before.matches('\n').count() + 1;
    let col = i - before.rfind('\n').map_or(0, |n| n + 1) + 1;
    Some((i, Location::new(path, line as u32, col as u32)))
}

fn locate_items(desc: &mut FileDesc, text: &str, path: &Path) {
    let locate_params = |params: &mut caustic_core::registry::Params, from: usize| {
        let names: Vec<String> = params.values.keys().cloned().collect();
        for n in names {
            if let Some((_, loc)) = find(text, &format!("\"{n}\""), from, path) {
                params.locations.0.insert(n, loc);
            }
        }
    };
    for items in [&mut desc.textures, &mut desc.materials] {
        for it in items.iter_mut() {
            if let Some((at, loc)) = find(text, &format!("\"{}\"", it.name), 0, path) {
                it.origin = Origin::at(loc);
                locate_params(&mut it.params, at);
            }
        }
    }
    if let Some(i) = &mut desc.integrator {
        if let Some((at, loc)) = find(text, "integrator", 0, path) {
            i.origin = Origin::at(loc);
            locate_params(&mut i.params, at);
        }
    }
    let mut from = 0;
    for l in &mut desc.lights {
        let (key, origin) = match l {
            LightDesc::Area { material, origin, .. } => (format!("\"{material}\""), origin),
            LightDesc::Named(n) => (format!("\"{}\"", n.kind), &mut n.origin),
        };
        if let Some((at, loc)) = find(text, &key, from, path) {
            *origin = Origin::at(loc);
            from = at + 1;
        }
        if let LightDesc::Named(n) = l {
            locate_params(&mut n.params, from.saturating_sub(1));
        }
    }
}
