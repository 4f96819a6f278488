//! A sky light as a caustic plugin: light `gradient_sky`, radiance at
//! infinity that goes from the horizon colour to the zenith colour with
//! elevation, and a ground colour below the horizon.
//!
//! L(w) = horizon + (zenith - horizon) c^e for c = w . up >= 0, ground below.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `zenith` | rgb | (0.3, 0.5, 1.0) | radiance straight up |
//! | `horizon` | rgb | (1.0, 0.9, 0.8) | radiance at the horizon |
//! | `ground` | rgb | 0.1 | radiance from below the horizon |
//! | `up` | vector | (0, 1, 0) | the zenith direction |
//! | `exponent` | float in [0.1, 32] | 1 | e: how fast the zenith colour takes over |
//!
//! Sampling picks the upper or lower hemisphere in proportion to the flux
//! each brings (kept within [0.05, 0.95] so neither is starved), then a
//! uniform direction in it; `pdf_li` is that mixture's density. Power is
//! the flux into the scene's bounding sphere, pi r^2 times the integral of
//! L over directions (in closed form). Load it with `--plugin gradient_sky`:
//! `lights: [Named((type: "gradient_sky", params: {"exponent": 2.0}))]`.

use caustic_plugin::geometry::Aabb;
use caustic_plugin::light::{light_entry, LightFlags, LightHit, LightSample, PluginLight, SceneSphere};
use caustic_plugin::math::{Frame, Rgb, Vec3, PI};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, ParamKind, ParamValue};
use caustic_plugin::{Error, ErrorKind, Plugin};

pub struct GradientSky {
    zenith: Rgb,
    horizon: Rgb,
    ground: Rgb,
    frame: Frame,
    exponent: f32,
    /// Probability of sampling the upper hemisphere.
    p_up: f32,
}

impl GradientSky {
    fn new(zenith: Rgb, horizon: Rgb, ground: Rgb, up: Vec3, exponent: f32) -> GradientSky {
        let mut sky = GradientSky { zenith, horizon, ground, frame: Frame::from_z(up), exponent, p_up: 0.5 };
        let (upper, lower) = (sky.upper_integral().luminance(), (ground * (2.0 * PI)).luminance());
        if upper + lower > 0.0 {
            sky.p_up = (upper / (upper + lower)).clamp(0.05, 0.95);
        }
        sky
    }

    /// The integral of L over the upper hemisphere: 2 pi (horizon +
    /// (zenith - horizon) / (e + 1)).
    fn upper_integral(&self) -> Rgb {
        (self.horizon + (self.zenith - self.horizon) * (1.0 / (self.exponent + 1.0))) * (2.0 * PI)
    }

    fn radiance_from(&self, dir: Vec3) -> Rgb {
        let c = dir.dot(self.frame.z);
        if c >= 0.0 {
            self.horizon + (self.zenith - self.horizon) * c.powf(self.exponent)
        } else {
            self.ground
        }
    }

    fn pdf_dir(&self, dir: Vec3) -> f32 {
        let p = if dir.dot(self.frame.z) >= 0.0 { self.p_up } else { 1.0 - self.p_up };
        p / (2.0 * PI)
    }
}

impl PluginLight for GradientSky {
    fn sample_li(&self, _: Vec3, u: [f32; 2], _: &SceneSphere) -> Option<LightSample> {
        // u[0] picks the hemisphere and is then reused, rescaled, for z.
        let (up, z) =
            if u[0] < self.p_up { (true, u[0] / self.p_up) } else { (false, (u[0] - self.p_up) / (1.0 - self.p_up)) };
        let z = z.min(1.0);
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * PI * u[1];
        let local = Vec3::new(r * phi.cos(), r * phi.sin(), if up { z } else { -z });
        let wi = self.frame.to_world(local).normalize();
        let pdf = self.pdf_dir(wi);
        Some(LightSample {
            p: Vec3::ZERO,
            p_err: Vec3::ZERO,
            wi,
            dist: f32::INFINITY,
            n: -wi,
            radiance: self.radiance_from(wi),
            pdf,
            infinite: true,
        })
    }

    fn pdf_li(&self, _: Vec3, at: &LightHit) -> f32 {
        match at {
            LightHit::Infinite { dir } => self.pdf_dir(*dir),
            LightHit::Surface { .. } => 0.0,
        }
    }

    fn radiance(&self, at: &LightHit, _: Vec3) -> Rgb {
        match at {
            LightHit::Infinite { dir } => self.radiance_from(*dir),
            LightHit::Surface { .. } => Rgb::BLACK,
        }
    }

    fn intersect(&self, _: Vec3, w: Vec3) -> Option<LightHit> {
        Some(LightHit::Infinite { dir: w })
    }

    fn power(&self, s: &SceneSphere) -> f32 {
        let total = self.upper_integral() + self.ground * (2.0 * PI);
        PI * s.radius * s.radius * total.luminance()
    }

    fn bounds(&self) -> Option<Aabb> {
        None
    }

    fn flags(&self) -> LightFlags {
        LightFlags { delta: false, infinite: true }
    }
}

/// Registers light `gradient_sky`.
pub struct GradientSkyPlugin;

impl Plugin for GradientSkyPlugin {
    fn name(&self) -> &str {
        "gradient_sky"
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let params = vec![
            param("zenith", ParamKind::Rgb, ParamValue::Rgb([0.3, 0.5, 1.0]), "radiance straight up").range(0.0, 1e6),
            param("horizon", ParamKind::Rgb, ParamValue::Rgb([1.0, 0.9, 0.8]), "radiance at the horizon")
                .range(0.0, 1e6),
            param("ground", ParamKind::Rgb, ParamValue::Float(0.1), "radiance from below the horizon").range(0.0, 1e6),
            param("up", ParamKind::Vector, ParamValue::Rgb([0.0, 1.0, 0.0]), "the zenith direction"),
            param("exponent", ParamKind::Float, ParamValue::Float(1.0), "how fast the zenith colour takes over")
                .range(0.1, 32.0),
        ];
        let mut cases = Case::standard(&params);
        cases.push(Case::with(
            "tilted, dark ground",
            &[("up", ParamValue::Rgb([0.3, 1.0, -0.2])), ("ground", ParamValue::Float(0.0))],
        ));
        let entry = light_entry("sky at infinity, from the horizon colour to the zenith colour", params, |p, _| {
            let up = p.vector("up").normalize_or_zero();
            if up == Vec3::ZERO {
                return Err(Error::new(ErrorKind::BadValue, "gradient_sky: up is zero"));
            }
            Ok(GradientSky::new(p.rgb("zenith"), p.rgb("horizon"), p.rgb("ground"), up, p.float("exponent") as f32))
        });
        r.lights.register("gradient_sky", entry.with_cases(cases))
    }
}

caustic_plugin::export_plugin!(GradientSkyPlugin);
