//! `include`: another scene file merged into this one, in either format.
//! Included paths are relative to the including file; a file that includes
//! itself, directly or not, is an error naming the cycle.

use super::desc::FileDesc;
use caustic_core::error::{Error, ErrorKind, Location, Result};
use std::path::{Path, PathBuf};

/// Reads a scene file of either format into a `FileDesc`, includes merged.
pub fn read_file(path: &Path, stack: &mut Vec<PathBuf>) -> Result<FileDesc> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("xml") => super::xml::read_xml_file(path, stack),
        Some("ron") => super::ron::read_ron_file(path, stack),
        _ => Err(Error::at(
            Location::file(path),
            "unknown scene format: expected a .xml (course homework or native tags) or .ron file",
        )),
    }
}

/// Merges the includes `desc` names (already resolved to absolute paths).
pub fn expand(mut desc: FileDesc, path: &Path, stack: &mut Vec<PathBuf>) -> Result<FileDesc> {
    let me = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    let includes = std::mem::take(&mut desc.include);
    let mut seen = Vec::new();
    stack.push(me);
    for inc in includes {
        let canon = inc
            .canonicalize()
            .map_err(|e| Error::new(ErrorKind::Io, format!("cannot include {}: {e}", inc.display())).or_at(Location::file(path)))?;
        if let Some(i) = stack.iter().position(|p| *p == canon) {
            let cycle: Vec<String> = stack[i..].iter().chain([&canon]).map(|p| p.display().to_string()).collect();
            stack.pop();
            return Err(Error::at(Location::file(path), format!("include cycle: {}", cycle.join(" -> "))));
        }
        let sub = read_file(&inc, stack)?;
        seen.push(inc.clone());
        seen.extend(sub.include.iter().cloned());
        desc.merge_included(FileDesc { include: Vec::new(), ..sub });
    }
    stack.pop();
    desc.include = seen;
    Ok(desc)
}
