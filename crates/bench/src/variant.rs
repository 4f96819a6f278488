//! The integrators a bench run compares, by name: `path` (MIS),
//! `path:mis`, `path:light` and `path:bsdf` (one technique alone). A
//! variant is a name and a constructor from the built scene, so an
//! integrator that is not built in (a plugin's) can be benched through
//! [`Variant::new`] without changing the harness.

use caustic_core::integrator::{Integrator, PathIntegrator, Strategy};
use caustic_scene::Scene;

type MakeIntegrator = dyn Fn(&Scene) -> Box<dyn Integrator> + Send + Sync;

pub struct Variant {
    pub name: String,
    make: Box<MakeIntegrator>,
}

impl Variant {
    pub fn new(
        name: impl Into<String>,
        make: impl Fn(&Scene) -> Box<dyn Integrator> + Send + Sync + 'static,
    ) -> Variant {
        Variant { name: name.into(), make: Box::new(make) }
    }

    /// The integrator for `scene` (built once per scene, so it may read the
    /// scene's settings such as `max_depth`).
    pub fn integrator(&self, scene: &Scene) -> Box<dyn Integrator> {
        (self.make)(scene)
    }

    /// A built-in variant by name; an unknown name is an error that lists
    /// the known ones and the closest.
    pub fn parse(name: &str) -> Result<Variant, String> {
        let (base, option) = name.split_once(':').unwrap_or((name, "mis"));
        match base {
            "path" => {
                let strategy: Strategy = option.parse().map_err(|e| format!("integrator '{name}': {e}"))?;
                Ok(Variant::new(name, move |scene: &Scene| {
                    Box::new(PathIntegrator { max_depth: scene.max_depth, strategy, ..Default::default() })
                        as Box<dyn Integrator>
                }))
            }
            o => Err(format!(
                "unknown integrator '{o}': expected one of {}{}",
                BUILT_IN.join(", "),
                caustic_core::error::suggest(o, BUILT_IN.iter().map(|s| s.split(':').next().unwrap_or(s)))
            )),
        }
    }

    /// A comma-separated list, e.g. "path,path:light,path:bsdf".
    pub fn parse_list(list: &str) -> Result<Vec<Variant>, String> {
        let v: Vec<Variant> =
            list.split(',').map(str::trim).filter(|s| !s.is_empty()).map(Variant::parse).collect::<Result<_, _>>()?;
        if v.is_empty() {
            return Err("no integrator given".into());
        }
        for (i, a) in v.iter().enumerate() {
            if v[..i].iter().any(|b| b.name == a.name) {
                return Err(format!("integrator '{}' is listed twice", a.name));
            }
        }
        Ok(v)
    }
}

/// The names [`Variant::parse`] knows.
pub const BUILT_IN: [&str; 4] = ["path", "path:mis", "path:light", "path:bsdf"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_typos_are_reported() {
        let v = Variant::parse_list("path, path:light,path:bsdf").unwrap();
        assert_eq!(v.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["path", "path:light", "path:bsdf"]);
        let e = Variant::parse("paht").err().unwrap();
        assert!(e.contains("did you mean 'path'"), "{e}");
        let e = Variant::parse("path:lihgt").err().unwrap();
        assert!(e.contains("did you mean 'light'"), "{e}");
        assert!(Variant::parse_list("path,path").is_err());
        assert!(Variant::parse_list(" , ").is_err());
    }
}
