//! The BxDF settings the conformance suite (`conformance/`) runs over.
//!
//! Adding a line here is all a new BxDF or parameter setting needs: every
//! property test (chi-square, pdf normalisation, furnace, reciprocity,
//! NaN sweep) iterates over this list. Cover the ends of each parameter's
//! range (Phong `Ns` 1 and 10000, IOR just above 1 and 2.4), because that
//! is where sampling code breaks.

// Only the conformance tests read the list today; it is ordinary code so
// benches and tools can reuse it without a test build.
#![cfg_attr(not(test), allow(dead_code))]

use super::{Bxdf, DielectricBxdf, DiffuseBxdf, MirrorBxdf, PhongBxdf};
use crate::math::Rgb;

/// One BxDF instance under test.
#[derive(Clone, Debug)]
pub(crate) struct Case {
    /// Unique, human-readable; it also seeds the case's random numbers, so
    /// adding a case does not change the samples any other case sees.
    pub name: String,
    pub bxdf: Bxdf<'static>,
    /// Scatters all incident energy for every `wo` (white diffuse, white
    /// mirror, dielectric): the furnace test then demands albedo = 1 rather
    /// than albedo <= 1.
    pub lossless: bool,
}

impl Case {
    pub fn new(name: impl Into<String>, bxdf: Bxdf<'static>) -> Case {
        Case { name: name.into(), bxdf, lossless: false }
    }

    pub fn lossless(name: impl Into<String>, bxdf: Bxdf<'static>) -> Case {
        Case { name: name.into(), bxdf, lossless: true }
    }
}

pub(crate) fn cases() -> Vec<Case> {
    let diffuse = |r: Rgb| Bxdf::Diffuse(DiffuseBxdf { r });
    vec![
        Case::new("diffuse R=0", diffuse(Rgb::BLACK)),
        Case::new("diffuse R=0.5", diffuse(Rgb::splat(0.5))),
        Case::lossless("diffuse R=1", diffuse(Rgb::WHITE)),
        Case::new("diffuse R=(0.9,0.4,0.05)", diffuse(Rgb::new(0.9, 0.4, 0.05))),
        phong("phong kd=0.5 ks=0.5 n=1", 0.5, 0.5, 1.0),
        phong("phong kd=0.3 ks=0.7 n=20", 0.3, 0.7, 20.0),
        phong("phong kd=0.1 ks=0.8 n=500", 0.1, 0.8, 500.0),
        phong("phong kd=0 ks=1 n=10000", 0.0, 1.0, 10_000.0),
        phong("phong kd=0.8 ks=0.1 n=100", 0.8, 0.1, 100.0),
        Case::lossless("mirror white", Bxdf::Mirror(MirrorBxdf { r: Rgb::WHITE })),
        Case::new("mirror tinted", Bxdf::Mirror(MirrorBxdf { r: Rgb::new(0.9, 0.6, 0.2) })),
        dielectric(1.0001),
        dielectric(1.33),
        dielectric(1.5),
        dielectric(2.4),
        Case::new("dielectric eta=1.5 tinted", Bxdf::Dielectric(DielectricBxdf { eta: 1.5, tint: Rgb::new(0.8, 1.0, 0.95) })),
    ]
}

fn phong(name: &str, kd: f32, ks: f32, n: f32) -> Case {
    Case::new(name, Bxdf::Phong(PhongBxdf { kd: Rgb::splat(kd), ks: Rgb::splat(ks), n }))
}

fn dielectric(eta: f32) -> Case {
    Case::lossless(format!("dielectric eta={eta}"), Bxdf::Dielectric(DielectricBxdf { eta, tint: Rgb::WHITE }))
}
