//! Do two renderers (or two settings of one) converge to the same image?
//!
//! Each side is rendered twice with independent seeds. The two renders of a
//! side estimate its noise, block by block, so the bound comes from the
//! images themselves and holds on any scene, fireflies included. Work is on
//! block averages of the channel mean (block pixels are independent: every
//! pixel has its own random stream; channels of one pixel are not, which is
//! why they are averaged first), each block weighted as relMSE weights a
//! pixel, by 1 / sqrt(r^2 + 0.01) with r the block's mean over both sides.
//!
//! With e_i the weighted difference of the two sides' means in block i and
//! n_i the weighted noise estimate of that difference (from the seed pairs,
//! so that E[n_i] = Var[e_i] when the sides agree):
//! - **block statistic** R = sum e_i^2 / sum n_i, about 1 when the sides
//!   agree, larger when some region differs. Its spread is about
//!   2 / sqrt(N_eff), where N_eff = (sum n_i)^2 / sum n_i^2 counts the
//!   blocks that carry the noise; the bound 1 + 10 / sqrt(N_eff) is about 5
//!   of those standard deviations (the ratio is right-skewed);
//! - **mean difference** D = mean e_i (for blocks brighter than 0.1 this is
//!   the relative brightness difference), with standard error
//!   s = sqrt(sum n_i) / N. The sides agree when |D| <= t s, t the Student-t
//!   quantile of a 4.5-sigma normal tail (the noise is estimated, from few
//!   blocks when a few carry it) with 3 N_eff degrees of freedom: each n_i
//!   has 1 or 2, and N_eff, computed from the noisy n_i, undercounts the
//!   blocks by a factor 3 or 2 (E[n^2] is 3 or 2 times E[n]^2). t is 4.8 at
//!   30 effective blocks, 6.7 at 5;
//! - **sensitivity**: the smallest uniform brightness change the mean test
//!   would catch with margin ((t + 2) s over the weighted brightness). A
//!   check whose sensitivity is worse than [`REQUIRED_SENSITIVITY`] fails as
//!   underpowered instead of passing vacuously. A heavy-tailed side (the
//!   noise in fewer than [`HEAVY_TAIL_SHARE`] of the blocks) must reach
//!   [`HEAVY_TAIL_SENSITIVITY`] instead: its sensitivity improves far more
//!   slowly than 1/sqrt(samples) (light sampling of veach-mis-cg21's Phong
//!   exponents of 1e4-1e5: 11.9% at 1024 spp, 7.4% at 16384, about
//!   samples^-0.17), so 5% would take some 160 times the samples.
//!
//! A firefly in one render enters both e_i and that side's n_i with the
//! same weight, so it widens the bound instead of failing the check. What
//! no test can fix is an estimator whose rare large samples were not drawn
//! at all (light sampling of a near-mirror reflecting a big light): its
//! renders look dark and quiet. The remedy is more samples; the symptom is
//! few effective blocks and poor sensitivity, which the rows report.

use crate::metrics::block_average;
use caustic_scene::image_io::RgbImage;

/// A check must be able to see a uniform brightness change of this size.
pub const REQUIRED_SENSITIVITY: f64 = 0.05;
/// A comparison whose noise sits in fewer than this share of its blocks is
/// of a heavy-tailed estimator...
pub const HEAVY_TAIL_SHARE: f64 = 0.1;
/// ...and must see a uniform change of this size.
pub const HEAVY_TAIL_SENSITIVITY: f64 = 0.10;

/// The mean test's tail, in normal standard deviations (two-sided p of
/// about 7e-6 per row).
const MEAN_Z: f64 = 4.5;
/// Standard errors of margin in the sensitivity: a change of that size
/// lands beyond the test's threshold with ~98% probability.
const SENSITIVITY_MARGIN: f64 = 2.0;

/// Student-t quantile matching the normal quantile `z` at `nu` degrees of
/// freedom (Cornish-Fisher expansion to 1/nu^3; within a few percent for
/// nu >= 5, an underestimate below).
pub fn t_quantile(z: f64, nu: f64) -> f64 {
    let nu = nu.max(1.0);
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * nu)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * nu * nu)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * nu.powi(3))
}

#[derive(Clone, Copy, Debug)]
pub struct Agreement {
    /// Block statistic R and its bound.
    pub ratio: f64,
    pub ratio_bound: f64,
    /// Weighted mean difference D (a over b minus one, roughly), its
    /// standard error, and the bound on |D| in standard errors.
    pub mean_diff: f64,
    pub mean_sigma: f64,
    pub mean_t: f64,
    /// Smallest uniform relative brightness change the test would catch.
    pub sensitivity: f64,
    pub blocks: usize,
    pub effective_blocks: f64,
}

impl Agreement {
    pub fn agrees(&self) -> bool {
        self.ratio <= self.ratio_bound && self.mean_diff.abs() <= self.mean_t * self.mean_sigma
    }

    /// The noise sits in a few blocks (see [`HEAVY_TAIL_SHARE`]).
    pub fn heavy_tailed(&self) -> bool {
        self.effective_blocks < HEAVY_TAIL_SHARE * self.blocks as f64
    }

    /// The sensitivity this comparison must reach.
    pub fn required_sensitivity(&self) -> f64 {
        if self.heavy_tailed() {
            HEAVY_TAIL_SENSITIVITY
        } else {
            REQUIRED_SENSITIVITY
        }
    }

    pub fn sensitive_enough(&self) -> bool {
        self.sensitivity <= self.required_sensitivity()
    }

    /// Sees a 5% change, heavy tail or not (more samples would not add
    /// power).
    pub fn at_full_power(&self) -> bool {
        self.sensitivity <= REQUIRED_SENSITIVITY
    }

    pub fn passes(&self) -> bool {
        self.agrees() && self.sensitive_enough()
    }

    /// The bound column of a report row.
    pub fn bound_text(&self) -> String {
        format!("R<={:.2}, |D|<={:.2}%", self.ratio_bound, 100.0 * self.mean_t * self.mean_sigma)
    }

    pub fn measured_text(&self) -> String {
        format!("R={:.2}, D={:+.2}%", self.ratio, 100.0 * self.mean_diff)
    }

    /// Why it passed or failed, with the sensitivity.
    pub fn message(&self) -> String {
        let mut m = format!(
            "{} blocks ({:.0} effective); catches a uniform {:.1}% change",
            self.blocks,
            self.effective_blocks,
            100.0 * self.sensitivity
        );
        if self.ratio > self.ratio_bound {
            m += "; FAIL: some region differs beyond the noise";
        }
        if self.mean_diff.abs() > self.mean_t * self.mean_sigma {
            m += &format!("; FAIL: brightness differs by {:.1} standard errors", self.mean_diff / self.mean_sigma);
        }
        if !self.sensitive_enough() {
            m += &format!(
                "; FAIL: underpowered (needs <= {:.0}%): more samples or pixels",
                100.0 * self.required_sensitivity()
            );
        }
        if self.heavy_tailed() && !self.at_full_power() {
            m += &format!(
                "; heavy-tailed (the noise sits in a few blocks), so {:.0}% is required, not {:.0}%",
                100.0 * HEAVY_TAIL_SENSITIVITY,
                100.0 * REQUIRED_SENSITIVITY
            );
        }
        if !self.passes() && self.heavy_tailed() {
            m += "; a heavy-tailed estimator looks dark and quiet until its rare samples are drawn";
        }
        m
    }
}

/// Compares side `a` against side `b`, each two renders with independent
/// seeds, over `block` x `block` pixel blocks. Errors when sizes differ or
/// the images are smaller than one block.
pub fn agreement(a: [&RgbImage; 2], b: [&RgbImage; 2], block: u32) -> Result<Agreement, String> {
    let size = (a[0].width, a[0].height);
    if [a[1], b[0], b[1]].iter().any(|i| (i.width, i.height) != size) {
        return Err("image sizes differ".into());
    }
    if size.0 < block || size.1 < block {
        return Err(format!("images of {}x{} are smaller than one {block}x{block} block", size.0, size.1));
    }
    let grey =
        |img: &RgbImage| -> Vec<f64> { block_average(img, block).pixels.iter().map(|p| p.average() as f64).collect() };
    let [a1, a2, b1, b2] = [grey(a[0]), grey(a[1]), grey(b[0]), grey(b[1])];
    let n = a1.len();
    let (mut sum_e, mut sum_e2, mut sum_n, mut sum_n2, mut sum_s) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let (ma, mb) = ((a1[i] + a2[i]) / 2.0, (b1[i] + b2[i]) / 2.0);
        let r = (ma + mb) / 2.0;
        let w = 1.0 / (r * r + 0.01).sqrt();
        let e = (ma - mb) * w;
        // Var(mean of two) = Var(one)/2, and E[(x1 - x2)^2] = 2 Var(one):
        // (x1 - x2)^2 / 4 estimates the variance of the pair's mean.
        let noise = ((a1[i] - a2[i]).powi(2) + (b1[i] - b2[i]).powi(2)) / 4.0 * w * w;
        sum_e += e;
        sum_e2 += e * e;
        sum_n += noise;
        sum_n2 += noise * noise;
        sum_s += r * w;
    }
    let nf = n as f64;
    // Identical images (a deterministic scene, e.g. a delta-only furnace):
    // no noise and no difference; agreement is exact.
    let (ratio, eff) = if sum_n > 0.0 {
        (sum_e2 / sum_n, sum_n * sum_n / sum_n2)
    } else {
        (if sum_e2 > 0.0 { f64::INFINITY } else { 0.0 }, nf)
    };
    let mean_sigma = (sum_n.sqrt() / nf).max(1e-12);
    let mean_t = t_quantile(MEAN_Z, 3.0 * eff);
    let brightness = sum_s / nf;
    let sensitivity =
        if brightness > 0.0 { (mean_t + SENSITIVITY_MARGIN) * mean_sigma / brightness } else { f64::INFINITY };
    Ok(Agreement {
        ratio,
        ratio_bound: 1.0 + 10.0 / eff.max(1.0).sqrt(),
        mean_diff: sum_e / nf,
        mean_sigma,
        mean_t,
        sensitivity,
        blocks: n,
        effective_blocks: eff,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::math::{Pcg32, Rgb};

    /// A w x h image of `level` plus uniform noise of half-width `amp`.
    fn noisy(w: u32, h: u32, level: f32, amp: f32, seed: u64) -> RgbImage {
        let mut rng = Pcg32::new(seed, 0);
        RgbImage {
            width: w,
            height: h,
            pixels: (0..w * h).map(|_| Rgb::splat(level + amp * (2.0 * rng.next_f32() - 1.0))).collect(),
        }
    }

    #[test]
    fn same_distribution_agrees_and_a_five_percent_change_does_not() {
        let (a1, a2) = (noisy(64, 64, 0.5, 0.3, 1), noisy(64, 64, 0.5, 0.3, 2));
        let (b1, b2) = (noisy(64, 64, 0.5, 0.3, 3), noisy(64, 64, 0.5, 0.3, 4));
        let same = agreement([&a1, &a2], [&b1, &b2], 4).unwrap();
        assert!(same.passes(), "{same:?}");
        assert!((same.ratio - 1.0).abs() < 0.5, "{same:?}");
        let (c1, c2) = (noisy(64, 64, 0.525, 0.3, 3), noisy(64, 64, 0.525, 0.3, 4));
        let brighter = agreement([&a1, &a2], [&c1, &c2], 4).unwrap();
        assert!(!brighter.agrees(), "{brighter:?}");
        assert!((brighter.mean_diff + 0.05).abs() < 0.01, "{brighter:?}");
    }

    #[test]
    fn a_local_difference_fails_the_block_statistic() {
        let (a1, a2) = (noisy(64, 64, 0.5, 0.2, 1), noisy(64, 64, 0.5, 0.2, 2));
        let (mut b1, mut b2) = (noisy(64, 64, 0.5, 0.2, 3), noisy(64, 64, 0.5, 0.2, 4));
        // One 16x16 corner is half as bright; the rest is the same.
        for y in 0..16 {
            for x in 0..16 {
                let i = (y * 64 + x) as usize;
                b1.pixels[i] *= 0.5;
                b2.pixels[i] *= 0.5;
            }
        }
        let g = agreement([&a1, &a2], [&b1, &b2], 4).unwrap();
        assert!(g.ratio > g.ratio_bound, "{g:?}");
    }

    #[test]
    fn too_much_noise_is_underpowered_not_a_pass() {
        let (a1, a2) = (noisy(16, 16, 0.5, 0.5, 1), noisy(16, 16, 0.5, 0.5, 2));
        let (b1, b2) = (noisy(16, 16, 0.5, 0.5, 3), noisy(16, 16, 0.5, 0.5, 4));
        let g = agreement([&a1, &a2], [&b1, &b2], 8).unwrap();
        assert!(g.agrees() && !g.sensitive_enough() && !g.passes(), "{g:?}");
    }

    #[test]
    fn a_heavy_tailed_comparison_needs_ten_percent_and_others_five() {
        let (a1, a2) = (noisy(16, 16, 0.5, 0.05, 1), noisy(16, 16, 0.5, 0.05, 2));
        let (b1, b2) = (noisy(16, 16, 0.5, 0.05, 3), noisy(16, 16, 0.5, 0.05, 4));
        let mut g = agreement([&a1, &a2], [&b1, &b2], 4).unwrap();
        assert!(!g.heavy_tailed() && g.required_sensitivity() == REQUIRED_SENSITIVITY, "{g:?}");
        // A firefly in one block of one render: that block carries the noise.
        let mut f = a1.clone();
        f.pixels[0] = Rgb::splat(400.0);
        let h = agreement([&f, &a2], [&b1, &b2], 4).unwrap();
        assert!(h.heavy_tailed() && h.required_sensitivity() == HEAVY_TAIL_SENSITIVITY, "{h:?}");
        // Between the two requirements: only a heavy-tailed side passes.
        g.sensitivity = 0.07;
        assert!(!g.sensitive_enough());
        let h = Agreement { sensitivity: 0.07, ..h };
        assert!(h.sensitive_enough() && !h.at_full_power());
    }

    #[test]
    fn t_quantiles_match_tables() {
        // Two-sided p = 1e-4 (z = 3.891): t tables give 4.482 at 30
        // degrees of freedom, 6.211 at 10, 7.12 at 8.
        assert!((t_quantile(3.891, 30.0) - 4.482).abs() < 0.02);
        assert!((t_quantile(3.891, 10.0) - 6.211).abs() < 0.25);
        assert!((t_quantile(3.891, 8.0) - 7.12).abs() < 0.5);
        assert!((t_quantile(3.891, 1e9) - 3.891).abs() < 1e-6);
    }

    #[test]
    fn identical_noiseless_images_agree_exactly() {
        let a = noisy(8, 8, 0.5, 0.0, 1);
        let g = agreement([&a, &a], [&a, &a], 4).unwrap();
        assert!(g.passes() && g.ratio == 0.0 && g.mean_diff == 0.0, "{g:?}");
        assert!(agreement([&a, &a], [&a, &noisy(4, 4, 0.5, 0.0, 1)], 4).is_err());
    }
}
