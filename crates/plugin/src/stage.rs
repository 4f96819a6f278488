//! Staging: a plugin builds into empty registries, and every factory it
//! registered is wrapped so that no call can unwind out of the plugin. This
//! runs in the plugin's code when the plugin is a library (through
//! `PluginObject::stage`), so the wrappers are the plugin's too.

use crate::Plugin;
use caustic_core::error::{Error, Result};
use caustic_core::film::Film;
use caustic_core::guard::catch_panic;
use caustic_core::integrator::{Integrator, PassContext, PassStats};
use caustic_core::registries::Registries;
use caustic_core::registry::{CheckedParams, Registry};
use caustic_core::scene::Scene;
use std::sync::Arc;

/// Runs `plugin.build` on empty registries and wraps what it registered so
/// that no call can unwind out of the plugin. Runs in the plugin's code
/// when the plugin is a library (through [`PluginObject::stage`]), so the
/// wrappers are the plugin's too.
pub(crate) fn stage(plugin: &dyn Plugin, report: fn(&str)) -> Result<Registries> {
    let name = catch_panic(|| plugin.name().to_string()).unwrap_or_else(|_| "?".into());
    let mut staged = Registries::empty();
    match catch_panic(|| plugin.build(&mut staged)) {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(e),
        Err(p) => return Err(Error::invalid(format!("plugin '{name}' panicked in build: {p}"))),
    }
    // Destructured so that a new kind of registry cannot be left unguarded.
    let Registries { bxdfs, textures, lights, integrators, samplers, light_samplers, media } = &mut staged;
    guard_factories(bxdfs, &name, |_, m| m);
    // Samplers are a closed enum: a plugin's factory returns a built-in kind.
    guard_factories(samplers, &name, |_, s| s);
    // So is the light sampler kind.
    guard_factories(light_samplers, &name, |_, s| s);
    // And media.
    guard_factories(media, &name, |_, m| m);
    guard_factories(textures, &name, |_, t| t);
    guard_factories(lights, &name, |_, l| l);
    guard_factories(integrators, &name, move |what, inner| {
        Box::new(GuardedIntegrator { inner, what: what.to_string(), report }) as Box<dyn Integrator>
    });
    Ok(staged)
}

fn guard_factories<T: 'static, Ctx: 'static>(
    reg: &mut Registry<T, Ctx>,
    plugin: &str,
    wrap: impl Fn(&str, T) -> T + Clone + Send + Sync + 'static,
) {
    let kind = reg.kind();
    for (name, entry) in reg.entries_mut() {
        let what = format!("{kind} '{name}' (plugin '{plugin}')");
        let inner = entry.factory.clone();
        let wrap = wrap.clone();
        entry.factory = Arc::new(move |p: &CheckedParams, ctx: &Ctx| match catch_panic(|| inner(p, ctx)) {
            Ok(made) => made.map(|t| wrap(&what, t)),
            Err(panic) => Err(Error::invalid(format!("{what} panicked while being created: {panic}"))),
        });
    }
}

/// A plugin's integrator with its passes under `catch_unwind`.
struct GuardedIntegrator {
    inner: Box<dyn Integrator>,
    what: String,
    report: fn(&str),
}

impl Integrator for GuardedIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        match catch_panic(|| self.inner.render_pass(scene, film, ctx)) {
            Ok(stats) => stats,
            Err(p) => {
                (self.report)(&format!("{} panicked in render_pass: {p}", self.what));
                PassStats { cancelled: true, ..Default::default() }
            }
        }
    }
    fn handles_media(&self) -> bool {
        catch_panic(|| self.inner.handles_media()).unwrap_or(false)
    }

    fn independent_samples(&self) -> bool {
        catch_panic(|| self.inner.independent_samples()).unwrap_or(false)
    }
}
