//! Furnace scenes: an object inside a closed, uniformly emitting sphere of
//! radiance 1, written as homework-layout files in a temporary folder.

use std::fmt::Write;
use std::path::PathBuf;

/// Icosphere triangles (subdivided icosahedron) of the given radius.
pub fn icosphere(subdiv: u32, radius: f32, centre: [f32; 3]) -> Vec<[[f32; 3]; 3]> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let norm = |v: [f32; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let mut verts: Vec<[f32; 3]> = [
        [-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0],
        [0.0, -1.0, t], [0.0, 1.0, t], [0.0, -1.0, -t], [0.0, 1.0, -t],
        [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0],
    ]
    .map(norm)
    .to_vec();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..subdiv {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: usize, b: usize, verts: &mut Vec<[f32; 3]>| {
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
        .map(|f| f.map(|i| [verts[i][0] * radius + centre[0], verts[i][1] * radius + centre[1], verts[i][2] * radius + centre[2]]))
        .collect()
}

/// Writes `o`'s triangles under `usemtl mat`; `smooth` adds per-corner
/// normals pointing away from `centre` (or toward it when `inward`).
fn write_mesh(obj: &mut String, tris: &[[[f32; 3]; 3]], mat: &str, centre: [f32; 3], smooth: bool, inward: bool, base: &mut usize) {
    writeln!(obj, "usemtl {mat}").unwrap();
    for t in tris {
        let t = if inward { [t[0], t[2], t[1]] } else { *t };
        for v in t {
            writeln!(obj, "v {} {} {}", v[0], v[1], v[2]).unwrap();
            if smooth {
                let s = if inward { -1.0 } else { 1.0 };
                writeln!(obj, "vn {} {} {}", s * (v[0] - centre[0]), s * (v[1] - centre[1]), s * (v[2] - centre[2])).unwrap();
            }
        }
        let i = *base;
        if smooth {
            writeln!(obj, "f {}//{} {}//{} {}//{}", i + 1, i + 1, i + 2, i + 2, i + 3, i + 3).unwrap();
        } else {
            writeln!(obj, "f {} {} {}", i + 1, i + 2, i + 3).unwrap();
        }
        *base += 3;
    }
}

/// A furnace scene: `object_mtl` is the MTL body (lines after `newmtl
/// Object`) of a sphere of radius 1 at the origin, inside an emitting
/// sphere of radius 10 (radiance 1, black Kd). The camera at z = 4 looks at
/// the object, which fills the image's centre.
pub fn furnace(name: &str, object_mtl: &str, smooth: bool) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("caustic-furnace-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj = String::from("mtllib furnace.mtl\n");
    let mut base = 0;
    write_mesh(&mut obj, &icosphere(3, 10.0, [0.0; 3]), "Enclosure", [0.0; 3], true, true, &mut base);
    write_mesh(&mut obj, &icosphere(4, 1.0, [0.0; 3]), "Object", [0.0; 3], smooth, false, &mut base);
    std::fs::write(dir.join("furnace.obj"), obj).unwrap();
    std::fs::write(dir.join("furnace.mtl"), format!("newmtl Enclosure\nKd 0 0 0\n\nnewmtl Object\n{object_mtl}\n")).unwrap();
    std::fs::write(
        dir.join("furnace.xml"),
        "<?xml version=\"1.0\"?>\n<camera type=\"perspective\" width=\"32\" height=\"32\" fovy=\"30\">\n<eye x=\"0\" y=\"0\" z=\"4\"/>\n<lookat x=\"0\" y=\"0\" z=\"0\"/>\n<up x=\"0\" y=\"1\" z=\"0\"/>\n</camera>\n<light mtlname=\"Enclosure\" radiance=\"1, 1, 1\"/>\n",
    )
    .unwrap();
    dir.join("furnace.xml")
}
