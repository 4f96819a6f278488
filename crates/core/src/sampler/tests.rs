//! Properties of the built-in samplers through the `Sampler` interface:
//! the values caustic drew before samplers, purity (the sharding contract),
//! stratification, decorrelation, range.

use super::layout::{self, Slot};
use super::*;
use crate::math::Pcg32;

/// Panics unless the 2^k points are a (0, k, 2)-net in base 2: for every
/// shape 2^-a x 2^-(k-a), exactly one point per elementary interval.
pub(crate) fn assert_net_u32(pts: &[[u32; 2]], k: u32, what: &str) {
    assert_eq!(pts.len(), 1usize << k);
    let top = |v: u32, bits: u32| v.checked_shr(32 - bits).unwrap_or(0) as usize;
    for a in 0..=k {
        let mut seen = vec![false; pts.len()];
        for p in pts {
            let cell = (top(p[0], a) << (k - a)) | top(p[1], k - a);
            assert!(!seen[cell], "{what}: k {k}, shape 2^-{a} x 2^-{}: two points in one interval", k - a);
            seen[cell] = true;
        }
    }
}

/// The same for values in [0, 1): the top bits of a float with 24 mantissa
/// bits are exact for k <= 24.
fn assert_net_f32(pts: &[[f32; 2]], k: u32, what: &str) {
    let fixed: Vec<[u32; 2]> = pts.iter().map(|p| p.map(|v| (v as f64 * 2f64.powi(32)) as u32)).collect();
    assert_net_u32(&fixed, k, what);
}

fn assert_stratified_1d(vals: &[f32], k: u32, what: &str) {
    let mut seen = vec![false; 1 << k];
    for &v in vals {
        let cell = (v as f64 * (1u64 << k) as f64) as usize;
        assert!(!seen[cell], "{what}: k {k}: two values in [{cell}/2^k, ..)");
        seen[cell] = true;
    }
}

fn sobol() -> Sampler {
    Sampler::sobol(0, DEFAULT_STRATIFIED_DIMS)
}

/// A 2D draw of sample `index` at dimension `dim`.
fn draw_2d(s: &mut Sampler, pixel: [u32; 2], index: u32, dim: u32) -> [f32; 2] {
    s.start_pixel_sample(pixel, index);
    s.set_dimension(dim);
    s.next_2d()
}

fn draw_1d(s: &mut Sampler, pixel: [u32; 2], index: u32, dim: u32) -> f32 {
    s.start_pixel_sample(pixel, index);
    s.set_dimension(dim);
    s.next_1d()
}

/// Value `dim` of a sample; for `independent`, which ignores jumps, that
/// is its `dim`-th draw.
fn value_at(s: &mut Sampler, pixel: [u32; 2], index: u32, dim: u32) -> f32 {
    s.start_pixel_sample(pixel, index);
    match s {
        Sampler::Independent(_) => (0..dim).for_each(|_| {
            s.next_1d();
        }),
        _ => s.set_dimension(dim),
    }
    s.next_1d()
}

#[test]
fn independent_reproduces_the_values_before_samplers() {
    // render_pixel_pass and PathIntegrator::li as they were: a fresh stream
    // per sample, drawn in order, pixel jitter first.
    for seed in [0u64, 1, 0xfeed] {
        let mut s = Sampler::independent(seed);
        for (x, y) in [(0u32, 0u32), (1, 0), (0, 1), (639, 479), (12345, 54321)] {
            let pixel_seed = crate::math::hash_u64(seed ^ crate::math::hash_u64(((y as u64) << 32) | x as u64));
            for index in [0u32, 1, 2, 77, 1 << 20] {
                let mut old = Pcg32::new(pixel_seed, index as u64);
                s.start_pixel_sample([x, y], index);
                assert_eq!(s.pixel_2d(), old.next_2d());
                for depth in 0..6 {
                    // The jumps a new path tracer makes change nothing.
                    s.set_dimension(layout::bounce(depth, Slot::LightChoice));
                    assert_eq!(s.next_1d(), old.next_f32());
                    assert_eq!(s.next_2d(), old.next_2d());
                    s.set_dimension(layout::bounce(depth, Slot::Lobe));
                    assert_eq!(s.next_1d(), old.next_f32());
                    assert_eq!(s.next_2d(), old.next_2d());
                }
            }
        }
    }
}

/// Values pinned: merging shards rendered by two builds is only exact if
/// both builds draw the same numbers, so any change here must be deliberate.
#[test]
fn values_are_pinned() {
    let mut s = Sampler::independent(0);
    s.start_pixel_sample([3, 5], 7);
    let got = [s.pixel_2d(), s.next_2d()];
    assert_eq!(got, PINNED_INDEPENDENT, "independent");
    let mut s = sobol();
    s.start_pixel_sample([3, 5], 7);
    let got = [s.pixel_2d(), s.next_2d()];
    assert_eq!(got, PINNED_SOBOL, "sobol");
}

const PINNED_INDEPENDENT: [[f32; 2]; 2] = [[0.65790427, 0.15761513], [0.42693585, 0.55372125]];
const PINNED_SOBOL: [[f32; 2]; 2] = [[0.53516895, 0.7076417], [0.83799624, 0.7138098]];

/// Everything one sample of a small "path" draws, in a fixed pattern.
fn sample_values(s: &mut Sampler, pixel: [u32; 2], index: u32) -> Vec<f32> {
    s.start_pixel_sample(pixel, index);
    // No jump first: a sample starts at dimension 0.
    let mut v = s.next_2d().to_vec();
    for depth in 0..3 {
        s.set_dimension(layout::bounce(depth, Slot::Light));
        v.extend(s.next_2d());
        s.set_dimension(layout::bounce(depth, Slot::Lobe));
        v.push(s.next_1d());
        v.extend(s.next_2d());
    }
    s.set_dimension(5000);
    v.push(s.next_1d());
    v
}

#[test]
fn values_depend_only_on_seed_pixel_index_and_dimension() {
    for proto in [Sampler::independent(9), Sampler::sobol(9, DEFAULT_STRATIFIED_DIMS)] {
        let (w, h, spp) = (5u32, 3u32, 24u32);
        // The reference: a fresh sampler per sample.
        let fresh = |p: [u32; 2], i: u32| sample_values(&mut proto.with_seed(9), p, i);
        // A "long render": one sampler reused over pixels in scan order.
        let mut s = proto.clone();
        for y in 0..h {
            for x in 0..w {
                for i in 0..spp {
                    assert_eq!(sample_values(&mut s, [x, y], i), fresh([x, y], i), "{}", proto.name());
                }
            }
        }
        // A "short render" in uneven passes, pixels visited backwards, one
        // sampler per pass, as threads of a later shard would: samples 0..5
        // then 5..24 equal the long render's.
        for (first, n) in [(0u32, 5u32), (5, 19)] {
            let mut s = proto.clone();
            for p in (0..w * h).rev() {
                for i in first..first + n {
                    let px = [p % w, p / w];
                    assert_eq!(sample_values(&mut s, px, i), fresh(px, i), "{}", proto.name());
                }
            }
        }
    }
}

#[test]
fn seeds_change_every_value() {
    for proto in [Sampler::independent(0), sobol()] {
        let (mut a, mut b) = (proto.with_seed(1), proto.with_seed(2));
        let va: Vec<f32> = (0..64).flat_map(|i| sample_values(&mut a, [4, 4], i)).collect();
        let vb: Vec<f32> = (0..64).flat_map(|i| sample_values(&mut b, [4, 4], i)).collect();
        let same = va.iter().zip(&vb).filter(|(x, y)| x == y).count();
        assert!(same < 4, "{}: {same} of {} values equal", proto.name(), va.len());
    }
}

#[test]
fn sobol_prefixes_and_aligned_blocks_are_nets() {
    let mut s = sobol();
    let dims = [
        layout::PIXEL,
        layout::LENS,
        layout::bounce(0, Slot::Light),
        layout::bounce(0, Slot::Bsdf),
        layout::bounce(7, Slot::Bsdf),
        1000,
    ];
    for pixel in [[0u32, 0], [1, 0], [17, 911]] {
        for dim in dims {
            for k in 0..=12u32 {
                // m = 0: the first 2^k samples of a render; m > 0: a pass or
                // shard of 2^k samples starting at a multiple of 2^k.
                for m in [0u32, 1, 3] {
                    let pts: Vec<[f32; 2]> =
                        ((m << k)..((m + 1) << k)).map(|i| draw_2d(&mut s, pixel, i, dim)).collect();
                    assert_net_f32(&pts, k, &format!("pixel {pixel:?} dim {dim} block {m}"));
                }
            }
        }
    }
    // pixel_2d is the 2D draw at dimension 0.
    s.start_pixel_sample([2, 2], 5);
    let p = s.pixel_2d();
    assert_eq!(p, draw_2d(&mut s, [2, 2], 5, 0));
}

#[test]
fn a_larger_net_is_checked_once() {
    let mut s = sobol();
    let k = 16;
    let pts: Vec<[f32; 2]> =
        (0..1u32 << k).map(|i| draw_2d(&mut s, [5, 6], i, layout::bounce(2, Slot::Light))).collect();
    assert_net_f32(&pts, k, "k = 16");
}

#[test]
fn sobol_1d_prefixes_are_stratified() {
    let mut s = sobol();
    for dim in [layout::bounce(0, Slot::LightChoice), layout::bounce(0, Slot::Lobe), layout::bounce(3, Slot::Roulette)]
    {
        for k in 0..=14u32 {
            for m in [0u32, 2] {
                let v: Vec<f32> = ((m << k)..((m + 1) << k)).map(|i| draw_1d(&mut s, [8, 1], i, dim)).collect();
                assert_stratified_1d(&v, k, &format!("dim {dim} block {m}"));
            }
        }
    }
}

#[test]
fn a_non_power_of_two_prefix_is_still_stratified_at_the_power_below() {
    // 100 samples: the first 64 are a net, and no interval of 1/64 holds
    // more than 2 of the 100 (one per aligned block of 64 it meets).
    let mut s = sobol();
    let v: Vec<f32> = (0..100).map(|i| draw_1d(&mut s, [3, 3], i, 9)).collect();
    assert_stratified_1d(&v[..64], 6, "first 64");
    let mut count = [0u32; 64];
    for &x in &v {
        count[(x * 64.0) as usize] += 1;
    }
    assert!(count.iter().all(|&c| (1..=2).contains(&c)), "{count:?}");
}

/// Pearson correlation of two equally long series.
fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().map(|&x| x as f64).sum::<f64>() / n, b.iter().map(|&x| x as f64).sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        let (dx, dy) = (x as f64 - ma, y as f64 - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

#[test]
fn dimensions_and_pixels_are_decorrelated() {
    let n = 4096u32;
    // 5 standard deviations of r for independent series.
    let bound = 5.0 / (n as f64).sqrt();
    for proto in [Sampler::independent(3), Sampler::sobol(3, DEFAULT_STRATIFIED_DIMS)] {
        let mut s = proto.clone();
        let series = |s: &mut Sampler, pixel: [u32; 2], dim: u32| -> Vec<f32> {
            (0..n).map(|i| value_at(s, pixel, i, dim)).collect()
        };
        let base = series(&mut s, [10, 10], 4);
        for (pixel, dim) in
            [([10, 10], 5), ([10, 10], 6), ([10, 10], 11), ([10, 10], 900), ([11, 10], 4), ([10, 11], 4), ([0, 0], 4)]
        {
            let r = correlation(&base, &series(&mut s, pixel, dim));
            assert!(r.abs() < bound, "{}: pixel {pixel:?} dim {dim}: r = {r}", proto.name());
        }
        // The two coordinates of one 2D draw.
        let (xs, ys): (Vec<f32>, Vec<f32>) =
            (0..n).map(|i| draw_2d(&mut s, [10, 10], i, 4)).map(|[x, y]| (x, y)).unzip();
        let r = correlation(&xs, &ys);
        assert!(r.abs() < bound, "{}: x against y: r = {r}", proto.name());
    }
}

#[test]
fn two_padded_dimensions_fill_the_square_evenly() {
    // Two 1D dimensions of one pixel are independent randomisations, so the
    // pairs (u_a, u_b) are uniform in the square: a chi-square on 16 x 16
    // cells. An unshuffled pair (same index order in both) would put the
    // points on a curve and fail by orders of magnitude.
    let mut s = sobol();
    let n = 4096u32;
    let mut cells = [0u32; 256];
    for i in 0..n {
        let a = draw_1d(&mut s, [7, 7], i, 4);
        let b = draw_1d(&mut s, [7, 7], i, 7);
        cells[((a * 16.0) as usize) * 16 + (b * 16.0) as usize] += 1;
    }
    let e = n as f64 / 256.0;
    let chi2: f64 = cells.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    // 255 degrees of freedom: mean 255, sd 22.6; the stratified marginals
    // only lower it.
    assert!(chi2 < 255.0 + 5.0 * 22.6, "chi2 = {chi2}");
}

#[test]
fn each_sample_is_uniform_over_the_randomisation() {
    // Over many pixels, sample 5 at one dimension is uniform: the estimator
    // of any integral is unbiased.
    let mut s = sobol();
    let (pixels, bins) = (65_536u32, 64usize);
    let mut hist = vec![0u32; bins];
    for p in 0..pixels {
        let v = draw_1d(&mut s, [p % 256, p / 256], 5, layout::bounce(1, Slot::Lobe));
        hist[(v * bins as f32) as usize] += 1;
    }
    let e = pixels as f64 / bins as f64;
    let chi2: f64 = hist.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    // 63 degrees of freedom: mean 63, sd 11.2.
    assert!(chi2 < 63.0 + 5.0 * 11.2, "chi2 = {chi2}");
}

#[test]
fn values_are_in_the_unit_interval() {
    assert!(to_unit(u32::MAX) < 1.0);
    assert_eq!(to_unit(0), 0.0);
    for proto in [Sampler::independent(5), sobol(), Sampler::sobol(5, 6)] {
        let mut s = proto.clone();
        for p in 0..64u32 {
            for i in 0..256 {
                for v in sample_values(&mut s, [p, 2 * p], i) {
                    assert!((0.0..1.0).contains(&v), "{}: {v}", proto.name());
                }
            }
        }
    }
}

#[test]
fn past_the_stratified_dimensions_values_are_independent() {
    let mut s = Sampler::sobol(0, 8);
    // A 2D draw at 6, 7 is still stratified; at 8 it is not: 256 independent
    // points hit every one of 256 cells with probability ~1e-110.
    let pts: Vec<[f32; 2]> = (0..256).map(|i| draw_2d(&mut s, [1, 1], i, 6)).collect();
    assert_net_f32(&pts, 8, "dim 6");
    for dim in [7, 8, 40] {
        let mut cells = [false; 256];
        for i in 0..256 {
            let [x, y] = draw_2d(&mut s, [1, 1], i, dim);
            cells[(x * 16.0) as usize * 16 + (y * 16.0) as usize] = true;
        }
        let hit = cells.iter().filter(|&&c| c).count();
        // Expected 256 (1 - 1/e) = 162 occupied cells, sd about 7.
        assert!((130..195).contains(&hit), "dim {dim}: {hit} cells occupied");
    }
    // The stratified dimensions are unchanged by the limit.
    let mut full = sobol();
    assert_eq!(draw_2d(&mut s, [1, 1], 3, 6), draw_2d(&mut full, [1, 1], 3, 6));
}
