//! Conformance cases: the parameter sets a kind's conformance suite runs an
//! entry at. Every entry declares its own, built-in or plugin, so the
//! suites follow registration: a registered BxDF, light or integrator is
//! tested without new test code, and one that declares no case fails its
//! suite rather than shipping untested.

use super::params::{ParamKind, ParamSpec, ParamValue, Params};

/// One parameter set to test an entry at.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Unique within the entry, human-readable; with the entry's name it
    /// seeds the case's random numbers, so adding a case does not change
    /// what any other case sees.
    pub label: String,
    pub params: Params,
    /// Loses no energy (white diffuse, a white mirror, a dielectric): the
    /// BxDF furnace then demands albedo = 1 rather than <= 1.
    pub lossless: bool,
    /// The BxDF furnace's upper bound on albedo: 1, except for models that
    /// gain energy by definition (the principled BSDF's Burley diffuse and
    /// sheen, as Mitsuba 3 defines them), which state their measured bound.
    pub max_albedo: f64,
    /// Whether the BxDF density checks run at grazing incidence too. A
    /// glossy lobe of α = 0.001 seen at cos θo = 0.01 is ~2e-5 rad wide in
    /// azimuth, below what the quadrature resolves; such a case is fitted
    /// at the other directions only (and says so in its outcome).
    pub fit_at_grazing: bool,
}

impl Case {
    pub fn new(label: impl Into<String>, params: Params) -> Case {
        Case { label: label.into(), params, lossless: false, max_albedo: 1.0, fit_at_grazing: true }
    }

    /// `(name, value)` pairs as a case.
    pub fn with(label: impl Into<String>, values: &[(&str, ParamValue)]) -> Case {
        let params = values.iter().fold(Params::new(), |p, (n, v)| p.with(n, v.clone()));
        Case::new(label, params)
    }

    pub fn lossless(mut self) -> Case {
        self.lossless = true;
        self
    }

    /// Albedo may reach `bound` (see [`Case::max_albedo`]).
    pub fn gains_energy(mut self, bound: f64) -> Case {
        self.max_albedo = bound;
        self
    }

    /// Not fitted at grazing incidence (see [`Case::fit_at_grazing`]).
    pub fn unresolvable_at_grazing(mut self) -> Case {
        self.fit_at_grazing = false;
        self
    }

    /// The cases every entry needs: its defaults, and each ranged
    /// parameter at both ends of its range (the others at their
    /// defaults), each choice of a string parameter. Required parameters
    /// have no default, so an entry with any gives its own cases instead.
    pub fn standard(specs: &[ParamSpec]) -> Vec<Case> {
        if specs.iter().any(|s| s.default.is_none()) {
            return Vec::new();
        }
        let mut cases = vec![Case::new("defaults", Params::new())];
        for s in specs {
            let number = |x: f64| match s.kind {
                ParamKind::Int => ParamValue::Int(x as i64),
                _ => ParamValue::Float(x),
            };
            if let Some((lo, hi)) = s.range {
                for x in [lo, hi] {
                    cases.push(Case::new(format!("{}={x}", s.name), Params::new().with(s.name, number(x))));
                }
            }
            for c in s.choices {
                cases.push(Case::new(
                    format!("{}={c}", s.name),
                    Params::new().with(s.name, ParamValue::String(c.to_string())),
                ));
            }
        }
        cases
    }

    /// The labels of the standard cases `specs` calls for that `cases`
    /// lacks (the suites refuse an entry whose cases miss any).
    pub fn missing_standard(specs: &[ParamSpec], cases: &[Case]) -> Vec<String> {
        Case::standard(specs)
            .into_iter()
            .filter(|want| !cases.iter().any(|c| c.params == want.params))
            .map(|c| c.label)
            .collect()
    }
}

/// What an entry asks of its kind's conformance suite.
#[derive(Clone, Debug, PartialEq)]
pub enum Conformance {
    /// Run these cases (none: the suite fails the entry).
    Cases(Vec<Case>),
    /// Not tested, and why (a debug view estimates no radiance).
    Exempt(&'static str),
}

impl Default for Conformance {
    fn default() -> Conformance {
        Conformance::Cases(Vec::new())
    }
}
