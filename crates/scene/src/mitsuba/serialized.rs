//! Mitsuba's `.serialized` meshes (Mitsuba 0.4+ and 3; file versions 3
//! and 4), read into the same [`ObjMesh`] an OBJ becomes.
//!
//! A file holds one or more shapes back to back, each a little-endian
//! header (`u16` 0x041C, `u16` version) and a zlib stream; after the last
//! shape, a dictionary of the shapes' byte offsets (`u64` each in
//! version 4, `u32` in version 3) and their count (`u32`) ends the file.
//! The stream holds `u32` flags, in version 4 the shape's name
//! (NUL-terminated), `u64` vertex and triangle counts, then per-vertex
//! positions, normals (flag 0x0001), UVs (0x0002) and colours (0x0008) as
//! `f32` (flag 0x1000) or `f64` (0x2000), then the triangles' indices as
//! `u32` (in both versions, as Mitsuba reads them).
//!
//! Without normals (and without `face_normals`) Mitsuba computes smooth
//! vertex normals; so do we, weighting each face by its angle at the
//! vertex as Mitsuba does. With `face_normals` the mesh has none (flat
//! shading).

use crate::obj::{ObjMesh, NONE};
use caustic_core::error::{Error, ErrorKind, Location, Result};
use caustic_core::math::{Vec2, Vec3};
use std::io::Read;
use std::path::Path;

const MAGIC: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x0001;
const HAS_UVS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const SINGLE: u32 = 0x1000;
const DOUBLE: u32 = 0x2000;

/// Reads shape `shape_index` of a `.serialized` file.
pub fn load_serialized(path: &Path, shape_index: u32, face_normals: bool) -> Result<ObjMesh> {
    crate::limits::check_size(path, crate::limits::MAX_MESH_BYTES, "a .serialized file")?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_serialized(&bytes, shape_index, face_normals, path)
}

fn bad(path: &Path, msg: impl Into<String>) -> Error {
    Error::new(ErrorKind::Syntax, msg).or_at(Location::file(path))
}

/// Parses the bytes of a `.serialized` file; `path` names it in messages.
pub fn parse_serialized(bytes: &[u8], shape_index: u32, face_normals: bool, path: &Path) -> Result<ObjMesh> {
    let u16_at = |i: usize| bytes.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let (magic, version) = (u16_at(0), u16_at(2));
    if magic != Some(MAGIC) {
        return Err(bad(path, "not a Mitsuba .serialized mesh (its first two bytes are not 0x041C)"));
    }
    let version = version.unwrap_or(0);
    if version != 3 && version != 4 {
        return Err(bad(path, format!("unsupported .serialized version {version}: Mitsuba writes 3 and 4")));
    }
    let offset = shape_offset(bytes, version, shape_index, path)?;
    let head = bytes.get(offset..offset + 4).ok_or_else(|| bad(path, "a shape offset past the end of the file"))?;
    if u16::from_le_bytes([head[0], head[1]]) != MAGIC {
        return Err(bad(path, format!("shape {shape_index}: no shape header at byte {offset}")));
    }
    let shape_version = u16::from_le_bytes([head[2], head[3]]);
    let mut data = Vec::new();
    flate2::read::ZlibDecoder::new(&bytes[offset + 4..])
        .read_to_end(&mut data)
        .map_err(|e| bad(path, format!("shape {shape_index}: cannot inflate its data: {e}")))?;
    decode(&data, shape_version, face_normals, path).map_err(|m| bad(path, format!("shape {shape_index}: {m}")))
}

/// Byte offset of shape `index`, from the dictionary at the end (a file
/// without one holds a single shape at offset 0).
fn shape_offset(bytes: &[u8], version: u16, index: u32, path: &Path) -> Result<usize> {
    let n = bytes.len();
    let count = n.checked_sub(4).map(|i| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize);
    let width = if version == 4 { 8 } else { 4 };
    let table = count.and_then(|c| c.checked_mul(width)).and_then(|t| n.checked_sub(4 + t));
    match (count, table) {
        (Some(count), Some(start)) if count > 0 => {
            if index as usize >= count {
                return Err(bad(
                    path,
                    format!("shape_index {index} is out of range: the file holds {count} shapes (0..{})", count - 1),
                ));
            }
            let at = start + index as usize * width;
            let off = if width == 8 {
                u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize
            } else {
                u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize
            };
            if off + 4 > start {
                return Err(bad(path, format!("shape {index}: its offset {off} lies past the shape data")));
            }
            Ok(off)
        }
        _ if index == 0 => Ok(0),
        _ => Err(bad(path, format!("shape_index {index}: the file has no shape dictionary"))),
    }
}

/// A little-endian cursor over the inflated stream.
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> std::result::Result<&[u8], String> {
        let s = self.b.get(self.at..self.at.checked_add(n).ok_or("a count too large")?);
        let s = s.ok_or_else(|| format!("its data ends early (wanted {n} bytes at {})", self.at))?;
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn reals(&mut self, n: usize, double: bool) -> std::result::Result<Vec<f32>, String> {
        let w = if double { 8 } else { 4 };
        let s = self.take(n.checked_mul(w).ok_or("a count too large")?)?;
        Ok(if double {
            s.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap()) as f32).collect()
        } else {
            s.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
        })
    }
}

fn decode(data: &[u8], version: u16, face_normals: bool, path: &Path) -> std::result::Result<ObjMesh, String> {
    let mut c = Cursor { b: data, at: 0 };
    let flags = c.u32()?;
    if version == 4 {
        let end = data[c.at..].iter().position(|&b| b == 0).ok_or("its name has no terminating NUL")?;
        c.at += end + 1;
    }
    let double = match (flags & SINGLE != 0, flags & DOUBLE != 0) {
        (true, false) => false,
        (false, true) => true,
        _ => return Err(format!("flags 0x{flags:04x} name neither single nor double precision")),
    };
    let (nv, nt) = (c.u64()?, c.u64()?);
    let nv = usize::try_from(nv).map_err(|_| "too many vertices")?;
    let nt = usize::try_from(nt).map_err(|_| "too many triangles")?;
    let positions = c.reals(nv.checked_mul(3).ok_or("too many vertices")?, double)?;
    let normals = if flags & HAS_NORMALS != 0 { Some(c.reals(nv * 3, double)?) } else { None };
    let uvs = if flags & HAS_UVS != 0 { Some(c.reals(nv * 2, double)?) } else { None };
    if flags & HAS_COLORS != 0 {
        c.reals(nv * 3, double)?;
    }
    // No more than the data can hold (12 bytes a triangle): the count is
    // the file's word.
    let mut indices = Vec::with_capacity(nt.min((data.len() - c.at) / 12) * 3);
    for _ in 0..nt.checked_mul(3).ok_or("too many triangles")? {
        let i = c.u32()? as usize;
        if i >= nv {
            return Err(format!("a triangle names vertex {i} of {nv}"));
        }
        indices.push(i);
    }
    let positions: Vec<Vec3> = positions.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    let normals = normals.map(|n| n.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect());
    let uvs = uvs.map(|t| t.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect());
    Ok(indexed_mesh(path, &positions, normals, uvs, &indices, face_normals))
}

/// An [`ObjMesh`] (one material slot) from indexed triangles, as Mitsuba
/// makes its meshes: without `normals` (and without `face_normals`) smooth
/// vertex normals; with `face_normals` none. Degenerate and non-finite
/// triangles are dropped and counted; indices must be in range.
pub(crate) fn indexed_mesh(
    path: &Path,
    positions: &[Vec3],
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    indices: &[usize],
    face_normals: bool,
) -> ObjMesh {
    let nt = indices.len() / 3;
    let vertex_normals: Option<Vec<Vec3>> = if face_normals {
        None
    } else {
        Some(normals.unwrap_or_else(|| smooth_normals(positions.len(), indices, |i| positions[i])))
    };
    let mut m = ObjMesh {
        path: path.to_path_buf(),
        tris: Vec::with_capacity(nt),
        normal_ids: Vec::with_capacity(nt),
        uv_ids: Vec::with_capacity(nt),
        material_ids: Vec::with_capacity(nt),
        normals: Vec::new(),
        uvs: Vec::new(),
        material_names: Vec::new(),
        mtllibs: Vec::new(),
        dropped_degenerate: 0,
        dropped_non_finite: 0,
    };
    for t in indices.chunks_exact(3) {
        let v = [positions[t[0]], positions[t[1]], positions[t[2]]];
        if !v.iter().all(|q| q.is_finite()) {
            m.dropped_non_finite += 1;
            continue;
        }
        let ng = (v[1] - v[0]).cross(v[2] - v[0]);
        if !(ng.length_squared() > 0.0) || !ng.is_finite() {
            m.dropped_degenerate += 1;
            continue;
        }
        let ng = ng.normalize();
        m.tris.push(v);
        m.material_ids.push(NONE);
        m.normal_ids.push(match &vertex_normals {
            Some(vn) => {
                let fix = |n: Vec3| if n.is_finite() && n.length_squared() > 1e-12 { n.normalize() } else { ng };
                m.normals.push([fix(vn[t[0]]), fix(vn[t[1]]), fix(vn[t[2]])]);
                (m.normals.len() - 1) as u32
            }
            None => NONE,
        });
        m.uv_ids.push(match &uvs {
            Some(uv) => {
                let q = |i: usize| if uv[i].is_finite() { uv[i] } else { Vec2::ZERO };
                m.uvs.push([q(t[0]), q(t[1]), q(t[2])]);
                (m.uvs.len() - 1) as u32
            }
            None => NONE,
        });
    }
    m
}

/// Vertex normals as the sum of the faces' normals around each vertex,
/// each weighted by the face's angle there (Mitsuba's rule).
pub(crate) fn smooth_normals(nv: usize, indices: &[usize], p: impl Fn(usize) -> Vec3) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; nv];
    for t in indices.chunks_exact(3) {
        let v = [p(t[0]), p(t[1]), p(t[2])];
        let face = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
        for k in 0..3 {
            let (a, b) = ((v[(k + 1) % 3] - v[k]).normalize_or_zero(), (v[(k + 2) % 3] - v[k]).normalize_or_zero());
            let angle = a.dot(b).clamp(-1.0, 1.0).acos();
            n[t[k]] += face * angle;
        }
    }
    n
}

/// A file of `version` with two shapes: a unit quad (two triangles) and
/// one triangle at z = 5.
#[cfg(test)]
pub(crate) fn test_file(version: u16) -> Vec<u8> {
    tests::write(version, &tests::two_shapes(), false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A shape's positions and triangles.
    pub(crate) type Part = (Vec<[f32; 3]>, Vec<[u32; 3]>);

    /// A file with the given shapes in `version`.
    pub(crate) fn write(version: u16, shapes: &[Part], normals: bool) -> Vec<u8> {
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for (verts, tris) in shapes {
            offsets.push(out.len() as u64);
            out.extend(MAGIC.to_le_bytes());
            out.extend(version.to_le_bytes());
            let mut s = Vec::new();
            let flags = SINGLE | if normals { HAS_NORMALS } else { 0 };
            s.extend(flags.to_le_bytes());
            if version == 4 {
                s.extend(b"mesh\0");
            }
            s.extend((verts.len() as u64).to_le_bytes());
            s.extend((tris.len() as u64).to_le_bytes());
            verts.iter().flatten().for_each(|x| s.extend(x.to_le_bytes()));
            if normals {
                verts.iter().for_each(|_| [0.0f32, 0.0, 1.0].iter().for_each(|x| s.extend(x.to_le_bytes())));
            }
            tris.iter().flatten().for_each(|i| s.extend(i.to_le_bytes()));
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(&s).unwrap();
            out.extend(z.finish().unwrap());
        }
        for o in &offsets {
            if version == 4 {
                out.extend(o.to_le_bytes());
            } else {
                out.extend((*o as u32).to_le_bytes());
            }
        }
        out.extend((shapes.len() as u32).to_le_bytes());
        out
    }

    pub(crate) fn two_shapes() -> Vec<Part> {
        let quad = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let tri = vec![[0.0, 0.0, 5.0], [2.0, 0.0, 5.0], [0.0, 2.0, 5.0]];
        vec![(quad, vec![[0, 1, 2], [0, 2, 3]]), (tri, vec![[0, 1, 2]])]
    }

    #[test]
    fn both_versions_read_each_shape_by_index() {
        for version in [3, 4] {
            let bytes = write(version, &two_shapes(), false);
            let p = Path::new("t.serialized");
            let a = parse_serialized(&bytes, 0, false, p).unwrap();
            let b = parse_serialized(&bytes, 1, false, p).unwrap();
            assert_eq!(a.tris.len(), 2, "version {version}");
            assert_eq!(b.tris.len(), 1);
            assert_eq!(b.tris[0][1], Vec3::new(2.0, 0.0, 5.0));
            // No normals in the file: smooth ones, here the plane's.
            assert!(a.normals.iter().flatten().all(|n| (*n - Vec3::Z).length() < 1e-6));
            let flat = parse_serialized(&bytes, 0, true, p).unwrap();
            assert!(flat.normals.is_empty() && flat.normal_ids.iter().all(|&i| i == NONE));
            let e = parse_serialized(&bytes, 2, false, p).err().expect("out of range").to_string();
            assert!(e.contains("holds 2 shapes"), "{e}");
        }
    }

    #[test]
    fn smooth_normals_of_a_bent_strip_average_by_angle() {
        // Two faces meeting at a right angle along the edge 0-1.
        let v = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let idx = [0, 1, 2, 1, 0, 3];
        let n = smooth_normals(4, &idx, |i| v[i]);
        let e = n[0].normalize();
        assert!((e - Vec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-6, "{e}");
    }

    #[test]
    fn damaged_files_are_errors_not_panics() {
        let p = Path::new("t.serialized");
        let good = write(4, &two_shapes(), true);
        for cut in [0, 1, 3, 4, 10, good.len() / 2, good.len() - 5, good.len() - 1] {
            let _ = parse_serialized(&good[..cut], 0, false, p);
            let _ = parse_serialized(&good[..cut], 1, false, p);
        }
        assert!(parse_serialized(b"PK\x03\x04", 0, false, p).err().expect("not a mesh").to_string().contains("0x041C"));
    }
}
