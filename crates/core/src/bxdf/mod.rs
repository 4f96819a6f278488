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
//! `Bxdf` at a hit never allocates. A built-in is one file implementing
//! [`BuiltinMaterial`] and one line in the `builtin_bxdfs!` list below
//! (docs/extending.md); the [`conformance`] suite then covers it through
//! its registry entry.

#[macro_use]
mod builtin;
pub mod conformance;
pub mod energy_compensation;
pub mod fresnel;
pub mod gauss_legendre;
pub mod gtr1;
pub mod microfacet;
pub mod plugin;
pub mod rough_transmittance;
pub mod special;

pub use builtin::BuiltinMaterial;

impl Material {
    /// Whether this is the `null` material: no surface, only a boundary
    /// between media, which rays pass straight through.
    #[inline]
    pub fn is_null(&self) -> bool {
        matches!(self, Material::Null(_))
    }

    /// The medium the material puts inside its triangles: a random walk's
    /// (`subsurface`, and `principled` with a nonzero `subsurface`).
    pub fn interior_medium(&self) -> Option<crate::medium::Homogeneous> {
        match self {
            Material::Subsurface(s) => Some(s.medium()),
            Material::Principled(p) => p.interior_medium(),
            _ => None,
        }
    }
}
pub use plugin::{bxdf_entry, ConstantModel, PluginBxdf, PluginMaterial, TexturedModel};

use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::Registry;

builtin_bxdfs! {
    diffuse::DiffuseMaterial => Diffuse,
    phong::PhongMaterial => Phong,
    mirror::MirrorMaterial => Mirror,
    dielectric::DielectricMaterial => Dielectric,
    conductor::ConductorMaterial => Conductor,
    roughconductor::RoughConductorMaterial => RoughConductor,
    roughdielectric::RoughDielectricMaterial => RoughDielectric,
    thindielectric::ThinDielectricMaterial => ThinDielectric,
    plastic::PlasticMaterial => Plastic,
    roughplastic::RoughPlasticMaterial => RoughPlastic,
    principled::PrincipledMaterial => Principled,
    null::NullMaterial => Null,
    subsurface::SubsurfaceMaterial => Subsurface,
}

pub type BxdfRegistry = Registry<Material, crate::context::BuildContext>;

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
    /// Whether `sample_f` reads `uc`. A BxDF of one lobe says `false`, and
    /// the integrators then skip that draw; the conformance suite checks
    /// that such a BxDF's samples do not depend on `uc`. Plugin BxDFs
    /// always get the number (`PluginMaterial` has no such declaration).
    fn chooses_lobe(&self) -> bool {
        true
    }
}

#[inline]
pub(crate) fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
