//! The light conformance suite: what every light must do, run over every
//! registered light (built-in or a plugin's) at the cases its entry
//! declares, and over area lights (which the scene makes from materials).
//!
//! | check | property |
//! |---|---|
//! | `chi-square` | `sample_li` from a point draws directions from the density `pdf_li` describes (the BxDF suite's test, the light seen as a sampler of directions) |
//! | `normalisation` | `pdf_li` integrates over the sphere of directions to the probability that `sample_li` returns a sample |
//! | `consistency` | a sample's pdf and radiance equal `pdf_li` and `radiance` where `intersect` finds the light along it (what MIS on emitter hits relies on) |
//! | `power` | `power` equals the flux through a sphere around the light (the scene's sphere for lights at infinity), integrated from `sample_li` |
//! | `finite` | finite, non-negative outputs at awkward reference points (on the light, in its plane, far away) |
//! | `emission` | `sample_le`'s rays carry `power` (the flux, estimated from their radiance over their densities), and `pdf_le` gives each ray's densities (the non-delta ones); a light that emits no rays (a plugin's finite light) skips it |
//!
//! Delta lights have no density: they skip the first three.

use super::{AreaLight, Light, LightHit, LightModel, SceneSphere};
use crate::bxdf::conformance::density_checks;
use crate::bxdf::{BsdfSample, BxdfFlags, BxdfModel, TransportMode};
use crate::error::Location;
use crate::math::{hash_u64, Frame, Pcg32, Rgb, Vec3};
use crate::registry::Conformance;
use std::f64::consts::PI as PI64;

/// Samples per chi-square fit. Fewer than the BxDF suite's million: an
/// area light's density jumps at the triangle's edges, which the
/// quadrature integrates to about 1e-4 of the total, a bias that a million
/// samples resolve and this many do not.
const CHI2_SAMPLES: u64 = 200_000;

/// The scene sphere the suite runs lights in.
pub const SPHERE: SceneSphere = SceneSphere { center: Vec3::ZERO, radius: 1.0 };

/// A light seen from `p` as a sampler of directions, in a frame whose z
/// points at the light: what the BxDF suite's density checks take.
struct Seen<'a> {
    light: &'a Light,
    p: Vec3,
    frame: Frame,
}

impl BxdfModel for Seen<'_> {
    fn f(&self, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        Rgb::BLACK
    }
    fn sample_f(&self, _: Vec3, _: f32, u: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        let s = self.light.sample_li(self.p, u, &SPHERE)?;
        let delta = self.light.flags().delta;
        Some(BsdfSample { wi: self.frame.to_local(s.wi), f: s.radiance, pdf: s.pdf, delta, eta: 1.0 })
    }
    fn pdf(&self, _: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        let w = self.frame.to_world(wi);
        self.light.intersect(self.p, w).map_or(0.0, |at| self.light.pdf_li(self.p, &at))
    }
    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: true, specular_only: self.light.flags().delta }
    }
}

/// A light under test.
pub struct LightCase {
    pub name: String,
    pub light: Light,
}

/// Area lights as the scene makes them: one-sided and two-sided.
pub fn area_cases() -> Vec<LightCase> {
    let tri = [Vec3::new(-0.5, 0.3, -0.4), Vec3::new(0.6, 0.25, -0.3), Vec3::new(0.1, 0.35, 0.7)];
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
    [("one-sided", false), ("two-sided", true)]
        .into_iter()
        .map(|(label, two)| LightCase {
            name: format!("area [{label}]"),
            light: Light::Area(AreaLight::new(tri, n, Rgb::new(4.0, 2.0, 1.0), two)),
        })
        .collect()
}

/// The cases entry `name` declares, made through its factory, or why it
/// cannot be tested (missing, no case, a standard case absent, a case that
/// cannot be made).
pub fn entry_cases(registry: &super::LightRegistry, name: &str) -> Result<Vec<LightCase>, String> {
    use crate::registry::Case;
    let entry = registry.get(name).ok_or_else(|| format!("light '{name}' is not registered"))?;
    let cases = match &entry.conformance {
        Conformance::Exempt(_) => return Ok(Vec::new()),
        Conformance::Cases(c) if c.is_empty() => {
            return Err(format!("light '{name}' declares no conformance case: give its entry `with_cases`"))
        }
        Conformance::Cases(c) => c,
    };
    let missing = Case::missing_standard(&entry.params, cases);
    if !missing.is_empty() {
        return Err(format!("light '{name}' lacks the standard cases {} (see Case::standard)", missing.join(", ")));
    }
    let ctx = crate::context::BuildContext::new(suite_textures());
    cases
        .iter()
        .map(|c| {
            let light = registry
                .create(name, &c.params, &ctx, &Location::default())
                .map_err(|e| format!("light '{name}' [{}] cannot be made: {e}", c.label))?;
            Ok(LightCase { name: format!("{name} [{}]", c.label), light })
        })
        .collect()
}

/// The texture a light's case may name (a texture-valued parameter): a
/// checkerboard of 8 x 8 squares with a contrast of 40, so importance
/// sampling has something to follow.
pub const TEXTURE: &str = "conformance checker";

fn suite_textures() -> std::collections::BTreeMap<String, crate::texture::TexParam> {
    let checker = crate::texture::Checkerboard { a: Rgb::new(4.0, 2.0, 1.0), b: Rgb::splat(0.1), scale: 8.0 };
    [(TEXTURE.to_string(), crate::texture::TexParam::Checker(checker))].into_iter().collect()
}

/// Every check on entry `name`: one line per failure, empty if it conforms.
pub fn check_entry(registry: &super::LightRegistry, name: &str) -> Vec<String> {
    match entry_cases(registry, name) {
        Err(why) => vec![why],
        Ok(cases) => cases.iter().flat_map(check).collect(),
    }
}

/// Where the suite looks at a light from: around its bounds, or from inside
/// the scene sphere for lights at infinity.
fn viewpoints(light: &Light) -> Vec<(String, Vec3)> {
    match light.bounds() {
        None => vec![("centre".into(), Vec3::ZERO), ("off centre".into(), Vec3::new(0.3, -0.2, 0.5))],
        Some(b) => {
            let (c, s) = (b.center(), (0.5 * b.diagonal()).max(0.25));
            let mut v = vec![
                ("above".to_string(), c + Vec3::new(0.1, 1.0, 0.2) * s * 1.5),
                ("below".into(), c - Vec3::new(0.2, 1.0, -0.1) * s * 1.5),
            ];
            if let Light::Area(a) = light {
                v.push(("in front, close".into(), c + a.n * (0.3 * s)));
            }
            v
        }
    }
}

fn rng_for(name: &str, what: &str) -> Pcg32 {
    let h = name.bytes().chain(what.bytes()).fold(0x006c_6967_6874_u64, |h, b| hash_u64(h ^ b as u64));
    Pcg32::new(h, hash_u64(h))
}

/// Runs every check on one light; one line per failure.
pub fn check(case: &LightCase) -> Vec<String> {
    let (name, light) = (&case.name, &case.light);
    let mut failures = Vec::new();
    let mut fail = |check: &str, at: &str, why: String| failures.push(format!("{check} | {name} @ {at}: {why}"));
    let views = viewpoints(light);
    for (label, p) in &views {
        let target = light.bounds().map_or(Vec3::Z, |b| (b.center() - *p).normalize_or_zero());
        let seen = Seen { light, p: *p, frame: Frame::from_z(if target == Vec3::ZERO { Vec3::Z } else { target }) };
        let [chi2, norm] = density_checks(&seen, Vec3::Z, &[name, label], views.len(), CHI2_SAMPLES);
        if let Err(why) = chi2 {
            fail("chi-square", label, why);
        }
        if let Err(why) = norm {
            fail("normalisation", label, why);
        }
        if let Err(why) = consistency(light, *p, &mut rng_for(name, label)) {
            fail("consistency", label, why);
        }
    }
    if let Err(why) = power(light, &mut rng_for(name, "power")) {
        fail("power", "sphere", why);
    }
    if let Err(why) = finite(light, &mut rng_for(name, "finite")) {
        fail("finite", "awkward points", why);
    }
    if let Err(why) = emission(light, &mut rng_for(name, "emission")) {
        fail("emission", "sample_le", why);
    }
    failures
}

/// The flux of `sample_le`'s rays, and their densities against `pdf_le`.
fn emission(light: &Light, rng: &mut Pcg32) -> Result<(), String> {
    const N: usize = 200_000;
    let flags = light.flags();
    let (mut sum, mut sum_sq, mut made) = (0.0f64, 0.0f64, 0usize);
    for _ in 0..N {
        let Some(e) = light.sample_le(rng.next_2d(), rng.next_2d(), &SPHERE) else { continue };
        made += 1;
        let cos = if e.n == Vec3::ZERO || flags.infinite { 1.0 } else { e.n.dot(e.w).abs() };
        let ok = e.pdf_pos > 0.0 && e.pdf_dir > 0.0 && e.radiance.is_finite() && (e.w.length() - 1.0).abs() < 1e-4;
        if !ok {
            return Err(format!("a bad sample: {e:?}"));
        }
        let flux = (e.radiance.luminance() * cos / (e.pdf_pos * e.pdf_dir)) as f64;
        sum += flux;
        sum_sq += flux * flux;
        let at = if flags.infinite { LightHit::Infinite { dir: -e.w } } else { LightHit::Surface { p: e.p } };
        let (pos, dir) = light.pdf_le(&at, e.n, e.w, &SPHERE);
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()) + 1e-12;
        // A delta's density is 1 in a sample and 0 from pdf_le.
        let pos_ok = if flags.delta && pos == 0.0 { e.pdf_pos == 1.0 } else { close(pos, e.pdf_pos) };
        let dir_ok = if flags.delta && dir == 0.0 { e.pdf_dir == 1.0 } else { close(dir, e.pdf_dir) };
        if !pos_ok || !dir_ok {
            return Err(format!("sample densities ({}, {}), pdf_le ({pos}, {dir})", e.pdf_pos, e.pdf_dir));
        }
    }
    if made == 0 {
        return Ok(());
    }
    let (mean, var) = (sum / N as f64, (sum_sq / N as f64 - (sum / N as f64).powi(2)).max(0.0));
    let sem = (var / N as f64).sqrt();
    let want = light.power(&SPHERE) as f64;
    if !((mean - want).abs() <= 4.0 * sem + 0.01 * want.abs() + 1e-9) {
        return Err(format!("power() = {want:.6}, the emitted rays carry {mean:.6} ± {sem:.2e}"));
    }
    Ok(())
}

fn consistency(light: &Light, p: Vec3, rng: &mut Pcg32) -> Result<(), String> {
    if light.flags().delta {
        return Ok(());
    }
    for _ in 0..2000 {
        let Some(s) = light.sample_li(p, rng.next_2d(), &SPHERE) else { continue };
        let Some(at) = light.intersect(p, s.wi) else {
            return Err(format!("sample {s:?} but intersect finds no light along it"));
        };
        let (pdf, l) = (light.pdf_li(p, &at), light.radiance(&at, -s.wi));
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()) + 1e-12;
        if !close(pdf, s.pdf) || !(0..3).all(|c| close(l.0[c], s.radiance.0[c])) {
            return Err(format!(
                "sample pdf {} radiance {:?}, but pdf_li {pdf} radiance {:?} there",
                s.pdf, s.radiance.0, l.0
            ));
        }
    }
    Ok(())
}

/// The flux through a sphere, from irradiance estimates at stratified
/// points on it: around the light's bounds with receivers facing inward,
/// or the scene sphere with receivers facing outward for lights at
/// infinity. Compared by luminance, the unit of `power`.
fn power(light: &Light, rng: &mut Pcg32) -> Result<(), String> {
    const POINTS: usize = 8192;
    const PER_POINT: usize = 32;
    let (center, radius, inward) = match light.bounds() {
        Some(b) => (b.center(), 4.0 * (0.5 * b.diagonal()).max(0.25), true),
        None => (SPHERE.center, SPHERE.radius, false),
    };
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    for i in 0..POINTS {
        // A Fibonacci lattice: evenly spread points.
        let z = 1.0 - (2.0 * i as f64 + 1.0) / POINTS as f64;
        let phi = i as f64 * PI64 * (3.0 - 5f64.sqrt());
        let r = (1.0 - z * z).sqrt();
        let out = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
        let x = center + out * radius;
        let n = if inward { -out } else { out };
        let mut e = 0.0f64;
        for _ in 0..PER_POINT {
            if let Some(s) = light.sample_li(x, rng.next_2d(), &SPHERE) {
                let cos = n.dot(s.wi).max(0.0);
                if s.pdf > 0.0 {
                    e += (s.radiance.luminance() * cos / s.pdf) as f64;
                }
            }
        }
        let e = e / PER_POINT as f64;
        sum += e;
        sum_sq += e * e;
    }
    let area = 4.0 * PI64 * (radius as f64).powi(2);
    let mean = sum / POINTS as f64;
    let flux = mean * area;
    let sem = ((sum_sq / POINTS as f64 - mean * mean).max(0.0) / POINTS as f64).sqrt() * area;
    let want = light.power(&SPHERE) as f64;
    let tol = 4.0 * sem + 0.01 * want.abs() + 1e-9;
    if !((flux - want).abs() <= tol) {
        return Err(format!("power() = {want:.6}, the flux integrates to {flux:.6} ± {sem:.2e}"));
    }
    Ok(())
}

fn finite(light: &Light, rng: &mut Pcg32) -> Result<(), String> {
    let mut points = vec![Vec3::ZERO, Vec3::splat(1e30), Vec3::splat(-1e-30), Vec3::new(1e20, -3.0, 0.5)];
    if let Light::Area(a) = light {
        points.extend([a.v[0], (a.v[0] + a.v[1]) * 0.5, a.v[0] * 0.4 + (a.v[1] + a.v[2]) * 0.3]);
    }
    if let Some(b) = light.bounds() {
        points.push(b.center());
    }
    for p in points {
        for _ in 0..256 {
            let Some(s) = light.sample_li(p, rng.next_2d(), &SPHERE) else { continue };
            let ok = s.pdf.is_finite()
                && s.pdf > 0.0
                && s.radiance.is_finite()
                && s.radiance.0.iter().all(|&c| c >= 0.0)
                && s.wi.is_finite();
            if !ok {
                return Err(format!("at {p}: {s:?}"));
            }
            let at = LightHit::Surface { p: s.p };
            let pdf = light.pdf_li(p, &at);
            if !(pdf.is_finite() && pdf >= 0.0) {
                return Err(format!("at {p}: pdf_li = {pdf}"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registries::Registries;

    #[test]
    fn every_registered_light_and_the_area_lights_pass() {
        let r = Registries::with_builtins();
        let names: Vec<String> = r.lights.names().map(String::from).collect();
        let mut failures: Vec<String> = names.iter().flat_map(|n| check_entry(&r.lights, n)).collect();
        failures.extend(area_cases().iter().flat_map(check));
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }

    #[test]
    fn the_suite_catches_a_wrong_power_and_a_caseless_entry() {
        use crate::geometry::Aabb;
        use crate::light::{light_entry, EnvironmentLight, LightFlags, LightRegistry, LightSample, PluginLight};
        /// A constant environment whose `power` is off by 10%.
        struct Off(EnvironmentLight);
        impl PluginLight for Off {
            fn sample_li(&self, p: Vec3, u: [f32; 2], s: &SceneSphere) -> Option<LightSample> {
                self.0.sample_li(p, u, s)
            }
            fn pdf_li(&self, p: Vec3, at: &LightHit) -> f32 {
                self.0.pdf_li(p, at)
            }
            fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb {
                self.0.radiance(at, w)
            }
            fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit> {
                self.0.intersect(p, w)
            }
            fn power(&self, s: &SceneSphere) -> f32 {
                1.1 * self.0.power(s)
            }
            fn bounds(&self) -> Option<Aabb> {
                None
            }
            fn flags(&self) -> LightFlags {
                self.0.flags()
            }
        }
        let off = Light::Plugin(std::sync::Arc::new(Off(EnvironmentLight { radiance: Rgb::WHITE })));
        let failures = check(&LightCase { name: "off".into(), light: off });
        // Both checks that measure the flux see it: from sample_li and from sample_le.
        assert!(
            failures.len() == 2
                && failures[0].starts_with("power | off @ sphere")
                && failures[1].starts_with("emission | off"),
            "{failures:?}"
        );
        let mut r = LightRegistry::new("light");
        r.register("caseless", light_entry("", vec![], |_, _| Ok(Off(EnvironmentLight { radiance: Rgb::WHITE }))))
            .unwrap();
        assert_eq!(
            check_entry(&r, "caseless"),
            ["light 'caseless' declares no conformance case: give its entry `with_cases`"]
        );
    }
}
