//! Stanford PLY meshes (ASCII and binary; the header through `ply-rs-bw`,
//! the payload by our own `Payload` reader) for Mitsuba's `ply` shape:
//! `vertex` elements with `x`, `y`, `z`, optional `nx`, `ny`, `nz` and
//! `u`/`v` (or `s`/`t`, `texture_u`/`texture_v`), and `face` elements with
//! a `vertex_indices` (or `vertex_index`) list; polygons are fanned from
//! their first corner. Without normals the mesh gets Mitsuba's smooth ones
//! (see [`super::serialized::indexed_mesh`]).

use super::serialized::indexed_mesh;
use crate::obj::ObjMesh;
use caustic_core::error::{Error, ErrorKind, Location, Result};
use caustic_core::math::{Vec2, Vec3};
use ply_rs_bw::ply::{Encoding, Header, PropertyType, ScalarType};
use std::io::BufRead;
use std::path::Path;

/// The header's element counts must fit in the file (ply-rs's payload
/// reader reserved memory for them before reading: a 200-byte file
/// claiming 4e9 vertices asked for 288 GB), and the faces in
/// [`crate::limits::MAX_TRIANGLES`].
/// Each element takes at least its scalars' and list lengths' bytes in a
/// binary file, and a character and a separator per property in an ASCII
/// one.
fn check_counts(header: &Header, size: u64) -> std::result::Result<(), String> {
    let bytes = |t: &ScalarType| bytes_of(t) as u64;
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

fn bytes_of(t: &ScalarType) -> usize {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

fn is_integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

/// One property's value: a number, or a list of numbers.
enum Value {
    Scalar(f64),
    List(Vec<f64>),
}

/// The payload, element by element, as `f64`s: read here rather than by
/// ply-rs, whose reader reserves a list's memory from the count the file
/// claims (a face claiming 4e9 indices aborted on a 171 GB allocation,
/// found by fuzzing). A list here may claim no more values than the rest
/// of the file (binary) or of its line (ASCII) holds.
struct Payload<'h> {
    header: &'h Header,
    /// Per element, per instance, per property.
    elements: Vec<Vec<Vec<Value>>>,
}

impl Payload<'_> {
    fn read<'h>(header: &'h Header, r: &mut impl BufRead, mut left: u64) -> std::result::Result<Payload<'h>, String> {
        let big = match header.encoding {
            Encoding::Ascii => None,
            Encoding::BinaryBigEndian => Some(true),
            Encoding::BinaryLittleEndian => Some(false),
        };
        let mut elements = Vec::with_capacity(header.elements.len());
        let mut line = String::new();
        for (name, e) in &header.elements {
            let mut items = Vec::with_capacity(e.count);
            for i in 0..e.count {
                let end = || format!("the file ends inside '{name}' element {i}");
                let mut values = Vec::with_capacity(e.properties.len());
                match big {
                    Some(big) => {
                        let mut scalar = |t: &ScalarType, left: &mut u64| -> std::result::Result<f64, String> {
                            let n = bytes_of(t);
                            if (n as u64) > *left {
                                return Err(end());
                            }
                            *left -= n as u64;
                            let mut b = [0u8; 8];
                            r.read_exact(&mut b[..n]).map_err(|_| end())?;
                            if big {
                                b[..n].reverse();
                            }
                            Ok(match t {
                                ScalarType::Char => b[0] as i8 as f64,
                                ScalarType::UChar => b[0] as f64,
                                ScalarType::Short => i16::from_le_bytes([b[0], b[1]]) as f64,
                                ScalarType::UShort => u16::from_le_bytes([b[0], b[1]]) as f64,
                                ScalarType::Int => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                                ScalarType::UInt => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                                ScalarType::Float => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                                ScalarType::Double => f64::from_le_bytes(b),
                            })
                        };
                        for p in e.properties.values() {
                            values.push(match &p.data_type {
                                PropertyType::Scalar(t) => Value::Scalar(scalar(t, &mut left)?),
                                PropertyType::List(ct, t) => {
                                    let n = scalar(ct, &mut left)?;
                                    if !(n >= 0.0) || n * bytes_of(t) as f64 > left as f64 {
                                        return Err(format!(
                                            "'{name}' element {i}: a list of {n} values, more than the rest of the file holds"
                                        ));
                                    }
                                    let v = (0..n as usize).map(|_| scalar(t, &mut left)).collect::<Result<_, _>>()?;
                                    Value::List(v)
                                }
                            });
                        }
                    }
                    None => {
                        line.clear();
                        if r.read_line(&mut line).map_err(|e| e.to_string())? == 0 {
                            return Err(end());
                        }
                        let mut words = line.split_whitespace();
                        let mut number = |what: &str| -> std::result::Result<f64, String> {
                            let w = words.next().ok_or_else(|| format!("'{name}' element {i}: {what} missing"))?;
                            w.parse::<f64>().map_err(|_| format!("'{name}' element {i}: '{w}' is not a number"))
                        };
                        for (pname, p) in &e.properties {
                            values.push(match &p.data_type {
                                PropertyType::Scalar(_) => Value::Scalar(number(pname)?),
                                PropertyType::List(..) => {
                                    let n = number(pname)?;
                                    // Each value takes at least two characters of the line.
                                    if !(n >= 0.0) || n > line.len() as f64 / 2.0 {
                                        return Err(format!(
                                            "'{name}' element {i}: a list of {n} values on a line of {} characters",
                                            line.len()
                                        ));
                                    }
                                    Value::List((0..n as usize).map(|_| number(pname)).collect::<Result<_, _>>()?)
                                }
                            });
                        }
                    }
                }
                items.push(values);
            }
            elements.push(items);
        }
        Ok(Payload { header, elements })
    }

    /// The instances of element `name`, with the index of each property.
    fn element(&self, name: &str) -> Option<(&[Vec<Value>], Vec<&str>)> {
        let k = self.header.elements.get_index_of(name)?;
        let props = self.header.elements[k].properties.keys().map(String::as_str).collect();
        Some((&self.elements[k], props))
    }
}

/// Reads a PLY file into a single-material mesh.
pub fn load_ply(path: &Path, face_normals: bool) -> Result<ObjMesh> {
    let bad = |msg: String| Error::new(ErrorKind::Syntax, msg).or_at(Location::file(path));
    crate::limits::check_size(path, crate::limits::MAX_MESH_BYTES, "a PLY file")?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut reader = std::io::BufReader::new(file);
    // ply-rs reads the header. It is a dependency, compiled with us: a
    // panic of its own (found by fuzzing: 2.0.3 unwraps a count that
    // overflows, as in "element vertex 99999999999999999999") becomes an
    // error naming the file.
    let header = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new().read_header(&mut reader)
    })) {
        Ok(Ok(h)) => h,
        Ok(Err(e)) => return Err(bad(format!("not a readable PLY file: {e}"))),
        Err(_) => return Err(bad("the PLY reader failed on this file".into())),
    };
    check_counts(&header, size).map_err(bad)?;
    let at = std::io::Seek::stream_position(&mut reader).map_err(|e| Error::io(path, e))?;
    let payload = Payload::read(&header, &mut reader, size.saturating_sub(at)).map_err(bad)?;
    let (vertices, vprops) = payload.element("vertex").ok_or_else(|| bad("no 'vertex' element".into()))?;
    let (faces, fprops) = payload.element("face").ok_or_else(|| bad("no 'face' element".into()))?;
    let slot = |names: &[&str]| names.iter().find_map(|n| vprops.iter().position(|p| p == n));
    let scalar = |v: &[Value], k: Option<usize>| match k.map(|k| &v[k]) {
        Some(Value::Scalar(x)) => Some(*x as f32),
        _ => None,
    };
    let (x, y, z) = (slot(&["x"]), slot(&["y"]), slot(&["z"]));
    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        match (scalar(v, x), scalar(v, y), scalar(v, z)) {
            (Some(x), Some(y), Some(z)) => positions.push(Vec3::new(x, y, z)),
            _ => return Err(bad(format!("vertex {i} lacks x, y or z"))),
        }
    }
    let (nx, ny, nz) = (slot(&["nx"]), slot(&["ny"]), slot(&["nz"]));
    let normals: Option<Vec<Vec3>> =
        vertices.iter().map(|v| Some(Vec3::new(scalar(v, nx)?, scalar(v, ny)?, scalar(v, nz)?))).collect();
    let (u, w) = (slot(&["u", "s", "texture_u"]), slot(&["v", "t", "texture_v"]));
    let uvs: Option<Vec<Vec2>> = vertices.iter().map(|v| Some(Vec2::new(scalar(v, u)?, scalar(v, w)?))).collect();
    // The corner list: an integer list named vertex_indices or vertex_index.
    let corner_slot = ["vertex_indices", "vertex_index"].iter().find_map(|n| {
        let k = fprops.iter().position(|p| p == n)?;
        let face_def = &header.elements["face"];
        matches!(&face_def.properties[k].data_type, PropertyType::List(_, t) if is_integer(t)).then_some(k)
    });
    let mut indices = Vec::with_capacity(faces.len().min(1 << 24) * 3);
    for (f, face) in faces.iter().enumerate() {
        let corners = match corner_slot.map(|k| &face[k]) {
            Some(Value::List(c)) => c,
            _ => return Err(bad(format!("face {f} has no vertex_indices list"))),
        };
        if let Some(&i) = corners.iter().find(|&&i| i < 0.0 || i as usize >= positions.len()) {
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

    /// Counts are the file's word: a list claiming 4e9 values, or more
    /// vertices than the file holds, is an error before any allocation.
    #[test]
    fn counts_larger_than_the_file_are_errors() {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uint double vertex_indices\nend_header\n".to_vec();
        b.extend([0u8; 24]);
        b.extend(u32::MAX.to_be_bytes());
        let e = load_ply(&write("list", &b), false).err().expect("a 4e9 list").to_string();
        assert!(e.contains("a list of 4294967295 values, more than the rest of the file holds"), "{e}");
        let a = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n200 0 0 0\n";
        let e = load_ply(&write("ascii-list", a), false).err().expect("a 200 list").to_string();
        assert!(e.contains("a list of 200 values on a line of"), "{e}");
        let v = b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nend_header\n0\n";
        let e = load_ply(&write("count", v), false).err().expect("4e9 vertices").to_string();
        assert!(e.contains("4000000000 'vertex' elements, more than the file's"), "{e}");
    }
}
