//! Piecewise-constant distributions on [0, 1] and [0, 1]^2 (pbrt's
//! `Distribution1D`/`Distribution2D`): sampling by inverting the CDF, with
//! the density of what was sampled.

/// A piecewise-constant density on [0, 1] over `n` equal cells.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    /// The cells' weights (non-negative).
    func: Vec<f32>,
    /// cdf[i] = probability of the cells before i; cdf[n] = 1.
    cdf: Vec<f32>,
    /// The integral of `func` over [0, 1].
    integral: f32,
}

impl Distribution1D {
    /// `func` must be non-empty, finite and non-negative; a zero function is
    /// treated as uniform (so sampling is always defined).
    pub fn new(func: Vec<f32>) -> Distribution1D {
        assert!(!func.is_empty(), "a distribution needs a cell");
        let n = func.len();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0f64);
        for &f in &func {
            cdf.push(cdf.last().unwrap() + f.max(0.0) as f64 / n as f64);
        }
        let integral = *cdf.last().unwrap();
        let cdf: Vec<f32> = if integral > 0.0 {
            cdf.iter().map(|c| (c / integral) as f32).collect()
        } else {
            (0..=n).map(|i| i as f32 / n as f32).collect()
        };
        Distribution1D { func, cdf, integral: integral as f32 }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }

    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// Samples x in [0, 1) for `u` in [0, 1): (x, its density, its cell).
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        let n = self.func.len();
        // The last cell whose cdf is <= u.
        let i = (self.cdf.partition_point(|&c| c <= u).max(1) - 1).min(n - 1);
        let width = self.cdf[i + 1] - self.cdf[i];
        let t = if width > 0.0 { ((u - self.cdf[i]) / width).clamp(0.0, 1.0) } else { 0.5 };
        let x = ((i as f32 + t) / n as f32).min(super::ONE_MINUS_EPSILON);
        (x, self.pdf_cell(i), i)
    }

    /// The density of cell `i`.
    pub fn pdf_cell(&self, i: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[i].max(0.0) / self.integral
        } else {
            1.0
        }
    }

    /// The density at x in [0, 1].
    pub fn pdf(&self, x: f32) -> f32 {
        let n = self.func.len();
        self.pdf_cell(((x * n as f32) as usize).min(n - 1))
    }
}

/// A piecewise-constant density on [0, 1]^2 over `nx` x `ny` cells: rows
/// (y) by their marginal, then x within the row.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// `func` holds `ny` rows of `nx` weights.
    pub fn new(func: &[f32], nx: usize, ny: usize) -> Distribution2D {
        assert_eq!(func.len(), nx * ny);
        let rows: Vec<Distribution1D> = func.chunks_exact(nx).map(|r| Distribution1D::new(r.to_vec())).collect();
        let marginal = Distribution1D::new(rows.iter().map(|r| r.integral()).collect());
        Distribution2D { rows, marginal }
    }

    /// A point of [0, 1)^2 and its density.
    pub fn sample(&self, u: [f32; 2]) -> ([f32; 2], f32) {
        let (y, py, row) = self.marginal.sample(u[1]);
        let (x, px, _) = self.rows[row].sample(u[0]);
        ([x, y], px * py)
    }

    pub fn pdf(&self, p: [f32; 2]) -> f32 {
        let ny = self.rows.len();
        let row = ((p[1] * ny as f32) as usize).min(ny - 1);
        self.marginal.pdf_cell(row) * self.rows[row].pdf(p[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_follow_the_weights_and_the_density_integrates_to_one() {
        let d = Distribution1D::new(vec![1.0, 0.0, 3.0, 4.0]);
        let mut counts = [0usize; 4];
        let n = 80_000;
        for k in 0..n {
            let (x, pdf, i) = d.sample((k as f32 + 0.5) / n as f32);
            assert_eq!(i, (x * 4.0) as usize);
            assert!((pdf - d.pdf(x)).abs() < 1e-6);
            counts[i] += 1;
        }
        for (c, w) in counts.iter().zip([1.0, 0.0, 3.0, 4.0]) {
            assert!((*c as f64 / n as f64 - w / 8.0).abs() < 1e-3, "{counts:?}");
        }
        let integral: f32 = (0..4).map(|i| d.pdf_cell(i) / 4.0).sum();
        assert!((integral - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_zero_function_is_sampled_uniformly() {
        let d = Distribution1D::new(vec![0.0; 3]);
        assert_eq!(d.pdf(0.4), 1.0);
        let (x, _, _) = d.sample(0.5);
        assert!((x - 0.5).abs() < 1e-6);
    }

    #[test]
    fn two_d_density_matches_what_is_sampled() {
        let f = [1.0, 2.0, 0.0, 4.0, 1.0, 1.0];
        let d = Distribution2D::new(&f, 3, 2);
        let total: f32 = f.iter().sum::<f32>() / 6.0;
        for (i, &w) in f.iter().enumerate() {
            let p = [((i % 3) as f32 + 0.5) / 3.0, ((i / 3) as f32 + 0.5) / 2.0];
            assert!((d.pdf(p) - w / total).abs() < 1e-5, "cell {i}: {} vs {}", d.pdf(p), w / total);
        }
        let (p, pdf) = d.sample([0.3, 0.9]);
        assert!((pdf - d.pdf(p)).abs() < 1e-5);
    }
}
