//! Spectra projected to linear sRGB, as the RGB builds of Mitsuba do it.
//!
//! A spectrum is given as (wavelength in nm, value) pairs and read as the
//! piecewise-linear function through them. Its CIE 1931 XYZ is the
//! integral against the 2° matching functions (CIE 015:2018, 5 nm table,
//! linearly interpolated) over [360, 830] nm, taken at 1000 equally spaced
//! wavelengths and normalised so that the constant 1 has Y = 1; XYZ goes to
//! linear sRGB (Rec. 709 primaries) by the matrix of IEC 61966-2-1.
//!
//! The two Mitsuba generations differ in what they do around that, and
//! [`SpectrumToRgb`] says which:
//! - Mitsuba 0.5 (`fromContinuousSpectrum` in RGB mode) first extends the
//!   spectrum to zero one average sample spacing beyond each end, and
//!   weights reflectances and emitters alike by the equal-energy white: a
//!   flat reflectance 1 becomes (1.2048, 0.9483, 0.9089).
//! - Mitsuba 3 (`spectrum_list_to_srgb`) skips wavelengths outside the
//!   given range, weights reflectances by the CIE D65 illuminant (so a flat
//!   reflectance 1 is white) and clips them to [0, 1]; emitters get no D65
//!   weight and are only clamped at 0.
//!
//! Mitsuba 0.5 integrates against a 1 nm table; the 5 nm table changes its
//! result in the fourth digit.

const CIE_MIN: f64 = 360.0;
const CIE_MAX: f64 = 830.0;
const STEPS: usize = 1000;

/// How a spectrum becomes RGB (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpectrumToRgb {
    /// Extend to zero beyond both ends (Mitsuba 0.5); else the spectrum is
    /// zero outside its range.
    pub zero_extend: bool,
    /// Weight by the D65 illuminant, normalised to Y = 1 (Mitsuba 3's
    /// reflectances).
    pub d65: bool,
    /// Clip to [0, 1] (Mitsuba 3's reflectances); else only clamp at 0.
    pub bounded: bool,
}

impl SpectrumToRgb {
    /// Mitsuba 0.5's conversion, for reflectances and emitters alike.
    pub const MITSUBA_05: SpectrumToRgb = SpectrumToRgb { zero_extend: true, d65: false, bounded: false };
    /// Mitsuba 3's conversion of a reflectance (`emitter` false) or of an
    /// emitter's radiance.
    pub const fn mitsuba_3(emitter: bool) -> SpectrumToRgb {
        SpectrumToRgb { zero_extend: false, d65: !emitter, bounded: !emitter }
    }
}

fn table<const N: usize>(text: &str) -> Vec<[f64; N]> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> =
                l.split(',').skip(1).map(|s| s.trim().parse().expect("a number in a built-in table")).collect();
            std::array::from_fn(|i| v[i])
        })
        .collect()
}

struct Tables {
    cmf: Vec<[f64; 3]>,
    d65: Vec<[f64; 1]>,
}

fn tables() -> &'static Tables {
    static T: std::sync::OnceLock<Tables> = std::sync::OnceLock::new();
    T.get_or_init(|| Tables {
        cmf: table::<3>(include_str!("cie1931_2deg_5nm.csv")),
        d65: table::<1>(include_str!("cie_d65_5nm.csv")),
    })
}

fn lerp_table<const N: usize>(t: &[[f64; N]], w: f64) -> [f64; N] {
    let n = t.len();
    let x = (w - CIE_MIN) * ((n - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (x.max(0.0) as usize).min(n - 2);
    let f = x - i0 as f64;
    std::array::from_fn(|c| t[i0][c] * (1.0 - f) + t[i0 + 1][c] * f)
}

/// The CIE 1931 matching functions x̄, ȳ, z̄ at `w` nm (0 outside the table).
pub fn cie_xyz(w: f64) -> [f64; 3] {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return [0.0; 3];
    }
    lerp_table(&tables().cmf, w)
}

/// XYZ to linear sRGB (Rec. 709 primaries, D65 white).
pub fn xyz_to_linear_srgb([x, y, z]: [f64; 3]) -> [f64; 3] {
    [
        3.240479 * x - 1.537150 * y - 0.498535 * z,
        -0.969256 * x + 1.875991 * y + 0.041556 * z,
        0.055648 * x - 0.204043 * y + 1.057311 * z,
    ]
}

/// The wavelengths of the quadrature.
fn wavelengths() -> impl Iterator<Item = f64> {
    (0..STEPS).map(|i| CIE_MIN + (i as f64 / (STEPS - 1) as f64) * (CIE_MAX - CIE_MIN))
}

/// XYZ of the weight function `s`, Y of the constant 1 (or of D65 when
/// `d65`) being 1.
fn integrate(s: impl Fn(f64) -> Option<f64>, d65: bool) -> [f64; 3] {
    let t = tables();
    let weight = |w: f64| if d65 { lerp_table(&t.d65, w)[0] } else { 1.0 };
    let (mut xyz, mut norm) = ([0.0f64; 3], 0.0f64);
    for w in wavelengths() {
        let c = lerp_table(&t.cmf, w);
        let wt = weight(w);
        norm += c[1] * wt;
        if let Some(v) = s(w) {
            for k in 0..3 {
                xyz[k] += c[k] * v * wt;
            }
        }
    }
    xyz.map(|v| v / norm)
}

/// Linear sRGB of the piecewise-linear spectrum through `samples` (sorted
/// by wavelength, at least two). Errors say what is wrong with the list.
pub fn spectrum_to_rgb(samples: &[(f64, f64)], how: SpectrumToRgb) -> Result<[f64; 3], String> {
    if samples.len() < 2 {
        return Err(format!("a spectrum needs at least two wavelength:value pairs, got {}", samples.len()));
    }
    if let Some(w) = samples.windows(2).find(|w| !(w[1].0 > w[0].0)) {
        return Err(format!("wavelengths must increase: {} nm follows {} nm", w[1].0, w[0].0));
    }
    if samples.iter().any(|(w, v)| !w.is_finite() || !v.is_finite()) {
        return Err("a spectrum sample is not a finite number".into());
    }
    let mut pts = samples.to_vec();
    if how.zero_extend {
        let spacing = (pts[pts.len() - 1].0 - pts[0].0) / (pts.len() - 1) as f64;
        if pts[0].1 != 0.0 {
            pts.insert(0, (pts[0].0 - spacing, 0.0));
        }
        if pts[pts.len() - 1].1 != 0.0 {
            pts.push((pts[pts.len() - 1].0 + spacing, 0.0));
        }
    }
    let (lo, hi) = (pts[0].0, pts[pts.len() - 1].0);
    let eval = |w: f64| {
        if w < lo || w > hi {
            return None;
        }
        let j = pts.partition_point(|p| p.0 <= w).clamp(1, pts.len() - 1) - 1;
        let ((w0, v0), (w1, v1)) = (pts[j], pts[j + 1]);
        Some(v0 + (v1 - v0) * (w - w0) / (w1 - w0))
    };
    let rgb = xyz_to_linear_srgb(integrate(eval, how.d65));
    Ok(rgb.map(|c| if how.bounded { c.clamp(0.0, 1.0) } else { c.max(0.0) }))
}

/// Linear sRGB of Planck's law at `kelvin`, in W m^-2 sr^-1 nm^-1 (Mitsuba
/// 0.5's `blackbody`, before its `scale`).
pub fn blackbody_to_rgb(kelvin: f64, how: SpectrumToRgb) -> [f64; 3] {
    const H: f64 = 6.626_070_15e-34;
    const C: f64 = 299_792_458.0;
    const K: f64 = 1.380_649e-23;
    let planck = |nm: f64| {
        let l = nm * 1e-9;
        Some(2.0 * H * C * C / l.powi(5) / ((H * C / (l * K * kelvin)).exp() - 1.0) * 1e-9)
    };
    xyz_to_linear_srgb(integrate(planck, how.d65)).map(|c| c.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(v: f64) -> Vec<(f64, f64)> {
        vec![(360.0, v), (830.0, v)]
    }

    #[test]
    fn a_flat_spectrum_is_equal_energy_white_in_05_and_white_in_3() {
        let e = spectrum_to_rgb(&flat(1.0), SpectrumToRgb::mitsuba_3(true)).unwrap();
        for (got, want) in e.iter().zip([1.2048, 0.9483, 0.9089]) {
            assert!((got - want).abs() < 2e-3, "{e:?}");
        }
        let w = spectrum_to_rgb(&flat(1.0), SpectrumToRgb::mitsuba_3(false)).unwrap();
        assert!(w.iter().all(|c| (c - 1.0).abs() < 3e-3), "{w:?}");
        // 0.5 extends a spectrum that ends above zero: the tails add a
        // little beyond 360-830 only where the table is zero, so nothing.
        let o = spectrum_to_rgb(&flat(0.5), SpectrumToRgb::MITSUBA_05).unwrap();
        for (got, want) in o.iter().zip(e) {
            assert!((got - 0.5 * want).abs() < 1e-9, "{o:?}");
        }
    }

    #[test]
    fn zero_extension_adds_the_ramps_mitsuba_05_adds() {
        // A box over 500-600 nm: 0.5 ramps to zero at 400 and 700 (one
        // spacing of 100 nm beyond each end), so it sees more light.
        let b = [(500.0, 1.0), (600.0, 1.0)];
        let o = spectrum_to_rgb(&b, SpectrumToRgb::MITSUBA_05).unwrap();
        let t = spectrum_to_rgb(&b, SpectrumToRgb::mitsuba_3(true)).unwrap();
        assert!(o[0] > 2.0 * t[0] && o[1] > t[1] && o[2] > t[2], "{o:?} vs {t:?}");
    }

    #[test]
    fn bad_lists_are_errors() {
        assert!(spectrum_to_rgb(&[(500.0, 1.0)], SpectrumToRgb::MITSUBA_05).is_err());
        assert!(spectrum_to_rgb(&[(500.0, 1.0), (400.0, 1.0)], SpectrumToRgb::MITSUBA_05).is_err());
        assert!(spectrum_to_rgb(&[(400.0, f64::NAN), (500.0, 1.0)], SpectrumToRgb::MITSUBA_05).is_err());
    }

    #[test]
    fn a_hotter_blackbody_is_bluer() {
        let warm = blackbody_to_rgb(2700.0, SpectrumToRgb::MITSUBA_05);
        let cold = blackbody_to_rgb(9000.0, SpectrumToRgb::MITSUBA_05);
        assert!(warm[0] / warm[2] > 2.0 && cold[2] / cold[0] > 1.0, "{warm:?} {cold:?}");
    }
}
