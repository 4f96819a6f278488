//! End-to-end rendering behaviour on our own scenes.

mod common;

use caustic::integrator::PathIntegrator;
use caustic::math::Rgb;
use common::*;

fn mean_region(img: &caustic::image_io::RgbImage, x0: u32, x1: u32, y0: u32, y1: u32) -> Rgb {
    let mut s = Rgb::BLACK;
    for y in y0..y1 {
        for x in x0..x1 {
            s += img.get(x, y);
        }
    }
    s / ((x1 - x0) * (y1 - y0)) as f32
}

#[test]
fn cornell_box_left_wall_is_on_the_left() {
    // The red LeftWall (x = 556) must appear on the image's left, the green
    // RightWall on the right, with the camera at z = -800 looking +z.
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((48, 48)));
    let img = render_path(&scene, 8, 3).image;
    let left = mean_region(&img, 1, 6, 10, 38);
    let right = mean_region(&img, 42, 47, 10, 38);
    assert!(left.r() > 2.0 * left.g() && left.r() > 2.0 * left.b(), "left strip {left:?} is not red");
    assert!(right.g() > 2.0 * right.r(), "right strip {right:?} is not green");
}

#[test]
fn same_seed_gives_the_same_image_on_any_thread_count() {
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((40, 30)));
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render_path(&scene, 6, seed).image.pixels)
    };
    let one = run(1, 9);
    assert_eq!(one, run(2, 9));
    assert_eq!(one, run(3, 9));
    assert_ne!(one, run(2, 10), "a different seed must change the image");
}

#[test]
fn max_depth_zero_shows_only_emitters() {
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((32, 32)));
    let img = render_with(&scene, &PathIntegrator { max_depth: 0, ..Default::default() }, 2, 1).image;
    let lit = img.pixels.iter().filter(|p| !p.is_black()).count();
    // Only the light is visible (a few pixels near the top); every other
    // pixel is exactly black, and lit pixels carry the light's radiance.
    assert!(lit > 0 && lit < 20, "{lit}");
    for p in img.pixels.iter().filter(|p| !p.is_black()) {
        assert!(p.r() <= 34.0 + 1e-3 && (p.r() / p.b() - 34.0 / 8.0).abs() < 1e-3, "{p:?}");
    }
}

#[test]
fn russian_roulette_is_unbiased() {
    // RR from the first bounce and RR never (rr_depth beyond max_depth) have
    // the same expectation. Compare the mean of the lower two thirds (no
    // light pixels, whose edge coverage dominates the variance) against a
    // standard error estimated from independent renders.
    let scene = load(&repo("datasets/cornell-box/cornell-box.xml"), Some((24, 24)));
    let region_mean = |rr_depth: u32, seed: u64| {
        let img = render_with(&scene, &PathIntegrator { rr_depth, ..Default::default() }, 64, seed).image;
        mean_region(&img, 0, 24, 8, 24).average() as f64
    };
    let runs = 6;
    let a: Vec<f64> = (0..runs).map(|s| region_mean(1, s)).collect();
    let b: Vec<f64> = (0..runs).map(|s| region_mean(100, 100 + s)).collect();
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, var / v.len() as f64)
    };
    let ((ma, va), (mb, vb)) = (stats(&a), stats(&b));
    let z = (ma - mb) / (va + vb).sqrt();
    assert!(z.abs() < 4.0, "RR changes the mean: {ma} vs {mb} (z = {z:.2})");
    // And the test has power: the two means agree to well under 1%.
    assert!(((ma - mb) / mb).abs() < 0.01, "{ma} vs {mb}");
}

/// The path tracer one camera ray at a time: `li` only, so the pass traces
/// no packets.
struct OneRayAtATime(PathIntegrator);

impl caustic::integrator::Integrator for OneRayAtATime {
    fn render_pass(
        &self,
        scene: &caustic::scene::Scene,
        film: &mut caustic::film::Film,
        ctx: &caustic::integrator::PassContext,
    ) -> caustic::integrator::PassStats {
        caustic::integrator::render_pixel_pass(self, scene, film, ctx)
    }
}

impl caustic::integrator::PixelIntegrator for OneRayAtATime {
    fn li(
        &self,
        scene: &caustic::scene::Scene,
        ray: caustic::math::Ray,
        sampler: &mut caustic::sampler::Sampler,
        rays: &mut u64,
    ) -> Rgb {
        self.0.li(scene, ray, sampler, rays)
    }
}

/// Camera rays traced in packets (`PixelIntegrator::FIRST_HIT`) give the
/// image that tracing them one at a time gives, on a tile
/// width that does not divide into packets, with both samplers and a lens.
#[test]
fn camera_ray_packets_change_nothing() {
    use caustic::integrator::PixelIntegrator;
    const { assert!(<PathIntegrator as PixelIntegrator>::FIRST_HIT) };
    for (path, size) in [("datasets/cornell-box/cornell-box.xml", (45, 30)), ("scenes/showcase.ron", (37, 21))] {
        let mut scene = load(&repo(path), Some(size));
        for sampler in [caustic::sampler::Sampler::sobol(0, 1024), caustic::sampler::Sampler::independent(0)] {
            scene.sampler = sampler;
            for aperture in [0.0, 0.05] {
                scene.camera.aperture = aperture;
                let packets = render_with(&scene, &PathIntegrator::default(), 3, 5);
                let single = render_with(&scene, &OneRayAtATime(PathIntegrator::default()), 3, 5);
                assert_eq!(packets.image.pixels, single.image.pixels, "{path}, aperture {aperture}");
                assert!(packets.image.pixels.iter().any(|p| !p.is_black()), "{path}: a black image");
            }
        }
    }
}
