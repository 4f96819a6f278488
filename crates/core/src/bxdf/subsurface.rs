//! Random-walk subsurface scattering, set up from what an artist gives: a
//! surface colour and a mean free path. The material is a smooth
//! dielectric boundary (its BxDF) over an interior homogeneous medium the
//! scene build makes from the parameters ([`SubsurfaceMaterial::medium`])
//! and puts inside every triangle of the material; `volpath` then walks
//! the light through that medium, which is the random walk.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `color` | 0.8 | the multiple-scattering albedo A the surface should show, per channel, in [0, 1) |
//! | `radius` | 0.1 | the mean free path d per channel, in scene units (how far light travels inside) |
//! | `eta` | 1.4 | the boundary's IOR, inside over outside |
//! | `g` | 0 | the interior's Henyey–Greenstein mean cosine |
//!
//! **Albedo inversion** (Chiang, Kutz and Burley 2016, "Practical and
//! controllable subsurface scattering for production path tracing"; the
//! fit Cycles' and appleseed's random walks use): the single-scattering
//! albedo `α = 1 − exp(−5.09406 A + 2.61188 A² − 4.31805 A³)` and the
//! extinction `σ_t = 1 / (d s)`, `s = 1.9 − A + 3.5 (A − 0.8)²`, per
//! channel. The fit is for a semi-infinite slab with an index-matched
//! boundary; a dielectric boundary and a thin object make the surface
//! somewhat darker than A.

use super::{BuiltinMaterial, DielectricBxdf};
use crate::context::BuildContext;
use crate::math::{Rgb, Vec2};
use crate::medium::{Homogeneous, Phase};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Debug)]
pub struct SubsurfaceMaterial {
    pub boundary: DielectricBxdf,
    pub color: Rgb,
    pub radius: Rgb,
    pub g: f32,
}

/// The single-scattering albedo whose multiple scattering shows `a`.
pub fn subsurface_albedo(a: f32) -> f32 {
    let a = a.clamp(0.0, 0.999);
    1.0 - (a * (-5.09406 + a * (2.61188 - 4.31805 * a))).exp()
}

/// The extinction for mean free path `d` at multiple-scattering albedo `a`.
pub fn subsurface_extinction(a: f32, d: f32) -> f32 {
    let a = a.clamp(0.0, 0.999);
    let s = 1.9 - a + 3.5 * (a - 0.8) * (a - 0.8);
    1.0 / (d * s).max(1e-12)
}

/// The interior medium whose random walk shows the multiple-scattering
/// albedo `color` at mean free path `radius` (per channel), with an HG
/// phase of mean cosine `g`: the albedo inversion above.
pub fn subsurface_medium(color: Rgb, radius: Rgb, g: f32) -> Homogeneous {
    let alpha = color.map(subsurface_albedo);
    let sigma_t = Rgb::new(
        subsurface_extinction(color.0[0], radius.0[0]),
        subsurface_extinction(color.0[1], radius.0[1]),
        subsurface_extinction(color.0[2], radius.0[2]),
    );
    let phase = if g == 0.0 { Phase::Isotropic } else { Phase::HenyeyGreenstein { g } };
    Homogeneous { sigma_a: sigma_t * (Rgb::WHITE - alpha), sigma_s: sigma_t * alpha, radiance: Rgb::BLACK, phase }
}

impl SubsurfaceMaterial {
    /// The interior medium the parameters call for.
    pub fn medium(&self) -> Homogeneous {
        subsurface_medium(self.color, self.radius, self.g)
    }
}

impl BuiltinMaterial for SubsurfaceMaterial {
    const NAME: &'static str = "subsurface";
    const DOC: &'static str =
        "random-walk subsurface: a dielectric boundary over a medium made from a surface colour and a mean free path (volpath)";
    /// The boundary: the smooth dielectric's lobes.
    type Bxdf<'a> = DielectricBxdf;

    fn params() -> Vec<ParamSpec> {
        vec![
            param("color", ParamKind::Rgb, ParamValue::Float(0.8), "the surface colour (multiple-scattering albedo)").range(0.0, 1.0),
            param("radius", ParamKind::Rgb, ParamValue::Float(0.1), "mean free path per channel (scene units)").range(1e-6, 1e6),
            param("eta", ParamKind::Float, ParamValue::Float(1.4), "the boundary's IOR, inside / outside").range(1.0, 4.0),
            param("g", ParamKind::Float, ParamValue::Float(0.0), "the interior's Henyey-Greenstein mean cosine").range(-0.999, 0.999),
        ]
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // The boundary alone is lossless (what it does not reflect it
        // transmits into the medium).
        cases.iter_mut().for_each(|c| c.lossless = true);
        cases
    }

    fn build(p: &CheckedParams, _: &BuildContext) -> Result<SubsurfaceMaterial> {
        Ok(SubsurfaceMaterial {
            boundary: DielectricBxdf { eta: p.float("eta") as f32, tint: Rgb::WHITE },
            color: p.rgb("color"),
            radius: p.rgb("radius"),
            g: p.float("g") as f32,
        })
    }

    #[inline]
    fn bxdf(&self, _: Vec2) -> DielectricBxdf {
        self.boundary
    }

    fn uses_uv(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inversion_is_monotone_and_ends_where_it_should() {
        assert_eq!(subsurface_albedo(0.0), 0.0);
        let mut last = 0.0;
        for i in 1..=100 {
            let a = subsurface_albedo(i as f32 / 100.0);
            assert!(a > last && a < 1.0, "{i}: {a}");
            last = a;
        }
        // A bright surface needs an albedo near 1 (most light survives
        // many scatterings); a middle grey much less than 1.
        assert!(subsurface_albedo(0.99) > 0.99 && subsurface_albedo(0.5) < 0.95);
    }
}
