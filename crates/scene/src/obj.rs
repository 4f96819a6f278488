//! Wavefront OBJ through tobj: triangles with their own per-corner normals
//! and UVs (the course files share no vertices), grouped by MTL material.
//!
//! Zero-area and non-finite triangles are dropped and counted. Normals of
//! zero or non-finite length fall back to the geometric normal; others are
//! normalised (some files carry unnormalised `vn`).

use crate::stamp::Stamp;
use caustic_core::error::{Error, Location, Result};
use caustic_core::math::{Vec2, Vec3};
use std::path::{Path, PathBuf};

pub struct ObjMesh {
    pub path: PathBuf,
    pub tris: Vec<[Vec3; 3]>,
    /// Per triangle: index into `normals`, or `NONE`.
    pub normal_ids: Vec<u32>,
    /// Per triangle: index into `uvs`, or `NONE`.
    pub uv_ids: Vec<u32>,
    /// Per triangle: index into `material_names`, or `NONE` (no usemtl, or
    /// one the MTL does not define).
    pub material_ids: Vec<u32>,
    pub normals: Vec<[Vec3; 3]>,
    pub uvs: Vec<[Vec2; 3]>,
    /// The MTL materials' names at load time, in the MTL's order: a
    /// re-read MTL with the same names can replace the materials without
    /// re-reading the mesh.
    pub material_names: Vec<String>,
    /// The `mtllib` files, resolved against the OBJ's folder.
    pub mtllibs: Vec<PathBuf>,
    pub dropped_degenerate: usize,
    pub dropped_non_finite: usize,
}

/// The materials of an OBJ's `mtllib` files.
#[derive(Clone, Debug, Default)]
pub struct MtlLib {
    pub materials: Vec<tobj::Material>,
    /// Folder that texture paths in the MTL are relative to.
    pub dir: PathBuf,
    /// Why the MTL could not be read, if none could.
    pub error: Option<String>,
    /// Per `mtllib` file, its stamp just before it was read.
    pub stamps: Vec<Option<Stamp>>,
}

impl MtlLib {
    pub fn names(&self) -> Vec<String> {
        self.materials.iter().map(|m| m.name.clone()).collect()
    }
}

/// Reads the MTL files as tobj does: in order, appended; an error only
/// when none could be read.
pub fn load_mtllibs(files: &[PathBuf], dir: &Path) -> MtlLib {
    let mut lib = MtlLib { dir: dir.to_path_buf(), ..Default::default() };
    let mut loaded = false;
    let mut error = None;
    for f in files {
        lib.stamps.push(Stamp::of(f));
        match load_mtl(f) {
            Ok(mats) => {
                lib.materials.extend(mats);
                loaded = true;
            }
            Err(e) => error = Some(e),
        }
    }
    if !loaded {
        lib.error = error;
    }
    lib
}

pub use caustic_core::scene::NONE;

/// One MTL file through tobj, after handling what tobj would panic on
/// (found by fuzzing: tobj 4.0.5 unwraps `Ka`/`Kd`/`Ks`/`Ke` with fewer than
/// three numbers). One number is a grey, as the MTL format defines it
/// (`Kd 0.5` is `Kd 0.5 0.5 0.5`); two are an error naming the line.
/// Errors name the file.
pub fn load_mtl(path: &Path) -> std::result::Result<Vec<tobj::Material>, String> {
    let text = crate::limits::read_text(path, "an MTL file").map_err(|e| e.to_string())?;
    let mut fixed = String::with_capacity(text.len());
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
            let rest: Vec<&str> = words.collect();
            let numbers = rest.iter().take(3).take_while(|w| w.parse::<f32>().is_ok()).count();
            match (rest.len(), numbers) {
                (_, 3) => {}
                (1, 1) => {
                    fixed += &format!("{key} {0} {0} {0}\n", rest[0]);
                    continue;
                }
                _ => {
                    return Err(format!(
                        "{}:{}: {key} needs one number (a grey) or three (r g b), found '{}'",
                        path.display(),
                        i + 1,
                        rest.join(" ")
                    ))
                }
            }
        }
        fixed += line;
        fixed.push('\n');
    }
    // tobj is a dependency, compiled with us: a panic of its own becomes an
    // error naming the file instead of taking the process down.
    let read = std::panic::catch_unwind(|| tobj::load_mtl_buf(&mut fixed.as_bytes()));
    match read {
        Ok(Ok((mats, _))) => Ok(mats),
        Ok(Err(e)) => Err(format!("{}: {e}", path.display())),
        Err(_) => Err(format!("{}: the MTL reader failed on this file", path.display())),
    }
}

/// Reads an OBJ and the MTL files it names.
pub fn load_obj(path: &Path) -> Result<(ObjMesh, MtlLib)> {
    if !path.is_file() {
        return Err(Error::io(path, std::io::Error::new(std::io::ErrorKind::NotFound, "OBJ file not found")));
    }
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    let mtl_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    // Each MTL's stamp is taken before it is read, so that a save during
    // the read is seen as a change later.
    let mtllibs = std::cell::RefCell::new(Vec::new());
    crate::limits::check_size(path, crate::limits::MAX_MESH_BYTES, "an OBJ file")?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mtl_error = std::cell::RefCell::new(None);
    let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut std::io::BufReader::new(file), &opts, |mtl: &Path| {
            let full = mtl_dir.join(mtl);
            mtllibs.borrow_mut().push((full.clone(), Stamp::of(&full)));
            // With tobj's map from names to indices, which `usemtl`
            // resolves through (its type is tobj's own).
            let named = |m: Vec<tobj::Material>| {
                let names = m.iter().enumerate().map(|(i, x)| (x.name.clone(), i)).collect();
                (m, names)
            };
            load_mtl(&full).map(named).map_err(|e| {
                *mtl_error.borrow_mut() = Some(e);
                tobj::LoadError::MaterialParseError
            })
        })
    }))
    .map_err(|_| Error::at(Location::file(path), "the OBJ reader failed on this file"))?;
    let (models, materials) = read.map_err(|e| locate_obj_error(path, e))?;
    let (mtllibs, stamps): (Vec<PathBuf>, Vec<Option<Stamp>>) = mtllibs.into_inner().into_iter().unzip();
    let lib = match materials {
        Ok(materials) => MtlLib { materials, dir: mtl_dir.clone(), error: None, stamps },
        Err(e) => {
            let error = mtl_error.into_inner().unwrap_or_else(|| format!("{e}"));
            MtlLib { materials: Vec::new(), dir: mtl_dir.clone(), error: Some(error), stamps }
        }
    };
    // tobj gives a corner without `vn`/`vt` the file's first or previous
    // one; find which faces really have them, to not invent attributes.
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let faces = scan_faces(&text);
    let total_tris: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    let face_of_tri: Option<Vec<FaceAttrs>> = (faces.iter().map(|f| f.tris as usize).sum::<usize>() == total_tris)
        .then(|| faces.iter().flat_map(|f| std::iter::repeat_n(*f, f.tris as usize)).collect());
    let mut tri_cursor = 0usize;
    let mut m = ObjMesh {
        path: path.to_path_buf(),
        tris: Vec::new(),
        normal_ids: Vec::new(),
        uv_ids: Vec::new(),
        material_ids: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        material_names: lib.names(),
        mtllibs,
        dropped_degenerate: 0,
        dropped_non_finite: 0,
    };
    for model in &models {
        let mesh = &model.mesh;
        let pos = |i: u32| {
            let i = i as usize * 3;
            Vec3::new(mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2])
        };
        let nrm = |i: u32| {
            let i = i as usize * 3;
            mesh.normals.get(i..i + 3).map(|s| Vec3::new(s[0], s[1], s[2]))
        };
        let tex = |i: u32| {
            let i = i as usize * 2;
            mesh.texcoords.get(i..i + 2).map(|s| Vec2::new(s[0], s[1]))
        };
        let mat = match mesh.material_id {
            Some(id) if id < m.material_names.len() => id as u32,
            _ => NONE,
        };
        for (f, idx) in mesh.indices.chunks_exact(3).enumerate() {
            let attrs = face_of_tri.as_ref().map_or(FaceAttrs { tris: 1, vt: true, vn: true }, |v| v[tri_cursor]);
            tri_cursor += 1;
            let v = [pos(idx[0]), pos(idx[1]), pos(idx[2])];
            if !v.iter().all(|p| p.is_finite()) {
                m.dropped_non_finite += 1;
                continue;
            }
            let ng = (v[1] - v[0]).cross(v[2] - v[0]);
            if !(ng.length_squared() > 0.0) || !ng.is_finite() {
                m.dropped_degenerate += 1;
                continue;
            }
            let ng = ng.normalize();
            let corner = |k: usize, list: &[u32]| list.get(f * 3 + k).copied();
            let n = if mesh.normal_indices.is_empty() || !attrs.vn {
                None
            } else {
                let ns: Option<Vec<Vec3>> = (0..3).map(|k| corner(k, &mesh.normal_indices).and_then(nrm)).collect();
                ns.map(|ns| {
                    let fix = |n: Vec3| if n.is_finite() && n.length_squared() > 1e-12 { n.normalize() } else { ng };
                    [fix(ns[0]), fix(ns[1]), fix(ns[2])]
                })
            };
            let uv = if mesh.texcoord_indices.is_empty() || !attrs.vt {
                None
            } else {
                let ts: Option<Vec<Vec2>> = (0..3).map(|k| corner(k, &mesh.texcoord_indices).and_then(tex)).collect();
                ts.map(|t| {
                    let fix = |t: Vec2| if t.is_finite() { t } else { Vec2::ZERO };
                    [fix(t[0]), fix(t[1]), fix(t[2])]
                })
            };
            m.tris.push(v);
            m.material_ids.push(mat);
            m.normal_ids.push(match n {
                Some(n) => {
                    m.normals.push(n);
                    (m.normals.len() - 1) as u32
                }
                None => NONE,
            });
            m.uv_ids.push(match uv {
                Some(t) => {
                    m.uvs.push(t);
                    (m.uvs.len() - 1) as u32
                }
                None => NONE,
            });
        }
    }
    Ok((m, lib))
}

#[derive(Clone, Copy, Debug)]
struct FaceAttrs {
    /// Triangles the face becomes (a polygon of k corners gives k - 2).
    tris: u32,
    vt: bool,
    vn: bool,
}

/// Per `f` line in file order (tobj's order too): whether every corner has
/// a texture coordinate and a normal.
fn scan_faces(text: &str) -> Vec<FaceAttrs> {
    let mut v = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("f") {
            continue;
        }
        let corners: Vec<&str> = words.collect();
        if corners.len() < 3 {
            continue;
        }
        let part = |c: &str, i: usize| c.split('/').nth(i).is_some_and(|s| !s.is_empty());
        v.push(FaceAttrs {
            tris: corners.len() as u32 - 2,
            vt: corners.iter().all(|c| part(c, 1)),
            vn: corners.iter().all(|c| part(c, 2)),
        });
    }
    v
}

/// tobj's errors carry no position: find the first line of the kind the
/// error names that does not parse, so the message can point at it.
fn locate_obj_error(path: &Path, e: tobj::LoadError) -> Error {
    use tobj::LoadError as L;
    let (keys, what): (&[&str], &str) = match e {
        L::PositionParseError => (&["v"], "a vertex position: 3 numbers"),
        L::NormalParseError => (&["vn"], "a normal: 3 numbers"),
        L::TexcoordParseError => (&["vt"], "a texture coordinate: 2 numbers"),
        L::FaceParseError | L::FaceVertexOutOfBounds | L::FaceTexCoordOutOfBounds | L::FaceNormalOutOfBounds => {
            (&["f"], "a face: 3 or more v, v/vt, v//vn or v/vt/vn indices of existing vertices")
        }
        L::OpenFileFailed | L::ReadError => return Error::io(path, std::io::Error::other(format!("{e}"))),
        _ => return Error::at(Location::file(path), format!("cannot read OBJ: {e}")),
    };
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let (mut nv, mut nt, mut nn) = (0i64, 0i64, 0i64);
    for (ln, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(k) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let col = line.find(k).unwrap_or(0) + 1;
        let bad = match k {
            "v" => {
                nv += 1;
                rest.len() < 3 || rest.iter().take(3).any(|w| w.parse::<f32>().is_err())
            }
            "vt" => {
                nt += 1;
                rest.is_empty() || rest.iter().take(2).any(|w| w.parse::<f32>().is_err())
            }
            "vn" => {
                nn += 1;
                rest.len() < 3 || rest.iter().take(3).any(|w| w.parse::<f32>().is_err())
            }
            "f" => {
                rest.len() < 3
                    || rest.iter().any(|w| {
                        w.split('/').enumerate().any(|(i, s)| {
                            if s.is_empty() {
                                return i == 0;
                            }
                            let Ok(x) = s.parse::<i64>() else { return true };
                            let n = [nv, nt, nn][i.min(2)];
                            x == 0 || x > n || -x > n
                        })
                    })
            }
            _ => false,
        };
        if bad && keys.contains(&k) {
            return Error::at(
                Location::new(path, ln as u32 + 1, col as u32),
                format!("expected {what}, found '{}'", line.trim()),
            );
        }
    }
    Error::at(Location::file(path), format!("cannot read OBJ: {e} (expected {what})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("caustic-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_colour_of_one_number_is_grey_and_of_two_an_error_naming_the_line() {
        // tobj 4.0.5 panicked on both (found by `caustic fuzz`).
        let grey = write("grey.mtl", "newmtl A\nKd 0.5\nKs 0.1 0.2 0.3\n");
        let m = load_mtl(&grey).unwrap();
        assert_eq!(m[0].diffuse, Some([0.5, 0.5, 0.5]));
        assert_eq!(m[0].specular, Some([0.1, 0.2, 0.3]));
        let two = write("two.mtl", "newmtl A\nKd 0.5 0.5 0.5\nnewmtl B\nKe 0.1 0.2\n");
        let e = load_mtl(&two).unwrap_err();
        assert!(e.ends_with("two.mtl:4: Ke needs one number (a grey) or three (r g b), found '0.1 0.2'"), "{e}");
    }

    #[test]
    fn usemtl_names_resolve_to_the_mtl_materials() {
        write("two.mtl", "newmtl Red\nKd 1 0 0\nnewmtl Grey\nKd 0.5\n");
        let p =
            write("two.obj", "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl Grey\nf 1 2 3\nusemtl Red\nf 1 3 2\n");
        let (m, lib) = load_obj(&p).unwrap();
        assert_eq!(lib.error, None);
        assert_eq!(m.material_ids, [1, 0]);
        assert_eq!(lib.materials[1].diffuse, Some([0.5; 3]));
    }

    #[test]
    fn drops_degenerate_triangles_and_fixes_normals() {
        let p = write("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nvn 0 0 2\nvn 0 0 0\nf 1//1 2//1 3//2\nf 1 2 4\n");
        let (m, lib) = load_obj(&p).unwrap();
        assert_eq!(m.tris.len(), 1);
        assert_eq!(m.dropped_degenerate, 1);
        assert_eq!(m.normals[0], [Vec3::Z, Vec3::Z, Vec3::Z]);
        assert_eq!(m.uv_ids[0], NONE);
        assert!(lib.materials.is_empty() && m.mtllibs.is_empty());
    }

    #[test]
    fn faces_without_normals_or_uvs_get_none() {
        // tobj fills missing corners with another face's normal and UV.
        let p = write(
            "m.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvt 0.5 0.5\nf 1/1/1 2/1/1 3/1/1\nf 1 2 4\nf 1/1 3/1 4/1\n",
        );
        let (m, _) = load_obj(&p).unwrap();
        assert_eq!(m.tris.len(), 3);
        assert_ne!(m.normal_ids[0], NONE);
        assert_ne!(m.uv_ids[0], NONE);
        assert_eq!((m.normal_ids[1], m.uv_ids[1]), (NONE, NONE));
        assert_eq!(m.normal_ids[2], NONE);
        assert_ne!(m.uv_ids[2], NONE);
    }

    #[test]
    fn bad_numbers_are_located() {
        let p = write("b.obj", "v 0 0 0\nv 1 0 0\n  v 0 x 0\nf 1 2 3\n");
        let e = load_obj(&p).err().unwrap().to_string();
        assert!(e.contains("b.obj:3:3") && e.contains("expected a vertex position"), "{e}");
        let p = write("c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
        let e = load_obj(&p).err().unwrap().to_string();
        assert!(e.contains("c.obj:4:1") && e.contains("expected a face"), "{e}");
    }

    #[test]
    fn missing_file_is_an_io_error() {
        let e = load_obj(Path::new("/nonexistent/x.obj")).err().unwrap().to_string();
        assert!(e.contains("/nonexistent/x.obj") && e.contains("not found"), "{e}");
    }
}
