//! Furnace scenes: an object inside a closed, uniformly emitting sphere of
//! radiance 1, written as homework-layout files in a temporary folder.

use std::fmt::Write;
use std::path::PathBuf;

/// Icosphere triangles (the stress suite's generator, in f32).
pub fn icosphere(subdiv: u32, radius: f32, centre: [f32; 3]) -> Vec<[[f32; 3]; 3]> {
    let c = centre.map(f64::from);
    caustic::stress::files::icosphere(subdiv, radius as f64, c).iter().map(|t| t.map(|v| v.map(|x| x as f32))).collect()
}

/// Writes `o`'s triangles under `usemtl mat`; `smooth` adds per-corner
/// normals pointing away from `centre` (or toward it when `inward`).
fn write_mesh(
    obj: &mut String,
    tris: &[[[f32; 3]; 3]],
    mat: &str,
    centre: [f32; 3],
    smooth: bool,
    inward: bool,
    base: &mut usize,
) {
    writeln!(obj, "usemtl {mat}").unwrap();
    for t in tris {
        let t = if inward { [t[0], t[2], t[1]] } else { *t };
        for v in t {
            writeln!(obj, "v {} {} {}", v[0], v[1], v[2]).unwrap();
            if smooth {
                let s = if inward { -1.0 } else { 1.0 };
                writeln!(obj, "vn {} {} {}", s * (v[0] - centre[0]), s * (v[1] - centre[1]), s * (v[2] - centre[2]))
                    .unwrap();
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
    std::fs::write(dir.join("furnace.mtl"), format!("newmtl Enclosure\nKd 0 0 0\n\nnewmtl Object\n{object_mtl}\n"))
        .unwrap();
    std::fs::write(
        dir.join("furnace.xml"),
        "<?xml version=\"1.0\"?>\n<camera type=\"perspective\" width=\"32\" height=\"32\" fovy=\"30\">\n<eye x=\"0\" y=\"0\" z=\"4\"/>\n<lookat x=\"0\" y=\"0\" z=\"0\"/>\n<up x=\"0\" y=\"1\" z=\"0\"/>\n</camera>\n<light mtlname=\"Enclosure\" radiance=\"1, 1, 1\"/>\n",
    )
    .unwrap();
    dir.join("furnace.xml")
}
