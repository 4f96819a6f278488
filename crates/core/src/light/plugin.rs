//! Lights from plugins. A plugin light is an `Arc<dyn PluginLight>` inside
//! [`Light::Plugin`](super::Light); every call is one virtual call into the
//! plugin through a `guarded_*` twin compiled into the plugin, so that a
//! panic there is caught on its side (see [`crate::guard`]) and the call
//! returns what an inert light would (no sample, pdf 0, black).
//!
//! The methods are [`LightModel`](super::LightModel)'s, with its
//! conventions.

use super::{Light, LightFlags, LightHit, LightSample, SceneSphere};
use crate::context::BuildContext;
use crate::geometry::Aabb;
use crate::guard::{catch_panic, PluginPanic};
use crate::math::{Rgb, Vec3};
use crate::registry::{CheckedParams, Entry, ParamSpec};
use std::fmt;
use std::sync::Arc;

/// A light made by a plugin. Called concurrently from the host's render
/// threads; it must not start threads.
pub trait PluginLight: Send + Sync {
    fn sample_li(&self, p_ref: Vec3, u: [f32; 2], sphere: &SceneSphere) -> Option<LightSample>;
    fn pdf_li(&self, p_ref: Vec3, at: &LightHit) -> f32;
    fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb;
    fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit>;
    fn power(&self, sphere: &SceneSphere) -> f32;
    fn bounds(&self) -> Option<Aabb>;
    fn flags(&self) -> LightFlags;

    // What the host calls; never override these.
    #[doc(hidden)]
    #[inline]
    fn guarded_sample_li(
        &self,
        p_ref: Vec3,
        u: [f32; 2],
        sphere: &SceneSphere,
    ) -> Result<Option<LightSample>, PluginPanic> {
        catch_panic(|| self.sample_li(p_ref, u, sphere))
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_pdf_li(&self, p_ref: Vec3, at: &LightHit) -> Result<f32, PluginPanic> {
        catch_panic(|| self.pdf_li(p_ref, at))
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_radiance(&self, at: &LightHit, w: Vec3) -> Result<Rgb, PluginPanic> {
        catch_panic(|| self.radiance(at, w))
    }
    #[doc(hidden)]
    fn guarded_intersect(&self, p: Vec3, w: Vec3) -> Result<Option<LightHit>, PluginPanic> {
        catch_panic(|| self.intersect(p, w))
    }
    #[doc(hidden)]
    fn guarded_power(&self, sphere: &SceneSphere) -> Result<f32, PluginPanic> {
        catch_panic(|| self.power(sphere))
    }
    #[doc(hidden)]
    fn guarded_bounds(&self) -> Result<Option<Aabb>, PluginPanic> {
        catch_panic(|| self.bounds())
    }
    #[doc(hidden)]
    #[inline]
    fn guarded_flags(&self) -> Result<LightFlags, PluginPanic> {
        catch_panic(|| self.flags())
    }
}

impl fmt::Debug for dyn PluginLight + '_ {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Not a call into the plugin: Debug must not be able to panic there.
        write!(f, "<plugin light at {:p}>", self as *const dyn PluginLight as *const ())
    }
}

/// A registry entry for a plugin light (declare its conformance cases with
/// `with_cases`).
pub fn light_entry<L, F>(doc: &'static str, params: Vec<ParamSpec>, factory: F) -> Entry<Light, BuildContext>
where
    L: PluginLight + 'static,
    F: Fn(&CheckedParams, &BuildContext) -> crate::Result<L> + Send + Sync + 'static,
{
    let mut e = Entry::new(doc, params, move |p: &CheckedParams, ctx: &BuildContext| {
        factory(p, ctx).map(|l| Light::Plugin(Arc::new(l)))
    });
    e.origin = "plugin".into();
    e
}

/// A plugin light made in world space, used in render space (the world
/// translated by `-origin`, `Scene::origin`): queries move to world space,
/// answers back. Each call still goes through the plugin's own guarded
/// twin.
pub(super) struct InRenderSpace {
    pub inner: Arc<dyn PluginLight>,
    pub origin: Vec3,
}

impl InRenderSpace {
    fn sphere(&self, s: &SceneSphere) -> SceneSphere {
        SceneSphere { center: s.center + self.origin, radius: s.radius }
    }
    fn to_world(&self, at: &LightHit) -> LightHit {
        match *at {
            LightHit::Surface { p } => LightHit::Surface { p: p + self.origin },
            inf => inf,
        }
    }
    fn to_render(&self, at: LightHit) -> LightHit {
        match at {
            LightHit::Surface { p } => LightHit::Surface { p: p - self.origin },
            inf => inf,
        }
    }
}

/// Only the guarded calls are used (they are what `Light` calls); the plain
/// ones answer as an inert light would if the plugin panics.
impl PluginLight for InRenderSpace {
    fn sample_li(&self, p_ref: Vec3, u: [f32; 2], sphere: &SceneSphere) -> Option<LightSample> {
        self.guarded_sample_li(p_ref, u, sphere).unwrap_or(None)
    }
    fn pdf_li(&self, p_ref: Vec3, at: &LightHit) -> f32 {
        self.guarded_pdf_li(p_ref, at).unwrap_or(0.0)
    }
    fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb {
        self.guarded_radiance(at, w).unwrap_or(Rgb::BLACK)
    }
    fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit> {
        self.guarded_intersect(p, w).unwrap_or(None)
    }
    fn power(&self, sphere: &SceneSphere) -> f32 {
        self.guarded_power(sphere).unwrap_or(0.0)
    }
    fn bounds(&self) -> Option<Aabb> {
        self.guarded_bounds().unwrap_or(None)
    }
    fn flags(&self) -> LightFlags {
        self.guarded_flags().unwrap_or_default()
    }
    fn guarded_sample_li(
        &self,
        p_ref: Vec3,
        u: [f32; 2],
        sphere: &SceneSphere,
    ) -> Result<Option<LightSample>, PluginPanic> {
        let s = self.inner.guarded_sample_li(p_ref + self.origin, u, &self.sphere(sphere))?;
        Ok(s.map(|s| LightSample { p: if s.infinite { s.p } else { s.p - self.origin }, ..s }))
    }
    fn guarded_pdf_li(&self, p_ref: Vec3, at: &LightHit) -> Result<f32, PluginPanic> {
        self.inner.guarded_pdf_li(p_ref + self.origin, &self.to_world(at))
    }
    fn guarded_radiance(&self, at: &LightHit, w: Vec3) -> Result<Rgb, PluginPanic> {
        self.inner.guarded_radiance(&self.to_world(at), w)
    }
    fn guarded_intersect(&self, p: Vec3, w: Vec3) -> Result<Option<LightHit>, PluginPanic> {
        Ok(self.inner.guarded_intersect(p + self.origin, w)?.map(|h| self.to_render(h)))
    }
    fn guarded_power(&self, sphere: &SceneSphere) -> Result<f32, PluginPanic> {
        self.inner.guarded_power(&self.sphere(sphere))
    }
    fn guarded_bounds(&self) -> Result<Option<Aabb>, PluginPanic> {
        Ok(self.inner.guarded_bounds()?.map(|b| b.translated(-self.origin)))
    }
    fn guarded_flags(&self) -> Result<LightFlags, PluginPanic> {
        self.inner.guarded_flags()
    }
}
