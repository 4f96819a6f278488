//! `include`: another scene file merged into this one, in either format.
//! Included paths are relative to the including file; a file that includes
//! itself, directly or not, is an error naming the cycle.

use super::desc::FileDesc;
use caustic_core::error::{Error, ErrorKind, Location, Result};
use std::path::{Path, PathBuf};

/// How a scene file is read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// Mitsuba's `-D name=value`: values for a Mitsuba scene's `$name`s,
    /// over its `<default>`s.
    pub defines: Vec<(String, String)>,
}

/// Reads a scene file of either format into a `FileDesc`, includes merged;
/// `stack` holds the files including this one (for cycle detection).
pub fn read_file(path: &Path, stack: &mut Vec<PathBuf>) -> Result<FileDesc> {
    read_file_with(path, stack, &ReadOptions::default())
}

/// As [`read_file`], with read options (Mitsuba's `-D` values). A `.xml`
/// whose root is `<scene version=..>` is a Mitsuba scene: its own reader
/// resolves its includes.
pub fn read_file_with(path: &Path, stack: &mut Vec<PathBuf>, options: &ReadOptions) -> Result<FileDesc> {
    let xml = match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("xml") => true,
        Some("ron") => false,
        _ => {
            let msg =
                "unknown scene format: expected a .xml (Mitsuba 0.5/3, course homework or native tags) or .ron file";
            return Err(Error::at(Location::file(path), msg));
        }
    };
    if xml {
        let text = crate::limits::read_text(path, "a scene file")?;
        if crate::mitsuba::is_mitsuba(&text) {
            return crate::mitsuba::read_mitsuba_file(path, &options.defines);
        }
    }
    let desc = if xml { crate::xml::read_xml_file(path)? } else { crate::ron::read_ron_file(path)? };
    let top = stack.is_empty();
    let mut desc = expand(desc, path, stack)?;
    if xml && top {
        crate::xml::add_homework_obj(&mut desc, path)?;
    }
    Ok(desc)
}

/// Merges the includes `desc` names (already resolved to absolute paths).
pub fn expand(mut desc: FileDesc, path: &Path, stack: &mut Vec<PathBuf>) -> Result<FileDesc> {
    let me = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    let includes = std::mem::take(&mut desc.include);
    let mut seen = Vec::new();
    stack.push(me);
    for inc in includes {
        let canon = inc.canonicalize().map_err(|e| {
            Error::new(ErrorKind::Io, format!("cannot include {}: {e}", inc.display())).or_at(Location::file(path))
        })?;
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
