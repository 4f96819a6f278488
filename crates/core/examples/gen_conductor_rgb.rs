//! Generator of the RGB conductor presets in `crates/core/src/bxdf/fresnel.rs`.
//!
//! Usage: `cargo run --release -p caustic-core --example gen_conductor_rgb -- DIR` where DIR
//! holds the spectral tables `NAME.eta.spd` and `NAME.k.spd` (wavelength in
//! nm, value; `#` comments) of Mitsuba's `data/ior/` (Luxpop data, after
//! Palik's Handbook of Optical Constants). Prints one Rust preset line per
//! material.
//!
//! The conversion is the one Mitsuba 3's RGB variants apply to a preset
//! (`ior_from_file` → `spectrum_list_to_srgb(.., bounded = false, d65 =
//! false)`): the spectrum, linearly interpolated, is integrated against the
//! CIE 1931 2° matching functions (5 nm table, linearly interpolated) at
//! 1000 equally spaced wavelengths over [360, 830] nm, normalised so that
//! the constant spectrum 1 has Y = 1 (no illuminant: equal-energy white),
//! converted from XYZ to linear sRGB, negatives clamped to 0. The eta and k
//! spectra are converted independently, as Mitsuba does. Mitsuba 0.5's RGB
//! build does the same up to its CIE table's interpolation (1 nm table,
//! `average` over [360, 830]); the two differ in the fourth digit.

use std::fs;
use std::path::Path;

const CIE_MIN: f64 = 360.0;
const CIE_MAX: f64 = 830.0;
const STEPS: usize = 1000;
/// 1 / (the 1000-step sum of ȳ × 470 / 1000): what makes Y(1) = 1.
const Y_NORMALIZATION: f64 = 1.0 / 106.750_259_399_414_06;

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

fn cie_table() -> Vec<[f64; 3]> {
    let text = include_str!("cie1931_2deg_5nm.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.trim().parse().unwrap()).collect();
            [v[1], v[2], v[3]]
        })
        .collect()
}

fn cie_xyz(table: &[[f64; 3]], w: f64) -> [f64; 3] {
    let n = table.len();
    let t = (w - CIE_MIN) * ((n - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (t.max(0.0) as usize).min(n - 2);
    let f = t - i0 as f64;
    std::array::from_fn(|c| table[i0][c] * (1.0 - f) + table[i0 + 1][c] * f)
}

fn spectrum_to_linear_srgb(table: &[[f64; 3]], data: &[(f64, f64)]) -> [f64; 3] {
    let mut xyz = [0.0f64; 3];
    for i in 0..STEPS {
        let w = CIE_MIN + (i as f64 / (STEPS - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < data[0].0 || w > data[data.len() - 1].0 {
            continue;
        }
        let j = data.partition_point(|p| p.0 <= w).clamp(1, data.len() - 1) - 1;
        let ((w0, v0), (w1, v1)) = (data[j], data[j + 1]);
        let v = v0 + (v1 - v0) * (w - w0) / (w1 - w0);
        let c = cie_xyz(table, w);
        for k in 0..3 {
            xyz[k] += c[k] * v;
        }
    }
    let scale = (CIE_MAX - CIE_MIN) * Y_NORMALIZATION / STEPS as f64;
    let [x, y, z] = xyz.map(|v| v * scale);
    // XYZ to linear sRGB (Rec. 709 primaries, D65 white).
    let rgb = [
        3.240479 * x - 1.537150 * y - 0.498535 * z,
        -0.969256 * x + 1.875991 * y + 0.041556 * z,
        0.055648 * x - 0.204043 * y + 1.057311 * z,
    ];
    rgb.map(|c| c.max(0.0))
}

fn main() {
    let dir = std::env::args().nth(1).expect("usage: gen_conductor_rgb DIR_WITH_SPD_FILES");
    let table = cie_table();
    assert_eq!(table.len(), 95);
    for name in ["Au", "Ag", "Cu", "Al", "Cr"] {
        let load =
            |part: &str| read_pairs(&fs::read_to_string(Path::new(&dir).join(format!("{name}.{part}.spd"))).unwrap());
        let eta = spectrum_to_linear_srgb(&table, &load("eta"));
        let k = spectrum_to_linear_srgb(&table, &load("k"));
        println!(
            "    (\"{name}\", Rgb::new({:.6}, {:.6}, {:.6}), Rgb::new({:.6}, {:.6}, {:.6})),",
            eta[0], eta[1], eta[2], k[0], k[1], k[2]
        );
    }
}
