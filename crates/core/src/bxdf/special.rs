//! The error function and its inverse, for the Beckmann distribution
//! (its Smith Λ and its visible-normal sampling). In f64: the Beckmann
//! inversion runs a Newton iteration whose residual must resolve
//! probabilities near 1e-7, below f32's resolution of values near 1.

use std::f64::consts::PI;

/// Complementary error function, relative error < 1.2e-7 for all x
/// (the Chebyshev fit of Numerical Recipes §6.2, `erfcc`). Its relative
/// (not absolute) accuracy in the tail is what Λ needs: there Λ is the
/// small difference of two terms of size erfc(a).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

pub fn erf(x: f64) -> f64 {
    1.0 - erfc(x)
}

/// Inverse error function on (-1, 1): a rational first guess refined by
/// Newton steps on `erf`, so the result is as accurate as `erf` itself.
/// Returns ±inf at ±1.
pub fn erfinv(y: f64) -> f64 {
    if y <= -1.0 {
        return f64::NEG_INFINITY;
    }
    if y >= 1.0 {
        return f64::INFINITY;
    }
    // First guess: Winitzki's closed form (error < 2e-3 everywhere).
    let a = 0.147;
    let ln = (1.0 - y * y).ln();
    let b = 2.0 / (PI * a) + 0.5 * ln;
    let mut x = (((b * b - ln / a).sqrt() - b).sqrt()).copysign(y);
    // Newton on erf(x) - y; erf'(x) = 2/sqrt(pi) exp(-x^2). In the far tail
    // the step is computed from erfc to keep the residual's precision.
    for _ in 0..3 {
        let residual = if y.abs() > 0.9 { (erfc(x.abs()) - (1.0 - y.abs())).copysign(-x) } else { erf(x) - y };
        let slope = 2.0 / PI.sqrt() * (-x * x).exp();
        if !(slope > 0.0) {
            break;
        }
        x -= residual / slope;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_reference_values() {
        // (x, erf x) from the standard tables (Abramowitz & Stegun 7.1).
        for (x, want) in [(0.1, 0.112_462_916), (0.5, 0.520_499_878), (1.0, 0.842_700_793), (2.0, 0.995_322_265)] {
            assert!((erf(x) - want).abs() < 2e-7, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + want).abs() < 2e-7);
        }
        // erfc(3) = 2.209049700e-5, erfc(5) = 1.537459794e-12: relative accuracy.
        assert!((erfc(3.0) / 2.209_049_700e-5 - 1.0).abs() < 2e-7);
        assert!((erfc(5.0) / 1.537_459_794e-12 - 1.0).abs() < 2e-7);
    }

    #[test]
    fn erfinv_inverts_erf() {
        for i in 1..2000 {
            let y = -1.0 + i as f64 / 1000.0;
            let x = erfinv(y);
            assert!((erf(x) - y).abs() < 1e-9 * (1.0 + 1.0 / (1.0 - y.abs())), "y = {y}: erf(erfinv) = {}", erf(x));
        }
        let y = 1.0 - 1e-7;
        assert!((erfc(erfinv(y)) / 1e-7 - 1.0).abs() < 1e-6);
    }
}
