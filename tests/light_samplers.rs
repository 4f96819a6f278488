//! Light samplers on real scenes: at the surface points camera rays reach
//! in every scene we ship and every course dataset, each built-in's pmf
//! sums to 1 over the scene's lights and `sample` reports `pmf`'s value bit
//! for bit; the path tracer with the light BVH converges to the image it
//! makes with the power sampler (an MIS weight on the wrong pmf would bias
//! it); and with resampled next-event estimation (`light_candidates`) to
//! the image it makes with one light sample.

mod common;

use caustic::integrator::PathIntegrator;
use caustic::light_sampler::{LightSampler, LightSamplerKind};
use caustic::math::Vec3;
use caustic::scene::Scene;
use common::*;

const KINDS: [LightSamplerKind; 3] = [LightSamplerKind::Power, LightSamplerKind::Uniform, LightSamplerKind::Bvh];

fn with_light_sampler(scene: &Scene, kind: LightSamplerKind) -> Scene {
    let mut s = scene.clone();
    s.light_sampler = LightSampler::build(kind, &s.lights, &s.sphere);
    s
}

/// The first hits of a grid of camera rays: (point, shading normal).
fn surface_points(scene: &Scene, nx: u32, ny: u32) -> Vec<(Vec3, Vec3)> {
    let (w, h) = (scene.camera.width as f32, scene.camera.height as f32);
    let mut v = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let ray = scene.camera.generate_ray((i as f32 + 0.5) / nx as f32 * w, (j as f32 + 0.5) / ny as f32 * h);
            if let Some(hit) = scene.intersect(&ray) {
                v.push((hit.p, hit.ns));
            }
        }
    }
    v
}

#[test]
fn every_light_sampler_keeps_the_contract_at_the_surface_points_of_every_scene() {
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 8, "{scenes:?}");
    let mut failures = Vec::new();
    for path in &scenes {
        let scene = load(path, Some((64, 48)));
        let points = surface_points(&scene, 16, 12);
        assert!(points.len() > 20, "{}: {} surface points", path.display(), points.len());
        for kind in KINDS {
            let s = LightSampler::build(kind, &scene.lights, &scene.sphere);
            let mut worst = 0.0f64;
            for &(p, n) in &points {
                let sum: f64 = (0..scene.lights.len()).map(|i| s.pmf(p, n, i) as f64).sum();
                let mut sampled = false;
                for k in 0..32 {
                    let Some((i, pmf)) = s.sample(p, n, (k as f32 + 0.5) / 32.0) else { continue };
                    sampled = true;
                    if pmf.to_bits() != s.pmf(p, n, i).to_bits() {
                        failures.push(format!(
                            "{} {kind:?}: sample gave light {i} pmf {pmf:e}, pmf() {:e}",
                            path.display(),
                            s.pmf(p, n, i)
                        ));
                    }
                }
                worst = worst.max(if sampled { (sum - 1.0).abs() } else { sum });
            }
            println!("{} {kind:?}: worst |sum of pmf - 1| {worst:.1e} over {} points", path.display(), points.len());
            if !(worst < 1e-4) {
                failures.push(format!("{} {kind:?}: the pmf sums to 1 within {worst:e} only", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// veach-mis (3040 emissive triangles and four sizes of light), the
/// many-lights scene and the Cornell box: the path tracer with `bvh`
/// against itself with `power`.
#[test]
fn path_with_the_light_bvh_converges_to_path_with_power() {
    let mut scenes = vec![repo("scenes/many-lights.ron"), repo("datasets/cornell-box/cornell-box.xml")];
    scenes.extend(shared("datasets/veach-mis/veach-mis.xml"));
    let mut failures = Vec::new();
    for path in &scenes {
        let scene = load(path, Some((48, 32)));
        let power = with_light_sampler(&scene, LightSamplerKind::Power);
        let bvh = with_light_sampler(&scene, LightSamplerKind::Bvh);
        let integrator = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
        let (e, allowed) = converges_to((&power, &integrator, 1024), (&bvh, &integrator, 256));
        println!("{}: block relMSE {e:.2e} (allowed {allowed:.2e})", path.display());
        if !(e < allowed) {
            failures
                .push(format!("{}: bvh against power {e:.2e}, above the {allowed:.2e} noise explains", path.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `light_candidates` above 1 (RIS over light samples, one traced) on every
/// shipped scene and dataset, with each light sampler on the many-lights
/// scene: the same image as one light sample per estimate. A wrong
/// weight, a pick that looks at more than its number, or an MIS weight
/// that no longer sums to one with the BSDF side's would bias it.
#[test]
fn resampled_next_event_estimation_converges_to_one_light_sample() {
    let mut cases: Vec<(std::path::PathBuf, Option<LightSamplerKind>)> =
        shipped_scenes().into_iter().map(|p| (p, None)).collect();
    cases.extend(KINDS.iter().map(|&k| (repo("scenes/many-lights.ron"), Some(k))));
    let mut failures = Vec::new();
    for (path, kind) in &cases {
        let mut scene = load(path, Some((32, 24)));
        if let Some(k) = kind {
            scene = with_light_sampler(&scene, *k);
        }
        let one = PathIntegrator { max_depth: scene.max_depth, ..Default::default() };
        let many = PathIntegrator { light_candidates: 4, ..one.clone() };
        let (e, allowed) = converges_to((&scene, &one, 1024), (&scene, &many, 512));
        println!("{} ({kind:?}): block relMSE {e:.2e} (allowed {allowed:.2e})", path.display());
        if !(e < allowed) {
            failures.push(format!(
                "{} ({kind:?}): 4 candidates against 1 {e:.2e}, above the {allowed:.2e} noise explains",
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A scene that names no light sampler gets `power` for at most
/// `POWER_AT_MOST` lights (the Cornell box's quad) and `bvh` above; a
/// named one is kept whatever the count.
#[test]
fn the_default_light_sampler_follows_the_light_count() {
    use caustic::light_sampler::POWER_AT_MOST;
    let mut seen = [false; 2];
    for path in shipped_scenes() {
        let mut desc = caustic::scene::read_desc(&path).unwrap_or_else(|e| panic!("{e}"));
        if desc.render.light_sampler.is_some() {
            continue;
        }
        desc.camera.width = 16;
        desc.camera.height = 12;
        let scene = caustic::scene::build_scene(&desc).unwrap_or_else(|e| panic!("{e}")).0;
        let few = scene.lights.len() <= POWER_AT_MOST;
        let want = if few { LightSamplerKind::Power } else { LightSamplerKind::Bvh };
        assert_eq!(scene.light_sampler.kind(), want, "{}: {} lights", path.display(), scene.lights.len());
        seen[few as usize] = true;
        desc.render.light_sampler = Some(caustic::scene::desc::NamedDesc {
            kind: "bvh".into(),
            params: Default::default(),
            origin: Default::default(),
        });
        let named = caustic::scene::build_scene(&desc).unwrap_or_else(|e| panic!("{e}")).0;
        assert_eq!(named.light_sampler.kind(), LightSamplerKind::Bvh, "{}: named bvh", path.display());
    }
    assert_eq!(seen, [true, true], "scenes with few lights and with many");
}
