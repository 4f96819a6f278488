//! Mitsuba scenes, read unchanged: Mitsuba 3 (and 2) and Mitsuba 0.4-0.6
//! XML, told apart by the root's `<scene version=..>`; `.serialized`
//! meshes. [`tree`] turns the XML into plugin objects; this module maps
//! each plugin onto our registries (the table in docs/mitsuba.md).
//!
//! Parameters: Mitsuba 0.5 warns about a property no plugin read and
//! renders on, Mitsuba 3 refuses the scene; we do the same per dialect,
//! naming the closest parameter the plugin takes. A parameter Mitsuba
//! reads that changes nothing in our render (a sampler's type, a film's
//! pixel format) is a warning naming it.

pub mod ply;
pub mod serialized;
#[cfg(test)]
mod tests;
pub mod tree;

use crate::desc::{CameraDesc, FileDesc, ItemDesc, LightDesc, MediumInterfaceDesc, NamedDesc, ShapeDesc, TransformOp};
use caustic_core::camera::PixelFilter;
use caustic_core::error::{suggest, Error, ErrorKind, Location, Origin, Result};
use caustic_core::math::Rgb;
use caustic_core::registry::{ParamValue, Params};
use glam::{Mat4, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use tree::{Obj, Prop, Value};

pub use tree::is_mitsuba;

/// Which Mitsuba wrote the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    /// Mitsuba 0.4-0.6 (camelCase names, `<camera>`-era conventions).
    V05,
    /// Mitsuba 2 and 3.
    V3,
}

/// Reads a Mitsuba scene; `defines` are `-D name=value` overrides of its
/// `<default>`s. Warnings go to the log.
pub fn read_mitsuba_file(path: &Path, defines: &[(String, String)]) -> Result<FileDesc> {
    let (desc, warnings) = read_mitsuba_with_warnings(path, defines)?;
    for w in warnings {
        log::warn!("{w}");
    }
    Ok(desc)
}

/// As [`read_mitsuba_file`], returning the warnings instead of logging them.
pub fn read_mitsuba_with_warnings(path: &Path, defines: &[(String, String)]) -> Result<(FileDesc, Vec<String>)> {
    let t = tree::Parser::new(defines).parse_file(path)?;
    let mut m = Mapper {
        dialect: t.dialect,
        desc: FileDesc::default(),
        warned: Vec::new(),
        materials: HashMap::new(),
        media: HashMap::new(),
        n: 0,
    };
    for o in &t.objects {
        m.top(o)?;
    }
    let mut desc = m.desc;
    desc.include = t.includes;
    Ok((desc, m.warned))
}

/// IORs Mitsuba knows by name (its documentation's table).
const NAMED_IORS: [(&str, f32); 23] = [
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// How a plugin's parameter is read.
#[derive(Clone, Copy)]
enum P {
    /// Our parameter of the same name.
    Same,
    /// Our parameter of another name.
    To(&'static str),
    /// Read by the mapping itself.
    Own,
    /// Accepted; changes nothing in our render (warned).
    NoEffect,
}

/// Our BxDF and the Mitsuba parameters it takes.
fn bsdf_params(kind: &str) -> Option<(&'static str, &'static [(&'static str, P)])> {
    use P::*;
    const ROUGH: [(&str, P); 4] = [("distribution", Same), ("alpha", Same), ("alpha_u", Same), ("alpha_v", Same)];
    Some(match kind {
        "diffuse" => ("diffuse", &[("reflectance", Same)]),
        "null" => ("null", &[]),
        "conductor" => (
            "conductor",
            &[("material", Own), ("eta", Own), ("k", Own), ("ext_eta", Own), ("specular_reflectance", Same)],
        ),
        "roughconductor" => (
            "roughconductor",
            &[
                ROUGH[0],
                ROUGH[1],
                ROUGH[2],
                ROUGH[3],
                ("material", Own),
                ("eta", Own),
                ("k", Own),
                ("ext_eta", Own),
                ("specular_reflectance", Same),
                ("sample_visible", NoEffect),
            ],
        ),
        "dielectric" => (
            "dielectric",
            &[
                ("int_ior", Own),
                ("ext_ior", Own),
                ("specular_reflectance", Own),
                ("specular_transmittance", To("tint")),
            ],
        ),
        "thindielectric" => (
            "thindielectric",
            &[("int_ior", Own), ("ext_ior", Own), ("specular_reflectance", Same), ("specular_transmittance", Same)],
        ),
        "roughdielectric" => (
            "roughdielectric",
            &[
                ROUGH[0],
                ROUGH[1],
                ROUGH[2],
                ROUGH[3],
                ("int_ior", Own),
                ("ext_ior", Own),
                ("specular_reflectance", Same),
                ("specular_transmittance", Same),
                ("sample_visible", NoEffect),
            ],
        ),
        "plastic" => (
            "plastic",
            &[
                ("int_ior", Own),
                ("ext_ior", Own),
                ("diffuse_reflectance", Same),
                ("specular_reflectance", Same),
                ("nonlinear", Same),
            ],
        ),
        "roughplastic" => (
            "roughplastic",
            &[
                ROUGH[0],
                ROUGH[1],
                ("int_ior", Own),
                ("ext_ior", Own),
                ("diffuse_reflectance", Same),
                ("specular_reflectance", Same),
                ("nonlinear", Same),
                ("sample_visible", NoEffect),
            ],
        ),
        "principled" => (
            "principled",
            &[
                ("base_color", Same),
                ("roughness", Same),
                ("anisotropic", Same),
                ("metallic", Same),
                ("spec_trans", Same),
                ("spec_tint", Same),
                ("sheen", Same),
                ("sheen_tint", Same),
                ("flatness", Same),
                ("clearcoat", Same),
                ("clearcoat_gloss", Same),
                ("specular", Same),
                ("eta", Same),
                ("diffuse_reflectance_sampling_rate", To("diffuse_sampling_rate")),
                ("main_specular_sampling_rate", To("specular_sampling_rate")),
                ("clearcoat_sampling_rate", Same),
            ],
        ),
        _ => return None,
    })
}

const BSDFS: [&str; 13] = [
    "diffuse",
    "conductor",
    "roughconductor",
    "dielectric",
    "thindielectric",
    "roughdielectric",
    "plastic",
    "roughplastic",
    "principled",
    "twosided",
    "normalmap",
    "bumpmap",
    "null",
];
/// Mitsuba BSDFs we know and do not have yet.
const BSDFS_MISSING: [&str; 3] = ["blendbsdf", "mask", "hair"];
const SHAPES: [&str; 8] = ["obj", "ply", "serialized", "rectangle", "cube", "sphere", "disk", "cylinder"];
const SHAPES_MISSING: [&str; 2] = ["shapegroup", "instance"];
const EMITTERS: [&str; 6] = ["area", "point", "spot", "directional", "constant", "envmap"];
const EMITTERS_MISSING: [&str; 3] = ["sunsky", "projector", "collimated"];

/// The mapping's state: the description so far, materials by id.
struct Mapper {
    dialect: Dialect,
    desc: FileDesc,
    warned: Vec<String>,
    /// Mitsuba bsdf ids (and anonymous ones) -> our material item.
    materials: HashMap<*const Obj, ItemDesc>,
    /// Mitsuba medium objects -> our medium's name.
    media: HashMap<*const Obj, String>,
    n: usize,
}

/// One plugin's properties as its mapping reads them: each read property
/// is marked, and what is left is reported.
struct Props<'a> {
    obj: &'a Obj,
    used: Vec<bool>,
}

impl<'a> Props<'a> {
    fn new(obj: &'a Obj) -> Props<'a> {
        Props { obj, used: vec![false; obj.props.len()] }
    }
    fn take(&mut self, name: &str) -> Option<&'a Prop> {
        let i = self.obj.props.iter().position(|p| p.name == name)?;
        self.used[i] = true;
        Some(&self.obj.props[i])
    }
    fn float(&mut self, name: &str) -> Result<Option<f64>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Float(x), .. }) => Ok(Some(*x)),
            Some(Prop { value: Value::Int(x), .. }) => Ok(Some(*x as f64)),
            Some(p) => Err(wrong(p, "a float")),
        }
    }
    fn int(&mut self, name: &str) -> Result<Option<i64>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Int(x), .. }) => Ok(Some(*x)),
            Some(p) => Err(wrong(p, "an integer")),
        }
    }
    fn bool(&mut self, name: &str) -> Result<Option<bool>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Bool(x), .. }) => Ok(Some(*x)),
            Some(p) => Err(wrong(p, "a boolean")),
        }
    }
    fn string(&mut self, name: &str) -> Result<Option<&'a str>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Str(x), .. }) => Ok(Some(x.as_str())),
            Some(p) => Err(wrong(p, "a string")),
        }
    }
    fn color(&mut self, name: &str) -> Result<Option<[f32; 3]>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Rgb(c), .. }) => Ok(Some(*c)),
            Some(Prop { value: Value::Float(x), .. }) => Ok(Some([*x as f32; 3])),
            Some(p) => Err(wrong(p, "a colour (rgb, spectrum or float)")),
        }
    }
    fn vector(&mut self, name: &str) -> Result<Option<Vec3>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Vector(v), .. }) => Ok(Some(Vec3::from(*v))),
            Some(p) => Err(wrong(p, "a point or vector")),
        }
    }
    fn transform(&mut self, name: &str) -> Result<Option<Mat4>> {
        match self.take(name) {
            None => Ok(None),
            Some(Prop { value: Value::Transform(m), .. }) => Ok(Some(*m)),
            Some(p) => Err(wrong(p, "a <transform>")),
        }
    }
    /// The properties no one read.
    fn left(&self) -> impl Iterator<Item = &'a Prop> + '_ {
        self.obj.props.iter().zip(&self.used).filter(|(_, u)| !**u).map(|(p, _)| p)
    }
}

fn wrong(p: &Prop, want: &str) -> Error {
    Error::at(p.loc.clone(), format!("'{}' is a {}, expected {want}", p.name, p.value.type_name()))
}

fn value_param(v: &Value) -> Option<ParamValue> {
    Some(match v {
        Value::Float(x) => ParamValue::Float(*x),
        Value::Int(x) => ParamValue::Int(*x),
        Value::Bool(b) => ParamValue::Bool(*b),
        Value::Str(s) => ParamValue::String(s.clone()),
        Value::Rgb(c) => ParamValue::Rgb(*c),
        Value::Vector(_) | Value::Transform(_) => return None,
    })
}

fn matrix_rows(m: Mat4) -> [[f32; 4]; 4] {
    m.transpose().to_cols_array_2d()
}

impl Mapper {
    fn warn(&mut self, at: &Location, msg: String) {
        let w = format!("{at}: {msg}");
        if !self.warned.contains(&w) {
            self.warned.push(w);
        }
    }

    /// Reports what a plugin's mapping did not read: an error in Mitsuba 3,
    /// a warning in 0.5 (as each renderer does).
    fn finish(&mut self, p: &Props, accepted: &[&str]) -> Result<()> {
        let o = p.obj;
        for prop in p.left() {
            let msg = format!(
                "{} '{}' has no parameter '{}'{}; it takes: {}",
                o.tag,
                o.kind,
                prop.name,
                suggest(&prop.name, accepted.iter().copied()),
                if accepted.is_empty() { "none".to_string() } else { accepted.join(", ") }
            );
            match self.dialect {
                Dialect::V3 => return Err(Error::new(ErrorKind::UnknownParameter, msg).or_at(prop.loc.clone())),
                Dialect::V05 => self.warn(&prop.loc, format!("{msg} (ignored, as Mitsuba 0.5 does)")),
            }
        }
        Ok(())
    }

    fn no_effect(&mut self, p: &mut Props, names: &[&str]) {
        for n in names {
            if let Some(prop) = p.take(n) {
                let msg = format!("{} '{}': '{}' has no effect in caustic (ignored)", p.obj.tag, p.obj.kind, n);
                self.warn(&prop.loc, msg);
            }
        }
    }

    fn unsupported(o: &Obj, known: &[&str], missing: &[&str]) -> Error {
        let msg = if missing.contains(&o.kind.as_str()) {
            format!("Mitsuba {} '{}' is not supported by caustic yet; supported: {}", o.tag, o.kind, known.join(", "))
        } else {
            format!(
                "unknown Mitsuba {} '{}'{}; supported: {}",
                o.tag,
                o.kind,
                suggest(&o.kind, known.iter().chain(missing).copied()),
                known.join(", ")
            )
        };
        Error::new(ErrorKind::UnknownName, msg).or_at(o.loc.clone())
    }

    fn fresh(&mut self, what: &str) -> String {
        self.n += 1;
        format!("{what}#{}", self.n)
    }

    fn top(&mut self, o: &Rc<Obj>) -> Result<()> {
        match o.tag.as_str() {
            "bsdf" => {
                self.material(o, None)?;
            }
            "texture" => {
                let name = o.id.clone().unwrap_or_else(|| self.fresh("texture"));
                self.texture(o, &name)?;
            }
            "shape" => self.shape(o)?,
            "emitter" => self.emitter(o)?,
            "sensor" => self.sensor(o)?,
            "integrator" => self.integrator(o)?,
            "medium" => {
                self.medium(o)?;
            }
            t => {
                return Err(Error::at(o.loc.clone(), format!("a <{t}> belongs inside another plugin, not in <scene>")))
            }
        }
        Ok(())
    }

    /// Our material for a Mitsuba bsdf, made once per bsdf object.
    fn material(&mut self, o: &Rc<Obj>, name: Option<String>) -> Result<String> {
        let key = Rc::as_ptr(o);
        if let Some(m) = self.materials.get(&key) {
            return Ok(m.name.clone());
        }
        let name = name.or_else(|| o.id.clone()).unwrap_or_else(|| self.fresh("bsdf"));
        let item = self.bsdf(o, &name)?;
        self.desc.materials.push(item.clone());
        self.materials.insert(key, item);
        Ok(name)
    }

    fn bsdf(&mut self, o: &Rc<Obj>, name: &str) -> Result<ItemDesc> {
        if o.kind == "twosided" {
            // Our opaque BxDFs already shade both sides alike.
            let inner: Vec<&Rc<Obj>> = o.children.iter().filter(|(_, c)| c.tag == "bsdf").map(|(_, c)| c).collect();
            let p = Props::new(o);
            self.finish(&p, &[])?;
            return match inner.as_slice() {
                [b] => self.bsdf(b, name),
                [] => Err(Error::at(o.loc.clone(), "bsdf 'twosided' needs a nested <bsdf>")),
                _ => Err(Error::at(
                    o.loc.clone(),
                    "bsdf 'twosided' with two BSDFs (a different one per side) is not supported by caustic yet",
                )),
            };
        }
        if o.kind == "normalmap" || o.kind == "bumpmap" {
            return self.perturbing_bsdf(o, name);
        }
        let Some((ours, table)) = bsdf_params(&o.kind) else {
            return Err(Self::unsupported(o, &BSDFS, &BSDFS_MISSING));
        };
        let mut p = Props::new(o);
        let mut params = Params::new();
        let mut kind = ours;
        for &(mname, how) in table {
            let ours = match how {
                P::Same => mname,
                P::To(n) => n,
                P::Own => continue,
                P::NoEffect => {
                    self.no_effect(&mut p, &[mname]);
                    continue;
                }
            };
            if let Some(prop) = p.take(mname) {
                let v = value_param(&prop.value).ok_or_else(|| wrong(prop, "a number, colour or string"))?;
                params.set(ours, v, Some(prop.loc.clone()));
            }
        }
        // Texture-valued parameters.
        for (pname, child) in &o.children {
            if child.tag != "texture" {
                continue;
            }
            let Some(pname) = pname else {
                return Err(Error::at(child.loc.clone(), "a texture inside a bsdf needs name=\"..\" (the parameter)"));
            };
            let Some(&(_, how)) = table.iter().find(|(n, _)| n == pname) else {
                let names: Vec<&str> = table.iter().map(|t| t.0).collect();
                return Err(Error::new(
                    ErrorKind::UnknownName,
                    format!("bsdf '{}' has no parameter '{pname}'{}", o.kind, suggest(pname, names.iter().copied())),
                )
                .or_at(child.loc.clone()));
            };
            let ours = match how {
                P::Same => pname.as_str(),
                P::To(n) => n,
                _ => {
                    return Err(Error::at(
                        child.loc.clone(),
                        format!("bsdf '{}': '{pname}' cannot be a texture", o.kind),
                    ))
                }
            };
            let tname = child.id.clone().unwrap_or_else(|| format!("{name}.{pname}"));
            if !self.desc.textures.iter().any(|t| t.name == tname) {
                self.texture(child, &tname)?;
            }
            params.set(ours, ParamValue::Texture { texture: tname }, Some(child.loc.clone()));
        }
        // IORs: a number or one of Mitsuba's names; eta = int / ext.
        if table.iter().any(|t| t.0 == "int_ior") {
            let (int_default, ext_default) = match (o.kind.as_str(), self.dialect) {
                ("plastic" | "roughplastic", _) => (1.49, 1.000277),
                _ => (1.5046, 1.000277),
            };
            let int = self.ior(&mut p, "int_ior", int_default)?;
            let ext = self.ior(&mut p, "ext_ior", ext_default)?;
            params.set("eta", ParamValue::Float((int / ext) as f64), None);
        }
        if o.kind == "conductor" || o.kind == "roughconductor" {
            let material = p.string("material")?.map(str::to_string);
            let (eta, k) = (p.color("eta")?, p.color("k")?);
            let ext = p.float("ext_eta")?.unwrap_or(1.0) as f32;
            match (eta, k) {
                (Some(e), Some(k)) => {
                    params.set("eta", ParamValue::Rgb(e.map(|x| x / ext)), None);
                    params.set("k", ParamValue::Rgb(k.map(|x| x / ext)), None);
                }
                (None, None) => {
                    // Mitsuba 0.5's default metal is copper; Mitsuba 3's is none.
                    let m =
                        material
                            .unwrap_or_else(|| if self.dialect == Dialect::V05 { "Cu".into() } else { "none".into() });
                    if ext != 1.0 && m != "none" {
                        return Err(Error::at(
                            o.loc.clone(),
                            "a named conductor under ext_eta != 1 is not supported by caustic yet: give eta and k",
                        ));
                    }
                    params.set("material", ParamValue::String(m), None);
                }
                _ => {
                    return Err(Error::at(o.loc.clone(), format!("bsdf '{}' needs both eta and k, or neither", o.kind)))
                }
            }
        }
        if o.kind == "roughconductor" || o.kind == "roughdielectric" {
            // Mitsuba's microfacet models use the separable Smith G2.
            params.set("masking", ParamValue::String("separable".into()), None);
        }
        if o.kind == "dielectric" {
            // Ours tints transmission only; a reflection tint needs the
            // rough model at alpha 0 (smooth).
            if let Some(prop) = p.take("specular_reflectance") {
                kind = "roughdielectric";
                let v = value_param(&prop.value).ok_or_else(|| wrong(prop, "a colour"))?;
                params.set("specular_reflectance", v, Some(prop.loc.clone()));
                params.set("alpha", ParamValue::Float(0.0), None);
                if let Some(t) = params.remove("tint") {
                    params.set("specular_transmittance", t, None);
                }
            }
        }
        let accepted: Vec<&str> = table.iter().map(|t| t.0).collect();
        self.finish(&p, &accepted)?;
        Ok(ItemDesc { name: name.to_string(), kind: kind.to_string(), params, origin: Origin::at(o.loc.clone()) })
    }

    fn ior(&mut self, p: &mut Props, name: &str, default: f32) -> Result<f32> {
        let Some(prop) = p.take(name) else { return Ok(default) };
        match &prop.value {
            Value::Float(x) => Ok(*x as f32),
            Value::Str(s) => {
                let key = s.trim().to_ascii_lowercase();
                NAMED_IORS.iter().find(|(n, _)| *n == key).map(|x| x.1).ok_or_else(|| {
                    Error::new(
                        ErrorKind::UnknownName,
                        format!(
                            "unknown IOR name '{s}'{}; known: {}",
                            suggest(&key, NAMED_IORS.iter().map(|x| x.0)),
                            NAMED_IORS.iter().map(|x| x.0).collect::<Vec<_>>().join(", ")
                        ),
                    )
                    .or_at(prop.loc.clone())
                })
            }
            _ => Err(wrong(prop, "a float or an IOR name")),
        }
    }

    /// `normalmap` and `bumpmap`: the nested BSDF's material with our
    /// `normal_map` or `bump_map` (and `bump_scale`) added. Mitsuba 0.5
    /// scales a bump map with a `scale` texture around the bitmap, Mitsuba
    /// 3 with the wrapper's `scale`; both become `bump_scale`.
    fn perturbing_bsdf(&mut self, o: &Rc<Obj>, name: &str) -> Result<ItemDesc> {
        let kind = o.kind.as_str();
        let of_tag =
            |tag: &str| -> Vec<&Rc<Obj>> { o.children.iter().filter(|(_, c)| c.tag == tag).map(|(_, c)| c).collect() };
        let (bsdfs, textures) = (of_tag("bsdf"), of_tag("texture"));
        let mut p = Props::new(o);
        let mut scale = if kind == "bumpmap" { p.float("scale")?.unwrap_or(1.0) } else { 1.0 };
        self.finish(&p, if kind == "bumpmap" { &["scale"] } else { &[] })?;
        let [inner] = bsdfs.as_slice() else {
            return Err(Error::at(o.loc.clone(), format!("bsdf '{kind}' needs exactly one nested <bsdf>")));
        };
        let [tex] = textures.as_slice() else {
            return Err(Error::at(o.loc.clone(), format!("bsdf '{kind}' needs exactly one <texture> (the map)")));
        };
        let mut tex: &Obj = tex;
        if kind == "bumpmap" && tex.kind == "scale" {
            let mut sp = Props::new(tex);
            scale *= sp.float("scale")?.unwrap_or(1.0);
            self.finish(&sp, &["scale"])?;
            let nested: Vec<&Rc<Obj>> =
                tex.children.iter().filter(|(_, c)| c.tag == "texture").map(|(_, c)| c).collect();
            let [t] = nested.as_slice() else {
                return Err(Error::at(tex.loc.clone(), "texture 'scale' needs exactly one nested <texture>"));
            };
            tex = t;
        }
        let mut item = self.bsdf(inner, name)?;
        if item.params.get("normal_map").is_some() || item.params.get("bump_map").is_some() {
            return Err(Error::at(
                o.loc.clone(),
                format!("bsdf '{kind}' around another normalmap or bumpmap is not supported"),
            ));
        }
        let tname = tex.id.clone().unwrap_or_else(|| format!("{name}.{kind}"));
        if !self.desc.textures.iter().any(|t| t.name == tname) {
            self.texture(tex, &tname)?;
        }
        let texture = ParamValue::Texture { texture: tname };
        if kind == "normalmap" {
            item.params.set("normal_map", texture, Some(tex.loc.clone()));
        } else {
            item.params.set("bump_map", texture, Some(tex.loc.clone()));
            item.params.set("bump_scale", ParamValue::Float(scale), Some(o.loc.clone()));
        }
        Ok(item)
    }

    fn texture(&mut self, o: &Obj, name: &str) -> Result<()> {
        let mut p = Props::new(o);
        let mut params = Params::new();
        let dir = o.loc.file.parent().unwrap_or(Path::new("")).to_path_buf();
        let kind = match o.kind.as_str() {
            "bitmap" => {
                let f = p
                    .string("filename")?
                    .ok_or_else(|| Error::at(o.loc.clone(), "texture 'bitmap' needs a filename"))?;
                params.set("filename", ParamValue::String(dir.join(f).to_string_lossy().into_owned()), None);
                if let Some(raw) = p.bool("raw")? {
                    params.set("raw", ParamValue::Bool(raw), None);
                }
                for (key, ok) in
                    [("filter_type", ["bilinear", "trilinear", "ewa"]), ("wrap_mode", ["repeat", "repeat", "repeat"])]
                {
                    if let Some(prop) = p.take(key) {
                        if !matches!(&prop.value, Value::Str(s) if ok.contains(&s.as_str())) {
                            let msg = format!(
                                "texture 'bitmap': {key} other than {} is not supported (read as {})",
                                ok[0], ok[0]
                            );
                            self.warn(&prop.loc, msg);
                        }
                    }
                }
                self.no_effect(&mut p, &["gamma", "max_anisotropy", "cache", "format"]);
                "image"
            }
            "checkerboard" => {
                for c in ["color0", "color1"] {
                    if let Some(v) = p.color(c)? {
                        params.set(c, ParamValue::Rgb(v), None);
                    }
                }
                // Mitsuba's pattern has two squares per unit of u and v.
                params.set("scale", ParamValue::Float(2.0), None);
                "checkerboard"
            }
            _ => {
                return Err(Self::unsupported(
                    o,
                    &["bitmap", "checkerboard"],
                    &["wireframe", "gridtexture", "curvature"],
                ))
            }
        };
        for uv in ["to_uv", "uoffset", "voffset", "uscale", "vscale"] {
            if let Some(prop) = p.take(uv) {
                return Err(Error::at(
                    prop.loc.clone(),
                    format!("texture '{}': '{uv}' is not supported by caustic yet", o.kind),
                ));
            }
        }
        let accepted: &[&str] = if kind == "image" {
            &["filename", "raw", "filter_type", "wrap_mode", "gamma", "max_anisotropy", "cache"]
        } else {
            &["color0", "color1"]
        };
        self.finish(&p, accepted)?;
        self.desc.textures.push(ItemDesc {
            name: name.to_string(),
            kind: kind.into(),
            params,
            origin: Origin::at(o.loc.clone()),
        });
        Ok(())
    }

    fn shape(&mut self, o: &Rc<Obj>) -> Result<()> {
        let mut p = Props::new(o);
        let label = o.id.clone().unwrap_or_else(|| self.fresh("shape"));
        let transform: Vec<TransformOp> =
            p.transform("to_world")?.map(|m| vec![TransformOp::Matrix(matrix_rows(m))]).unwrap_or_default();
        let bsdfs: Vec<&Rc<Obj>> = o.children.iter().filter(|(_, c)| c.tag == "bsdf").map(|(_, c)| c).collect();
        let emitters: Vec<&Rc<Obj>> = o.children.iter().filter(|(_, c)| c.tag == "emitter").map(|(_, c)| c).collect();
        let mut medium = MediumInterfaceDesc::default();
        for (name, c) in &o.children {
            match c.tag.as_str() {
                "bsdf" | "emitter" => {}
                "medium" => {
                    let ours = Some(self.medium(c)?);
                    match name.as_deref() {
                        Some("interior") => medium.interior = ours,
                        Some("exterior") => medium.exterior = ours,
                        other => {
                            return Err(Error::at(
                                c.loc.clone(),
                                format!(
                                    "a <medium> inside a shape is named \"interior\" or \"exterior\", not {}",
                                    other.map_or("nothing".to_string(), |n| format!("\"{n}\""))
                                ),
                            ))
                        }
                    }
                }
                t => {
                    return Err(Error::at(
                        c.loc.clone(),
                        format!("a <{t}> inside a shape is not supported by caustic yet"),
                    ))
                }
            }
        }
        let mut material = match bsdfs.as_slice() {
            [] => self.default_material(!emitters.is_empty()),
            [b] => self.material(b, if b.id.is_none() { Some(format!("{label}.bsdf")) } else { None })?,
            _ => return Err(Error::at(o.loc.clone(), "a shape has one bsdf")),
        };
        match emitters.as_slice() {
            [] => {}
            [e] => {
                if e.kind != "area" {
                    return Err(Error::at(
                        e.loc.clone(),
                        format!("emitter '{}' inside a shape: only 'area' belongs there", e.kind),
                    ));
                }
                let mut ep = Props::new(e);
                let radiance = ep.color("radiance")?.unwrap_or([1.0; 3]);
                self.no_effect(&mut ep, &["sampling_weight"]);
                self.finish(&ep, &["radiance", "sampling_weight"])?;
                // An emitting shape gets its own copy of its material, so
                // that shapes sharing the bsdf do not emit with it.
                let mut copy = self.desc.materials.iter().find(|m| m.name == material).cloned().expect("made above");
                copy.name = format!("{label}.emitting");
                material = copy.name.clone();
                self.desc.materials.push(copy);
                self.desc.lights.push(LightDesc::Area {
                    material: material.clone(),
                    radiance: Rgb::new(radiance[0], radiance[1], radiance[2]),
                    two_sided: false,
                    origin: Origin::at(e.loc.clone()),
                });
            }
            _ => return Err(Error::at(o.loc.clone(), "a shape has at most one emitter")),
        }
        let dir = o.loc.file.parent().unwrap_or(Path::new("")).to_path_buf();
        let flip = p.bool("flip_normals")?.unwrap_or(false);
        let shape = match o.kind.as_str() {
            "obj" | "ply" | "serialized" => {
                let f = p
                    .string("filename")?
                    .ok_or_else(|| Error::at(o.loc.clone(), format!("shape '{}' needs a filename", o.kind)))?;
                let path: PathBuf = dir.join(f);
                if !path.is_file() {
                    let prop = o.props.iter().find(|q| q.name == "filename").unwrap();
                    return Err(Error::new(
                        ErrorKind::Io,
                        format!("shape '{}': {} does not exist", o.kind, path.display()),
                    )
                    .or_at(prop.loc.clone()));
                }
                let shape_index = if o.kind == "serialized" {
                    let i = p.int("shape_index")?.unwrap_or(0);
                    u32::try_from(i).map_err(|_| Error::at(o.loc.clone(), format!("shape_index {i} is negative")))?
                } else {
                    0
                };
                if o.kind == "obj" {
                    if let Some(false) = p.bool("flip_tex_coords")? {
                        self.warn(
                            &o.loc,
                            "shape 'obj': flip_tex_coords = false is not supported (read as true)".into(),
                        );
                    }
                }
                let face_normals = p.bool("face_normals")?.unwrap_or(false);
                ShapeDesc::Mesh { path, material, shape_index, face_normals, flip_normals: flip, transform, medium }
            }
            "rectangle" => ShapeDesc::Quad { material, transform: self.flipped(transform, flip), medium },
            "disk" => ShapeDesc::Disk { material, transform: self.flipped(transform, flip), medium },
            "cylinder" => {
                let p0 = p.vector("p0")?.unwrap_or(Vec3::ZERO);
                let p1 = p.vector("p1")?.unwrap_or(Vec3::Z);
                let radius = p.float("radius")?.unwrap_or(1.0) as f32;
                if flip {
                    self.warn(&o.loc, "shape 'cylinder': flip_normals is not supported (ignored)".into());
                }
                ShapeDesc::Cylinder { p0: p0.into(), p1: p1.into(), radius, material, transform, medium }
            }
            "sphere" => {
                let center = p.vector("center")?.unwrap_or(Vec3::ZERO);
                let radius = p.float("radius")?.unwrap_or(1.0) as f32;
                if flip {
                    self.warn(&o.loc, "shape 'sphere': flip_normals is not supported (ignored)".into());
                }
                ShapeDesc::Sphere { center: center.into(), radius, material, transform, medium }
            }
            "cube" => {
                // [-1, 1]^3 as six rectangles, normals outward.
                let faces: [(Vec3, f32); 6] = [
                    (Vec3::X, 90.0),
                    (Vec3::X, -90.0),
                    (Vec3::Y, 90.0),
                    (Vec3::Y, -90.0),
                    (Vec3::Y, 0.0),
                    (Vec3::Y, 180.0),
                ];
                // Rotations about x tip the +z face onto -y and +y, about
                // y onto +x, -x, +z and -z.
                for (axis, deg) in faces {
                    let mut ops = vec![
                        TransformOp::Translate([0.0, 0.0, 1.0]),
                        TransformOp::Rotate { axis: axis.into(), degrees: deg },
                    ];
                    ops.extend(transform.iter().cloned());
                    self.desc.shapes.push(ShapeDesc::Quad {
                        material: material.clone(),
                        transform: self.flipped(ops, flip),
                        medium: medium.clone(),
                    });
                }
                let accepted = ["to_world", "flip_normals"];
                return self.finish(&p, &accepted);
            }
            _ => return Err(Self::unsupported(o, &SHAPES, &SHAPES_MISSING)),
        };
        let accepted: &[&str] = match o.kind.as_str() {
            "obj" => &["filename", "face_normals", "flip_normals", "flip_tex_coords", "to_world"],
            "ply" => &["filename", "face_normals", "flip_normals", "flip_tex_coords", "to_world"],
            "serialized" => &["filename", "shape_index", "face_normals", "flip_normals", "to_world"],
            "sphere" => &["center", "radius", "flip_normals", "to_world"],
            "cylinder" => &["p0", "p1", "radius", "flip_normals", "to_world"],
            _ => &["flip_normals", "to_world"],
        };
        self.finish(&p, accepted)?;
        self.desc.shapes.push(shape);
        Ok(())
    }

    /// `ops` then a mirror through the shape's own plane (z = 0 before the
    /// transform), for flipped rectangles.
    fn flipped(&self, ops: Vec<TransformOp>, flip: bool) -> Vec<TransformOp> {
        if !flip {
            return ops;
        }
        let mut v = vec![TransformOp::Rotate { axis: [1.0, 0.0, 0.0], degrees: 180.0 }];
        v.extend(ops);
        v
    }

    /// Mitsuba's default for a shape without a bsdf: diffuse 0.5, or black
    /// on an emitter (both Mitsubas).
    fn default_material(&mut self, emitter: bool) -> String {
        let (name, albedo) = if emitter { ("(mitsuba emitter default)", 0.0) } else { ("(mitsuba default)", 0.5) };
        if !self.desc.materials.iter().any(|m| m.name == name) {
            self.desc.materials.push(ItemDesc {
                name: name.into(),
                kind: "diffuse".into(),
                params: Params::new().with("reflectance", ParamValue::Rgb([albedo; 3])),
                origin: Origin::default(),
            });
        }
        name.into()
    }

    fn emitter(&mut self, o: &Obj) -> Result<()> {
        let mut p = Props::new(o);
        let xf = p.transform("to_world")?.unwrap_or(Mat4::IDENTITY);
        let mut params = Params::new();
        let rgb = |c: [f32; 3]| ParamValue::Rgb(c);
        let vec = |v: Vec3| ParamValue::Rgb(v.into());
        let (kind, accepted): (&str, &[&str]) = match o.kind.as_str() {
            "point" => {
                let pos = p.vector("position")?.unwrap_or(Vec3::ZERO);
                params.set("position", vec(xf.transform_point3(pos)), None);
                params.set("intensity", rgb(p.color("intensity")?.unwrap_or([1.0; 3])), None);
                ("point", &["position", "intensity", "to_world", "sampling_weight"])
            }
            "spot" => {
                let pos = xf.transform_point3(Vec3::ZERO);
                params.set("position", vec(pos), None);
                params.set("look_at", vec(xf.transform_point3(Vec3::Z)), None);
                params.set("intensity", rgb(p.color("intensity")?.unwrap_or([1.0; 3])), None);
                let cutoff = p.float("cutoff_angle")?.unwrap_or(20.0);
                let beam = p.float("beam_width")?.unwrap_or(cutoff * 0.75);
                params.set("cutoff", ParamValue::Float(cutoff), None);
                params.set("falloff_start", ParamValue::Float(beam.min(cutoff)), None);
                if p.take("texture").is_some() || o.children.iter().any(|(_, c)| c.tag == "texture") {
                    return Err(Error::at(
                        o.loc.clone(),
                        "emitter 'spot': a projected texture is not supported by caustic yet",
                    ));
                }
                ("spot", &["intensity", "cutoff_angle", "beam_width", "to_world", "sampling_weight"])
            }
            "directional" => {
                let d = p.vector("direction")?.unwrap_or(Vec3::Z);
                params.set("direction", vec(xf.transform_vector3(d).normalize_or_zero()), None);
                params.set("irradiance", rgb(p.color("irradiance")?.unwrap_or([1.0; 3])), None);
                ("directional", &["direction", "irradiance", "to_world", "sampling_weight"])
            }
            "constant" => {
                params.set("radiance", rgb(p.color("radiance")?.unwrap_or([1.0; 3])), None);
                ("environment", &["radiance", "sampling_weight"])
            }
            "envmap" => {
                let f = p
                    .string("filename")?
                    .ok_or_else(|| Error::at(o.loc.clone(), "emitter 'envmap' needs a filename"))?;
                let path = o.loc.file.parent().unwrap_or(Path::new("")).join(f);
                if !path.is_file() {
                    return Err(Error::new(
                        ErrorKind::Io,
                        format!("emitter 'envmap': {} does not exist", path.display()),
                    )
                    .or_at(o.loc.clone()));
                }
                let tname = o.id.clone().map_or_else(|| self.fresh("envmap"), |id| format!("{id}.image"));
                let tparams = Params::new().with("filename", ParamValue::String(path.to_string_lossy().into_owned()));
                self.desc.textures.push(ItemDesc {
                    name: tname.clone(),
                    kind: "image".into(),
                    params: tparams,
                    origin: Origin::at(o.loc.clone()),
                });
                params.set("radiance", ParamValue::Texture { texture: tname }, None);
                params.set("scale", ParamValue::Float(p.float("scale")?.unwrap_or(1.0)), None);
                // The rotation part of to_world, as an axis and an angle.
                let m = glam::Mat3::from_mat4(xf);
                let m = glam::Mat3::from_cols(m.x_axis.normalize(), m.y_axis.normalize(), m.z_axis.normalize());
                if let Some((axis, degrees)) = turn(&m) {
                    params.set("rotate_axis", vec(axis), None);
                    params.set("rotate_degrees", ParamValue::Float(degrees as f64), None);
                }
                self.no_effect(&mut p, &["gamma", "cache", "filter_type", "mis_compensation"]);
                (
                    "envmap",
                    &[
                        "filename",
                        "scale",
                        "to_world",
                        "sampling_weight",
                        "gamma",
                        "cache",
                        "filter_type",
                        "mis_compensation",
                    ],
                )
            }
            "area" => return Err(Error::at(o.loc.clone(), "an 'area' emitter goes inside the <shape> that emits")),
            _ => return Err(Self::unsupported(o, &EMITTERS, &EMITTERS_MISSING)),
        };
        self.no_effect(&mut p, &["sampling_weight"]);
        self.finish(&p, accepted)?;
        self.desc.lights.push(LightDesc::Named(NamedDesc {
            kind: kind.into(),
            params,
            origin: Origin::at(o.loc.clone()),
        }));
        Ok(())
    }

    /// Our medium for a Mitsuba medium, made once per medium object;
    /// returns its name.
    fn medium(&mut self, o: &Rc<Obj>) -> Result<String> {
        let key = Rc::as_ptr(o);
        if let Some(n) = self.media.get(&key) {
            return Ok(n.clone());
        }
        if o.kind != "homogeneous" && o.kind != "heterogeneous" {
            return Err(Self::unsupported(o, &["homogeneous", "heterogeneous"], &[]));
        }
        let name = o.id.clone().unwrap_or_else(|| self.fresh("medium"));
        let mut p = Props::new(o);
        let mut params = Params::new();
        let heterogeneous = o.kind == "heterogeneous";
        // Mitsuba 3: sigma_t and albedo; 0.5: also sigma_a and sigma_s, and
        // densityMultiplier for scale.
        for (mname, ours) in [
            ("sigma_t", "sigma_t"),
            ("albedo", "albedo"),
            ("sigma_a", "sigma_a"),
            ("sigma_s", "sigma_s"),
            ("scale", "scale"),
            ("density_multiplier", "scale"),
        ] {
            if let Some(prop) = p.take(mname) {
                let v = match (&prop.value, ours) {
                    (Value::Float(x), "scale") => ParamValue::Float(*x),
                    (Value::Int(x), "scale") => ParamValue::Float(*x as f64),
                    (Value::Float(x), _) => ParamValue::Float(*x),
                    (Value::Int(x), _) => ParamValue::Float(*x as f64),
                    (Value::Rgb(c), _) if ours != "scale" => ParamValue::Rgb(*c),
                    _ => return Err(wrong(prop, "a float or a colour")),
                };
                params.set(ours, v, Some(prop.loc.clone()));
            }
        }
        self.no_effect(&mut p, &["sample_emitters"]);
        let mut boxes = Vec::new();
        for (cname, c) in &o.children {
            match c.tag.as_str() {
                "volume" if heterogeneous => self.volume(c, cname.as_deref(), &mut params, &mut boxes)?,
                "phase" => {
                    let mut pp = Props::new(c);
                    match c.kind.as_str() {
                        "isotropic" => {}
                        "hg" => {
                            params.set("phase", ParamValue::String("hg".into()), Some(c.loc.clone()));
                            let g = pp.float("g")?.unwrap_or(0.8);
                            params.set("g", ParamValue::Float(g), Some(c.loc.clone()));
                        }
                        _ => {
                            return Err(Self::unsupported(
                                c,
                                &["isotropic", "hg"],
                                &["rayleigh", "sggx", "blendphase", "tabphase"],
                            ))
                        }
                    }
                    self.finish(&pp, if c.kind == "hg" { &["g"] } else { &[] })?;
                }
                t => {
                    return Err(Error::at(
                        c.loc.clone(),
                        format!("a <{t}> inside a medium is not supported by caustic yet (constant coefficients only)"),
                    ))
                }
            }
        }
        self.finish(
            &p,
            &["sigma_t", "albedo", "sigma_a", "sigma_s", "scale", "density_multiplier", "sample_emitters"],
        )?;
        if heterogeneous && params.get("filename").is_none() {
            return Err(Error::at(
                o.loc.clone(),
                "medium 'heterogeneous' needs a gridvolume for its sigma_t (3) or density (0.5)",
            ));
        }
        // caustic looks an albedo grid up in the density's box.
        if let [(_, a), (_, b)] = boxes.as_slice() {
            let same = match (a, b) {
                (Some(a), Some(b)) => a.abs_diff_eq(*b, 1e-5),
                (None, None) => true,
                _ => false,
            };
            if !same {
                return Err(Error::at(
                    o.loc.clone(),
                    "medium 'heterogeneous': its albedo gridvolume must have the same to_world as its density",
                ));
            }
        }
        self.desc.media.push(ItemDesc {
            name: name.clone(),
            kind: if heterogeneous { "grid" } else { "homogeneous" }.into(),
            params,
            origin: Origin::at(o.loc.clone()),
        });
        self.media.insert(key, name.clone());
        Ok(name)
    }

    /// A heterogeneous medium's `<volume>`: the density grid (`sigma_t` in
    /// Mitsuba 3, `density` in 0.5; a `gridvolume`), a grid of albedos
    /// (`albedo`, a `gridvolume` over the same box) or a constant albedo
    /// (`constvolume`). A grid's box is recorded in `boxes` under its role,
    /// for the medium to check that the two grids agree.
    fn volume(
        &mut self,
        c: &Obj,
        name: Option<&str>,
        params: &mut Params,
        boxes: &mut Vec<(String, Option<Mat4>)>,
    ) -> Result<()> {
        let mut vp = Props::new(c);
        match (name, c.kind.as_str()) {
            (Some(role @ ("sigma_t" | "density" | "albedo")), "gridvolume") => {
                let f = vp.string("filename")?.ok_or_else(|| Error::at(c.loc.clone(), "gridvolume needs a filename"))?;
                let dir = c.loc.file.parent().unwrap_or(Path::new("")).to_path_buf();
                let file = ParamValue::String(dir.join(f).to_string_lossy().into_owned());
                let m = vp.transform("to_world")?;
                boxes.push((role.to_string(), m));
                if role == "albedo" {
                    params.set("albedo_filename", file, Some(c.loc.clone()));
                } else {
                    params.set("filename", file, None);
                    // Mitsuba 3 maps the unit cube by to_world; 0.5 uses the
                    // file's box (then to_world, which must be absent here).
                    if self.dialect == Dialect::V3 || m.is_some() {
                        let (min, max, rotation) = grid_box(&m.unwrap_or(Mat4::IDENTITY)).map_err(|why| {
                            Error::at(c.loc.clone(), format!("gridvolume: its to_world {why}"))
                        })?;
                        params.set("min", ParamValue::Rgb(min.to_array()), None);
                        params.set("max", ParamValue::Rgb(max.to_array()), None);
                        if let Some((axis, degrees)) = rotation {
                            params.set("rotate_axis", ParamValue::Rgb(axis.to_array()), None);
                            params.set("rotate_degrees", ParamValue::Float(degrees as f64), None);
                        }
                    }
                }
                self.no_effect(&mut vp, &["use_grid_bbox", "filter_type", "wrap_mode", "raw", "accel"]);
                self.finish(&vp, &["filename", "to_world", "use_grid_bbox", "filter_type", "wrap_mode", "raw", "accel"])
            }
            (Some("albedo"), "constvolume") => {
                let v = vp.color("value")?.unwrap_or([0.75; 3]);
                params.set("albedo", ParamValue::Rgb(v), None);
                self.finish(&vp, &["value"])
            }
            (n, k) => Err(Error::at(
                c.loc.clone(),
                format!(
                    "volume '{k}' as {}: supported are gridvolumes for sigma_t (density in 0.5) and albedo, and a constvolume or constant albedo",
                    n.unwrap_or("(unnamed)")
                ),
            )),
        }
    }

    fn sensor(&mut self, o: &Obj) -> Result<()> {
        if self.desc.camera.is_some() {
            return Err(Error::at(o.loc.clone(), "a second <sensor>: caustic renders one camera per scene"));
        }
        if o.kind != "perspective" && o.kind != "thinlens" {
            return Err(Self::unsupported(
                o,
                &["perspective", "thinlens"],
                &["orthographic", "radiancemeter", "irradiancemeter"],
            ));
        }
        let mut p = Props::new(o);
        let (mut width, mut height, mut filter) = (768u32, 576u32, PixelFilter::Box);
        let mut camera_medium = None;
        for (_, c) in &o.children {
            match c.tag.as_str() {
                "film" => (width, height, filter) = self.film(c)?,
                "sampler" => self.sampler(c)?,
                "medium" => camera_medium = Some(self.medium(c)?),
                _ => return Err(Error::at(c.loc.clone(), format!("a <{}> inside a sensor is not supported", c.tag))),
            }
        }
        let aspect = width as f64 / height as f64;
        let fov_x = match p.float("fov")? {
            Some(fov) => {
                let axis = p.string("fov_axis")?.unwrap_or("x");
                let t = (fov.to_radians() / 2.0).tan();
                let tx = match axis {
                    "x" => t,
                    "y" => t * aspect,
                    "diagonal" => t / (1.0 + 1.0 / (aspect * aspect)).sqrt(),
                    "smaller" if aspect > 1.0 => t * aspect,
                    "smaller" => t,
                    "larger" if aspect > 1.0 => t,
                    "larger" => t * aspect,
                    other => {
                        const AXES: [&str; 5] = ["x", "y", "diagonal", "smaller", "larger"];
                        return Err(Error::at(
                            o.loc.clone(),
                            format!("fov_axis '{other}': expected one of {}{}", AXES.join(", "), suggest(other, AXES)),
                        ));
                    }
                };
                2.0 * tx.atan()
            }
            None => {
                let f = p.string("focal_length")?.unwrap_or("50mm");
                let mm: f64 = f.trim_end_matches("mm").trim().parse().map_err(|_| {
                    Error::at(o.loc.clone(), format!("focal_length \"{f}\" is not a length in mm (e.g. \"50mm\")"))
                })?;
                let diag = 2.0 * ((36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan();
                2.0 * ((diag / 2.0).tan() / (1.0 + 1.0 / (aspect * aspect)).sqrt()).atan()
            }
        };
        let fovy = (2.0 * ((fov_x / 2.0).tan() / aspect).atan()).to_degrees() as f32;
        let m = p.transform("to_world")?.unwrap_or(Mat4::IDENTITY);
        // Mitsuba's camera looks down +z with +x to the image's left; ours
        // looks down -z with +x to the right.
        let ours = m * Mat4::from_scale(Vec3::new(-1.0, 1.0, -1.0));
        let (aperture, focus_distance) = if o.kind == "thinlens" {
            (p.float("aperture_radius")?.unwrap_or(0.03) as f32, Some(p.float("focus_distance")?.unwrap_or(0.0) as f32))
        } else {
            (0.0, None)
        };
        for clip in ["near_clip", "far_clip"] {
            if let Some(prop) = p.take(clip) {
                let msg = format!("sensor '{}': '{clip}' is not applied by caustic (nothing is clipped)", o.kind);
                self.warn(&prop.loc.clone(), msg);
            }
        }
        self.no_effect(&mut p, &["shutter_open", "shutter_close", "srf"]);
        if o.kind == "perspective" {
            // Read by Mitsuba's projective cameras; a pinhole has no focus.
            self.no_effect(&mut p, &["focus_distance"]);
        }
        let accepted = ["fov", "fov_axis", "focal_length", "to_world", "near_clip", "far_clip", "focus_distance"];
        let mut accepted = accepted.to_vec();
        if o.kind == "thinlens" {
            accepted.push("aperture_radius");
        }
        self.finish(&p, &accepted)?;
        self.desc.camera = Some(CameraDesc {
            eye: [0.0; 3],
            look_at: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            matrix: Some(matrix_rows(ours)),
            fovy,
            width,
            height,
            aperture,
            focus_distance,
            filter,
            medium: camera_medium,
        });
        Ok(())
    }

    /// A film's `rfilter`: box, tent and gaussian are ours; the others have
    /// negative lobes, which filter importance sampling cannot take.
    fn rfilter(&mut self, o: &Obj) -> Result<PixelFilter> {
        let mut p = Props::new(o);
        let f = match o.kind.as_str() {
            "box" => PixelFilter::Box,
            "tent" => PixelFilter::Tent { radius: p.float("radius")?.unwrap_or(1.0) as f32 },
            "gaussian" => PixelFilter::Gaussian { stddev: p.float("stddev")?.unwrap_or(0.5) as f32 },
            "mitchell" | "catmullrom" | "lanczos" => {
                let msg = format!(
                    "rfilter '{}' is not supported (it has negative lobes): rendered with a box filter",
                    o.kind
                );
                self.warn(&o.loc, msg);
                self.no_effect(&mut p, &["b", "c", "lobes", "radius"]);
                PixelFilter::Box
            }
            _ => {
                return Err(Self::unsupported(o, &["box", "tent", "gaussian"], &["mitchell", "catmullrom", "lanczos"]))
            }
        };
        let accepted: &[&str] = match o.kind.as_str() {
            "tent" => &["radius"],
            "gaussian" => &["stddev"],
            "box" => &[],
            _ => &["b", "c", "lobes", "radius"],
        };
        self.finish(&p, accepted)?;
        Ok(f)
    }

    fn film(&mut self, o: &Obj) -> Result<(u32, u32, PixelFilter)> {
        if o.kind != "hdrfilm" && o.kind != "ldrfilm" {
            return Err(Self::unsupported(o, &["hdrfilm", "ldrfilm"], &["specfilm", "mfilm"]));
        }
        let mut p = Props::new(o);
        let size = |p: &mut Props, n: &str, d: u32| -> Result<u32> {
            match p.int(n)? {
                None => Ok(d),
                Some(v) if (1..=1 << 16).contains(&v) => Ok(v as u32),
                Some(v) => Err(Error::at(o.loc.clone(), format!("film {n} {v} is out of range (1..65536)"))),
            }
        };
        let (w, h) = (size(&mut p, "width", 768)?, size(&mut p, "height", 576)?);
        for crop in ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"] {
            if let Some(prop) = p.take(crop) {
                return Err(Error::at(
                    prop.loc.clone(),
                    format!("film '{}': '{crop}' is not supported by caustic yet", o.kind),
                ));
            }
        }
        let mut filter = PixelFilter::Box;
        for (_, c) in &o.children {
            if c.tag == "rfilter" {
                filter = self.rfilter(c)?;
            }
        }
        const FORMAT: [&str; 12] = [
            "pixel_format",
            "component_format",
            "file_format",
            "banner",
            "high_quality_edges",
            "attach_log",
            "tonemap_method",
            "gamma",
            "exposure",
            "sample_border",
            "compact",
            "label",
        ];
        self.no_effect(&mut p, &FORMAT);
        let mut accepted = vec!["width", "height", "crop_offset_x", "crop_offset_y", "crop_width", "crop_height"];
        accepted.extend(FORMAT);
        self.finish(&p, &accepted)?;
        Ok((w, h, filter))
    }

    fn sampler(&mut self, o: &Obj) -> Result<()> {
        let mut p = Props::new(o);
        if let Some(n) = p.int("sample_count")? {
            let n = u32::try_from(n)
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| Error::at(o.loc.clone(), "sample_count must be positive"))?;
            self.desc.render.spp = Some(n);
        }
        if let Some(s) = p.int("seed")? {
            self.desc.render.seed = Some(s as u64);
        }
        let ours = if o.kind == "independent" { "independent" } else { "sobol" };
        if o.kind != "independent" {
            self.warn(&o.loc, format!("sampler '{}' is read as caustic's 'sobol' (the sample count is kept)", o.kind));
        }
        self.desc.render.sampler =
            Some(NamedDesc { kind: ours.into(), params: Params::new(), origin: Origin::at(o.loc.clone()) });
        self.no_effect(&mut p, &["scramble_seed", "jitter", "dimension", "pixel_samples"]);
        self.finish(&p, &["sample_count", "seed", "scramble_seed", "jitter", "dimension"])
    }

    fn integrator(&mut self, o: &Obj) -> Result<()> {
        let mut p = Props::new(o);
        let mut params = Params::new();
        let kind = match o.kind.as_str() {
            "path" | "direct" | "volpath" | "volpathmis" => {
                if o.kind != "direct" {
                    // Mitsuba counts path segments (1: emitters seen
                    // directly); we count scattering events (0: the same).
                    // Unbounded (-1) is 1000 events, where roulette has ended
                    // every path long before.
                    let depth = p.int("max_depth")?.unwrap_or(-1);
                    let ours = match depth {
                        -1 => 1000,
                        d if d >= 1 => (d - 1).min(10_000),
                        d => {
                            return Err(Error::at(
                                o.loc.clone(),
                                format!("max_depth {d}: Mitsuba takes -1 (unbounded) or 1 and more"),
                            ))
                        }
                    };
                    params.set("max_depth", ParamValue::Int(ours), None);
                    let rr = p.int("rr_depth")?.unwrap_or(5);
                    params.set("rr_depth", ParamValue::Int(rr.clamp(0, 10_000)), None);
                }
                if let Some(prop) = p.take("hide_emitters") {
                    if matches!(prop.value, Value::Bool(true)) {
                        return Err(Error::at(
                            prop.loc.clone(),
                            "hide_emitters = true is not supported by caustic yet",
                        ));
                    }
                }
                self.no_effect(&mut p, &["strict_normals", "emitter_samples", "bsdf_samples", "shading_samples"]);
                // Mitsuba's volpathmis is volpath with spectral MIS, which
                // ours always does.
                if o.kind == "volpathmis" {
                    "volpath".to_string()
                } else {
                    o.kind.clone()
                }
            }
            _ => {
                return Err(Self::unsupported(
                    o,
                    &["path", "direct", "volpath", "volpathmis"],
                    &["bdpt", "pssmlt", "mlt", "erpt", "ptracer", "aov", "moment"],
                ))
            }
        };
        let accepted: &[&str] = if kind != "direct" {
            &["max_depth", "rr_depth", "hide_emitters", "strict_normals"]
        } else {
            &["hide_emitters", "strict_normals", "emitter_samples", "bsdf_samples", "shading_samples"]
        };
        self.finish(&p, accepted)?;
        self.desc.integrator = Some(NamedDesc { kind, params, origin: Origin::at(o.loc.clone()) });
        Ok(())
    }
}

/// Mitsuba's `-D name=value` pairs from `name=value` strings.
pub fn parse_defines(items: &[String]) -> Result<Vec<(String, String)>> {
    items
        .iter()
        .map(|s| {
            s.split_once('=')
                .map(|(n, v)| (n.trim().to_string(), v.to_string()))
                .filter(|(n, _)| !n.is_empty())
                .ok_or_else(|| Error::new(ErrorKind::Invalid, format!("-D {s}: expected name=value")))
        })
        .collect()
}

/// A grid's box, `min` and `max`, and its turn about its centre (an axis
/// and degrees) if it turns.
type GridBox = (Vec3, Vec3, Option<(Vec3, f32)>);

/// A gridvolume's `to_world` (the unit cube to the world) as our grid's box
/// and rotation about its centre; or why not (a shear, a mirror, a zero
/// scale).
fn grid_box(m: &Mat4) -> std::result::Result<GridBox, &'static str> {
    let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    let size = Vec3::new(cols[0].length(), cols[1].length(), cols[2].length());
    if !(size.min_element() > 0.0) || !size.is_finite() || m.row(3) != glam::Vec4::W {
        return Err("is not an affine map of non-zero scales");
    }
    let unit = cols.map(|c| c / c.length());
    let dots = [unit[0].dot(unit[1]), unit[1].dot(unit[2]), unit[0].dot(unit[2])];
    if dots.iter().any(|d| d.abs() > 1e-4) {
        return Err("shears the box: rotations, scales and translations are supported");
    }
    let r = glam::Mat3::from_cols(unit[0], unit[1], unit[2]);
    if r.determinant() < 0.0 {
        return Err("mirrors the box: rotations, scales and translations are supported");
    }
    // world(u) = t + R (size * u); our box turns about its centre.
    let centre = m.w_axis.truncate() + r * (size * 0.5);
    Ok((centre - size * 0.5, centre + size * 0.5, turn(&r)))
}

/// Rotation `r` as a unit axis and degrees in (0, 180]; `None` for (nearly)
/// no turn.
fn turn(r: &glam::Mat3) -> Option<(Vec3, f32)> {
    let (axis, angle) = glam::Quat::from_mat3(r).to_axis_angle();
    let (axis, angle) =
        if angle > std::f32::consts::PI { (-axis, 2.0 * std::f32::consts::PI - angle) } else { (axis, angle) };
    (angle.abs() > 1e-6).then(|| (axis, angle.to_degrees()))
}
