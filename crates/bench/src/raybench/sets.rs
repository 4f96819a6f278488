//! The three benchmark ray sets, deterministic for a given mesh.
//!
//! | set | rays | origin | direction | t_max |
//! |---|---|---|---|---|
//! | primary | 1000 x 1000 pixels, 8 x 8 tiles in scan order | pinhole camera outside the box, framing its eight corners | through the pixel centre | inf |
//! | incoherent | N | area-weighted uniform point on the surface, offset (`offset_ray_origin`) to the chosen side | cosine-distributed about the geometric normal, side 50/50 | inf |
//! | any-hit | same as incoherent | same | same | distance to a uniform point of the bounding box |

use caustic_core::geometry::{barycentric_point, Aabb};
use caustic_core::math::Vec3;
use caustic_core::math::{offset_ray_origin, warp, Frame, Pcg32, Ray};

pub const PRIMARY_SIDE: usize = 1000;
const TILE: usize = 8;

/// Primary rays of a `PRIMARY_SIDE`-square image; the camera looks at the
/// box centre from direction (0.6, 0.5, 0.8), 2.5 bounding-sphere radii
/// away, with the narrowest square field of view that holds all eight
/// corners of the box.
pub fn primary(bounds: Aabb) -> Vec<Ray> {
    let c = bounds.center();
    let radius = (0.5 * bounds.diagonal()).max(1e-20);
    let back = Vec3::new(0.6, 0.5, 0.8).normalize();
    let eye = c + back * (2.5 * radius);
    let f = Frame::from_z(-back);
    let tan_half = (0..8)
        .map(|i| {
            let p = Vec3::new(
                if i & 1 == 0 { bounds.min.x } else { bounds.max.x },
                if i & 2 == 0 { bounds.min.y } else { bounds.max.y },
                if i & 4 == 0 { bounds.min.z } else { bounds.max.z },
            );
            let l = f.to_local(p - eye);
            (l.x / l.z).abs().max((l.y / l.z).abs())
        })
        .fold(0.0f32, f32::max)
        .max(1e-6);
    let n = PRIMARY_SIDE;
    let mut rays = Vec::with_capacity(n * n);
    for ty in (0..n).step_by(TILE) {
        for tx in (0..n).step_by(TILE) {
            for y in ty..(ty + TILE).min(n) {
                for x in tx..(tx + TILE).min(n) {
                    let sx = (2.0 * (x as f32 + 0.5) / n as f32 - 1.0) * tan_half;
                    let sy = (1.0 - 2.0 * (y as f32 + 0.5) / n as f32) * tan_half;
                    let d = f.to_world(Vec3::new(sx, sy, 1.0)).normalize();
                    rays.push(Ray::new(eye, d));
                }
            }
        }
    }
    rays
}

/// `count` rays leaving the surface; see the module table.
pub fn incoherent(tris: &[[Vec3; 3]], count: usize, seed: u64) -> Vec<Ray> {
    let mut cdf = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for t in tris {
        total += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length() as f64;
        cdf.push(total);
    }
    assert!(total > 0.0, "the mesh has no area");
    let mut rng = Pcg32::new(seed, 1);
    (0..count)
        .map(|_| {
            let x = rng.next_f32() as f64 * total;
            let i = cdf.partition_point(|&c| c <= x).min(tris.len() - 1);
            let t = &tris[i];
            let (b0, b1) = warp::uniform_triangle(rng.next_f32(), rng.next_f32());
            let (p, p_err) = barycentric_point(t, b1, 1.0 - b0 - b1);
            let mut n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            if rng.next_f32() < 0.5 {
                n = -n;
            }
            let d = Frame::from_z(n).to_world(warp::cosine_hemisphere(rng.next_f32(), rng.next_f32())).normalize();
            Ray::new(offset_ray_origin(p, p_err, n), d)
        })
        .collect()
}

/// The incoherent rays, each ending at the distance of a uniform random
/// point of `bounds`.
pub fn any_hit(incoherent: &[Ray], bounds: Aabb, seed: u64) -> Vec<Ray> {
    let mut rng = Pcg32::new(seed, 2);
    incoherent
        .iter()
        .map(|r| {
            let q = bounds.min + bounds.extent() * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            Ray { t_max: (q - r.o).length(), ..*r }
        })
        .collect()
}
