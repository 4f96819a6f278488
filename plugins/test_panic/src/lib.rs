//! Fixture of `tests/plugins.rs`: bxdf `panics_in_factory` panics when
//! created; bxdf `panics_when_sampled` is created fine and panics in every
//! call; bxdf `bad_values` returns NaN, infinite and negative values and
//! pdfs and samples with a zero pdf. The host must turn the first into an
//! error, the others into black, counted samples, and go on.

use caustic_plugin::bxdf::{bxdf_entry, BsdfSample, BxdfFlags, PluginMaterial, TransportMode};
use caustic_plugin::math::{Rgb, Vec2, Vec3};
use caustic_plugin::registries::Registries;
use caustic_plugin::Plugin;

struct PanicsWhenSampled;

impl PluginMaterial for PanicsWhenSampled {
    fn f(&self, _: Vec2, _: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        panic!("test_panic: f")
    }
    fn sample_f(&self, _: Vec2, _: Vec3, _: f32, _: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        panic!("test_panic: sample_f")
    }
    fn pdf(&self, _: Vec2, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        panic!("test_panic: pdf")
    }
    fn flags(&self, _: Vec2) -> BxdfFlags {
        panic!("test_panic: flags")
    }
}

struct BadValues;

impl PluginMaterial for BadValues {
    fn f(&self, _: Vec2, wo: Vec3, _: Vec3, _: TransportMode) -> Rgb {
        // A different bad value by direction.
        if wo.x > 0.0 {
            Rgb::new(f32::NAN, 0.5, 0.5)
        } else {
            Rgb::new(-1.0, f32::INFINITY, 0.5)
        }
    }
    fn sample_f(&self, _: Vec2, wo: Vec3, uc: f32, _: [f32; 2], _: TransportMode) -> Option<BsdfSample> {
        let (f, pdf) = if uc < 0.5 { (Rgb::splat(0.3), 0.0) } else { (Rgb::splat(f32::NAN), 1.0) };
        Some(BsdfSample { wi: Vec3::new(-wo.x, -wo.y, wo.z), f, pdf, delta: false, eta: 1.0 })
    }
    fn pdf(&self, _: Vec2, _: Vec3, _: Vec3, _: TransportMode) -> f32 {
        -1.0
    }
    fn flags(&self, _: Vec2) -> BxdfFlags {
        BxdfFlags { reflection: true, ..BxdfFlags::default() }
    }
    fn uses_uv(&self) -> bool {
        false
    }
}

pub struct TestPanic;

impl Plugin for TestPanic {
    fn name(&self) -> &str {
        "test_panic"
    }
    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        r.bxdfs.register(
            "panics_in_factory",
            bxdf_entry("panics when created", vec![], |_, _| -> caustic_plugin::Result<PanicsWhenSampled> {
                panic!("test_panic: deliberate panic in a factory")
            }),
        )?;
        r.bxdfs.register(
            "panics_when_sampled",
            bxdf_entry("panics in every call", vec![], |_, _| Ok(PanicsWhenSampled)),
        )?;
        r.bxdfs.register(
            "bad_values",
            bxdf_entry("returns NaN, infinite and negative values", vec![], |_, _| Ok(BadValues)),
        )
    }
}

caustic_plugin::export_plugin!(TestPanic);
