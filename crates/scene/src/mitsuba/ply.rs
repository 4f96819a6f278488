//! Stanford PLY meshes (ASCII and binary, through `ply-rs-bw`) for
//! Mitsuba's `ply` shape: `vertex` elements with `x`, `y`, `z`, optional
//! `nx`, `ny`, `nz` and `u`/`v` (or `s`/`t`, `texture_u`/`texture_v`),
//! and `face` elements with a `vertex_indices` (or `vertex_index`) list;
//! polygons are fanned from their first corner. Without normals the mesh
//! gets Mitsuba's smooth ones (see [`super::serialized::indexed_mesh`]).

use super::serialized::indexed_mesh;
use crate::obj::ObjMesh;
use caustic_core::error::{Error, ErrorKind, Location, Result};
use caustic_core::math::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Encoding, Header, Property, PropertyType, ScalarType};
use std::path::Path;

fn scalar(p: &Property) -> Option<f64> {
    Some(match p {
        Property::Char(x) => *x as f64,
        Property::UChar(x) => *x as f64,
        Property::Short(x) => *x as f64,
        Property::UShort(x) => *x as f64,
        Property::Int(x) => *x as f64,
        Property::UInt(x) => *x as f64,
        Property::Float(x) => *x as f64,
        Property::Double(x) => *x,
        _ => return None,
    })
}

fn list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
        _ => return None,
    })
}

/// The header's element counts must fit in the file (the reader reserves
/// memory for them before reading: a 200-byte file claiming 4e9 vertices
/// would ask for 288 GB), and the faces in [`crate::limits::MAX_TRIANGLES`].
/// Each element takes at least its scalars' and list lengths' bytes in a
/// binary file, and a character and a separator per property in an ASCII
/// one.
fn check_counts(header: &Header, size: u64) -> std::result::Result<(), String> {
    let bytes = |t: &ScalarType| match t {
        ScalarType::Char | ScalarType::UChar => 1u64,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    };
    let mut need = 0u64;
    for (name, e) in &header.elements {
        let each: u64 = match header.encoding {
            Encoding::Ascii => 2 * e.properties.len() as u64,
            _ => e
                .properties
                .values()
                .map(|p| match &p.data_type {
                    PropertyType::Scalar(t) => bytes(t),
                    PropertyType::List(n, _) => bytes(n),
                })
                .sum(),
        };
        need = need.saturating_add((e.count as u64).saturating_mul(each.max(1)));
        if need > size {
            return Err(format!(
                "the header declares {} '{name}' elements, more than the file's {size} bytes can hold",
                e.count
            ));
        }
        if name == "face" && e.count > crate::limits::MAX_TRIANGLES {
            return Err(format!("{} faces: at most {} triangles are rendered", e.count, crate::limits::MAX_TRIANGLES));
        }
    }
    Ok(())
}

fn get(e: &DefaultElement, names: &[&str]) -> Option<f32> {
    names.iter().find_map(|n| e.get(*n)).and_then(scalar).map(|x| x as f32)
}

/// Reads a PLY file into a single-material mesh.
pub fn load_ply(path: &Path, face_normals: bool) -> Result<ObjMesh> {
    let bad = |msg: String| Error::new(ErrorKind::Syntax, msg).or_at(Location::file(path));
    crate::limits::check_size(path, crate::limits::MAX_MESH_BYTES, "a PLY file")?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let parser = Parser::<DefaultElement>::new();
    let mut reader = std::io::BufReader::new(file);
    // ply-rs is a dependency, compiled with us: a panic of its own (found
    // by fuzzing: 2.0.3 unwraps a count that overflows, as in "element
    // vertex 99999999999999999999") becomes an error naming the file.
    fn contained<T>(f: impl FnOnce() -> std::io::Result<T>) -> std::result::Result<T, String> {
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(e)) => Err(format!("not a readable PLY file: {e}")),
            Err(_) => Err("the PLY reader failed on this file".into()),
        }
    }
    let header = contained(|| parser.read_header(&mut reader)).map_err(bad)?;
    check_counts(&header, size).map_err(bad)?;
    let payload = contained(|| parser.read_payload(&mut reader, &header)).map_err(bad)?;
    let vertices = payload.get("vertex").ok_or_else(|| bad("no 'vertex' element".into()))?;
    let faces = payload.get("face").ok_or_else(|| bad("no 'face' element".into()))?;
    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        match (get(v, &["x"]), get(v, &["y"]), get(v, &["z"])) {
            (Some(x), Some(y), Some(z)) => positions.push(Vec3::new(x, y, z)),
            _ => return Err(bad(format!("vertex {i} lacks x, y or z"))),
        }
    }
    let normals: Option<Vec<Vec3>> =
        vertices.iter().map(|v| Some(Vec3::new(get(v, &["nx"])?, get(v, &["ny"])?, get(v, &["nz"])?))).collect();
    let uvs: Option<Vec<Vec2>> = vertices
        .iter()
        .map(|v| Some(Vec2::new(get(v, &["u", "s", "texture_u"])?, get(v, &["v", "t", "texture_v"])?)))
        .collect();
    let mut indices = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        let corners = ["vertex_indices", "vertex_index"]
            .iter()
            .find_map(|n| face.get(*n))
            .and_then(list)
            .ok_or_else(|| bad(format!("face {f} has no vertex_indices list")))?;
        if let Some(&i) = corners.iter().find(|&&i| i < 0 || i as usize >= positions.len()) {
            return Err(bad(format!("face {f} names vertex {i} of {}", positions.len())));
        }
        for k in 1..corners.len().saturating_sub(1) {
            indices.extend([corners[0] as usize, corners[k] as usize, corners[k + 1] as usize]);
        }
    }
    Ok(indexed_mesh(path, &positions, normals, uvs, &indices, face_normals))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &[u8]) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("caustic-ply-{}-{name}.ply", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn ascii_quads_fan_into_triangles_with_their_normals_and_uvs() {
        let text = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n1 1 0 0 0 1 1 1\n0 1 0 0 0 1 0 1\n4 0 1 2 3\n";
        let m = load_ply(&write("ascii", text), false).unwrap();
        assert_eq!(m.tris.len(), 2);
        assert!(m.normals.iter().flatten().all(|n| *n == Vec3::Z));
        assert_eq!(m.uvs[1][1], Vec2::new(1.0, 1.0));
    }

    #[test]
    fn binary_files_read_and_bad_indices_are_errors() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            v.iter().for_each(|x| b.extend(x.to_le_bytes()));
        }
        b.push(3);
        [0u32, 1, 2].iter().for_each(|i| b.extend(i.to_le_bytes()));
        let m = load_ply(&write("binary", &b), false).unwrap();
        assert_eq!(m.tris.len(), 1);
        // No normals in the file: smooth ones, the face's here.
        assert!((m.normals[0][0] - Vec3::Z).length() < 1e-6);
        let n = b.len();
        b[n - 4..].copy_from_slice(&7u32.to_le_bytes());
        let e = load_ply(&write("bad", &b), false).err().expect("vertex 7 of 3").to_string();
        assert!(e.contains("names vertex 7 of 3"), "{e}");
        let e = load_ply(&write("junk", b"not a ply"), false).err().expect("junk").to_string();
        assert!(e.contains("not a readable PLY"), "{e}");
    }
}
