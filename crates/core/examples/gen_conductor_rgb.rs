//! Generator of the RGB conductor presets in `crates/core/src/bxdf/fresnel.rs`.
//!
//! Usage: `cargo run --release -p caustic-core --example gen_conductor_rgb -- DIR` where DIR
//! holds the spectral tables `NAME.eta.spd` and `NAME.k.spd` (wavelength in
//! nm, value; `#` comments) of Mitsuba's `data/ior/` (Luxpop data, after
//! Palik's Handbook of Optical Constants). Prints one Rust preset line per
//! material.
//!
//! The conversion ([`caustic_core::math::spectrum`]) is the one Mitsuba 3's RGB variants apply to a preset
//! (`ior_from_file` → `spectrum_list_to_srgb(.., bounded = false, d65 =
//! false)`): the spectrum, linearly interpolated, is integrated against the
//! CIE 1931 2° matching functions (5 nm table, linearly interpolated) at
//! 1000 equally spaced wavelengths over [360, 830] nm, normalised so that
//! the constant spectrum 1 has Y = 1 (no illuminant: equal-energy white),
//! converted from XYZ to linear sRGB, negatives clamped to 0. The eta and k
//! spectra are converted independently, as Mitsuba does. Mitsuba 0.5's RGB
//! build does the same up to its CIE table's interpolation (1 nm table,
//! `average` over [360, 830]); the two differ in the fourth digit.

use caustic_core::math::spectrum::{spectrum_to_rgb, SpectrumToRgb};
use std::fs;
use std::path::Path;

fn read_pairs(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split([',', ' ', '\t']).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect()
}

fn main() {
    let dir = std::env::args().nth(1).expect("usage: gen_conductor_rgb DIR_WITH_SPD_FILES");
    for name in ["Au", "Ag", "Cu", "Al", "Cr"] {
        let load =
            |part: &str| read_pairs(&fs::read_to_string(Path::new(&dir).join(format!("{name}.{part}.spd"))).unwrap());
        let eta = spectrum_to_rgb(&load("eta"), SpectrumToRgb::mitsuba_3(true)).unwrap();
        let k = spectrum_to_rgb(&load("k"), SpectrumToRgb::mitsuba_3(true)).unwrap();
        println!(
            "    (\"{name}\", Rgb::new({:.6}, {:.6}, {:.6}), Rgb::new({:.6}, {:.6}, {:.6})),",
            eta[0], eta[1], eta[2], k[0], k[1], k[2]
        );
    }
}
