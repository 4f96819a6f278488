//! How a built-in light is declared: one file that implements
//! [`LightModel`](super::LightModel) and [`BuiltinLight`], and one line in
//! the `builtin_lights!` list of `light/mod.rs`, which makes the
//! [`Light`](super::Light) enum, its static dispatch and the registration.
//! Lights the scene makes itself (area lights, from emitting materials) are
//! listed apart: they are variants of the enum but have no registry name.

use super::LightModel;
use crate::context::BuildContext;
use crate::math::Vec3;
use crate::registry::{Case, CheckedParams, ParamSpec};
use crate::Result;

pub trait BuiltinLight: LightModel + Clone + std::fmt::Debug + Send + Sync + Sized + 'static {
    const NAME: &'static str;
    const DOC: &'static str;
    fn params() -> Vec<ParamSpec>;
    /// Parameter sets the light conformance suite runs.
    fn cases() -> Vec<Case>;
    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<Self>;
    /// Moves the light by `by` (into render space, `Scene::origin`); lights
    /// with no position (at infinity, directional) keep the default.
    fn translate(&mut self, by: Vec3) {
        let _ = by;
    }
}

macro_rules! builtin_lights {
    (
        made_by_the_scene: $($smodule:ident :: $stype:ident => $svariant:ident),* ;
        registered: $($module:ident :: $light:ident => $variant:ident),+ $(,)?
    ) => {
        $(mod $smodule; pub use $smodule::*;)*
        $(mod $module; pub use $module::*;)+

        /// Any light: a built-in (static dispatch) or a plugin's.
        #[derive(Clone, Debug)]
        pub enum Light {
            $($svariant($stype),)*
            $($variant($light),)+
            Plugin(std::sync::Arc<dyn PluginLight>),
        }

        impl LightModel for Light {
            #[inline]
            fn sample_li(&self, p_ref: Vec3, u: [f32; 2], sphere: &SceneSphere) -> Option<LightSample> {
                match self {
                    $(Light::$svariant(l) => l.sample_li(p_ref, u, sphere),)*
                    $(Light::$variant(l) => l.sample_li(p_ref, u, sphere),)+
                    Light::Plugin(l) => guarded(l.guarded_sample_li(p_ref, u, sphere), None),
                }
            }
            #[inline]
            fn pdf_li(&self, p_ref: Vec3, at: &LightHit) -> f32 {
                match self {
                    $(Light::$svariant(l) => l.pdf_li(p_ref, at),)*
                    $(Light::$variant(l) => l.pdf_li(p_ref, at),)+
                    Light::Plugin(l) => guarded(l.guarded_pdf_li(p_ref, at), 0.0),
                }
            }
            #[inline]
            fn radiance(&self, at: &LightHit, w: Vec3) -> Rgb {
                match self {
                    $(Light::$svariant(l) => l.radiance(at, w),)*
                    $(Light::$variant(l) => l.radiance(at, w),)+
                    Light::Plugin(l) => guarded(l.guarded_radiance(at, w), Rgb::BLACK),
                }
            }
            fn intersect(&self, p: Vec3, w: Vec3) -> Option<LightHit> {
                match self {
                    $(Light::$svariant(l) => l.intersect(p, w),)*
                    $(Light::$variant(l) => l.intersect(p, w),)+
                    Light::Plugin(l) => guarded(l.guarded_intersect(p, w), None),
                }
            }
            fn power(&self, sphere: &SceneSphere) -> f32 {
                match self {
                    $(Light::$svariant(l) => l.power(sphere),)*
                    $(Light::$variant(l) => l.power(sphere),)+
                    Light::Plugin(l) => guarded(l.guarded_power(sphere), 0.0),
                }
            }
            fn bounds(&self) -> Option<Aabb> {
                match self {
                    $(Light::$svariant(l) => l.bounds(),)*
                    $(Light::$variant(l) => l.bounds(),)+
                    Light::Plugin(l) => guarded(l.guarded_bounds(), None),
                }
            }
            fn sample_le(&self, u_pos: [f32; 2], u_dir: [f32; 2], sphere: &SceneSphere) -> Option<EmissionSample> {
                match self {
                    $(Light::$svariant(l) => l.sample_le(u_pos, u_dir, sphere),)*
                    $(Light::$variant(l) => l.sample_le(u_pos, u_dir, sphere),)+
                    // Through this enum's sample_li, which guards the call.
                    Light::Plugin(_) if self.flags().infinite => infinite_sample_le(self, u_pos, u_dir, sphere),
                    Light::Plugin(_) => None,
                }
            }
            fn pdf_le(&self, at: &LightHit, n: Vec3, w: Vec3, sphere: &SceneSphere) -> (f32, f32) {
                match self {
                    $(Light::$svariant(l) => l.pdf_le(at, n, w, sphere),)*
                    $(Light::$variant(l) => l.pdf_le(at, n, w, sphere),)+
                    Light::Plugin(_) if self.flags().infinite => infinite_pdf_le(self, w, sphere),
                    Light::Plugin(_) => (0.0, 0.0),
                }
            }
            #[inline]
            fn flags(&self) -> LightFlags {
                match self {
                    $(Light::$svariant(l) => l.flags(),)*
                    $(Light::$variant(l) => l.flags(),)+
                    Light::Plugin(l) => guarded(l.guarded_flags(), LightFlags::default()),
                }
            }
        }

        impl Light {
            /// Moves the light by `by`: built lights are made in world
            /// space, the scene is traced in render space (`Scene::origin`).
            pub fn translate(&mut self, by: Vec3) {
                if by == Vec3::ZERO {
                    return;
                }
                match self {
                    $(Light::$svariant(l) => l.translate(by),)*
                    $(Light::$variant(l) => BuiltinLight::translate(l, by),)+
                    Light::Plugin(l) => {
                        *l = std::sync::Arc::new(plugin::InRenderSpace { inner: l.clone(), origin: -by });
                    }
                }
            }

            /// The registry name of its kind ("area" for area lights,
            /// "plugin" for a plugin's).
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Light::$svariant(_) => stringify!($smodule),)*
                    $(Light::$variant(_) => <$light as BuiltinLight>::NAME,)+
                    Light::Plugin(_) => "plugin",
                }
            }
        }

        /// Registers every built-in light, through the same path as plugins.
        pub fn register_builtins(r: &mut LightRegistry) -> crate::Result<()> {
            $(r.register(
                <$light as BuiltinLight>::NAME,
                crate::registry::builtin(<$light>::DOC, <$light>::params(), |p, ctx: &crate::context::BuildContext| {
                    <$light>::build(p, ctx).map(Light::$variant)
                })
                .with_cases(<$light>::cases()),
            )?;)+
            Ok(())
        }
    };
}
