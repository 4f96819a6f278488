//! Oren–Nayar rough diffuse reflection, as a caustic plugin: bxdf
//! `oren_nayar`.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `reflectance` | rgb or texture | 0.5 | albedo R of the facets, in [0, 1] |
//! | `sigma` | float | 20 | standard deviation of the facet slope angle, in degrees, [0, 90]; 0 is Lambertian |
//!
//! ```ron
//! materials: [(name: "rough", type: "oren_nayar", params: {"sigma": 20.0, "reflectance": 0.8})]
//! ```
//!
//! Build with `cargo build --release -p oren_nayar` (it lands in
//! `target/release/liboren_nayar.so`) and load with
//! `caustic render scene.ron --plugin oren_nayar`.
//!
//! The model is the qualitative one of Oren & Nayar (1994), as in pbrt-v3:
//! `f = R/π (A + B max(0, cos(φi − φo)) sin α tan β)` with
//! `α = max(θi, θo)`, `β = min(θi, θo)`, `A = 1 − σ²/(2(σ² + 0.33))`,
//! `B = 0.45 σ²/(σ² + 0.09)` (σ in radians). It is reciprocal and sampled
//! like Lambert (cosine-weighted, pdf = cos θi / π). It is not exactly
//! energy-conserving: at grazing incidence its albedo exceeds R by up to
//! 1.5% for σ between about 5° and 19° (a property of the model, which the
//! conformance furnace shows for R = 1, σ = 10°); below grazing and for
//! σ ≥ 20° it is below R.

use caustic_plugin::bxdf::{bxdf_entry, BsdfSample, BxdfFlags, BxdfModel, TexturedModel, TransportMode};
use caustic_plugin::math::{warp, Rgb, Vec3, INV_PI};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, ParamKind, ParamValue};
use caustic_plugin::Plugin;

/// The Oren–Nayar BxDF with its constants for one σ.
#[derive(Clone, Copy, Debug)]
pub struct OrenNayar {
    pub r: Rgb,
    a: f32,
    b: f32,
}

impl OrenNayar {
    pub fn new(r: Rgb, sigma_degrees: f32) -> OrenNayar {
        let s2 = sigma_degrees.to_radians().powi(2);
        OrenNayar { r, a: 1.0 - s2 / (2.0 * (s2 + 0.33)), b: 0.45 * s2 / (s2 + 0.09) }
    }
}

impl BxdfModel for OrenNayar {
    fn f(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::BLACK;
        }
        // sin θ from the xy length: symmetric in wo and wi, so f is
        // reciprocal to the last bit.
        let (sin_o, sin_i) = (wo.truncate().length(), wi.truncate().length());
        let cos_dphi = if sin_o > 1e-4 && sin_i > 1e-4 {
            ((wo.x * wi.x + wo.y * wi.y) / (sin_o * sin_i)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // α is the larger angle, so the smaller cosine.
        let (sin_alpha, tan_beta) = if wi.z > wo.z { (sin_o, sin_i / wi.z) } else { (sin_i, sin_o / wo.z) };
        self.r * (INV_PI * (self.a + self.b * cos_dphi * sin_alpha * tan_beta))
    }

    fn sample_f(&self, wo: Vec3, _uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = warp::cosine_hemisphere(u[0], u[1]);
        let pdf = warp::cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.f(wo, wi, mode), pdf, delta: false, eta: 1.0 })
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _: TransportMode) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        warp::cosine_hemisphere_pdf(wi.z)
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: false, specular_only: false }
    }
}

/// Registers bxdf `oren_nayar`.
pub struct OrenNayarPlugin;

impl Plugin for OrenNayarPlugin {
    fn name(&self) -> &str {
        "oren_nayar"
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let params = vec![
            param("reflectance", ParamKind::Spectrum, ParamValue::Float(0.5), "albedo of the facets").range(0.0, 1.0),
            param("sigma", ParamKind::Float, ParamValue::Float(20.0), "facet slope standard deviation, degrees")
                .range(0.0, 90.0),
        ];
        // The conformance suite runs these: the defaults, the ends of each
        // range, and two settings of our own.
        let mut cases = Case::standard(&params);
        cases.push(Case::with("grey, sigma 20", &[("reflectance", ParamValue::Float(0.8))]));
        cases.push(Case::with(
            "coloured, sigma 45",
            &[("reflectance", ParamValue::Rgb([0.9, 0.5, 0.2])), ("sigma", ParamValue::Float(45.0))],
        ));
        let doc = "Oren-Nayar rough diffuse reflection (qualitative model); sigma = 0 is Lambertian";
        let entry = bxdf_entry(doc, params, |p, ctx| {
            let refl = ctx.tex_param(p, "reflectance")?;
            let constant = refl.is_const();
            let model = OrenNayar::new(Rgb::BLACK, p.float("sigma") as f32);
            Ok(TexturedModel::new(move |uv| OrenNayar { r: refl.eval(uv), ..model }).with_uses_uv(!constant))
        });
        r.bxdfs.register("oren_nayar", entry.with_cases(cases))
    }
}

caustic_plugin::export_plugin!(OrenNayarPlugin);
