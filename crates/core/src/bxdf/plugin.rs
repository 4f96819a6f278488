//! BxDFs from plugins: the one place the hot loop goes through `dyn`.
//!
//! A plugin material is an `Arc<dyn PluginMaterial>` inside
//! [`Material::Plugin`]; at a hit, [`Material::bxdf`] makes a
//! [`PluginBxdf`], which is only a reference to it plus the hit's uv, so
//! per-hit creation allocates nothing and costs no texture lookup. Each
//! `f` / `sample_f` / `pdf` / `flags` call is then one virtual call into
//! the plugin, which builds whatever it needs at that uv.
//!
//! Conventions are the built-ins' (see [`super`]): local shading frame with
//! z = shading normal, `wo` and `wi` pointing away from the surface, `f`
//! without the cosine, `pdf` per unit solid angle of `wi`, no sample as
//! `None`. `uv` is the hit's texture coordinate ((0, 0) on meshes without
//! UVs); a material whose parameters are all constant ignores it.
//!
//! Most plugins need none of this: write a plain [`BxdfModel`] and wrap it
//! with [`ConstantModel`] (constant parameters) or [`TexturedModel`]
//! (parameters looked up at the uv), then register it with [`bxdf_entry`]:
//!
//! ```ignore
//! r.bxdfs.register("oren_nayar", bxdf_entry("Oren-Nayar rough diffuse", specs, |p, ctx| {
//!     let (refl, sigma) = (ctx.tex_param(p, "reflectance")?, p.float("sigma") as f32);
//!     Ok(TexturedModel::new(move |uv| OrenNayar::new(refl.eval(uv), sigma)))
//! }))?;
//! ```
//!
//! Panics. A panic in a plugin call must not unwind into the host (the
//! plugin's copy of std threw it and the host's cannot catch it: see
//! `crate::guard`), so the host never calls the four methods directly: it
//! calls the `guarded_*` twins, whose default bodies catch the panic *in the
//! plugin's code* (they are instantiated for the plugin's type, in the
//! plugin). A call that panicked counts in [`crate::guard::plugin_panics`]
//! and returns what a black, non-scattering surface would: `f` = 0,
//! `pdf` = 0, `sample_f` = `None`, `flags` = no lobes. The path ends there;
//! the image shows a black spot rather than the render aborting.

use super::{BsdfSample, BxdfFlags, BxdfModel, Material, TransportMode};
use crate::context::BuildContext;
use crate::guard::{catch_panic, record_panic, report_bad_value, PluginPanic};
use crate::math::{Rgb, Vec2, Vec3};
use crate::registry::{CheckedParams, Entry, ParamSpec};
use std::fmt;
use std::marker::PhantomData;
use std::sync::Arc;

/// A material made by a plugin: a BxDF whose parameters may vary with the
/// hit's uv. Called concurrently from the host's render threads; it must
/// not start threads or use a rayon pool of its own.
pub trait PluginMaterial: Send + Sync {
    fn f(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb;
    /// `uc` picks a lobe, `u` samples inside it.
    fn sample_f(&self, uv: Vec2, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample>;
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32;
    fn flags(&self, uv: Vec2) -> BxdfFlags;
    /// Whether any parameter varies with uv (then hits need UVs).
    fn uses_uv(&self) -> bool {
        true
    }
    /// Whether the model depends on the tangent's direction (then the
    /// shading frame's x follows the mesh's UVs, as for built-in
    /// anisotropic models).
    fn anisotropic(&self) -> bool {
        false
    }

    // What the host calls: the methods above under `catch_unwind`, compiled
    // into the plugin. Never override these.
    #[doc(hidden)]
    #[inline]
    fn guarded_f(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> Result<Rgb, PluginPanic> {
        catch_panic(|| self.f(uv, wo, wi, mode))
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_sample_f(
        &self,
        uv: Vec2,
        wo: Vec3,
        uc: f32,
        u: [f32; 2],
        mode: TransportMode,
    ) -> Result<Option<BsdfSample>, PluginPanic> {
        catch_panic(|| self.sample_f(uv, wo, uc, u, mode))
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> Result<f32, PluginPanic> {
        catch_panic(|| self.pdf(uv, wo, wi, mode))
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_flags(&self, uv: Vec2) -> Result<BxdfFlags, PluginPanic> {
        catch_panic(|| self.flags(uv))
    }
    #[doc(hidden)]
    fn guarded_uses_uv(&self) -> Result<bool, PluginPanic> {
        catch_panic(|| self.uses_uv())
    }
    #[doc(hidden)]
    fn guarded_anisotropic(&self) -> Result<bool, PluginPanic> {
        catch_panic(|| self.anisotropic())
    }
    /// The implementing type's name (its crate path names the plugin), for
    /// the warning about values the host discarded.
    #[doc(hidden)]
    fn type_name(&self) -> &'static str {
        std::any::type_name::<Self>()
    }
}

/// A value the renderer can use: finite and non-negative on every channel.
#[inline]
fn usable(c: Rgb) -> bool {
    c.0.iter().all(|v| v.is_finite() && *v >= 0.0)
}

impl fmt::Debug for dyn PluginMaterial + '_ {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Not a call into the plugin: Debug must not be able to panic there.
        write!(f, "<plugin material at {:p}>", self as *const dyn PluginMaterial as *const ())
    }
}

/// A plugin's BxDF at one hit: the material and the hit's uv.
#[derive(Clone, Copy)]
pub struct PluginBxdf<'a> {
    pub material: &'a dyn PluginMaterial,
    pub uv: Vec2,
}

impl fmt::Debug for PluginBxdf<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PluginBxdf {{ material: {:?}, uv: {} }}", self.material, self.uv)
    }
}

impl PluginBxdf<'_> {
    #[cold]
    #[inline(never)]
    fn discard(&self, what: &str) {
        report_bad_value(self.material.type_name(), what);
    }
}

/// A plugin's answers are checked before the integrator sees them: a
/// value or pdf that is NaN, infinite or negative, or a sample with a zero
/// pdf, is discarded (black, 0, no sample) and counted
/// ([`crate::guard::plugin_bad_values`]), and the plugin is named once in a
/// warning, so a misbehaving BxDF cannot put NaN or negative light on the
/// film.
impl BxdfModel for PluginBxdf<'_> {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let f = self.material.guarded_f(self.uv, wo, wi, mode).unwrap_or_else(|p| {
            record_panic(&p);
            Rgb::BLACK
        });
        if usable(f) {
            f
        } else {
            self.discard(&format!("f = {:?}", f.0));
            Rgb::BLACK
        }
    }

    #[inline]
    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        let s = self.material.guarded_sample_f(self.uv, wo, uc, u, mode).unwrap_or_else(|p| {
            record_panic(&p);
            None
        })?;
        let ok = s.pdf.is_finite()
            && s.pdf > 0.0
            && usable(s.f)
            && s.wi.is_finite()
            && s.wi != Vec3::ZERO
            && s.eta.is_finite()
            && s.eta > 0.0;
        if ok {
            Some(s)
        } else {
            self.discard(&format!("a sample with f = {:?}, pdf = {}, wi = {}, eta = {}", s.f.0, s.pdf, s.wi, s.eta));
            None
        }
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let pdf = self.material.guarded_pdf(self.uv, wo, wi, mode).unwrap_or_else(|p| {
            record_panic(&p);
            0.0
        });
        if pdf.is_finite() && pdf >= 0.0 {
            pdf
        } else {
            self.discard(&format!("pdf = {pdf}"));
            0.0
        }
    }

    #[inline]
    fn flags(&self) -> BxdfFlags {
        self.material.guarded_flags(self.uv).unwrap_or_else(|p| {
            record_panic(&p);
            BxdfFlags::default()
        })
    }
}

/// A plugin material whose BxDF is the same everywhere.
#[derive(Clone, Copy, Debug)]
pub struct ConstantModel<B>(pub B);

impl<B: BxdfModel + Send + Sync> PluginMaterial for ConstantModel<B> {
    #[inline]
    fn f(&self, _: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        self.0.f(wo, wi, mode)
    }
    #[inline]
    fn sample_f(&self, _: Vec2, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        self.0.sample_f(wo, uc, u, mode)
    }
    #[inline]
    fn pdf(&self, _: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        self.0.pdf(wo, wi, mode)
    }
    #[inline]
    fn flags(&self, _: Vec2) -> BxdfFlags {
        self.0.flags()
    }
    fn uses_uv(&self) -> bool {
        false
    }
}

/// A plugin material whose BxDF is built at each call from the uv by `at`
/// (typically: texture lookups, then a `BxdfModel` struct). Keep `at`
/// cheap; it runs once per `f`, `sample_f`, `pdf` and `flags` call.
pub struct TexturedModel<B, F> {
    at: F,
    uses_uv: bool,
    model: PhantomData<fn() -> B>,
}

impl<B, F: Fn(Vec2) -> B> TexturedModel<B, F> {
    pub fn new(at: F) -> TexturedModel<B, F> {
        TexturedModel { at, uses_uv: true, model: PhantomData }
    }

    /// Says whether `at` depends on the uv at all (`false` when every
    /// texture parameter turned out constant); `new` assumes it does.
    pub fn with_uses_uv(mut self, uses_uv: bool) -> TexturedModel<B, F> {
        self.uses_uv = uses_uv;
        self
    }
}

impl<B: BxdfModel, F: Fn(Vec2) -> B + Send + Sync> PluginMaterial for TexturedModel<B, F> {
    #[inline]
    fn f(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        (self.at)(uv).f(wo, wi, mode)
    }
    #[inline]
    fn sample_f(&self, uv: Vec2, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        (self.at)(uv).sample_f(wo, uc, u, mode)
    }
    #[inline]
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        (self.at)(uv).pdf(wo, wi, mode)
    }
    #[inline]
    fn flags(&self, uv: Vec2) -> BxdfFlags {
        (self.at)(uv).flags()
    }
    fn uses_uv(&self) -> bool {
        self.uses_uv
    }
}

/// A registry entry for a plugin BxDF: `factory` reads the checked
/// parameters (and the scene's textures through `ctx`) and returns the
/// material, which becomes a [`Material::Plugin`]. The origin is filled in
/// when the plugin is loaded. Declare its conformance cases with
/// `.with_cases(..)`: an entry without any fails the suite.
pub fn bxdf_entry<M, F>(doc: &'static str, params: Vec<ParamSpec>, factory: F) -> Entry<Material, BuildContext>
where
    M: PluginMaterial + 'static,
    F: Fn(&CheckedParams, &BuildContext) -> crate::Result<M> + Send + Sync + 'static,
{
    let mut e = Entry::new(doc, params, move |p: &CheckedParams, ctx: &BuildContext| {
        factory(p, ctx).map(|m| Material::Plugin(Arc::new(m)))
    });
    e.origin = "plugin".into();
    e
}
