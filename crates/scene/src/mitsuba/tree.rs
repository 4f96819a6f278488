//! Mitsuba XML to a tree of plugin objects: the dialect by the root's
//! `version`, `<default>` and `$name` substitution (with `-D` overrides),
//! `<include>`, `id`/`<ref>`, property tags (colours and spectra already
//! projected to linear RGB, transforms composed). Property names are in
//! Mitsuba 3's snake_case whatever the dialect (`intIOR` is `int_ior`).

use super::Dialect;
use caustic_core::error::{suggest, Error, ErrorKind, Location, Result};
use caustic_core::math::spectrum::{blackbody_to_rgb, spectrum_to_rgb, SpectrumToRgb};
use caustic_core::texture::srgb_to_linear;
use glam::{Mat4, Vec3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// The tags that make a plugin object.
pub const PLUGIN_TAGS: [&str; 12] = [
    "bsdf",
    "texture",
    "shape",
    "emitter",
    "sensor",
    "film",
    "sampler",
    "integrator",
    "rfilter",
    "medium",
    "phase",
    "volume",
];

const PROPERTY_TAGS: [&str; 11] =
    ["float", "integer", "boolean", "string", "rgb", "srgb", "spectrum", "blackbody", "vector", "point", "transform"];

#[derive(Clone, Debug)]
pub enum Value {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
    Rgb([f32; 3]),
    Vector([f32; 3]),
    Transform(Mat4),
}

impl Value {
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Float(_) => "float",
            Value::Int(_) => "integer",
            Value::Bool(_) => "boolean",
            Value::Str(_) => "string",
            Value::Rgb(_) => "colour",
            Value::Vector(_) => "vector",
            Value::Transform(_) => "transform",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Prop {
    pub name: String,
    pub value: Value,
    pub loc: Location,
}

/// One plugin object: `<bsdf type="diffuse" id=..>` and what it holds.
#[derive(Debug)]
pub struct Obj {
    pub tag: String,
    pub kind: String,
    pub id: Option<String>,
    pub loc: Location,
    pub props: Vec<Prop>,
    /// Nested objects and resolved references, with the `name` they were
    /// given (a texture's parameter, Mitsuba 3's `<ref name=..>`).
    pub children: Vec<(Option<String>, Rc<Obj>)>,
}

/// What a file and its includes hold.
pub struct Tree {
    pub dialect: Dialect,
    pub objects: Vec<Rc<Obj>>,
    /// Included files, for watching.
    pub includes: Vec<PathBuf>,
}

/// Mitsuba 0.5's camelCase names in Mitsuba 3's snake_case: `intIOR` ->
/// `int_ior`, `toWorld` -> `to_world`; snake_case names are unchanged.
pub fn snake_case(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut s = String::with_capacity(name.len() + 4);
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() {
            let prev_lower = i > 0 && (chars[i - 1].is_ascii_lowercase() || chars[i - 1].is_ascii_digit());
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_ascii_lowercase());
            let prev_upper = i > 0 && chars[i - 1].is_ascii_uppercase();
            if i > 0 && (prev_lower || (prev_upper && next_lower)) {
                s.push('_');
            }
            s.push(c.to_ascii_lowercase());
        } else {
            s.push(c);
        }
    }
    s
}

/// Whether `text` is a Mitsuba scene: its root element is `<scene version=..>`.
pub fn is_mitsuba(text: &str) -> bool {
    let t = text.trim_start_matches('\u{feff}');
    let mut rest = t;
    // Skip the declaration and comments before the root.
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("<?") {
            rest = r.split_once("?>").map_or("", |x| x.1);
        } else if let Some(r) = rest.strip_prefix("<!--") {
            rest = r.split_once("-->").map_or("", |x| x.1);
        } else {
            break;
        }
    }
    rest.starts_with("<scene") && rest.split_once('>').is_some_and(|(head, _)| head.contains("version"))
}

pub struct Parser<'d> {
    defines: HashMap<String, String>,
    /// Names given on the command line (they win over `<default>`).
    cli: &'d [(String, String)],
    ids: HashMap<String, Rc<Obj>>,
    includes: Vec<PathBuf>,
    stack: Vec<PathBuf>,
    dialect: Option<Dialect>,
}

struct File<'a, 'i> {
    doc: &'a Document<'i>,
    path: &'a Path,
}

impl File<'_, '_> {
    fn loc(&self, n: Node) -> Location {
        let p = self.doc.text_pos_at(n.range().start);
        Location::new(self.path, p.row, p.col)
    }
    fn attr_loc(&self, n: Node, a: &str) -> Location {
        match n.attribute_node(a) {
            Some(at) => {
                let p = self.doc.text_pos_at(at.range_value().start);
                Location::new(self.path, p.row, p.col)
            }
            None => self.loc(n),
        }
    }
    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::at(self.loc(n), msg)
    }
    fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }
}

impl<'d> Parser<'d> {
    pub fn new(cli: &'d [(String, String)]) -> Parser<'d> {
        let defines = cli.iter().cloned().collect();
        Parser { defines, cli, ids: HashMap::new(), includes: Vec::new(), stack: Vec::new(), dialect: None }
    }

    pub fn parse_file(mut self, path: &Path) -> Result<Tree> {
        let objects = self.file(path)?;
        Ok(Tree { dialect: self.dialect.unwrap_or(Dialect::V3), objects, includes: self.includes })
    }

    fn file(&mut self, path: &Path) -> Result<Vec<Rc<Obj>>> {
        let text = crate::limits::read_text(path, "a scene file")?;
        let canon = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if let Some(i) = self.stack.iter().position(|p| *p == canon) {
            let cycle: Vec<String> = self.stack[i..].iter().chain([&canon]).map(|p| p.display().to_string()).collect();
            return Err(Error::at(Location::file(path), format!("include cycle: {}", cycle.join(" -> "))));
        }
        crate::limits::check_xml_nesting(&text, path)?;
        let doc = Document::parse(text.trim_start_matches('\u{feff}')).map_err(|e| {
            let p = e.pos();
            Error::at(Location::new(path, p.row, p.col), format!("malformed XML: {e}"))
        })?;
        let f = File { doc: &doc, path };
        let root = doc.root_element();
        if root.tag_name().name() != "scene" {
            return Err(f.err(root, format!("a Mitsuba file's root is <scene>, not <{}>", root.tag_name().name())));
        }
        let version = root.attribute("version").ok_or_else(|| f.err(root, "<scene> without a version"))?;
        let dialect = match version.split('.').next().and_then(|m| m.trim().parse::<u32>().ok()) {
            Some(0) => Dialect::V05,
            Some(2) | Some(3) => Dialect::V3,
            _ => {
                return Err(Error::at(
                    f.attr_loc(root, "version"),
                    format!("unsupported Mitsuba scene version \"{version}\": caustic reads 0.4-0.6 and 2.x-3.x"),
                ))
            }
        };
        // The top file decides; included files of either dialect are read
        // by their own version.
        self.dialect.get_or_insert(dialect);
        self.stack.push(canon);
        let mut out = Vec::new();
        for el in root.children().filter(|n| n.is_element()) {
            let tag = el.tag_name().name();
            match tag {
                "default" => {
                    let name = self.attr(&f, el, "name")?;
                    let value = self.attr(&f, el, "value")?;
                    if !self.cli.iter().any(|(n, _)| *n == name) {
                        self.defines.entry(name).or_insert(value);
                    }
                }
                "include" => {
                    let file = self.attr(&f, el, "filename")?;
                    let p = f.dir().join(&file);
                    if !p.is_file() {
                        return Err(Error::new(ErrorKind::Io, format!("cannot include {}: no such file", p.display()))
                            .or_at(f.attr_loc(el, "filename")));
                    }
                    self.includes.push(p.clone());
                    out.extend(self.file(&p)?);
                }
                t if PLUGIN_TAGS.contains(&t) => {
                    let o = self.object(&f, el, dialect, false)?;
                    out.push(o);
                }
                "ref" => return Err(f.err(el, "a <ref> at the top level refers to nothing: put it inside a plugin")),
                _ => {
                    let all: Vec<&str> = PLUGIN_TAGS.iter().copied().chain(["default", "include"]).collect();
                    return Err(f.err(
                        el,
                        format!(
                            "unexpected <{tag}> in <scene>: expected one of {}{}",
                            all.join(", "),
                            suggest(tag, all.iter().copied())
                        ),
                    ));
                }
            }
        }
        self.stack.pop();
        Ok(out)
    }

    /// An attribute with `$name` substituted.
    fn attr(&self, f: &File, el: Node, name: &str) -> Result<String> {
        let raw = el
            .attribute(name)
            .ok_or_else(|| f.err(el, format!("<{}> needs a {name}=\"...\" attribute", el.tag_name().name())))?;
        self.subst(raw, &f.attr_loc(el, name))
    }

    fn opt_attr(&self, f: &File, el: Node, name: &str) -> Result<Option<String>> {
        el.attribute(name).map(|raw| self.subst(raw, &f.attr_loc(el, name))).transpose()
    }

    fn subst(&self, raw: &str, loc: &Location) -> Result<String> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::with_capacity(raw.len());
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let end = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
            let name = &after[..end];
            match self.defines.get(name) {
                Some(v) if !name.is_empty() => out.push_str(v),
                _ => {
                    let known: Vec<&str> = self.defines.keys().map(String::as_str).collect();
                    return Err(Error::at(
                        loc.clone(),
                        format!(
                            "${name} is not defined: give it with <default name=\"{name}\" value=..> or -D {name}=..{}",
                            suggest(name, known.iter().copied())
                        ),
                    ));
                }
            }
            rest = &after[end..];
        }
        out.push_str(rest);
        Ok(out)
    }

    fn object(&mut self, f: &File, el: Node, dialect: Dialect, in_emitter: bool) -> Result<Rc<Obj>> {
        let tag = el.tag_name().name().to_string();
        let kind = match self.opt_attr(f, el, "type")? {
            Some(k) => k,
            None => return Err(f.err(el, format!("<{tag}> needs a type=\"...\" attribute"))),
        };
        let id = self.opt_attr(f, el, "id")?;
        let emitter = in_emitter || tag == "emitter";
        let mut o = Obj { tag, kind, id: id.clone(), loc: f.loc(el), props: Vec::new(), children: Vec::new() };
        for c in el.children().filter(|n| n.is_element()) {
            let ctag = c.tag_name().name();
            if PLUGIN_TAGS.contains(&ctag) {
                let name = self.opt_attr(f, c, "name")?.map(|n| snake_case(&n));
                let child = self.object(f, c, dialect, emitter)?;
                o.children.push((name, child));
            } else if ctag == "ref" {
                let rid = self.attr(f, c, "id")?;
                let target = self.ids.get(&rid).cloned().ok_or_else(|| {
                    let known: Vec<&str> = self.ids.keys().map(String::as_str).collect();
                    Error::new(
                        ErrorKind::UnknownName,
                        format!(
                            "<ref id=\"{rid}\"> names no object declared before it{}",
                            suggest(&rid, known.iter().copied())
                        ),
                    )
                    .or_at(f.attr_loc(c, "id"))
                })?;
                let name = self.opt_attr(f, c, "name")?.map(|n| snake_case(&n));
                o.children.push((name, target));
            } else if PROPERTY_TAGS.contains(&ctag) {
                let name = snake_case(&self.attr(f, c, "name")?);
                let value = self.property(f, c, dialect, emitter)?;
                o.props.push(Prop { name, value, loc: f.loc(c) });
            } else {
                let all: Vec<&str> = PLUGIN_TAGS.iter().chain(PROPERTY_TAGS.iter()).copied().chain(["ref"]).collect();
                return Err(f.err(
                    c,
                    format!(
                        "unexpected <{ctag}> in <{}>: expected a property or a nested plugin{}",
                        o.tag,
                        suggest(ctag, all.iter().copied())
                    ),
                ));
            }
        }
        let o = Rc::new(o);
        if let Some(id) = id {
            self.ids.insert(id, o.clone());
        }
        Ok(o)
    }

    fn numbers(&self, f: &File, el: Node, attr: &str) -> Result<Vec<f64>> {
        let text = self.attr(f, el, attr)?;
        let loc = f.attr_loc(el, attr);
        text.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>().map_err(|_| Error::at(loc.clone(), format!("'{t}' is not a number (in \"{text}\")")))
            })
            .collect()
    }

    fn number(&self, f: &File, el: Node, attr: &str) -> Result<f64> {
        match self.numbers(f, el, attr)?.as_slice() {
            [x] => Ok(*x),
            _ => Err(Error::at(f.attr_loc(el, attr), format!("{attr}=\"..\" must be one number"))),
        }
    }

    /// x, y, z attributes (missing ones `default`) or Mitsuba 3's value="x, y, z".
    fn xyz(&self, f: &File, el: Node, default: f64) -> Result<[f32; 3]> {
        if el.attribute("value").is_some() {
            return match self.numbers(f, el, "value")?.as_slice() {
                [x, y, z] => Ok([*x as f32, *y as f32, *z as f32]),
                [x] => Ok([*x as f32; 3]),
                _ => Err(Error::at(f.attr_loc(el, "value"), "value=\"..\" must be 1 or 3 numbers")),
            };
        }
        let mut v = [default as f32; 3];
        for (i, a) in ["x", "y", "z"].iter().enumerate() {
            if el.attribute(*a).is_some() {
                v[i] = self.number(f, el, a)? as f32;
            }
        }
        Ok(v)
    }

    fn property(&self, f: &File, el: Node, dialect: Dialect, emitter: bool) -> Result<Value> {
        let tag = el.tag_name().name();
        let name = el.attribute("name").unwrap_or("");
        let bad =
            |what: &str| Error::at(f.attr_loc(el, "value"), format!("<{tag} name=\"{name}\"> value is not {what}"));
        Ok(match tag {
            "float" => Value::Float(self.attr(f, el, "value")?.trim().parse().map_err(|_| bad("a number"))?),
            "integer" => Value::Int(self.attr(f, el, "value")?.trim().parse().map_err(|_| bad("an integer"))?),
            "boolean" => Value::Bool(match self.attr(f, el, "value")?.trim() {
                "true" => true,
                "false" => false,
                _ => return Err(bad("true or false")),
            }),
            "string" => Value::Str(self.attr(f, el, "value")?),
            "rgb" | "srgb" => {
                let v = self.attr(f, el, "value")?;
                let c = if let Some(hex) = v.trim().strip_prefix('#') {
                    let n =
                        u32::from_str_radix(hex, 16).ok().filter(|_| hex.len() == 6).ok_or_else(|| bad("#rrggbb"))?;
                    let srgb = [(n >> 16) & 255, (n >> 8) & 255, n & 255].map(|b| b as f32 / 255.0);
                    srgb.map(srgb_to_linear)
                } else {
                    let n = self.numbers(f, el, "value")?;
                    let c = match n.as_slice() {
                        [r, g, b] => [*r as f32, *g as f32, *b as f32],
                        [x] => [*x as f32; 3],
                        _ => return Err(bad("1 or 3 numbers")),
                    };
                    if tag == "srgb" {
                        c.map(srgb_to_linear)
                    } else {
                        c
                    }
                };
                Value::Rgb(c)
            }
            "spectrum" => Value::Rgb(self.spectrum(f, el, dialect, emitter)?),
            "blackbody" => {
                let t = self.attr(f, el, "temperature")?;
                let t: f64 = t.trim().trim_end_matches(['k', 'K']).parse().map_err(|_| {
                    Error::at(f.attr_loc(el, "temperature"), format!("temperature=\"{t}\" is not a number of kelvins"))
                })?;
                let scale = if el.attribute("scale").is_some() { self.number(f, el, "scale")? } else { 1.0 };
                let how = match dialect {
                    Dialect::V05 => SpectrumToRgb::MITSUBA_05,
                    Dialect::V3 => SpectrumToRgb::mitsuba_3(true),
                };
                Value::Rgb(blackbody_to_rgb(t, how).map(|c| (c * scale) as f32))
            }
            "vector" | "point" => Value::Vector(self.xyz(f, el, 0.0)?),
            "transform" => Value::Transform(self.transform(f, el)?),
            _ => unreachable!("property tags are checked by the caller"),
        })
    }

    fn spectrum(&self, f: &File, el: Node, dialect: Dialect, emitter: bool) -> Result<[f32; 3]> {
        let how = match dialect {
            Dialect::V05 => SpectrumToRgb::MITSUBA_05,
            Dialect::V3 => SpectrumToRgb::mitsuba_3(emitter),
        };
        let loc = f.attr_loc(el, if el.attribute("filename").is_some() { "filename" } else { "value" });
        let pairs: Vec<(f64, f64)> = if let Some(file) = self.opt_attr(f, el, "filename")? {
            let p = f.dir().join(&file);
            let text = crate::limits::read_text(&p, "a spectrum file").map_err(|e| e.or_at(loc.clone()))?;
            let mut v = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let l = line.trim();
                if l.is_empty() || l.starts_with('#') {
                    continue;
                }
                let nums: Vec<f64> = l.split_whitespace().filter_map(|t| t.parse().ok()).collect();
                match nums.as_slice() {
                    [w, x] => v.push((*w, *x)),
                    _ => {
                        return Err(Error::at(
                            Location::new(&p, i as u32 + 1, 1),
                            format!("expected 'wavelength value', found \"{l}\""),
                        ))
                    }
                }
            }
            v
        } else {
            let text = self.attr(f, el, "value")?;
            let tokens: Vec<&str> =
                text.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).collect();
            if tokens.len() == 1 && !tokens[0].contains(':') {
                let v: f64 = tokens[0]
                    .parse()
                    .map_err(|_| Error::at(loc.clone(), format!("'{}' is not a number", tokens[0])))?;
                // Mitsuba 3 gives an emitter's uniform spectrum the
                // equal-energy white's colour; 0.5 keeps the value.
                let white = match dialect {
                    Dialect::V3 if emitter => spectrum_to_rgb(&[(360.0, 1.0), (830.0, 1.0)], how).unwrap(),
                    _ => [1.0; 3],
                };
                return Ok(white.map(|w| (w * v) as f32));
            }
            let mut v = Vec::with_capacity(tokens.len());
            for t in tokens {
                let (w, x) = t.split_once(':').ok_or_else(|| {
                    Error::at(loc.clone(), format!("'{t}': a spectrum is one number or wavelength:value pairs"))
                })?;
                let num = |s: &str| {
                    s.trim().parse::<f64>().map_err(|_| Error::at(loc.clone(), format!("'{s}' is not a number")))
                };
                v.push((num(w)?, num(x)?));
            }
            v
        };
        let rgb = spectrum_to_rgb(&pairs, how).map_err(|m| Error::at(loc, m))?;
        Ok(rgb.map(|c| c as f32))
    }

    fn transform(&self, f: &File, el: Node) -> Result<Mat4> {
        let mut m = Mat4::IDENTITY;
        for op in el.children().filter(|n| n.is_element()) {
            let t = match op.tag_name().name() {
                "translate" => Mat4::from_translation(Vec3::from(self.xyz(f, op, 0.0)?)),
                "scale" => Mat4::from_scale(Vec3::from(self.xyz(f, op, 1.0)?)),
                "rotate" => {
                    let axis = Vec3::from(self.xyz(f, op, 0.0)?);
                    let angle = self.number(f, op, "angle")?;
                    if axis.length_squared() == 0.0 {
                        return Err(f.err(op, "<rotate> needs a non-zero axis (x=, y=, z= or value=)"));
                    }
                    Mat4::from_axis_angle(axis.normalize(), (angle as f32).to_radians())
                }
                "matrix" => {
                    let v = self.numbers(f, op, "value")?;
                    let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
                    match v.len() {
                        16 => Mat4::from_cols_slice(&v).transpose(),
                        9 => {
                            let r = glam::Mat3::from_cols_slice(&v).transpose();
                            Mat4::from_mat3(r)
                        }
                        n => {
                            return Err(Error::at(
                                f.attr_loc(op, "value"),
                                format!("a <matrix> has 16 (or 9) numbers, not {n}"),
                            ))
                        }
                    }
                }
                "lookat" | "look_at" => {
                    let p = |a: &str| -> Result<Vec3> {
                        match self.numbers(f, op, a)?.as_slice() {
                            [x, y, z] => Ok(Vec3::new(*x as f32, *y as f32, *z as f32)),
                            _ => Err(Error::at(f.attr_loc(op, a), format!("{a}=\"..\" must be 3 numbers"))),
                        }
                    };
                    let (origin, target) = (p("origin")?, p("target")?);
                    let up = if op.attribute("up").is_some() { p("up")? } else { Vec3::Y };
                    let dir = (target - origin).normalize_or_zero();
                    let left = up.normalize_or_zero().cross(dir).normalize_or_zero();
                    if dir == Vec3::ZERO || left == Vec3::ZERO {
                        return Err(f.err(op, "<lookat>: origin and target coincide, or up is parallel to the view"));
                    }
                    let new_up = dir.cross(left);
                    Mat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0))
                }
                other => {
                    const OPS: [&str; 5] = ["translate", "rotate", "scale", "matrix", "lookat"];
                    return Err(f.err(
                        op,
                        format!(
                            "unknown transform <{other}>: expected one of {}{}",
                            OPS.join(", "),
                            suggest(other, OPS)
                        ),
                    ));
                }
            };
            // Each operation applies after the ones before it.
            m = t * m;
        }
        if !m.is_finite() {
            return Err(f.err(el, "the transform is not finite"));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camel_case_names_become_mitsuba_3_names() {
        for (a, b) in [
            ("intIOR", "int_ior"),
            ("toWorld", "to_world"),
            ("specularReflectance", "specular_reflectance"),
            ("alphaU", "alpha_u"),
            ("shapeIndex", "shape_index"),
            ("to_world", "to_world"),
            ("fovAxis", "fov_axis"),
        ] {
            assert_eq!(snake_case(a), b);
        }
    }

    #[test]
    fn mitsuba_files_are_told_from_ours() {
        assert!(is_mitsuba("<?xml version='1.0'?>\n<!-- x -->\n<scene version=\"0.5.0\">"));
        assert!(is_mitsuba("<scene version='3.0.0'>"));
        assert!(!is_mitsuba("<camera type=\"perspective\"/>"));
        assert!(!is_mitsuba("<scene><camera/></scene>"));
    }
}
