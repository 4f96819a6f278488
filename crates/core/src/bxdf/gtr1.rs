//! The GTR1 ("generalised Trowbridge–Reitz", γ = 1) distribution of
//! Burley 2012, used only by the principled BSDF's clearcoat lobe, with
//! Mitsuba 3's conventions (`principledhelpers.h`).
//!
//! D(wm) = (α² - 1) / (π ln(α²) (1 + (α² - 1) cos² θm)), normalised so
//! that ∫ D cos θm dωm = 1; sampled in proportion to D cos θm
//! (cos² θm = (1 - α^(2(1 - u1))) / (1 - α²), φ = 2π u0), without visible
//! normals (Mitsuba does not use them here either).

use crate::math::{Vec3, PI};

#[derive(Clone, Copy, Debug)]
pub struct Gtr1 {
    pub alpha: f32,
}

impl Gtr1 {
    #[inline]
    pub fn d(&self, wm: Vec3) -> f32 {
        let a2 = self.alpha * self.alpha;
        let cos2 = wm.z * wm.z;
        let d = (a2 - 1.0) / (PI * a2.ln() * (1.0 + (a2 - 1.0) * cos2));
        // Mitsuba's guard: nothing below the surface, nothing denormal.
        if d * wm.z > 1e-20 {
            d
        } else {
            0.0
        }
    }

    /// Density of [`Gtr1::sample`] per solid angle of wm: D cos θm.
    #[inline]
    pub fn pdf(&self, wm: Vec3) -> f32 {
        if wm.z < 0.0 {
            0.0
        } else {
            wm.z * self.d(wm)
        }
    }

    #[inline]
    pub fn sample(&self, u: [f32; 2]) -> Vec3 {
        let (s, c) = (2.0 * PI * u[0]).sin_cos();
        let a2 = self.alpha * self.alpha;
        let cos2 = (1.0 - a2.powf(1.0 - u[1])) / (1.0 - a2);
        let sin_t = (1.0 - cos2).max(0.0).sqrt();
        Vec3::new(c * sin_t, s * sin_t, cos2.max(0.0).sqrt())
    }
}
