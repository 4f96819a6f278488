//! The `bdpt` registry entry: its parameters, cases and factory.

use crate::bdpt::Bdpt;
use crate::mis::Heuristic;
use caustic_plugin::integrator::{max_depth, max_depth_param, Integrator, IntegratorContext, MAX_DEPTH_PARAM};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, Entry, ParamKind, ParamValue};
use caustic_plugin::{Error, ErrorKind, Plugin};

pub const NAME: &str = "bdpt";
const HEURISTICS: [&str; 2] = ["power", "balance"];

pub struct BdptPlugin;

impl Plugin for BdptPlugin {
    fn name(&self) -> &str {
        NAME
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let params = vec![
            max_depth_param(),
            param(
                "rr_depth",
                ParamKind::Int,
                ParamValue::Int(3),
                "scattering events of a subpath before Russian roulette may end it",
            )
            .range(0.0, 1e4),
            param("mis", ParamKind::String, ParamValue::String("power".into()), "power or balance heuristic")
                .choices(&HEURISTICS),
            param(
                "light_tracing",
                ParamKind::Bool,
                ParamValue::Bool(true),
                "the t = 1 strategies: connect light subpaths to the camera and splat",
            ),
            param(
                "light_paths",
                ParamKind::Float,
                ParamValue::Float(crate::bdpt::DEFAULT_LIGHT_PATHS as f64),
                "light subpaths per camera sample: the probability a sample traces one (the s >= 2 and t = 1 strategies)",
            )
            .range(1e-3, 1.0),
            param(
                "debug_strategies",
                ParamKind::String,
                ParamValue::String(String::new()),
                "only these strategies, `s,t` pairs separated by `;` (empty: all)",
            ),
            param(
                "debug_unweighted",
                ParamKind::Bool,
                ParamValue::Bool(false),
                "with debug_strategies: without the MIS weights",
            ),
        ];
        let s = |v: &str| ParamValue::String(v.into());
        let cases = vec![
            Case::new("defaults", Default::default()),
            Case::with("balance heuristic", &[("mis", s("balance"))]),
            Case::with("no light tracing", &[("light_tracing", ParamValue::Bool(false))]),
            Case::with("max_depth 2", &[(MAX_DEPTH_PARAM, ParamValue::Int(2))]),
            Case::with("a light path every sample", &[("light_paths", ParamValue::Float(1.0))]),
        ];
        let entry = Entry::new(
            "bidirectional path tracer: every connection strategy (s, t) with light tracing, MIS by the power or balance heuristic",
            params,
            |p, ctx: &IntegratorContext| {
                let mis = match p.string("mis") {
                    "balance" => Heuristic::Balance,
                    _ => Heuristic::Power,
                };
                let max_depth = max_depth(p, ctx);
                let only = crate::bdpt::parse_strategies(p.string("debug_strategies"))
                    .map_err(|e| Error::new(ErrorKind::BadValue, format!("bdpt: debug_strategies: {e}")))?;
                let bdpt = Bdpt {
                    max_depth,
                    rr_depth: p.int("rr_depth").max(0) as u32,
                    mis,
                    light_tracing: p.bool("light_tracing"),
                    only,
                    unweighted: p.bool("debug_unweighted"),
                    light_paths: p.float("light_paths") as f32,
                };
                Ok(Box::new(bdpt) as Box<dyn Integrator>)
            },
        )
        .with_cases(cases);
        r.integrators.register(NAME, entry)
    }
}
