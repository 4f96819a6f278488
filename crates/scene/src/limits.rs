//! Hard limits on what a file may make the readers do, each checked before
//! the work it bounds, each an error naming the file, the limit and what
//! the file asked for. They stop hostile or broken files (and a mistyped
//! path to a video file), not real scenes: every limit is far above the
//! largest scene we know of.
//!
//! | limit | value | checked |
//! |---|---|---|
//! | scene file (XML, RON, MTL, spectrum) size | [`MAX_TEXT_BYTES`] | from the file's size, before reading |
//! | mesh file (OBJ, PLY, `.serialized`) size | [`MAX_MESH_BYTES`] | from the file's size, before reading |
//! | XML element nesting | [`MAX_NESTING`] | by a scan before parsing (the XML parser recurses per level, and 100k levels overflow its stack) |
//! | RON nesting | [`MAX_NESTING`] | by the RON parser's recursion limit |
//! | triangles in a scene | [`MAX_TRIANGLES`] | before the geometry is gathered (a triangle's index is 32 bits) |
//! | image side, pixels, decoding memory | `images::MAX_IMAGE_SIDE`, `images::MAX_IMAGE_PIXELS`, `images::MAX_PIXELS_PER_BYTE`, `images::MAX_IMAGE_BYTES` | from the image's header, before decoding; EXR tiles, chunks, layers and channels from its headers (`images::check_exr_header`) |
//! | include depth | cycles are errors | `include` |

use caustic_core::error::{Error, Location, Result};
use std::path::Path;

/// Scene descriptions, MTL libraries, spectrum files.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;
/// OBJ, PLY and `.serialized` meshes.
pub const MAX_MESH_BYTES: u64 = 16 << 30;
/// Elements inside elements (XML), or values inside values (RON). Real
/// scenes nest fewer than 20 deep.
pub const MAX_NESTING: usize = 256;
/// Triangles in one scene: a billion (some 100 GB of geometry and BVH).
pub const MAX_TRIANGLES: usize = 1 << 30;

fn bytes(n: u64) -> String {
    match n {
        n if n >= 1 << 30 => format!("{:.1} GiB", n as f64 / (1u64 << 30) as f64),
        n => format!("{:.1} MiB", n as f64 / (1u64 << 20) as f64),
    }
}

/// The file's size, if it is at most `max` bytes.
pub fn check_size(path: &Path, max: u64, what: &str) -> Result<()> {
    let len = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    if len > max {
        return Err(Error::at(
            Location::file(path),
            format!("{} is too large for {what}: at most {} are read", bytes(len), bytes(max)),
        ));
    }
    Ok(())
}

/// Reads a text file (a scene description, an MTL) of at most
/// [`MAX_TEXT_BYTES`].
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    check_size(path, MAX_TEXT_BYTES, what)?;
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// An error if XML `text` nests elements deeper than [`MAX_NESTING`], at
/// the element that goes past it. A linear scan that skips comments,
/// CDATA, processing instructions, declarations and quoted attribute
/// values; on malformed text it may count wrong, and the parser then
/// reports the malformation.
pub fn check_xml_nesting(text: &str, path: &Path) -> Result<()> {
    let b = text.as_bytes();
    let (mut i, mut depth) = (0usize, 0usize);
    let skip_to = |from: usize, end: &[u8]| -> usize {
        b[from..].windows(end.len()).position(|w| w == end).map_or(b.len(), |k| from + k + end.len())
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            i = skip_to(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(i + 2, b">");
        } else {
            // A start tag: to its end, past quoted values.
            let start = i;
            let mut j = i + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (Some(q), c) if c == q => quote = None,
                    (Some(_), _) => {}
                    (None, c @ (b'"' | b'\'')) => quote = Some(c),
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let empty = j > start + 1 && b[j - 1] == b'/';
            if !empty {
                depth += 1;
                if depth > MAX_NESTING {
                    let line = 1 + b[..start].iter().filter(|&&c| c == b'\n').count();
                    let col = start - b[..start].iter().rposition(|&c| c == b'\n').map_or(0, |k| k + 1) + 1;
                    return Err(Error::at(
                        Location::new(path, line as u32, col as u32),
                        format!("elements are nested more than {MAX_NESTING} deep here"),
                    ));
                }
            }
            i = j + 1;
        }
    }
    Ok(())
}

/// An error if a scene would have more than [`MAX_TRIANGLES`] triangles
/// (the scene file is named by the caller).
pub fn check_triangles(n: usize) -> Result<()> {
    if n > MAX_TRIANGLES {
        return Err(Error::invalid(format!("the scene has {n} triangles: at most {MAX_TRIANGLES} are rendered")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deep(n: usize) -> String {
        "<a>".repeat(n) + &"</a>".repeat(n)
    }

    #[test]
    fn nesting_is_counted_past_comments_quotes_and_empty_elements() {
        let p = Path::new("x.xml");
        assert!(check_xml_nesting(&deep(MAX_NESTING), p).is_ok());
        let e = check_xml_nesting(&format!("<s>\n  {}", deep(MAX_NESTING)), p).unwrap_err().to_string();
        assert!(e.contains("x.xml:2:") && e.contains("nested more than 256"), "{e}");
        // None of these open an element.
        let flat = "<e a='<b>' c=\"</d>\"/><!-- <f> --><![CDATA[<g>]]><?pi <h>?>".repeat(1000);
        assert!(check_xml_nesting(&format!("<r>{flat}</r>"), p).is_ok());
    }
}
