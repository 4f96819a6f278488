//! How a built-in integrator is declared: one file with a type that
//! implements [`Integrator`](super::Integrator) and [`BuiltinIntegrator`],
//! and its name in the `builtin_integrators!` list of `integrator/mod.rs`
//! (`module: Type, ...;`), which makes the `mod` line and the
//! registration.

use super::IntegratorContext;
use crate::registry::{CheckedParams, Conformance, ParamSpec};
use crate::Result;

pub trait BuiltinIntegrator: super::Integrator + Sized + 'static {
    const NAME: &'static str;
    const DOC: &'static str;
    fn params() -> Vec<ParamSpec>;
    /// The cases the integrator conformance suite (`tests/integrators.rs`:
    /// white furnace, agreement with `path`) runs, or why it is exempt (a
    /// debug view estimates no radiance).
    fn conformance() -> Conformance;
    fn build(p: &CheckedParams, ctx: &IntegratorContext) -> Result<Self>;
}

macro_rules! builtin_integrators {
    ($($module:ident : $($integrator:ident),+ ;)+) => {
        $(mod $module; pub use $module::*;)+

        /// Registers every built-in integrator, through the same path as
        /// plugins.
        pub fn register_builtins(r: &mut IntegratorRegistry) -> crate::Result<()> {
            $($(
                let mut e = crate::registry::builtin(
                    <$integrator as BuiltinIntegrator>::DOC,
                    <$integrator>::params(),
                    |p, ctx: &IntegratorContext| Ok(Box::new(<$integrator>::build(p, ctx)?) as Box<dyn Integrator>),
                );
                e.conformance = <$integrator>::conformance();
                r.register(<$integrator as BuiltinIntegrator>::NAME, e)?;
            )+)+
            Ok(())
        }
    };
}
