//! Registries: everything a scene names by a string (a BxDF, a light, a
//! texture, an integrator) is looked up here. A factory receives checked
//! parameters and a kind-specific context and returns the object or an
//! error. Built-ins register through the same path as plugins, and a
//! duplicate name is an error.
//!
//! Each entry declares its parameters ([`ParamSpec`]: name, type, default,
//! range, choices, doc) and its conformance cases ([`Conformance`]). The
//! specs validate a scene's parameters (an unknown name is an error naming
//! the closest valid one, a wrong type or an out-of-range value says what
//! was expected) and make the `caustic plugins` listing and the viewer's
//! widgets; the cases are what the kind's conformance suite runs.
//!
//! This module is generic: it knows no kind of object. The registries of
//! the four kinds are gathered in [`crate::registries`].

mod case;
mod params;

pub use case::{Case, Conformance};
pub use params::{param, required, CheckedParams, Locations, ParamKind, ParamSpec, ParamValue, Params, SpectrumValue};

use crate::error::{suggest, Error, ErrorKind, Location, Result};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A factory: checked parameters and what the build context offers
/// (textures resolved by name) to an object.
pub type Factory<T, Ctx> = Arc<dyn Fn(&CheckedParams, &Ctx) -> Result<T> + Send + Sync>;

pub struct Entry<T, Ctx> {
    pub doc: &'static str,
    pub params: Vec<ParamSpec>,
    pub factory: Factory<T, Ctx>,
    /// Where it came from: "built-in" or a plugin's path.
    pub origin: String,
    /// What the kind's conformance suite runs it at.
    pub conformance: Conformance,
}

impl<T, Ctx> Entry<T, Ctx> {
    pub fn new(
        doc: &'static str,
        params: Vec<ParamSpec>,
        factory: impl Fn(&CheckedParams, &Ctx) -> Result<T> + Send + Sync + 'static,
    ) -> Entry<T, Ctx> {
        Entry {
            doc,
            params,
            factory: Arc::new(factory),
            origin: "built-in".into(),
            conformance: Conformance::default(),
        }
    }

    /// The conformance cases (see [`Case::standard`] for the usual ones).
    pub fn with_cases(mut self, cases: Vec<Case>) -> Entry<T, Ctx> {
        self.conformance = Conformance::Cases(cases);
        self
    }

    /// No conformance run, and why.
    pub fn exempt(mut self, why: &'static str) -> Entry<T, Ctx> {
        self.conformance = Conformance::Exempt(why);
        self
    }
}

/// A built-in entry (its cases still to be declared with `with_cases`).
pub fn builtin<T, Ctx>(
    doc: &'static str,
    params: Vec<ParamSpec>,
    factory: impl Fn(&CheckedParams, &Ctx) -> Result<T> + Send + Sync + 'static,
) -> Entry<T, Ctx> {
    Entry::new(doc, params, factory)
}

/// name -> factory for one kind of object.
pub struct Registry<T, Ctx> {
    kind: &'static str,
    entries: BTreeMap<String, Entry<T, Ctx>>,
}

impl<T, Ctx> Registry<T, Ctx> {
    pub fn new(kind: &'static str) -> Registry<T, Ctx> {
        Registry { kind, entries: BTreeMap::new() }
    }

    pub fn kind(&self) -> &'static str {
        self.kind
    }

    /// Registers `name`; a name registered twice is an error.
    pub fn register(&mut self, name: &str, entry: Entry<T, Ctx>) -> Result<()> {
        if let Some(old) = self.entries.get(name) {
            return Err(self.duplicate(name, &old.origin, &entry.origin));
        }
        self.entries.insert(name.to_string(), entry);
        Ok(())
    }

    fn duplicate(&self, name: &str, old: &str, new: &str) -> Error {
        Error::new(ErrorKind::Duplicate, format!("{} '{name}' is registered twice ({old} and {new})", self.kind))
    }

    pub fn get(&self, name: &str) -> Option<&Entry<T, Ctx>> {
        self.entries.get(name)
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    pub fn entries(&self) -> impl Iterator<Item = (&str, &Entry<T, Ctx>)> {
        self.entries.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// Every entry, mutable (the plugin loader wraps factories).
    pub fn entries_mut(&mut self) -> impl Iterator<Item = (&str, &mut Entry<T, Ctx>)> {
        self.entries.iter_mut().map(|(k, v)| (k.as_str(), v))
    }

    /// Looks `name` up, checks `params` against its specs and calls the
    /// factory. Errors name the closest registered name or parameter and
    /// carry `at` (or the parameter's own location) when the factory's
    /// error has none.
    pub fn create(&self, name: &str, params: &Params, ctx: &Ctx, at: &Location) -> Result<T> {
        let entry = self.entries.get(name).ok_or_else(|| {
            let names: Vec<&str> = self.names().collect();
            let msg = format!(
                "unknown {} '{name}'{}; registered: {}",
                self.kind,
                suggest(name, names.iter().copied()),
                names.join(", ")
            );
            Error::new(ErrorKind::UnknownName, msg).or_at(at.clone())
        })?;
        let what = format!("{} '{name}'", self.kind);
        let checked = CheckedParams::check(params, &entry.params, &what, at)?;
        (entry.factory)(&checked, ctx).map_err(|e| e.or_at(at.clone()))
    }

    /// The duplicate-name error `absorb` would meet, if any.
    pub fn clash(&self, other: &Registry<T, Ctx>, origin: &str) -> Result<()> {
        match other.entries.keys().find_map(|name| self.entries.get(name).map(|old| (name, old))) {
            Some((name, old)) => Err(self.duplicate(name, &old.origin, origin)),
            None => Ok(()),
        }
    }

    /// Moves `other`'s entries in, their origin set to `origin`; the caller
    /// checked `clash`. Returns the names moved.
    pub fn absorb(&mut self, other: Registry<T, Ctx>, origin: &str) -> Vec<String> {
        let mut names = Vec::new();
        for (name, mut entry) in other.entries {
            entry.origin = origin.to_string();
            names.push(name.clone());
            self.entries.insert(name, entry);
        }
        names
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg() -> Registry<f64, ()> {
        let mut r = Registry::new("bxdf");
        let params = vec![
            param("roughness", ParamKind::Float, ParamValue::Float(0.5), "r").range(0.0, 1.0),
            param("base_color", ParamKind::Spectrum, ParamValue::Rgb([0.8; 3]), "c").range(0.0, 1.0),
            param("distribution", ParamKind::String, ParamValue::String("ggx".into()), "d")
                .choices(&["ggx", "beckmann"]),
        ];
        r.register("principled", Entry::new("test", params, |p: &CheckedParams, _: &()| Ok(p.float("roughness"))))
            .unwrap();
        r
    }

    #[test]
    fn defaults_and_typed_getters() {
        let r = reg();
        assert_eq!(r.create("principled", &Params::new(), &(), &Location::default()).unwrap(), 0.5);
        let p = Params::new().with("roughness", ParamValue::Int(1));
        assert_eq!(r.create("principled", &p, &(), &Location::default()).unwrap(), 1.0);
    }

    #[test]
    fn errors_suggest_the_closest_name() {
        let r = reg();
        let mut p = Params::new();
        p.set("roughnes", ParamValue::Float(0.1), Some(Location::new("s.ron", 4, 9)));
        let e = r.create("principled", &p, &(), &Location::new("s.ron", 3, 1)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.ron:4:9: unknown parameter 'roughnes' for bxdf 'principled'; did you mean 'roughness'?"
        );
        assert_eq!(e.kind(), ErrorKind::UnknownParameter);
        let e = r.create("princippled", &Params::new(), &(), &Location::new("s.ron", 3, 1)).unwrap_err();
        assert!(e.to_string().starts_with("s.ron:3:1: unknown bxdf 'princippled'; did you mean 'principled'?"), "{e}");
        assert_eq!(e.kind(), ErrorKind::UnknownName);
        let p = Params::new().with("roughness", ParamValue::String("x".into()));
        let e = r.create("principled", &p, &(), &Location::default()).unwrap_err().to_string();
        assert!(e.contains("is string \"x\": expected float"), "{e}");
    }

    #[test]
    fn ranges_and_choices_are_checked() {
        let r = reg();
        let at = Location::new("s.ron", 2, 5);
        let e = r.create("principled", &Params::new().with("roughness", ParamValue::Float(1.5)), &(), &at).unwrap_err();
        assert_eq!(e.to_string(), "s.ron:2:5: parameter 'roughness' of bxdf 'principled': 1.5 is outside [0, 1]");
        assert_eq!(e.kind(), ErrorKind::BadValue);
        let p = Params::new().with("base_color", ParamValue::Rgb([0.2, 1.2, 0.0]));
        let e = r.create("principled", &p, &(), &at).unwrap_err().to_string();
        assert!(e.ends_with("1.2 is outside [0, 1]"), "{e}");
        let p = Params::new().with("distribution", ParamValue::String("gxx".into()));
        let e = r.create("principled", &p, &(), &at).unwrap_err().to_string();
        assert!(e.ends_with("\"gxx\" is not one of ggx, beckmann; did you mean 'ggx'?"), "{e}");
        // The standard cases: defaults, both ends of each range, each choice.
        let labels: Vec<String> =
            Case::standard(&r.get("principled").unwrap().params).into_iter().map(|c| c.label).collect();
        assert_eq!(
            labels,
            [
                "defaults",
                "roughness=0",
                "roughness=1",
                "base_color=0",
                "base_color=1",
                "distribution=ggx",
                "distribution=beckmann"
            ]
        );
    }

    #[test]
    fn duplicate_names_are_refused() {
        let mut r = reg();
        let mut dup = Entry::new("", vec![], |_: &CheckedParams, _: &()| Ok(0.0));
        dup.origin = "plugin x.so".into();
        let e = r.register("principled", dup).unwrap_err();
        assert!(e.to_string().contains("registered twice (built-in and plugin x.so)"), "{e}");
        assert_eq!(e.kind(), ErrorKind::Duplicate);
    }
}
