//! Every built-in light sampler against the contract (module doc): the pmf
//! sums to 1 over all lights at every point a light can reach, `sample`'s
//! pmf is `pmf`'s bit for bit, and sampling frequencies match the pmf
//! (Pearson's chi-square). Then what the BVH is for: it prefers the near
//! light, never picks one that cannot reach the point, and stays shallow.

use super::*;
use crate::light::{AreaLight, DirectionalLight, EnvironmentLight, LightModel, PointLight, SpotLight};
use crate::math::{stats, warp, Pcg32, Rgb};

const KINDS: [LightSamplerKind; 3] = [LightSamplerKind::Power, LightSamplerKind::Uniform, LightSamplerKind::Bvh];
const SPHERE: SceneSphere = SceneSphere { center: Vec3::ZERO, radius: 10.0 };

fn unit(rng: &mut Pcg32) -> Vec3 {
    warp::uniform_sphere(rng.next_f32(), rng.next_f32())
}

fn point_in(rng: &mut Pcg32, half: f32) -> Vec3 {
    Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * (2.0 * half) - Vec3::splat(half)
}

/// `n` triangles of every orientation, size and power (log-uniform over six
/// decades, some two-sided, some black), point and spot lights, an
/// environment and a directional light.
fn mixed_lights(n: usize, seed: u64) -> Vec<Light> {
    let mut rng = Pcg32::new(seed, 7);
    let mut lights = Vec::new();
    for i in 0..n {
        let c = point_in(&mut rng, 5.0);
        let size = 0.01 + rng.next_f32();
        let v = [c, c + unit(&mut rng) * size, c + unit(&mut rng) * size];
        let normal = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let radiance = if i % 19 == 3 { 0.0 } else { 10f32.powf(6.0 * rng.next_f32() - 3.0) };
        lights.push(Light::Area(AreaLight::new(v, normal, Rgb::splat(radiance), i % 5 == 0)));
    }
    for _ in 0..3 {
        lights.push(Light::Point(PointLight { p: point_in(&mut rng, 5.0), intensity: Rgb::splat(2.0) }));
    }
    for _ in 0..2 {
        lights.push(Light::Spot(SpotLight {
            p: point_in(&mut rng, 5.0),
            axis: unit(&mut rng),
            intensity: Rgb::splat(5.0),
            cos_cutoff: 0.5,
            cos_start: 0.8,
        }));
    }
    lights.push(Light::Environment(EnvironmentLight { radiance: Rgb::splat(0.1) }));
    lights.push(Light::Directional(DirectionalLight { w: Vec3::Y, irradiance: Rgb::splat(1.0) }));
    lights
}

/// Shading points, some with no normal (a point in a medium).
fn points(count: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Pcg32::new(seed, 11);
    (0..count).map(|i| (point_in(&mut rng, 6.0), if i % 7 == 0 { Vec3::ZERO } else { unit(&mut rng) })).collect()
}

#[test]
fn pmf_sums_to_one_and_sample_agrees_with_pmf_bit_for_bit() {
    let lights = mixed_lights(300, 1);
    for kind in KINDS {
        let s = LightSampler::build(kind, &lights, &SPHERE);
        for (p, n) in points(200, 2) {
            let sum: f64 = (0..lights.len()).map(|i| s.pmf(p, n, i) as f64).sum();
            let mut sampled = 0;
            for k in 0..128 {
                let u = (k as f32 + 0.5) / 128.0;
                if let Some((i, pmf)) = s.sample(p, n, u) {
                    sampled += 1;
                    assert!(pmf > 0.0, "{kind:?} at {p}: sampled light {i} with pmf {pmf}");
                    assert_eq!(pmf.to_bits(), s.pmf(p, n, i).to_bits(), "{kind:?} at {p}, {n}: light {i}");
                }
            }
            if sampled > 0 {
                assert!((sum - 1.0).abs() < 1e-4, "{kind:?} at {p}, {n}: the pmf sums to {sum}");
            } else {
                assert_eq!(sum, 0.0, "{kind:?} at {p}: nothing sampled but the pmf sums to {sum}");
            }
        }
        assert!(lights.iter().enumerate().all(|(i, l)| l.power(&SPHERE) > 0.0
            || kind == LightSamplerKind::Uniform
            || s.pmf(Vec3::ZERO, Vec3::Y, i) == 0.0));
    }
}

#[test]
fn sample_many_answers_as_sample_does_bit_for_bit() {
    let lights = mixed_lights(300, 5);
    let mut rng = Pcg32::new(9, 3);
    for kind in KINDS {
        let s = LightSampler::build(kind, &lights, &SPHERE);
        for (p, n) in points(100, 6) {
            // Random numbers, repeats, and the ends of [0, 1).
            let mut us: Vec<f32> = (0..37).map(|_| rng.next_f32()).collect();
            us.extend([0.0, 0.0, us[3], 1.0 - f32::EPSILON / 2.0]);
            // More numbers than `sample_many` sorts on the stack, then fewer.
            let mut out = vec![None; us.len()];
            s.sample_many(p, n, &us, &mut out);
            let mut few = [None; 5];
            s.sample_many(p, n, &us[..5], &mut few);
            assert_eq!(few, out[..5], "{kind:?} at {p}, {n}");
            for (&u, got) in us.iter().zip(&out) {
                let want = s.sample(p, n, u);
                assert_eq!(
                    got.map(|(i, pmf)| (i, pmf.to_bits())),
                    want.map(|(i, pmf)| (i, pmf.to_bits())),
                    "{kind:?} at {p}, {n}, u {u}"
                );
            }
        }
    }
}

/// The BVH's descent gives the same bits in its AVX2 entry points and its
/// baseline ones (the same IEEE operations per lane, in one AVX vector or
/// two SSE ones). Where the CPU has no AVX2 both are the baseline.
#[test]
fn bvh_descent_is_the_same_with_and_without_avx() {
    let lights = mixed_lights(500, 12);
    let avx = BvhLightSampler::new(&lights, &SPHERE);
    let base = avx.clone().without_avx();
    let mut rng = Pcg32::new(21, 5);
    let mut checked = 0;
    for (p, n) in points(300, 13) {
        let us: Vec<f32> = (0..8).map(|_| rng.next_f32()).collect();
        for &u in &us {
            let (a, b) = (avx.choose(p, n, u), base.choose(p, n, u));
            assert_eq!(
                a.map(|(i, q, r)| (i, q.to_bits(), r.to_bits())),
                b.map(|(i, q, r)| (i, q.to_bits(), r.to_bits()))
            );
            checked += a.is_some() as usize;
        }
        for light in 0..lights.len() {
            assert_eq!(avx.pmf(p, n, light).to_bits(), base.pmf(p, n, light).to_bits(), "light {light} at {p}, {n}");
        }
        let (mut a, mut b) = ([None; 8], [None; 8]);
        avx.sample_many(p, n, &us, &mut a);
        base.sample_many(p, n, &us, &mut b);
        assert_eq!(a, b);
    }
    assert!(checked > 2000, "{checked} choices made");
}

/// `choose` is `sample` plus the number stretched over the chosen light's
/// share: evenly spaced numbers come out evenly spaced over [0, 1) for
/// each light (so a stratified number stays stratified on every light).
#[test]
fn choose_stretches_the_number_over_the_chosen_light_s_share() {
    let lights = mixed_lights(60, 8);
    let count = 1 << 16;
    for kind in KINDS {
        let s = LightSampler::build(kind, &lights, &SPHERE);
        for (p, n) in points(6, 9) {
            let mut per_light = vec![Vec::new(); lights.len()];
            for k in 0..count {
                let u = (k as f32 + 0.5) / count as f32;
                let chosen = s.choose(p, n, u);
                let sampled = s.sample(p, n, u);
                assert_eq!(chosen.map(|(i, pmf, _)| (i, pmf.to_bits())), sampled.map(|(i, pmf)| (i, pmf.to_bits())));
                if let Some((i, _, rest)) = chosen {
                    assert!((0.0..1.0).contains(&rest), "{kind:?}: {rest} out of [0, 1)");
                    per_light[i].push(rest);
                }
            }
            for (i, rest) in per_light.iter().enumerate().filter(|(_, r)| r.len() >= 64) {
                let c = rest.len() as f32;
                // One interval of u per light: in order, and evenly spread.
                assert!(rest.windows(2).all(|w| w[0] <= w[1]), "{kind:?} light {i}: not monotonic");
                for (j, &r) in rest.iter().enumerate() {
                    let even = (j as f32 + 0.5) / c;
                    assert!(
                        (r - even).abs() <= 2.0 / c + 1e-4,
                        "{kind:?} light {i}: number {j} of {c} at {r}, not {even}"
                    );
                }
            }
        }
    }
}

#[test]
fn sampling_frequencies_match_the_pmf() {
    let lights = mixed_lights(60, 3);
    let places = points(4, 4);
    let tests = KINDS.len() * places.len();
    let alpha = stats::sidak(0.01, tests);
    let draws = 40_000;
    let mut rng = Pcg32::new(5, 5);
    for kind in KINDS {
        let s = LightSampler::build(kind, &lights, &SPHERE);
        for &(p, n) in &places {
            let mut observed = vec![0.0f64; lights.len()];
            for _ in 0..draws {
                if let Some((i, _)) = s.sample(p, n, rng.next_f32()) {
                    observed[i] += 1.0;
                }
            }
            let total: f64 = observed.iter().sum();
            let expected: Vec<f64> = (0..lights.len()).map(|i| s.pmf(p, n, i) as f64 * total).collect();
            let t = stats::pearson_pooled(&observed, &expected, 5.0);
            assert!(
                t.p_value > alpha,
                "{kind:?} at {p}: chi-square {} on {} dof, p = {:e}",
                t.statistic,
                t.dof,
                t.p_value
            );
        }
    }
}

fn quad_facing(center: Vec3, normal: Vec3, size: f32, radiance: f32) -> [Light; 2] {
    let f = crate::math::Frame::from_z(normal);
    let (a, b) = (f.to_world(Vec3::X) * size, f.to_world(Vec3::Y) * size);
    let v = [center - a - b, center + a - b, center + a + b, center - a + b];
    [[v[0], v[1], v[2]], [v[0], v[2], v[3]]]
        .map(|t| Light::Area(AreaLight::new(t, normal, Rgb::splat(radiance), false)))
}

#[test]
fn bvh_prefers_the_near_light_and_never_picks_one_facing_away() {
    let p = Vec3::ZERO;
    let mut lights = Vec::new();
    lights.extend(quad_facing(Vec3::new(0.0, 1.0, 0.0), -Vec3::Y, 0.1, 1.0)); // near, facing p
    lights.extend(quad_facing(Vec3::new(0.0, 10.0, 0.0), -Vec3::Y, 0.1, 1.0)); // far, facing p
    lights.extend(quad_facing(Vec3::new(0.0, -1.0, 0.0), -Vec3::Y, 0.1, 100.0)); // near, facing away
    let s = LightSampler::build(LightSamplerKind::Bvh, &lights, &SPHERE);
    let pmf: Vec<f32> = (0..lights.len()).map(|i| s.pmf(p, Vec3::Y, i)).collect();
    assert!(pmf[0] > 30.0 * pmf[2], "near {} vs far {}", pmf[0], pmf[2]);
    assert_eq!(&pmf[4..], &[0.0, 0.0], "a one-sided light facing away is never chosen");
    // Power alone would pick the bright light behind nearly always.
    let power = LightSampler::build(LightSamplerKind::Power, &lights, &SPHERE);
    assert!(power.pmf(p, Vec3::Y, 4) > 0.45);
    // With only the light facing away, nothing can be chosen.
    let away = LightSampler::build(LightSamplerKind::Bvh, &lights[4..], &SPHERE);
    assert!(!away.is_empty());
    assert_eq!(away.sample(p, Vec3::Y, 0.3), None);
    assert_eq!(away.pmf(p, Vec3::Y, 0), 0.0);
}

#[test]
fn bvh_depth_stays_within_the_trail_on_skewed_powers() {
    // Powers growing geometrically along a line: the cost split peels the
    // brightest off one at a time until the median takes over.
    let lights: Vec<Light> = (0..5000)
        .map(|i| {
            Light::Point(PointLight { p: Vec3::new(i as f32 * 0.01, 0.0, 0.0), intensity: Rgb::splat(1.02f32.powi(i)) })
        })
        .collect();
    let s = BvhLightSampler::new(&lights, &SPHERE);
    let depth = s.depth();
    assert!(depth <= 63, "depth {depth}");
    for (p, n) in points(20, 9) {
        let sum: f64 = (0..lights.len()).map(|i| s.pmf(p, n, i) as f64).sum();
        assert!((sum - 1.0).abs() < 1e-4, "at {p}: {sum}");
    }
}

#[test]
fn empty_samplers_choose_nothing() {
    for kind in KINDS {
        let s = LightSampler::build(kind, &[], &SPHERE);
        assert!(s.is_empty());
        assert_eq!(s.sample(Vec3::ZERO, Vec3::Y, 0.5), None);
        assert_eq!(s.pmf(Vec3::ZERO, Vec3::Y, 0), 0.0);
    }
}
