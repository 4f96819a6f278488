//! How a built-in BxDF is declared: one file that implements
//! [`BuiltinMaterial`], and one line in the `builtin_bxdfs!` list of
//! `bxdf/mod.rs`. The macro makes everything else from that list: the
//! `mod` line, the [`Material`](super::Material) and [`Bxdf`](super::Bxdf)
//! enums with their static dispatch, `kind` and `uses_uv`, and the
//! registration under [`BuiltinMaterial::NAME`] with the parameter specs
//! and conformance cases the file declares.

use super::BxdfModel;
use crate::context::BuildContext;
use crate::math::Vec2;
use crate::registry::{Case, CheckedParams, ParamSpec};
use crate::Result;

/// A built-in material: its registry entry (name, doc, parameters,
/// conformance cases), how it is made from checked parameters, and the
/// BxDF it is at a hit.
pub trait BuiltinMaterial: Clone + std::fmt::Debug + Send + Sync + Sized + 'static {
    /// The registry name, as scenes write it.
    const NAME: &'static str;
    /// One line for `caustic plugins` and the docs.
    const DOC: &'static str;
    /// The BxDF with every parameter resolved at one hit; it may borrow
    /// what the material owns (rough plastic's tables).
    type Bxdf<'a>: BxdfModel + Copy + std::fmt::Debug
    where
        Self: 'a;

    fn params() -> Vec<ParamSpec>;
    /// Parameter sets the conformance suite runs (see
    /// [`Case::standard`](crate::registry::Case::standard) for the usual
    /// ones: the defaults and the ends of every range).
    fn cases() -> Vec<Case>;
    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<Self>;
    /// The BxDF at texture coordinate `uv`; must not allocate.
    fn bxdf(&self, uv: Vec2) -> Self::Bxdf<'_>;
    /// Whether any parameter is a texture (then hits need UVs).
    fn uses_uv(&self) -> bool;
    /// Whether the BxDF depends on the tangent's direction (anisotropic
    /// roughness): its shading frame's x then follows the mesh's UVs.
    fn anisotropic(&self) -> bool {
        false
    }
}

/// Declares the built-in BxDFs: `module::MaterialType => Variant,` per line.
/// See the module docs.
macro_rules! builtin_bxdfs {
    ($($module:ident :: $material:ident => $variant:ident),+ $(,)?) => {
        $(mod $module; pub use $module::*;)+

        /// A material: a built-in's parameters (constants or textures), or
        /// a plugin's material (the only `dyn` one).
        #[derive(Clone, Debug)]
        pub enum Material {
            $($variant($material),)+
            Plugin(std::sync::Arc<dyn PluginMaterial>),
        }

        /// A BxDF with its parameters resolved at one hit point; it borrows
        /// the material it came from (a plugin's, or a built-in's tables).
        #[derive(Clone, Copy, Debug)]
        pub enum Bxdf<'a> {
            $($variant(<$material as BuiltinMaterial>::Bxdf<'a>),)+
            Plugin(PluginBxdf<'a>),
        }

        impl BxdfModel for Bxdf<'_> {
            #[inline]
            fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
                match self { $(Bxdf::$variant(b) => b.f(wo, wi, mode),)+ Bxdf::Plugin(b) => b.f(wo, wi, mode) }
            }
            #[inline]
            fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
                match self {
                    $(Bxdf::$variant(b) => b.sample_f(wo, uc, u, mode),)+
                    Bxdf::Plugin(b) => b.sample_f(wo, uc, u, mode),
                }
            }
            #[inline]
            fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
                match self { $(Bxdf::$variant(b) => b.pdf(wo, wi, mode),)+ Bxdf::Plugin(b) => b.pdf(wo, wi, mode) }
            }
            #[inline]
            fn flags(&self) -> BxdfFlags {
                match self { $(Bxdf::$variant(b) => b.flags(),)+ Bxdf::Plugin(b) => b.flags() }
            }
            #[inline]
            fn chooses_lobe(&self) -> bool {
                match self { $(Bxdf::$variant(b) => b.chooses_lobe(),)+ Bxdf::Plugin(b) => b.chooses_lobe() }
            }
        }

        impl Material {
            /// The BxDF at texture coordinate `uv`. It borrows `self` (a
            /// plugin BxDF is a reference to its material), and never
            /// allocates.
            #[inline]
            pub fn bxdf(&self, uv: Vec2) -> Bxdf<'_> {
                match self {
                    $(Material::$variant(m) => Bxdf::$variant(m.bxdf(uv)),)+
                    Material::Plugin(m) => Bxdf::Plugin(PluginBxdf { material: &**m, uv }),
                }
            }

            /// Whether any parameter is a texture (then hits need UVs).
            pub fn uses_uv(&self) -> bool {
                match self {
                    $(Material::$variant(m) => m.uses_uv(),)+
                    Material::Plugin(m) => m.guarded_uses_uv().unwrap_or_else(|p| {
                        crate::guard::record_panic(&p);
                        true
                    }),
                }
            }

            /// Whether the BxDF depends on the tangent's direction (then
            /// the shading frame follows the mesh's UVs, `Scene::shade`).
            pub fn anisotropic(&self) -> bool {
                match self {
                    $(Material::$variant(m) => m.anisotropic(),)+
                    Material::Plugin(m) => m.guarded_anisotropic().unwrap_or_else(|p| {
                        crate::guard::record_panic(&p);
                        false
                    }),
                }
            }

            /// The model's registry name ("plugin" for a plugin's), for logs.
            pub fn kind(&self) -> &'static str {
                match self { $(Material::$variant(_) => <$material as BuiltinMaterial>::NAME,)+ Material::Plugin(_) => "plugin" }
            }
        }

        /// Registers every built-in BxDF, through the same path as plugins.
        pub fn register_builtins(r: &mut BxdfRegistry) -> crate::Result<()> {
            $(r.register(<$material as BuiltinMaterial>::NAME, builtin::entry::<$material, _>(Material::$variant))?;)+
            Ok(())
        }
    };
}

/// The registry entry of a built-in, wrapping the made material into its
/// `Material` variant with `wrap`.
pub(super) fn entry<M: BuiltinMaterial, W>(wrap: W) -> crate::registry::Entry<super::Material, BuildContext>
where
    W: Fn(M) -> super::Material + Send + Sync + 'static,
{
    crate::registry::builtin(M::DOC, M::params(), move |p, ctx: &BuildContext| M::build(p, ctx).map(&wrap))
        .with_cases(M::cases())
}
