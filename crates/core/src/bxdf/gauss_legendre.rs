//! Gauss–Legendre quadrature nodes, for the tables this crate computes
//! (rough transmittance, directional albedo, diffuse Fresnel reflectance).

/// `(nodes, weights)` of the n-point rule on [0, 1] (weights sum to 1):
/// exact for polynomials of degree 2n - 1. Nodes by Newton's method on the
/// Legendre polynomial P_n from Chebyshev first guesses.
pub fn gauss_legendre01(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n > 0);
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pn1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        // Map [-1, 1] to [0, 1]: nodes halve, weights 2/((1-x^2) P'^2) halve.
        nodes[i] = 0.5 * (1.0 - x);
        weights[i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// Composite rule: `panels` equal sub-intervals of [0, 1], `n` nodes each.
pub fn composite01(panels: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre01(n);
    let h = 1.0 / panels as f64;
    let mut nodes = Vec::with_capacity(panels * n);
    let mut weights = Vec::with_capacity(panels * n);
    for p in 0..panels {
        for i in 0..n {
            nodes.push((p as f64 + x[i]) * h);
            weights.push(w[i] * h);
        }
    }
    (nodes, weights)
}

/// [`composite01`] after the change of variable u = S(s) =
/// s³(10 - 15 s + 6 s²) (the quintic smoothstep), whose derivative
/// 30 s²(1 - s)² vanishes at both ends: nodes crowd towards 0 and 1,
/// which tames integrands with end-point singularities. The sample maps
/// of visible normals have them (the spherical cap's √(1 - u) at the
/// visibility horizon, Beckmann's erf⁻¹ tails at both ends); integrated
/// over the sample square with this map, a directional albedo converges to
/// 1e-6 at 32 panels where plain nodes drifted by 1e-4.
pub fn smoothstep_composite01(panels: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = composite01(panels, n);
    x.iter()
        .zip(&w)
        .map(|(&s, &w)| (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), w * 30.0 * s * s * (1.0 - s) * (1.0 - s)))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_polynomials_and_smooth_functions_exactly() {
        for n in [1, 2, 5, 16, 64] {
            let (x, w) = gauss_legendre01(n);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-13, "n = {n}");
            // x^(2n-1) integrates to 1/(2n).
            let d = 2 * n - 1;
            let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(d as i32)).sum();
            assert!((s - 1.0 / (2 * n) as f64).abs() < 1e-13, "n = {n}: {s}");
        }
        let (x, w) = composite01(4, 8);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * (3.0 * x).exp()).sum();
        assert!((s - ((3.0f64).exp() - 1.0) / 3.0).abs() < 1e-12);
        // ∫ 1/√(1 - u) du = 2 despite the singularity at u = 1; plain
        // nodes are off by 1e-2.
        let (x, w) = smoothstep_composite01(8, 8);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| if *x < 1.0 { w / (1.0 - x).sqrt() } else { 0.0 }).sum();
        assert!((s - 2.0).abs() < 1e-4, "{s}");
        let (x, w) = composite01(8, 8);
        let plain: f64 = x.iter().zip(&w).map(|(x, w)| w / (1.0 - x).sqrt()).sum();
        assert!((plain - 2.0).abs() > 1e-3, "{plain}");
    }
}
