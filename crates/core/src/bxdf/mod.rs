//! BxDFs: the local scattering models, and the materials that make them at a
//! hit point.
//!
//! Conventions (pbrt-v4's): everything is in the local shading frame with
//! z = shading normal; `wo` (toward the viewer) and `wi` (toward the light)
//! both point away from the surface; `f` never includes the cosine;
//! `pdf` is per unit solid angle of `wi`; a sample is `Option<BsdfSample>`
//! (no sample rather than a zero-pdf sample). A delta lobe evaluates to zero
//! in `f` and `pdf` and is reached only through `sample_f`, whose sample has
//! `delta` set, `pdf` the discrete probability of having chosen that lobe,
//! and `f` such that `f * |cos(wi)| / pdf` is the sample's throughput weight.
//!
//! Built-ins are dispatched through the [`Bxdf`] enum (static dispatch in
//! the hot loop); a plugin's BxDF is the enum's one `dyn` variant
//! ([`plugin`]), a reference to its material plus the hit's uv, so making a
//! `Bxdf` at a hit never allocates.

mod cases;
pub mod conformance;
mod dielectric;
mod diffuse;
mod material;
mod mirror;
mod phong;
pub mod plugin;

pub use dielectric::{fresnel_dielectric, refract, DielectricBxdf};
pub use diffuse::DiffuseBxdf;
pub use material::Material;
pub use mirror::MirrorBxdf;
pub use phong::{phong_material, PhongBxdf};
pub use plugin::{bxdf_entry, ConstantModel, PluginBxdf, PluginMaterial, TexturedModel};

use crate::math::{Rgb, Vec3};
use crate::registry::BxdfRegistry;

/// Which quantity a path carries: radiance from the camera, or importance
/// from a light. Only non-symmetric BxDFs (refraction) care.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// What lobes a BxDF has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BxdfFlags {
    pub reflection: bool,
    pub transmission: bool,
    /// Only delta lobes: light sampling and MIS skip it.
    pub specular_only: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// The BxDF value (no cosine). For a delta lobe, the value of the lobe's
    /// Dirac weight: `f * |cos| / pdf` is the sample's throughput.
    pub f: Rgb,
    /// Solid-angle pdf; for a delta lobe, the discrete probability of
    /// having picked that lobe.
    pub pdf: f32,
    /// Sampled from a delta lobe.
    pub delta: bool,
    /// Relative IOR crossed (1 for reflection), for Russian roulette.
    pub eta: f32,
}

/// The interface every BxDF implements; the enum below dispatches to the
/// built-ins.
pub trait BxdfModel {
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb;
    /// `uc` picks a lobe, `u` samples inside it.
    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample>;
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32;
    fn flags(&self) -> BxdfFlags;
}

/// A BxDF with its parameters resolved at one hit point; it borrows the
/// material it came from (only plugin BxDFs use the borrow).
#[derive(Clone, Copy, Debug)]
pub enum Bxdf<'a> {
    Diffuse(DiffuseBxdf),
    Phong(PhongBxdf),
    Mirror(MirrorBxdf),
    Dielectric(DielectricBxdf),
    Plugin(PluginBxdf<'a>),
}

macro_rules! dispatch {
    ($self:ident, $b:ident => $e:expr) => {
        match $self {
            Bxdf::Diffuse($b) => $e,
            Bxdf::Phong($b) => $e,
            Bxdf::Mirror($b) => $e,
            Bxdf::Dielectric($b) => $e,
            Bxdf::Plugin($b) => $e,
        }
    };
}

impl BxdfModel for Bxdf<'_> {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        dispatch!(self, b => b.f(wo, wi, mode))
    }
    #[inline]
    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample_f(wo, uc, u, mode))
    }
    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        dispatch!(self, b => b.pdf(wo, wi, mode))
    }
    #[inline]
    fn flags(&self) -> BxdfFlags {
        dispatch!(self, b => b.flags())
    }
}

/// Registers the built-in BxDFs (one line each; the entry lives beside the
/// BxDF).
pub fn register_builtins(r: &mut BxdfRegistry) -> crate::Result<()> {
    r.register("diffuse", diffuse::entry())?;
    r.register("phong", phong::entry())?;
    r.register("mirror", mirror::entry())?;
    r.register("dielectric", dielectric::entry())?;
    Ok(())
}

#[inline]
pub(crate) fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
