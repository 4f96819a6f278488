//! Adaptive 2D Simpson quadrature on rectangles.

#[derive(Clone, Copy, Debug)]
pub struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

/// Subdivisions always made before a rectangle may be accepted (nodes
/// 1/16 of the rectangle apart), so that a lobe much narrower than a
/// histogram cell cannot fall between the first nodes and look like zero
/// to both estimates. Enough for Phong Ns = 10^4 (lobe ~0.01 rad wide),
/// which `quadrature_integrates_a_phong_lobe_of_exponent_ten_thousand_to_one`
/// checks.
pub const MIN_DEPTH: u32 = 2;
pub const MAX_DEPTH: u32 = 10;

/// 3×3 node values: `v[i][j] = f(x0 + i hx / 2, y0 + j hy / 2)`.
type Nodes = [[f64; 3]; 3];

/// `(∫∫ f over r, error estimate)`, aiming at an absolute error `tol`:
/// tensor Simpson on 3×3 nodes against its four quarters (5×5 nodes),
/// Richardson-corrected where they agree, subdivided where they do not.
pub fn integrate(f: &impl Fn(f64, f64) -> f64, r: Rect, tol: f64) -> (f64, f64) {
    integrate_from_depth(f, r, tol, MIN_DEPTH)
}

/// [`integrate`] with subdivisions forced down to `min_depth` (nodes
/// 2^-(min_depth + 2) of the rectangle apart) before any is accepted.
pub fn integrate_from_depth(f: &impl Fn(f64, f64) -> f64, r: Rect, tol: f64, min_depth: u32) -> (f64, f64) {
    let v: Nodes = std::array::from_fn(|i| std::array::from_fn(|j| f(r.x(i as f64 / 2.0), r.y(j as f64 / 2.0))));
    refine(f, r, &v, simpson(&v, r), tol, 0, min_depth.min(MAX_DEPTH))
}

impl Rect {
    fn x(&self, t: f64) -> f64 {
        self.x0 + t * (self.x1 - self.x0)
    }
    fn y(&self, t: f64) -> f64 {
        self.y0 + t * (self.y1 - self.y0)
    }
    fn area(&self) -> f64 {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
}

fn simpson(v: &Nodes, r: Rect) -> f64 {
    const W: [f64; 3] = [1.0, 4.0, 1.0];
    let mut sum = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            sum += W[i] * W[j] * v[i][j];
        }
    }
    sum * r.area() / 36.0
}

fn refine(
    f: &impl Fn(f64, f64) -> f64,
    r: Rect,
    v: &Nodes,
    whole: f64,
    tol: f64,
    depth: u32,
    min_depth: u32,
) -> (f64, f64) {
    let mut g = [[0.0; 5]; 5];
    for (i, row) in g.iter_mut().enumerate() {
        for (j, value) in row.iter_mut().enumerate() {
            *value =
                if i % 2 == 0 && j % 2 == 0 { v[i / 2][j / 2] } else { f(r.x(i as f64 / 4.0), r.y(j as f64 / 4.0)) };
        }
    }
    let quarters: [(Rect, Nodes, f64); 4] = std::array::from_fn(|k| {
        let (a, b) = (k / 2, k % 2);
        let q = Rect {
            x0: r.x(a as f64 / 2.0),
            x1: r.x((a + 1) as f64 / 2.0),
            y0: r.y(b as f64 / 2.0),
            y1: r.y((b + 1) as f64 / 2.0),
        };
        let n: Nodes = std::array::from_fn(|i| std::array::from_fn(|j| g[2 * a + i][2 * b + j]));
        (q, n, simpson(&n, q))
    });
    let fine: f64 = quarters.iter().map(|q| q.2).sum();
    let diff = fine - whole;
    // Simpson's error falls 16× per halving, hence the 15s.
    let converged = depth >= min_depth && diff.abs() <= 15.0 * tol;
    if converged || depth == MAX_DEPTH || !diff.is_finite() {
        let error = if converged { diff.abs() / 15.0 } else { diff.abs() };
        return (fine + diff / 15.0, error);
    }
    // tol/2 rather than tol/4 per quarter: along a kink or jump the
    // number of rectangles doubles per level while each one's error only
    // falls 4×, and a quarter of the tolerance would never be met.
    quarters.iter().fold((0.0, 0.0), |(sum, err), (q, n, s)| {
        let (a, e) = refine(f, *q, n, *s, tol / 2.0, depth + 1, min_depth);
        (sum + a, err + e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn hemisphere() -> Rect {
        Rect { x0: 0.0, x1: 1.0, y0: -PI, y1: PI }
    }

    #[test]
    fn cosine_lobe_integrates_to_one() {
        let (v, _) = integrate(&|x, _| x / PI, hemisphere(), 1e-9);
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }

    #[test]
    fn off_grid_gaussian_integrates_to_one() {
        // sigma is half the first node spacing (1/16), the peak off every node.
        let (s, cx, cy) = (0.03, 0.3137, 0.2718);
        let g = |x: f64, y: f64| (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp() / (2.0 * PI * s * s);
        let (v, _) = integrate(&g, Rect { x0: 0.0, x1: 1.0, y0: 0.0, y1: 1.0 }, 1e-7);
        assert!((v - 1.0).abs() < 1e-5, "{v}");
    }

    #[test]
    fn jump_is_integrated_to_tolerance() {
        let (v, _) = integrate(
            &|x, y| if x + 0.3 * y > 0.5 { 1.0 } else { 0.0 },
            Rect { x0: 0.0, x1: 1.0, y0: 0.0, y1: 1.0 },
            1e-4,
        );
        assert!((v - 0.65).abs() < 1e-3, "{v}");
    }
}
