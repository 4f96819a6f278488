//! Writing test scenes in the homework layout (NAME.xml with the camera and
//! `<light>`s, NAME.obj, NAME.mtl, textures) into temporary folders, so
//! that every stress check goes through the same reader as a user's scene.
//!
//! Positions are f64 here and written with Rust's shortest round-trip
//! formatting; the OBJ reader rounds them to f32 once, as it would any file.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub type P3 = [f64; 3];

/// A folder under the system temp dir, removed when dropped. Names carry
/// the process id and a counter, so concurrent runs (parallel tests) never
/// share one.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> std::io::Result<TempDir> {
        static SEQ: AtomicU64 = AtomicU64::new(0);
        let n = SEQ.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("caustic-stress-{}-{n}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p)?;
        Ok(TempDir(p))
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The camera of a homework XML.
#[derive(Clone, Copy, Debug)]
pub struct CameraSpec {
    pub eye: P3,
    pub look_at: P3,
    pub up: P3,
    pub fovy: f64,
    pub width: u32,
    pub height: u32,
}

/// One scene's files as text, before they are written. Checks that test
/// hostile input edit these strings directly.
#[derive(Clone, Debug)]
pub struct SceneFiles {
    /// Base name: NAME.xml, NAME.obj, NAME.mtl.
    pub name: String,
    pub xml: String,
    pub obj: String,
    pub mtl: String,
    /// Further files (textures) by file name.
    pub extra: Vec<(String, Vec<u8>)>,
}

impl SceneFiles {
    /// `lights` are (material, radiance text) pairs: the text goes into the
    /// XML as is, so hostile values ("nan, 1, 1") can be written too.
    pub fn new(name: &str, cam: &CameraSpec, lights: &[(&str, &str)], obj: &ObjWriter, mtl: &str) -> SceneFiles {
        SceneFiles {
            name: name.to_string(),
            xml: camera_xml(cam) + &lights.iter().map(|(m, r)| light_xml(m, r)).collect::<String>(),
            obj: format!("mtllib {name}.mtl\n{}", obj.text),
            mtl: mtl.to_string(),
            extra: Vec::new(),
        }
    }

    /// Writes the files into `dir`; returns the XML's path.
    pub fn write(&self, dir: &Path) -> std::io::Result<PathBuf> {
        std::fs::write(dir.join(format!("{}.obj", self.name)), &self.obj)?;
        std::fs::write(dir.join(format!("{}.mtl", self.name)), &self.mtl)?;
        for (f, bytes) in &self.extra {
            std::fs::write(dir.join(f), bytes)?;
        }
        let xml = dir.join(format!("{}.xml", self.name));
        std::fs::write(&xml, &self.xml)?;
        Ok(xml)
    }
}

pub fn camera_xml(c: &CameraSpec) -> String {
    let v = |tag: &str, p: P3| format!("\t<{tag} x=\"{}\" y=\"{}\" z=\"{}\"/>\n", p[0], p[1], p[2]);
    format!(
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<camera type=\"perspective\" width=\"{}\" height=\"{}\" fovy=\"{}\">\n{}{}{}</camera>\n",
        c.width,
        c.height,
        c.fovy,
        v("eye", c.eye),
        v("lookat", c.look_at),
        v("up", c.up)
    )
}

pub fn light_xml(material: &str, radiance: &str) -> String {
    format!("<light mtlname=\"{material}\" radiance=\"{radiance}\"/>\n")
}

/// Builds OBJ text: positions, optional normals and UVs, faces grouped
/// under `usemtl`. Every triangle gets its own corners, as in the course
/// files, except [`ObjWriter::closed_box`], which shares its 8 corners so
/// that its edges are watertight by construction.
#[derive(Clone, Debug, Default)]
pub struct ObjWriter {
    pub text: String,
    verts: usize,
    uvs: usize,
    normals: usize,
    material: Option<String>,
}

impl ObjWriter {
    pub fn usemtl(&mut self, m: &str) {
        if self.material.as_deref() != Some(m) {
            writeln!(self.text, "usemtl {m}").unwrap();
            self.material = Some(m.to_string());
        }
    }

    /// Adds a position, returns its 1-based index.
    pub fn v(&mut self, p: P3) -> usize {
        writeln!(self.text, "v {} {} {}", p[0], p[1], p[2]).unwrap();
        self.verts += 1;
        self.verts
    }

    pub fn vt(&mut self, u: f64, v: f64) -> usize {
        writeln!(self.text, "vt {u} {v}").unwrap();
        self.uvs += 1;
        self.uvs
    }

    pub fn vn(&mut self, n: P3) -> usize {
        writeln!(self.text, "vn {} {} {}", n[0], n[1], n[2]).unwrap();
        self.normals += 1;
        self.normals
    }

    /// Raw lines (hostile input that the helpers would not write).
    pub fn raw(&mut self, s: &str) {
        self.text.push_str(s);
        if !s.ends_with('\n') {
            self.text.push('\n');
        }
    }

    pub fn tri(&mut self, a: P3, b: P3, c: P3) {
        let (i, j, k) = (self.v(a), self.v(b), self.v(c));
        writeln!(self.text, "f {i} {j} {k}").unwrap();
    }

    /// A quad a-b-c-d as two triangles (winding a, b, c: the front side is
    /// the one from which the corners run counter-clockwise).
    pub fn quad(&mut self, a: P3, b: P3, c: P3, d: P3) {
        self.tri(a, b, c);
        self.tri(a, c, d);
    }

    /// A quad with UVs (0,0), (1,0), (1,1), (0,1) at a, b, c, d.
    pub fn quad_uv(&mut self, a: P3, b: P3, c: P3, d: P3) {
        let vs = [self.v(a), self.v(b), self.v(c), self.v(d)];
        let ts = [self.vt(0.0, 0.0), self.vt(1.0, 0.0), self.vt(1.0, 1.0), self.vt(0.0, 1.0)];
        for [x, y, z] in [[0, 1, 2], [0, 2, 3]] {
            writeln!(self.text, "f {}/{} {}/{} {}/{}", vs[x], ts[x], vs[y], ts[y], vs[z], ts[z]).unwrap();
        }
    }

    /// The 12 triangles of an axis-aligned box, sharing its 8 corners (so
    /// no crack can open along an edge), wound with normals outward, or
    /// inward when `inward`.
    pub fn closed_box(&mut self, lo: P3, hi: P3, inward: bool) {
        self.hexahedron(box_corners(lo, hi), inward);
    }

    /// A closed six-faced solid from 8 shared corners, indexed by bits
    /// 1 = +x, 2 = +y, 4 = +z of the box it is a deformation of (a rotated
    /// or moved box keeps its winding).
    pub fn hexahedron(&mut self, corners: [P3; 8], inward: bool) {
        self.hexahedron_without(corners, inward, None);
    }

    /// [`ObjWriter::hexahedron`] with face `skip` left out (0..6: -x, +x,
    /// -y, +y, -z, +z): a box with a hole.
    pub fn hexahedron_without(&mut self, corners: [P3; 8], inward: bool, skip: Option<usize>) {
        let base = self.verts;
        for p in corners {
            self.v(p);
        }
        // Each face counter-clockwise seen from outside.
        const FACES: [[usize; 4]; 6] =
            [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
        for (_, f) in FACES.iter().enumerate().filter(|(k, _)| Some(*k) != skip) {
            let f = f.map(|i| base + i + 1);
            let (a, b, c, d) = if inward { (f[0], f[3], f[2], f[1]) } else { (f[0], f[1], f[2], f[3]) };
            writeln!(self.text, "f {a} {b} {c}\nf {a} {c} {d}").unwrap();
        }
    }

    /// Triangles with per-corner normals `n(p)` (smooth shading).
    pub fn smooth_tris(&mut self, tris: &[[P3; 3]], n: impl Fn(P3) -> P3) {
        for t in tris {
            let mut f = String::from("f");
            for &p in t {
                let (i, j) = (self.v(p), self.vn(n(p)));
                write!(f, " {i}//{j}").unwrap();
            }
            writeln!(self.text, "{f}").unwrap();
        }
    }

    pub fn tris(&mut self, tris: &[[P3; 3]]) {
        for t in tris {
            self.tri(t[0], t[1], t[2]);
        }
    }
}

/// The corners of an axis-aligned box in [`ObjWriter::hexahedron`] order.
pub fn box_corners(lo: P3, hi: P3) -> [P3; 8] {
    std::array::from_fn(|i| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    })
}

/// Icosphere triangles (a subdivided icosahedron), wound outward.
pub fn icosphere(subdiv: u32, radius: f64, centre: P3) -> Vec<[P3; 3]> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let norm = |v: P3| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let mut verts: Vec<P3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .map(norm)
    .to_vec();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdiv {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: usize, b: usize, verts: &mut Vec<P3>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (verts[a], verts[b]);
                verts.push(norm([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                verts.len() - 1
            })
        };
        faces = faces
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (mid(a, b, &mut verts), mid(b, c, &mut verts), mid(c, a, &mut verts));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    faces
        .iter()
        .map(|f| {
            f.map(|i| {
                [verts[i][0] * radius + centre[0], verts[i][1] * radius + centre[1], verts[i][2] * radius + centre[2]]
            })
        })
        .collect()
}

/// Reverses each triangle's winding (an outward icosphere becomes inward).
pub fn flipped(tris: Vec<[P3; 3]>) -> Vec<[P3; 3]> {
    tris.into_iter().map(|[a, b, c]| [a, c, b]).collect()
}

/// A PNG of `w` x `h` texels, a two-colour checkerboard of 8 x 8 cells.
pub fn checker_png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        if ((x / 8) + (y / 8)) % 2 == 0 {
            image::Rgb([200, 180, 40])
        } else {
            image::Rgb([30, 60, 160])
        }
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).expect("encoding a PNG in memory cannot fail");
    out.into_inner()
}
