//! The integrators a bench run compares, by name: `path` (MIS),
//! `path:mis`, `path:light` and `path:bsdf` (one technique alone). A
//! variant is a name and a constructor from the built scene, so an
//! integrator that is not built in (a plugin's) can be benched through
//! [`Variant::new`] without changing the harness, or by its registry name
//! ([`Variant::parse_list_in`]: `bdpt` once the plugin is loaded).
//!
//! A name may end in `@SAMPLER` to render with that light sampler instead
//! of the scene's (`path@bvh`, `path:light@uniform`). A registered
//! integrator's name may carry parameters after colons,
//! `NAME:KEY=VALUE:KEY=VALUE` (`restir:candidates=8:temporal_cap=0`), the
//! values as `--set` reads them.

use caustic_core::integrator::{Integrator, IntegratorContext, PathIntegrator, Strategy};
use caustic_core::light_sampler::{LightSampler, LightSamplerKind};
use caustic_core::registries::Registries;
use caustic_core::registry::{ParamValue, Params};
use caustic_scene::Scene;
use std::borrow::Cow;
use std::sync::Arc;

type MakeIntegrator = dyn Fn(&Scene) -> Box<dyn Integrator> + Send + Sync;

pub struct Variant {
    pub name: String,
    make: Box<MakeIntegrator>,
    /// Replaces the scene's light sampler.
    pub light_sampler: Option<LightSamplerKind>,
}

impl Variant {
    pub fn new(
        name: impl Into<String>,
        make: impl Fn(&Scene) -> Box<dyn Integrator> + Send + Sync + 'static,
    ) -> Variant {
        Variant { name: name.into(), make: Box::new(make), light_sampler: None }
    }

    /// The scene this variant renders: `scene`, with its light sampler
    /// replaced when the variant names one.
    pub fn scene<'a>(&self, scene: &'a Scene) -> Cow<'a, Scene> {
        match self.light_sampler {
            Some(kind) if kind != scene.light_sampler.kind() => {
                let mut s = scene.clone();
                s.light_sampler = LightSampler::build(kind, &s.lights, &s.sphere);
                Cow::Owned(s)
            }
            _ => Cow::Borrowed(scene),
        }
    }

    /// Splits `name@sampler` into the integrator's name and the light
    /// sampler.
    fn split_light_sampler(name: &str) -> Result<(&str, Option<LightSamplerKind>), String> {
        match name.split_once('@') {
            Some((base, ls)) => Ok((base, Some(ls.parse().map_err(|e| format!("integrator '{name}': {e}"))?))),
            None => Ok((name, None)),
        }
    }

    /// The integrator for `scene` (built once per scene, so it may read the
    /// scene's settings such as `max_depth`).
    pub fn integrator(&self, scene: &Scene) -> Box<dyn Integrator> {
        (self.make)(scene)
    }

    /// A built-in variant by name; an unknown name is an error that lists
    /// the known ones and the closest.
    pub fn parse(full: &str) -> Result<Variant, String> {
        let (name, light_sampler) = Variant::split_light_sampler(full)?;
        let mut v = Variant::parse_integrator(name)?;
        v.name = full.to_string();
        v.light_sampler = light_sampler;
        Ok(v)
    }

    fn parse_integrator(name: &str) -> Result<Variant, String> {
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

    /// An integrator of `registries` by name, `NAME` or
    /// `NAME:KEY=VALUE:...`, at its default parameters but those given and
    /// the scene's `max_depth` (a plugin's: `bdpt`, `restir:candidates=8`).
    pub fn registered(full: &str, registries: &Arc<Registries>) -> Result<Variant, String> {
        let mut parts = full.split(':');
        let name = parts.next().unwrap_or(full).to_string();
        let mut params = Params::new();
        for kv in parts {
            let (k, v) = kv.split_once('=').ok_or_else(|| format!("integrator '{full}': '{kv}' is not KEY=VALUE"))?;
            params = params.with(k.trim(), ParamValue::from_text(v.trim()));
        }
        let make = |r: &Registries, max_depth| {
            let ctx = IntegratorContext { max_depth };
            r.integrators.create(&name, &params, &ctx, &Default::default())
        };
        // Made once here, so that an unknown name, parameter or a failing
        // factory is an error now rather than in the middle of a run.
        make(registries, None).map_err(|e| format!("integrator '{full}': {e}"))?;
        let r = registries.clone();
        Ok(Variant::new(full, move |scene: &Scene| {
            let ctx = IntegratorContext { max_depth: Some(scene.max_depth) };
            match r.integrators.create(&name, &params, &ctx, &Default::default()) {
                Ok(i) => i,
                // It was made above with the same parameters; only the
                // context's max_depth differs.
                Err(e) => panic!("integrator '{name}' could be made once and not again: {e}"),
            }
        }))
    }

    /// A comma-separated list, e.g. "path,path:light,path:bsdf".
    pub fn parse_list(list: &str) -> Result<Vec<Variant>, String> {
        Variant::parse_list_in(list, None)
    }

    /// Like [`Variant::parse_list`], with names that are not built-in
    /// variants looked up in `registries` ([`Variant::registered`]).
    pub fn parse_list_in(list: &str, registries: Option<&Arc<Registries>>) -> Result<Vec<Variant>, String> {
        let one = |full: &str| {
            let (name, light_sampler) = Variant::split_light_sampler(full)?;
            // Parameters (`NAME:KEY=VALUE`) go through the registry, built-ins
            // too (`path:rr_depth=1`).
            let base = name.split(':').next().unwrap_or(name);
            let mut v = match (registries, name.contains('=')) {
                (Some(r), true) if r.integrators.get(base).is_some() => Variant::registered(name, r),
                (Some(r), false) if Variant::parse_integrator(name).is_err() && r.integrators.get(base).is_some() => {
                    Variant::registered(name, r)
                }
                _ => Variant::parse_integrator(name),
            }?;
            v.name = full.to_string();
            v.light_sampler = light_sampler;
            Ok::<Variant, String>(v)
        };
        let v: Vec<Variant> =
            list.split(',').map(str::trim).filter(|s| !s.is_empty()).map(one).collect::<Result<_, _>>()?;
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
        let v = Variant::parse_list("path@bvh,path:light@uniform,path").unwrap();
        assert_eq!(v[0].light_sampler, Some(LightSamplerKind::Bvh));
        assert_eq!(v[1].light_sampler, Some(LightSamplerKind::Uniform));
        assert_eq!(v[2].light_sampler, None);
        let e = Variant::parse("path@bvv").err().unwrap();
        assert!(e.contains("did you mean 'bvh'"), "{e}");
    }

    #[test]
    fn registered_integrators_take_parameters_after_colons() {
        let r = Arc::new(Registries::with_builtins());
        let v = Variant::parse_list_in("path,path:rr_depth=1:strategy=light@power,direct", Some(&r)).unwrap();
        assert_eq!(
            v.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            ["path", "path:rr_depth=1:strategy=light@power", "direct"]
        );
        assert_eq!(v[1].light_sampler, Some(LightSamplerKind::Power));
        let e = Variant::parse_list_in("path:rr_dpeth=2", Some(&r)).err().unwrap();
        assert!(e.contains("rr_dpeth") && e.contains("rr_depth"), "{e}");
        let e = Variant::parse_list_in("direct:max_depth=2", Some(&r)).err().unwrap();
        assert!(e.contains("takes no parameters"), "{e}");
        let e = Variant::parse_list_in("path:rr_depth=1:light", Some(&r)).err().unwrap();
        assert!(e.contains("not KEY=VALUE"), "{e}");
    }
}
