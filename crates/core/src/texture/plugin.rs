//! Textures from plugins. A plugin texture is an `Arc<dyn PluginTexture>`
//! inside [`TexParam::Plugin`](super::TexParam); every lookup is one
//! virtual call into the plugin, through a `guarded_*` twin compiled into
//! the plugin so that a panic there is caught on its side (see
//! [`crate::guard`]) and the lookup returns black.

use super::{TexParam, TextureContext};
use crate::guard::{catch_panic, PluginPanic};
use crate::math::{Rgb, Vec2};
use crate::registry::{CheckedParams, Entry, ParamSpec};
use std::fmt;
use std::sync::Arc;

/// A texture made by a plugin. Called concurrently from the host's render
/// threads; it must not start threads.
pub trait PluginTexture: Send + Sync {
    fn eval(&self, uv: Vec2) -> Rgb;
    /// An upper bound of `eval` per channel.
    fn max_value(&self) -> Rgb;

    // What the host calls; never override these.
    #[doc(hidden)]
    #[inline]
    fn guarded_eval(&self, uv: Vec2) -> Result<Rgb, PluginPanic> {
        catch_panic(|| self.eval(uv))
    }
    #[doc(hidden)]
    fn guarded_max_value(&self) -> Result<Rgb, PluginPanic> {
        catch_panic(|| self.max_value())
    }
}

impl fmt::Debug for dyn PluginTexture + '_ {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Not a call into the plugin: Debug must not be able to panic there.
        write!(f, "<plugin texture at {:p}>", self as *const dyn PluginTexture as *const ())
    }
}

/// A registry entry for a plugin texture (declare its conformance cases
/// with `with_cases`).
pub fn texture_entry<T, F>(doc: &'static str, params: Vec<ParamSpec>, factory: F) -> Entry<TexParam, TextureContext>
where
    T: PluginTexture + 'static,
    F: Fn(&CheckedParams, &TextureContext) -> crate::Result<T> + Send + Sync + 'static,
{
    let mut e = Entry::new(doc, params, move |p: &CheckedParams, ctx: &TextureContext| {
        factory(p, ctx).map(|t| TexParam::Plugin(Arc::new(t)))
    });
    e.origin = "plugin".into();
    e
}
