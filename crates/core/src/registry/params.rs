//! Parameters: the closed set of value types a scene (or a plugin) can
//! pass to a factory, the specs entries declare, and the checked view a
//! factory reads.

use crate::error::{suggest, Error, ErrorKind, Location, Result};
use crate::math::Rgb;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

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
    Texture {
        texture: String,
    },
    String(String),
}

impl ParamValue {
    /// A value written as text (`--set NAME=VALUE`, bench variants): an
    /// int, a float, `true`/`false`, `r,g,b`, else a string.
    pub fn from_text(v: &str) -> ParamValue {
        if let Ok(i) = v.parse::<i64>() {
            return ParamValue::Int(i);
        }
        if let Ok(x) = v.parse::<f64>() {
            return ParamValue::Float(x);
        }
        match v {
            "true" => return ParamValue::Bool(true),
            "false" => return ParamValue::Bool(false),
            _ => {}
        }
        let parts: Vec<Option<f32>> = v.split(',').map(|t| t.trim().parse().ok()).collect();
        if let [Some(r), Some(g), Some(b)] = parts[..] {
            return ParamValue::Rgb([r, g, b]);
        }
        ParamValue::String(v.to_string())
    }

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

/// One declared parameter of a registry entry. The loader checks values
/// against `range` and `choices`; the viewer shows a slider for a ranged
/// number and a dropdown for a string with choices; the conformance suites
/// run every entry at the ends of each range ([`Case::standard`](super::Case::standard)).
#[derive(Clone, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    /// None: required.
    pub default: Option<ParamValue>,
    pub doc: &'static str,
    /// Inclusive bounds of a number (every channel of an rgb constant;
    /// textures are not checked).
    pub range: Option<(f64, f64)>,
    /// The values a string may take (empty: any).
    pub choices: &'static [&'static str],
}

impl ParamSpec {
    pub fn new(name: &'static str, kind: ParamKind, default: Option<ParamValue>, doc: &'static str) -> ParamSpec {
        ParamSpec { name, kind, default, doc, range: None, choices: &[] }
    }

    /// Values outside `[lo, hi]` are refused.
    pub fn range(mut self, lo: f64, hi: f64) -> ParamSpec {
        self.range = Some((lo, hi));
        self
    }

    /// A string parameter that takes one of `choices`.
    pub fn choices(mut self, choices: &'static [&'static str]) -> ParamSpec {
        self.choices = choices;
        self
    }

    /// What is wrong with `v` beyond its type (out of range, not a
    /// choice), if anything.
    fn value_error(&self, v: &ParamValue) -> Option<String> {
        if let Some((lo, hi)) = self.range {
            // (value, as written): an rgb channel prints as the f32 it is.
            let numbers: Vec<(f64, String)> = match v {
                ParamValue::Int(i) => vec![(*i as f64, i.to_string())],
                ParamValue::Float(x) => vec![(*x, x.to_string())],
                ParamValue::Rgb(c) if self.kind != ParamKind::Vector => {
                    c.iter().map(|&x| (x as f64, x.to_string())).collect()
                }
                _ => Vec::new(),
            };
            if let Some((_, x)) = numbers.iter().find(|(x, _)| !(lo..=hi).contains(x)) {
                return Some(format!("{x} is outside [{lo}, {hi}]"));
            }
        }
        match v {
            ParamValue::String(s) if !self.choices.is_empty() && !self.choices.contains(&s.as_str()) => Some(format!(
                "\"{s}\" is not one of {}{}",
                self.choices.join(", "),
                suggest(s, self.choices.iter().copied())
            )),
            _ => None,
        }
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

    /// Drops `name` (its default applies again).
    pub fn remove(&mut self, name: &str) -> Option<ParamValue> {
        self.locations.0.remove(name);
        self.values.remove(name)
    }

    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    /// Where parameter `name` was written, else where its owner was.
    pub fn location_of(&self, name: &str, owner: &Location) -> Location {
        self.locations.0.get(name).unwrap_or(owner).clone()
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
    /// Validates names, types, ranges and choices; `what` is e.g.
    /// "bxdf 'principled'".
    pub fn check(
        params: &'a Params,
        specs: &'a [ParamSpec],
        what: &str,
        owner: &Location,
    ) -> Result<CheckedParams<'a>> {
        for (name, v) in &params.values {
            let at = params.location_of(name, owner);
            let Some(spec) = specs.iter().find(|s| s.name == name) else {
                let hint = if specs.is_empty() {
                    "; it takes no parameters".to_string()
                } else {
                    match suggest(name, specs.iter().map(|s| s.name)) {
                        s if s.is_empty() => {
                            format!("; expected one of {}", specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", "))
                        }
                        s => s,
                    }
                };
                return Err(Error::new(
                    ErrorKind::UnknownParameter,
                    format!("unknown parameter '{name}' for {what}{hint}"),
                )
                .or_at(at));
            };
            if !spec.kind.accepts(v) {
                let msg =
                    format!("parameter '{name}' of {what} is {} {v}: expected {}", v.type_name(), spec.kind.name());
                return Err(Error::new(ErrorKind::BadValue, msg).or_at(at));
            }
            if let Some(why) = spec.value_error(v) {
                return Err(Error::new(ErrorKind::BadValue, format!("parameter '{name}' of {what}: {why}")).or_at(at));
            }
        }
        if let Some(s) = specs.iter().find(|s| s.default.is_none() && !params.values.contains_key(s.name)) {
            let msg = format!("{what} needs parameter '{}' ({})", s.name, s.kind.name());
            return Err(Error::new(ErrorKind::Missing, msg).or_at(owner.clone()));
        }
        Ok(CheckedParams { params, specs })
    }

    /// Whether the scene gave `name` (false: its default applies).
    pub fn is_given(&self, name: &str) -> bool {
        self.params.get(name).is_some()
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

/// Shorthand for a parameter spec with a default.
pub fn param(name: &'static str, kind: ParamKind, default: ParamValue, doc: &'static str) -> ParamSpec {
    ParamSpec::new(name, kind, Some(default), doc)
}

/// Shorthand for a required parameter spec.
pub fn required(name: &'static str, kind: ParamKind, doc: &'static str) -> ParamSpec {
    ParamSpec::new(name, kind, None, doc)
}
