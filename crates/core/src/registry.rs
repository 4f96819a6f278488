//! Registries: everything a scene names by a string (a BxDF, a light, a
//! texture, an integrator) is looked up here. A factory receives `Params`
//! (name -> value) and returns the object or an error. Built-ins register
//! through the same path as plugins, and a duplicate name is an error.
//!
//! Each entry declares its parameters (`ParamSpec`: name, type, default,
//! doc). The same specs validate a scene's parameters (an unknown name is an
//! error naming the closest valid one, a wrong type says which type was
//! expected) and produce the `caustic plugins` listing and the viewer's
//! widgets.

use crate::error::{suggest, Error, Location, Result};
use crate::math::Rgb;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

/// A parameter value: a closed set of types (nothing crosses the plugin
/// boundary as `Any`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Rgb([f32; 3]),
    /// A reference to a named texture: `(texture: "wood")` in RON,
    /// `<ref name=.. id=..>` in XML.
    Texture { texture: String },
    String(String),
}

impl ParamValue {
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "bool",
            ParamValue::Int(_) => "int",
            ParamValue::Float(_) => "float",
            ParamValue::Rgb(_) => "rgb",
            ParamValue::Texture { .. } => "texture",
            ParamValue::String(_) => "string",
        }
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Float(x) => write!(f, "{x}"),
            ParamValue::Rgb(c) => write!(f, "({}, {}, {})", c[0], c[1], c[2]),
            ParamValue::Texture { texture } => write!(f, "texture '{texture}'"),
            ParamValue::String(s) => write!(f, "\"{s}\""),
        }
    }
}

/// The type a parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    Bool,
    Int,
    Float,
    Rgb,
    /// A point or direction (x, y, z), written like an rgb triple.
    Vector,
    /// An rgb constant (or a float, as grey) or a texture reference.
    Spectrum,
    /// A float constant or a texture reference (its first channel).
    FloatTexture,
    String,
}

impl ParamKind {
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Bool => "bool",
            ParamKind::Int => "int",
            ParamKind::Float => "float",
            ParamKind::Rgb => "rgb",
            ParamKind::Vector => "vector",
            ParamKind::Spectrum => "rgb or texture",
            ParamKind::FloatTexture => "float or texture",
            ParamKind::String => "string",
        }
    }

    fn accepts(self, v: &ParamValue) -> bool {
        use ParamValue as V;
        matches!(
            (self, v),
            (ParamKind::Bool, V::Bool(_))
                | (ParamKind::Int, V::Int(_))
                | (ParamKind::Float, V::Float(_) | V::Int(_))
                | (ParamKind::Rgb, V::Rgb(_) | V::Float(_) | V::Int(_))
                | (ParamKind::Vector, V::Rgb(_))
                | (ParamKind::Spectrum, V::Rgb(_) | V::Float(_) | V::Int(_) | V::Texture { .. })
                | (ParamKind::FloatTexture, V::Float(_) | V::Int(_) | V::Texture { .. })
                | (ParamKind::String, V::String(_))
        )
    }
}

/// One declared parameter of a registry entry.
#[derive(Clone, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    /// None: required.
    pub default: Option<ParamValue>,
    pub doc: &'static str,
}

impl ParamSpec {
    pub fn new(name: &'static str, kind: ParamKind, default: Option<ParamValue>, doc: &'static str) -> ParamSpec {
        ParamSpec { name, kind, default, doc }
    }
}

/// Parameters as a scene gives them, with where each was written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Params {
    pub values: BTreeMap<String, ParamValue>,
    /// Where each parameter was written (ignored by `==`).
    #[serde(skip)]
    pub locations: Locations,
}

#[derive(Clone, Debug, Default)]
pub struct Locations(pub BTreeMap<String, Location>);

impl PartialEq for Locations {
    fn eq(&self, _: &Locations) -> bool {
        true
    }
}

impl Params {
    pub fn new() -> Params {
        Params::default()
    }

    pub fn with(mut self, name: &str, v: ParamValue) -> Params {
        self.values.insert(name.to_string(), v);
        self
    }

    pub fn set(&mut self, name: &str, v: ParamValue, loc: Option<Location>) {
        self.values.insert(name.to_string(), v);
        if let Some(l) = loc {
            self.locations.0.insert(name.to_string(), l);
        }
    }

    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    fn loc_prefix(&self, name: &str, owner: &Location) -> String {
        let l = self.locations.0.get(name).unwrap_or(owner);
        if l.file.as_os_str().is_empty() {
            String::new()
        } else {
            format!("{l}: ")
        }
    }
}

/// Parameters checked against an entry's specs, with typed getters that
/// fall back to the declared defaults. A factory can only read declared
/// parameters, so every parameter a scene gives was either declared (and
/// read) or rejected up front: nothing is silently ignored.
pub struct CheckedParams<'a> {
    params: &'a Params,
    specs: &'a [ParamSpec],
}

impl<'a> CheckedParams<'a> {
    /// Validates names and types; `what` is e.g. "bxdf 'principled'".
    pub fn check(params: &'a Params, specs: &'a [ParamSpec], what: &str, owner: &Location) -> Result<CheckedParams<'a>> {
        for (name, v) in &params.values {
            let loc = params.loc_prefix(name, owner);
            match specs.iter().find(|s| s.name == name) {
                None => {
                    return Err(Error::Invalid(format!(
                        "{loc}unknown parameter '{name}' for {what}{}",
                        if specs.is_empty() {
                            "; it takes no parameters".to_string()
                        } else {
                            let s = suggest(name, specs.iter().map(|s| s.name));
                            if s.is_empty() {
                                format!("; expected one of {}", specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", "))
                            } else {
                                s
                            }
                        }
                    )))
                }
                Some(spec) if !spec.kind.accepts(v) => {
                    return Err(Error::Invalid(format!(
                        "{loc}parameter '{name}' of {what} is {} {v}: expected {}",
                        v.type_name(),
                        spec.kind.name()
                    )))
                }
                Some(_) => {}
            }
        }
        for s in specs.iter().filter(|s| s.default.is_none()) {
            if !params.values.contains_key(s.name) {
                return Err(Error::Invalid(format!(
                    "{}{what} needs parameter '{}' ({})",
                    params.loc_prefix("", owner),
                    s.name,
                    s.kind.name()
                )));
            }
        }
        Ok(CheckedParams { params, specs })
    }

    fn value(&self, name: &str) -> &ParamValue {
        match self.params.get(name) {
            Some(v) => v,
            None => self
                .specs
                .iter()
                .find(|s| s.name == name)
                .and_then(|s| s.default.as_ref())
                .unwrap_or_else(|| panic!("factory reads undeclared parameter '{name}' (a bug in its spec list)")),
        }
    }

    pub fn float(&self, name: &str) -> f64 {
        match self.value(name) {
            ParamValue::Float(x) => *x,
            ParamValue::Int(i) => *i as f64,
            _ => unreachable!("checked"),
        }
    }

    pub fn int(&self, name: &str) -> i64 {
        match self.value(name) {
            ParamValue::Int(i) => *i,
            _ => unreachable!("checked"),
        }
    }

    pub fn bool(&self, name: &str) -> bool {
        match self.value(name) {
            ParamValue::Bool(b) => *b,
            _ => unreachable!("checked"),
        }
    }

    pub fn string(&self, name: &str) -> &str {
        match self.value(name) {
            ParamValue::String(s) => s,
            _ => unreachable!("checked"),
        }
    }

    pub fn rgb(&self, name: &str) -> Rgb {
        match self.value(name) {
            ParamValue::Rgb(c) => Rgb(*c),
            ParamValue::Float(x) => Rgb::splat(*x as f32),
            ParamValue::Int(i) => Rgb::splat(*i as f32),
            _ => unreachable!("checked"),
        }
    }

    pub fn vector(&self, name: &str) -> glam::Vec3 {
        match self.value(name) {
            ParamValue::Rgb(c) => glam::Vec3::from(*c),
            _ => unreachable!("checked"),
        }
    }

    /// A constant rgb, or the name of a texture.
    pub fn spectrum(&self, name: &str) -> SpectrumValue {
        match self.value(name) {
            ParamValue::Texture { texture } => SpectrumValue::Texture(texture.clone()),
            _ => SpectrumValue::Const(self.rgb(name)),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    Const(Rgb),
    Texture(String),
}

/// A factory: checked parameters and what the build context offers
/// (textures resolved by name) to an object.
pub type Factory<T, Ctx> = Arc<dyn Fn(&CheckedParams, &Ctx) -> Result<T> + Send + Sync>;

pub struct Entry<T, Ctx> {
    pub doc: &'static str,
    pub params: Vec<ParamSpec>,
    pub factory: Factory<T, Ctx>,
    /// Where it came from: "built-in" or a plugin's path.
    pub origin: String,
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
            return Err(Error::Invalid(format!(
                "{} '{name}' is registered twice ({} and {})",
                self.kind, old.origin, entry.origin
            )));
        }
        self.entries.insert(name.to_string(), entry);
        Ok(())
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

    /// Looks `name` up, checks `params` against its specs and calls the
    /// factory. Errors name the closest registered name or parameter.
    pub fn create(&self, name: &str, params: &Params, ctx: &Ctx, at: &Location) -> Result<T> {
        let entry = self.entries.get(name).ok_or_else(|| {
            let names: Vec<&str> = self.names().collect();
            let loc = if at.file.as_os_str().is_empty() { String::new() } else { format!("{at}: ") };
            Error::Invalid(format!(
                "{loc}unknown {} '{name}'{}; registered: {}",
                self.kind,
                suggest(name, names.iter().copied()),
                names.join(", ")
            ))
        })?;
        let what = format!("{} '{name}'", self.kind);
        let checked = CheckedParams::check(params, &entry.params, &what, at)?;
        (entry.factory)(&checked, ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg() -> Registry<f64, ()> {
        let mut r = Registry::new("bxdf");
        r.register(
            "principled",
            Entry {
                doc: "test",
                params: vec![
                    ParamSpec::new("roughness", ParamKind::Float, Some(ParamValue::Float(0.5)), "r"),
                    ParamSpec::new("base_color", ParamKind::Spectrum, Some(ParamValue::Rgb([0.8; 3])), "c"),
                ],
                factory: Arc::new(|p: &CheckedParams, _: &()| Ok(p.float("roughness"))),
                origin: "built-in".into(),
            },
        )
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
        let e = r.create("principled", &p, &(), &Location::new("s.ron", 3, 1)).unwrap_err().to_string();
        assert_eq!(e, "s.ron:4:9: unknown parameter 'roughnes' for bxdf 'principled'; did you mean 'roughness'?");
        let e = r.create("princippled", &Params::new(), &(), &Location::new("s.ron", 3, 1)).unwrap_err().to_string();
        assert!(e.starts_with("s.ron:3:1: unknown bxdf 'princippled'; did you mean 'principled'?"), "{e}");
        let p = Params::new().with("roughness", ParamValue::String("x".into()));
        let e = r.create("principled", &p, &(), &Location::default()).unwrap_err().to_string();
        assert!(e.contains("is string \"x\": expected float"), "{e}");
    }

    #[test]
    fn duplicate_names_are_refused() {
        let mut r = reg();
        let dup = Entry { doc: "", params: vec![], factory: Arc::new(|_: &CheckedParams, _: &()| Ok(0.0)), origin: "plugin x.so".into() };
        let e = r.register("principled", dup).unwrap_err().to_string();
        assert!(e.contains("registered twice (built-in and plugin x.so)"), "{e}");
    }
}

/// What material and light factories get from the scene being built:
/// the scene's textures by name.
#[derive(Clone, Default)]
pub struct BuildContext {
    pub textures: BTreeMap<String, crate::texture::TexParam>,
}

impl BuildContext {
    /// A spectrum parameter as a `TexParam`: a constant, or a texture the
    /// scene defines (an unknown texture name is an error with a
    /// suggestion).
    pub fn tex_param(&self, p: &CheckedParams, name: &str) -> Result<crate::texture::TexParam> {
        match p.spectrum(name) {
            SpectrumValue::Const(c) => Ok(crate::texture::TexParam::Const(c)),
            SpectrumValue::Texture(t) => self.textures.get(&t).cloned().ok_or_else(|| {
                Error::Invalid(format!(
                    "parameter '{name}' names texture '{t}', which the scene does not define{}",
                    suggest(&t, self.textures.keys().map(String::as_str))
                ))
            }),
        }
    }
}

/// Context of texture factories: where relative file names are resolved,
/// and the scene layer's image cache (it loads each file once).
pub struct TextureContext {
    pub base_dir: std::path::PathBuf,
    pub images: Arc<dyn crate::texture::ImageLoader>,
}

pub type BxdfRegistry = Registry<crate::bxdf::Material, BuildContext>;
pub type TextureRegistry = Registry<crate::texture::TexParam, TextureContext>;
pub type LightRegistry = Registry<crate::light::Light, BuildContext>;
pub type IntegratorRegistry = Registry<Box<dyn crate::integrator::Integrator>, IntegratorContext>;

/// Settings an integrator factory may default to (the scene's render
/// settings; a parameter given explicitly wins).
#[derive(Clone, Debug, Default)]
pub struct IntegratorContext {
    pub max_depth: Option<u32>,
}

/// One registry per kind of named object.
pub struct Registries {
    pub bxdfs: BxdfRegistry,
    pub textures: TextureRegistry,
    pub lights: LightRegistry,
    pub integrators: IntegratorRegistry,
}

impl Registries {
    pub fn empty() -> Registries {
        Registries {
            bxdfs: Registry::new("bxdf"),
            textures: Registry::new("texture"),
            lights: Registry::new("light"),
            integrators: Registry::new("integrator"),
        }
    }

    /// The built-ins, registered through the same path as plugins.
    pub fn with_builtins() -> Registries {
        let mut r = Registries::empty();
        r.add_builtins().expect("built-in names are unique");
        r
    }

    fn add_builtins(&mut self) -> Result<()> {
        crate::bxdf::register_builtins(&mut self.bxdfs)?;
        crate::texture::register_builtins(&mut self.textures)?;
        crate::light::register_builtins(&mut self.lights)?;
        crate::integrator::register_builtins(&mut self.integrators)?;
        Ok(())
    }
}

/// Shorthand for a parameter spec with a default.
pub fn param(name: &'static str, kind: ParamKind, default: ParamValue, doc: &'static str) -> ParamSpec {
    ParamSpec::new(name, kind, Some(default), doc)
}

/// Shorthand for a required parameter spec.
pub fn required(name: &'static str, kind: ParamKind, doc: &'static str) -> ParamSpec {
    ParamSpec::new(name, kind, None, doc)
}

/// A built-in entry.
pub fn builtin<T, Ctx>(
    doc: &'static str,
    params: Vec<ParamSpec>,
    factory: impl Fn(&CheckedParams, &Ctx) -> Result<T> + Send + Sync + 'static,
) -> Entry<T, Ctx> {
    Entry { doc, params, factory: Arc::new(factory), origin: "built-in".into() }
}

// ---------------------------------------------------------------------------
// Merging registries (plugins build into empty registries, then merge)

impl<T, Ctx> Registry<T, Ctx> {
    /// Every entry, mutable (the plugin loader wraps factories).
    pub fn entries_mut(&mut self) -> impl Iterator<Item = (&str, &mut Entry<T, Ctx>)> {
        self.entries.iter_mut().map(|(k, v)| (k.as_str(), v))
    }

    /// The duplicate-name error `absorb` would meet, if any.
    fn clash(&self, other: &Registry<T, Ctx>, origin: &str) -> Result<()> {
        match other.entries.keys().find_map(|name| self.entries.get(name).map(|old| (name, old))) {
            Some((name, old)) => Err(Error::Invalid(format!(
                "{} '{name}' is registered twice ({} and {origin})",
                self.kind, old.origin
            ))),
            None => Ok(()),
        }
    }

    /// Moves `other`'s entries in, their origin set to `origin`; the caller
    /// checked `clash`. Returns the names moved.
    fn absorb(&mut self, other: Registry<T, Ctx>, origin: &str) -> Vec<String> {
        let mut names = Vec::new();
        for (name, mut entry) in other.entries {
            entry.origin = origin.to_string();
            names.push(name.clone());
            self.entries.insert(name, entry);
        }
        names
    }
}

impl Registries {
    /// Adds every entry of `other` (a plugin's), with `origin`, all or
    /// nothing: a name registered on both sides is an error and nothing is
    /// added. Returns `(kind, name)` of what was added.
    pub fn merge(&mut self, other: Registries, origin: &str) -> Result<Vec<(&'static str, String)>> {
        // Destructured so that a new kind of registry cannot be forgotten.
        let Registries { bxdfs, textures, lights, integrators } = other;
        self.bxdfs.clash(&bxdfs, origin)?;
        self.textures.clash(&textures, origin)?;
        self.lights.clash(&lights, origin)?;
        self.integrators.clash(&integrators, origin)?;
        let mut added = Vec::new();
        let mut note = |kind: &'static str, names: Vec<String>| added.extend(names.into_iter().map(|n| (kind, n)));
        note(self.bxdfs.kind(), self.bxdfs.absorb(bxdfs, origin));
        note(self.textures.kind(), self.textures.absorb(textures, origin));
        note(self.lights.kind(), self.lights.absorb(lights, origin));
        note(self.integrators.kind(), self.integrators.absorb(integrators, origin));
        Ok(added)
    }
}
