//! Watertightness and robustness of ray casting.

use caustic::bench::raybench::mesh::Mesh;
use caustic::geometry::{Bvh, Isa};
use caustic::math::{warp, Pcg32, Ray, Vec3};

/// A closed icosphere (the stress suite's generator): vertices shared
/// exactly between neighbouring triangles.
fn icosphere(subdiv: u32, radius: f32, centre: Vec3) -> Vec<[Vec3; 3]> {
    let c = centre.to_array().map(f64::from);
    caustic::stress::files::icosphere(subdiv, radius as f64, c)
        .iter()
        .map(|t| t.map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)))
        .collect()
}

#[test]
fn rays_through_shared_edges_and_vertices_never_slip_through() {
    // From points inside a closed mesh, rays aimed exactly at vertices and
    // at points on shared edges must all hit.
    for (scale, centre) in [(1.0, Vec3::ZERO), (1e-3, Vec3::new(0.3, -0.2, 0.1)), (1e3, Vec3::new(1e3, 5e2, -2e3))] {
        let mesh = icosphere(3, scale, centre);
        let bvh = Bvh::build(&mesh);
        let mut rng = Pcg32::new(4, 4);
        let mut tested = 0;
        for tri in mesh.iter().step_by(3) {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                for target in [a, (a + b) * 0.5, a + (b - a) * 0.25] {
                    let o =
                        centre + warp::uniform_sphere(rng.next_f32(), rng.next_f32()) * (0.3 * scale * rng.next_f32());
                    let ray = Ray::new(o, (target - o).normalize());
                    assert!(
                        bvh.intersect(&ray).is_some(),
                        "scale {scale}: ray {ray:?} slipped through toward {target:?}"
                    );
                    assert!(bvh.occluded(&ray));
                    tested += 1;
                }
            }
        }
        assert!(tested > 1000);
    }
}

#[test]
fn offset_origins_do_not_self_intersect_at_any_scale() {
    // A ray that hits a flat mesh and leaves from the hit point (offset by
    // its error bound) must not hit the mesh again: not the triangle it
    // starts on, nor a coplanar neighbour, on either side, for directions
    // from the normal down to grazing at 1e-6 rad, from 1e-5 to 1e5 scale
    // and up to 1e6 scene sizes from the origin.
    // The grid is tilted, or lies in y = 0 (exact y, so a zero error bound
    // along the normal: the triangle test's bound on t must do the work).
    for scale in [1e-5f32, 1e-3, 1.0, 1e3, 1e5] {
        for far in [0.0, 1e4, 1e6] {
            for tilted in [true, false] {
                let (tested, hits) = caustic::stress::scale::grazing_rehits(scale, far, 4000, tilted);
                let at = format!("scale {scale}, far {far}, tilted {tilted}");
                assert!(tested > 3000, "{at}: only {tested} rays hit the grid");
                assert_eq!(hits, 0, "{at}: {hits} of {tested} rays re-hit the surface they left");
            }
        }
    }
}

#[test]
fn rays_through_every_vertex_and_edge_of_a_closed_mesh_never_miss() {
    // A closed sphere mesh (with 80-triangle fans at the poles, where many
    // edges meet): rays from three inside points aimed exactly at every
    // vertex and every edge midpoint, and from outside at the centre through
    // them, must all hit, on every instruction set of the wide tree.
    let mesh = Mesh::displaced_sphere(12_000);
    let tris = mesh.soup();
    let mut targets: Vec<Vec3> = mesh.positions.clone();
    for t in &mesh.indices {
        for k in 0..3 {
            targets.push(0.5 * (mesh.positions[t[k] as usize] + mesh.positions[t[(k + 1) % 3] as usize]));
        }
    }
    let origins = [Vec3::ZERO, Vec3::new(0.1, -0.05, 0.2), Vec3::new(-0.3, 0.2, 0.1)];
    for isa in Isa::available() {
        let bvh = Bvh::build(&tris).with_isa(isa);
        let mut misses = 0;
        for &p in &targets {
            for &o in &origins {
                let ray = Ray::new(o, (p - o).normalize());
                misses += bvh.intersect(&ray).is_none() as usize + !bvh.occluded(&ray) as usize;
            }
            let far = p * 3.0;
            misses += bvh.intersect(&Ray::new(far, (-far).normalize())).is_none() as usize;
        }
        assert_eq!(misses, 0, "{isa:?}: {misses} rays slipped through of {}", targets.len() * 7);
    }
}
