//! How a built-in texture is declared: one file that implements
//! [`BuiltinTexture`], and one line in the `builtin_textures!` list of
//! `texture/mod.rs`, which makes the [`TexParam`](super::TexParam) enum, its
//! static dispatch and the registration.

use super::TextureContext;
use crate::math::{Rgb, Vec2};
use crate::registry::{Case, CheckedParams, ParamSpec};
use crate::Result;

pub trait BuiltinTexture: Clone + std::fmt::Debug + Send + Sync + Sized + 'static {
    const NAME: &'static str;
    const DOC: &'static str;
    fn params() -> Vec<ParamSpec>;
    /// Parameter sets the texture conformance suite runs.
    fn cases() -> Vec<Case>;
    fn build(p: &CheckedParams, ctx: &TextureContext) -> Result<Self>;
    /// The value at texture coordinate `uv` (any finite or non-finite uv;
    /// textures wrap).
    fn eval(&self, uv: Vec2) -> Rgb;
    /// An upper bound of `eval` per channel (energy checks, MTL's
    /// Kd + Ks <= 1).
    fn max_value(&self) -> Rgb;
    /// The derivative of the first channel with respect to u and v: what
    /// bump mapping reads. By default central differences (±1/2048 in uv);
    /// a texture with an exact derivative gives it.
    fn scalar_gradient(&self, uv: Vec2) -> Vec2 {
        central_difference(|uv| self.eval(uv).0[0], uv)
    }
}

/// Central differences of `f` in u and v, [`GRADIENT_STEP`] apart.
pub(super) fn central_difference(f: impl Fn(Vec2) -> f32, uv: Vec2) -> Vec2 {
    let h = GRADIENT_STEP;
    let du = f(uv + Vec2::new(h, 0.0)) - f(uv - Vec2::new(h, 0.0));
    let dv = f(uv + Vec2::new(0.0, h)) - f(uv - Vec2::new(0.0, h));
    Vec2::new(du, dv) / (2.0 * h)
}

/// The half-step of [`central_difference`], in uv units.
pub(super) const GRADIENT_STEP: f32 = 1.0 / 2048.0;

/// Declares the built-in textures: `module::Type => Variant,` per line.
macro_rules! builtin_textures {
    ($($module:ident :: $texture:ident => $variant:ident),+ $(,)?) => {
        $(mod $module; pub use $module::*;)+

        /// A colour or scalar parameter: a constant (no lookup at shading
        /// time), a built-in texture, or a plugin's.
        #[derive(Clone, Debug)]
        pub enum TexParam {
            $($variant($texture),)+
            Plugin(std::sync::Arc<dyn PluginTexture>),
        }

        impl TexParam {
            #[inline]
            pub fn eval(&self, uv: Vec2) -> Rgb {
                match self {
                    $(TexParam::$variant(t) => t.eval(uv),)+
                    TexParam::Plugin(t) => t.guarded_eval(uv).unwrap_or_else(|p| {
                        crate::guard::record_panic(&p);
                        Rgb::BLACK
                    }),
                }
            }

            /// The largest value per channel.
            pub fn max_value(&self) -> Rgb {
                match self {
                    $(TexParam::$variant(t) => t.max_value(),)+
                    TexParam::Plugin(t) => t.guarded_max_value().unwrap_or_else(|p| {
                        crate::guard::record_panic(&p);
                        Rgb::BLACK
                    }),
                }
            }

            /// The derivative of the first channel along u and v
            /// ([`BuiltinTexture::scalar_gradient`]; a plugin's by central
            /// differences).
            pub fn scalar_gradient(&self, uv: Vec2) -> Vec2 {
                match self {
                    $(TexParam::$variant(t) => t.scalar_gradient(uv),)+
                    TexParam::Plugin(_) => builtin::central_difference(|uv| self.eval_scalar(uv), uv),
                }
            }

            /// The registry name of its kind ("plugin" for a plugin's).
            pub fn kind(&self) -> &'static str {
                match self { $(TexParam::$variant(_) => <$texture as BuiltinTexture>::NAME,)+ TexParam::Plugin(_) => "plugin" }
            }
        }

        /// Registers every built-in texture, through the same path as plugins.
        pub fn register_builtins(r: &mut TextureRegistry) -> crate::Result<()> {
            $(r.register(
                <$texture as BuiltinTexture>::NAME,
                crate::registry::builtin(<$texture>::DOC, <$texture>::params(), |p, ctx: &TextureContext| {
                    <$texture>::build(p, ctx).map(TexParam::$variant)
                })
                .with_cases(<$texture>::cases()),
            )?;)+
            Ok(())
        }
    };
}
