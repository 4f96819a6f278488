use glam::Vec3;

/// Moves a ray origin `p` off the surface with geometric normal `ng` (on the
/// side of `ng`), by a distance that scales with |p| instead of a fixed
/// epsilon: integer-ULP steps away from the origin plus a tiny absolute step
/// near zero (Wächter & Binder, "A Fast and Robust Method for Avoiding
/// Self-Intersection", Ray Tracing Gems, ch. 6). The same scene renders the
/// same at 1e-3 and at 1e3 scale.
///
/// Pass `-ng` to leave on the other side (refraction, or a shadow ray toward
/// the back).
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3) -> Vec3 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    // 64 ULPs: the smallest power of two that passes the self-intersection
    // test at scales 1e-3 to 1e3 (tests/geometry.rs); 256 (the paper's)
    // over-offsets far from the origin.
    const INT_SCALE: f32 = 64.0;
    let of_i = [(INT_SCALE * ng.x) as i32, (INT_SCALE * ng.y) as i32, (INT_SCALE * ng.z) as i32];
    let step = |p: f32, o: i32| -> f32 {
        let bits = p.to_bits() as i32;
        let moved = bits + if p < 0.0 { -o } else { o };
        f32::from_bits(moved as u32)
    };
    let p_i = Vec3::new(step(p.x, of_i[0]), step(p.y, of_i[1]), step(p.z, of_i[2]));
    Vec3::new(
        if p.x.abs() < ORIGIN { p.x + FLOAT_SCALE * ng.x } else { p_i.x },
        if p.y.abs() < ORIGIN { p.y + FLOAT_SCALE * ng.y } else { p_i.y },
        if p.z.abs() < ORIGIN { p.z + FLOAT_SCALE * ng.z } else { p_i.z },
    )
}
