//! Meshes for the ray-kernel benchmark: an OBJ's triangles as the
//! renderer sees them, or a generated displaced sphere.
//!
//! | source | triangles | notes |
//! |---|---|---|
//! | [`obj_triangles`] | every face of the file, triangulated | the scene loader's: zero-area and non-finite triangles dropped (2432 of the staircase's 31,407) |
//! | [`Mesh::displaced_sphere`] | about the number asked for | closed, consistently wound, shared vertices; bumpy at several scales |

use caustic_core::math::Vec3;
use std::path::Path;

/// An indexed triangle mesh (shared vertices, so edges are exactly shared).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub indices: Vec<[u32; 3]>,
}

/// The triangles of an OBJ file, loaded as a scene loads them.
pub fn obj_triangles(path: &Path) -> caustic_core::Result<Vec<[Vec3; 3]>> {
    Ok(caustic_scene::obj::load_obj(path)?.0.tris)
}

impl Mesh {
    /// The triangles as a soup, in index order (what a BVH is built over).
    pub fn soup(&self) -> Vec<[Vec3; 3]> {
        self.indices.iter().map(|t| t.map(|i| self.positions[i as usize])).collect()
    }

    /// A unit sphere on a latitude-longitude grid with about `target`
    /// triangles (rows r, 2r columns, one triangle per pole quad: fans of
    /// 2r triangles at the poles), its radius displaced by a sum of sines
    /// so that it is bumpy at several scales.
    pub fn displaced_sphere(target: usize) -> Mesh {
        let rows = ((target as f64 / 4.0).sqrt().round() as usize).max(2);
        let cols = 2 * rows;
        let mut m = Mesh::default();
        let radius = |d: Vec3| {
            1.0 + 0.06 * (7.0 * d.x).sin() * (9.0 * d.y).sin() * (8.0 * d.z).sin()
                + 0.02 * (31.0 * d.x + 3.0 * d.y).sin() * (29.0 * d.z).sin()
                + 0.005 * (97.0 * d.y).sin() * (101.0 * d.x + 2.0 * d.z).sin()
        };
        m.positions.push(Vec3::new(0.0, 1.0, 0.0) * radius(Vec3::Y));
        for i in 1..rows {
            let theta = std::f32::consts::PI * i as f32 / rows as f32;
            for j in 0..cols {
                let phi = 2.0 * std::f32::consts::PI * j as f32 / cols as f32;
                let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                m.positions.push(d * radius(d));
            }
        }
        let south = m.positions.len() as u32;
        m.positions.push(Vec3::new(0.0, -1.0, 0.0) * radius(-Vec3::Y));
        let at = |i: usize, j: usize| (1 + (i - 1) * cols + j % cols) as u32;
        for j in 0..cols {
            m.indices.push([0, at(1, j + 1), at(1, j)]);
        }
        for i in 1..rows - 1 {
            for j in 0..cols {
                let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
                m.indices.push([a, b, d]);
                m.indices.push([a, d, c]);
            }
        }
        for j in 0..cols {
            m.indices.push([south, at(rows - 1, j), at(rows - 1, j + 1)]);
        }
        m
    }
}
