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
