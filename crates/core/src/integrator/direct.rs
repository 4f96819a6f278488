//! Direct lighting only: emitters seen directly plus one bounce with MIS
//! (the path tracer at max depth 1).
//!
//! No parameters.

use super::{BuiltinIntegrator, Integrator, IntegratorContext, PassContext, PassStats, PathIntegrator};
use crate::film::Film;
use crate::registry::{Case, CheckedParams, Conformance, ParamSpec};
use crate::scene::Scene;
use crate::Result;

#[derive(Clone, Debug)]
pub struct DirectIntegrator(pub PathIntegrator);

impl Integrator for DirectIntegrator {
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        self.0.render_pass(scene, film, ctx)
    }

    fn independent_samples(&self) -> bool {
        true
    }
}

impl BuiltinIntegrator for DirectIntegrator {
    const NAME: &'static str = "direct";
    const DOC: &'static str = "direct lighting only: emitters seen directly plus one bounce, with MIS";

    fn params() -> Vec<ParamSpec> {
        Vec::new()
    }

    /// Exact on the suite's furnace (a convex object sees only the
    /// enclosure), and on its agreement scene at one bounce.
    fn conformance() -> Conformance {
        Conformance::Cases(vec![Case::new("defaults", Default::default())])
    }

    fn build(_: &CheckedParams, _: &IntegratorContext) -> Result<DirectIntegrator> {
        Ok(DirectIntegrator(PathIntegrator { max_depth: 1, ..Default::default() }))
    }
}
