//! The course-homework XML: a `<camera>` and `<light mtlname= radiance=>`
//! elements as siblings (no root element), geometry from the OBJ of the same
//! base name as the XML (or the folder's only .obj).
//!
//! Both camera dialects are read:
//! - 2022+: `<camera type="perspective" width= height= fovy=>` with
//!   `<eye x= y= z=/>`, `<lookat .../>`, `<up .../>`;
//! - 2021: `<eye value="x, y, z"/>`, `<fovy value=/>`, `<width value=/>`,
//!   `<height value=/>` as children.
//!
//! Extra, optional: `<light ... two_sided="true"/>` for files whose lights
//! must emit on both sides.
//!
//! The native schema (the same as the RON one, see docs/scene-dsl.md) is
//! read from the same file, so a homework XML can gain an `<integrator>` or
//! a `<material>` override without leaving XML: `<render>`, `<integrator>`,
//! `<texture>`, `<material>`, `<shape>`, `<light type=..>`, `<include>`,
//! with parameters as `<float|integer|boolean|rgb|string name= value=/>`
//! and `<ref name= texture=/>`. When a file (with its includes) has no
//! `<shape>`, the OBJ of its own base name is the geometry.

use super::desc::{CameraDesc, FileDesc, ItemDesc, LightDesc, NamedDesc, RenderDesc, ShapeDesc, TransformOp};
use caustic_core::error::{suggest, Error, Location, Origin, Result};
use caustic_core::math::Rgb;
use caustic_core::registry::{ParamValue, Params};
use roxmltree::{Document, Node};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const TOP_LEVEL: [&str; 11] = [
    "camera",
    "light",
    "render",
    "integrator",
    "sampler",
    "light_sampler",
    "texture",
    "material",
    "medium",
    "shape",
    "include",
];

const ROOT_OPEN: &str = "<caustic-root>";

pub fn read_xml_file(path: &Path) -> Result<FileDesc> {
    let text = crate::limits::read_text(path, "a scene file")?;
    parse_xml(&text, path)
}

/// Parses scene XML text; `path` names the file in messages and anchors
/// relative paths. Includes are listed, not read (see [`crate::include`]).
pub fn parse_xml(text: &str, path: &Path) -> Result<FileDesc> {
    // The files have several top-level elements: wrap them in a root. The
    // root's opening tag goes right after the XML declaration, on its line,
    // so every later line keeps its number.
    crate::limits::check_xml_nesting(text, path)?;
    let (decl_end, wrapped) = wrap(text);
    let doc = Document::parse(&wrapped).map_err(|e| {
        let p = e.pos();
        let col = if p.row == 1 && p.col as usize > decl_end { p.col - ROOT_OPEN.len() as u32 } else { p.col };
        Error::at(Location::new(path, p.row, col), format!("malformed XML: {e}"))
    })?;
    let r = Reader { doc: &doc, path, decl_end };
    r.scene()
}

/// The homework layout: a scene file (with its includes merged) that names
/// no shapes means the OBJ of the same base name beside it.
pub fn add_homework_obj(desc: &mut FileDesc, path: &Path) -> Result<()> {
    if desc.shapes.is_empty() {
        desc.shapes.push(ShapeDesc::Obj {
            path: find_obj(path)?,
            materials: BTreeMap::new(),
            transform: Vec::new(),
            medium: Default::default(),
        });
    }
    Ok(())
}

fn wrap(text: &str) -> (usize, String) {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let decl_end = if text.trim_start().starts_with("<?xml") { text.find("?>").map(|i| i + 2).unwrap_or(0) } else { 0 };
    let mut s = String::with_capacity(text.len() + 32);
    s.push_str(&text[..decl_end]);
    s.push_str(ROOT_OPEN);
    s.push_str(&text[decl_end..]);
    s.push_str("</caustic-root>");
    (decl_end, s)
}

struct Reader<'a, 'i> {
    doc: &'a Document<'i>,
    path: &'a Path,
    decl_end: usize,
}

impl<'a, 'i> Reader<'a, 'i> {
    fn loc(&self, node: Node) -> Location {
        self.loc_at(node.range().start)
    }

    fn loc_at(&self, pos: usize) -> Location {
        let p = self.doc.text_pos_at(pos);
        let col = if p.row == 1 && p.col as usize > self.decl_end { p.col - ROOT_OPEN.len() as u32 } else { p.col };
        Location::new(self.path, p.row, col)
    }

    fn attr_loc(&self, node: Node, name: &str) -> Location {
        match node.attribute_node(name) {
            Some(a) => self.loc_at(a.range_value().start),
            None => self.loc(node),
        }
    }

    fn err(&self, node: Node, msg: impl Into<String>) -> Error {
        Error::at(self.loc(node), msg)
    }

    fn scene(&self) -> Result<FileDesc> {
        let root = self.doc.root_element();
        let dir = self.path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut d = FileDesc::default();
        for el in root.children().filter(|n| n.is_element()) {
            match el.tag_name().name() {
                "camera" => {
                    if d.camera.is_some() {
                        return Err(self.err(el, "a second <camera>: a scene has exactly one"));
                    }
                    d.camera = Some(self.camera(el)?);
                }
                "light" => d.lights.push(self.light(el)?),
                "render" => {
                    let sampler = d.render.sampler.take();
                    let light_sampler = d.render.light_sampler.take();
                    d.render = self.render(el)?;
                    d.render.sampler = sampler;
                    d.render.light_sampler = light_sampler;
                }
                "integrator" | "sampler" | "light_sampler" => {
                    self.check_attrs(el, &["type"])?;
                    let named = NamedDesc {
                        kind: self.req_attr(el, "type")?.to_string(),
                        params: self.params(el)?,
                        origin: Origin::at(self.loc(el)),
                    };
                    match el.tag_name().name() {
                        "integrator" => d.integrator = Some(named),
                        "sampler" => d.render.sampler = Some(named),
                        _ => d.render.light_sampler = Some(named),
                    }
                }
                "texture" | "material" | "medium" => {
                    self.check_attrs(el, &["name", "type"])?;
                    let item = ItemDesc {
                        name: self.req_attr(el, "name")?.to_string(),
                        kind: self.req_attr(el, "type")?.to_string(),
                        params: self.params(el)?,
                        origin: Origin::at(self.loc(el)),
                    };
                    match el.tag_name().name() {
                        "texture" => d.textures.push(item),
                        "material" => d.materials.push(item),
                        _ => d.media.push(item),
                    }
                }
                "shape" => d.shapes.push(self.shape(el)?),
                "include" => {
                    self.check_attrs(el, &["filename"])?;
                    d.include.push(PathBuf::from(self.req_attr(el, "filename")?));
                }
                other => {
                    return Err(self.err(
                        el,
                        format!(
                            "unexpected element <{other}>: expected one of {}{}",
                            TOP_LEVEL.join(", "),
                            suggest(other, TOP_LEVEL)
                        ),
                    ))
                }
            }
        }
        super::ron::resolve_paths(&mut d, &dir);
        Ok(d)
    }

    fn req_attr(&self, el: Node<'a, 'i>, name: &str) -> Result<&'a str> {
        el.attribute(name).ok_or_else(|| self.err(el, format!("<{}> has no {name} attribute", el.tag_name().name())))
    }

    fn render(&self, el: Node) -> Result<RenderDesc> {
        self.check_attrs(el, &["spp", "max_depth", "seed", "max_time"])?;
        Ok(RenderDesc {
            spp: self.opt_num(el, "spp")?,
            max_depth: self.opt_num(el, "max_depth")?,
            seed: self.opt_num(el, "seed")?,
            max_time: self.opt_num(el, "max_time")?,
            sampler: None,
            light_sampler: None,
        })
    }

    /// `<float|integer|boolean|rgb|string name= value=/>` and `<ref name= texture=/>` children.
    fn params(&self, el: Node) -> Result<Params> {
        let mut p = Params::new();
        for c in el.children().filter(|n| n.is_element()) {
            let tag = c.tag_name().name();
            if tag == "ref" {
                self.check_attrs(c, &["name", "texture"])?;
                let name = self.req_attr(c, "name")?;
                p.set(
                    name,
                    ParamValue::Texture { texture: self.req_attr(c, "texture")?.to_string() },
                    Some(self.loc(c)),
                );
                continue;
            }
            const KINDS: [&str; 7] = ["float", "integer", "boolean", "rgb", "vector", "string", "ref"];
            if !KINDS[..6].contains(&tag) {
                return Err(self.err(
                    c,
                    format!(
                        "unexpected element <{tag}> in <{}>: expected a parameter ({}){}",
                        el.tag_name().name(),
                        KINDS.join(", "),
                        suggest(tag, KINDS)
                    ),
                ));
            }
            self.check_attrs(c, &["name", "value"])?;
            let name = self.req_attr(c, "name")?;
            let text = self.req_attr(c, "value")?;
            let loc = self.attr_loc(c, "value");
            let bad = |what: &str| Error::at(loc.clone(), format!("{tag} '{name}' value=\"{text}\" is not {what}"));
            let v = match tag {
                "float" => ParamValue::Float(text.trim().parse().map_err(|_| bad("a number"))?),
                "integer" => ParamValue::Int(text.trim().parse().map_err(|_| bad("an integer"))?),
                "boolean" => ParamValue::Bool(match text.trim() {
                    "true" => true,
                    "false" => false,
                    _ => return Err(bad("true or false")),
                }),
                "rgb" | "vector" => {
                    let v = parse_list(text, &loc)?;
                    match v.as_slice() {
                        [r, g, b] => ParamValue::Rgb([*r, *g, *b]),
                        [x] => ParamValue::Rgb([*x; 3]),
                        _ => return Err(bad("3 numbers (r, g, b)")),
                    }
                }
                _ => ParamValue::String(text.to_string()),
            };
            p.set(name, v, Some(self.loc(c)));
        }
        Ok(p)
    }

    fn shape(&self, el: Node) -> Result<ShapeDesc> {
        const TYPES: [&str; 3] = ["obj", "sphere", "quad"];
        let kind = self.req_attr(el, "type")?;
        let mut transform = Vec::new();
        let mut materials = BTreeMap::new();
        for c in el.children().filter(|n| n.is_element()) {
            let tag = c.tag_name().name();
            match tag {
                "translate" | "scale" => {
                    self.check_attrs(c, &["value", "x", "y", "z"])?;
                    let v = self.vec3(c)?;
                    transform.push(if tag == "translate" { TransformOp::Translate(v) } else { TransformOp::Scale(v) });
                }
                "rotate" => {
                    self.check_attrs(c, &["axis", "degrees"])?;
                    let loc = self.attr_loc(c, "axis");
                    let a = parse_list(self.req_attr(c, "axis")?, &loc)?;
                    if a.len() != 3 {
                        return Err(Error::at(loc, "axis: expected 3 numbers"));
                    }
                    let degrees =
                        self.opt_num(c, "degrees")?.ok_or_else(|| self.err(c, "<rotate> has no degrees attribute"))?;
                    transform.push(TransformOp::Rotate { axis: [a[0], a[1], a[2]], degrees });
                }
                "matrix" => transform.push(TransformOp::Matrix(self.matrix(c)?)),
                "override" if kind == "obj" => {
                    self.check_attrs(c, &["mtl", "material"])?;
                    materials.insert(self.req_attr(c, "mtl")?.to_string(), self.req_attr(c, "material")?.to_string());
                }
                other => {
                    return Err(self.err(
                        c,
                        format!(
                            "unexpected element <{other}> in <shape>: expected translate, rotate, scale, matrix{}",
                            if kind == "obj" { " or override" } else { "" }
                        ),
                    ))
                }
            }
        }
        // The media on the shape's two sides (exterior: the side its
        // normals face), as RON's `medium: (interior, exterior)`.
        let medium = crate::desc::MediumInterfaceDesc {
            interior: el.attribute("interior").map(str::to_string),
            exterior: el.attribute("exterior").map(str::to_string),
        };
        Ok(match kind {
            "obj" => {
                self.check_attrs(el, &["type", "filename", "interior", "exterior"])?;
                ShapeDesc::Obj { path: PathBuf::from(self.req_attr(el, "filename")?), materials, transform, medium }
            }
            "sphere" => {
                self.check_attrs(el, &["type", "center", "radius", "material", "interior", "exterior"])?;
                let loc = self.attr_loc(el, "center");
                let c = el.attribute("center").map(|t| parse_list(t, &loc)).transpose()?.unwrap_or(vec![0.0; 3]);
                if c.len() != 3 {
                    return Err(Error::at(loc, "center: expected 3 numbers"));
                }
                let radius = self.opt_num(el, "radius")?.unwrap_or(1.0);
                ShapeDesc::Sphere {
                    center: [c[0], c[1], c[2]],
                    radius,
                    material: self.req_attr(el, "material")?.to_string(),
                    transform,
                    medium,
                }
            }
            "quad" => {
                self.check_attrs(el, &["type", "material", "interior", "exterior"])?;
                ShapeDesc::Quad { material: self.req_attr(el, "material")?.to_string(), transform, medium }
            }
            other => {
                return Err(Error::at(
                    self.attr_loc(el, "type"),
                    format!(
                        "unknown shape type '{other}': expected one of {}{}",
                        TYPES.join(", "),
                        suggest(other, TYPES)
                    ),
                ))
            }
        })
    }

    fn matrix(&self, el: Node) -> Result<[[f32; 4]; 4]> {
        self.check_attrs(el, &["value"])?;
        let loc = self.attr_loc(el, "value");
        let v = parse_list(self.req_attr(el, "value")?, &loc)?;
        if v.len() != 16 {
            return Err(Error::at(loc, format!("matrix has {} numbers: expected 16 (row-major 4x4)", v.len())));
        }
        Ok([
            [v[0], v[1], v[2], v[3]],
            [v[4], v[5], v[6], v[7]],
            [v[8], v[9], v[10], v[11]],
            [v[12], v[13], v[14], v[15]],
        ])
    }

    fn camera(&self, el: Node) -> Result<CameraDesc> {
        if let Some(t) = el.attribute("type") {
            if t != "perspective" {
                return Err(Error::at(
                    self.attr_loc(el, "type"),
                    format!("camera type '{t}' is not supported: expected 'perspective'"),
                ));
            }
        }
        self.check_attrs(el, &["type", "width", "height", "fovy", "aperture", "focus_distance", "medium"])?;
        let mut matrix = None;
        let mut eye = None;
        let mut look_at = None;
        let mut up = None;
        let mut fovy = self.opt_num::<f32>(el, "fovy")?;
        let mut width = self.opt_num::<u32>(el, "width")?;
        let mut height = self.opt_num::<u32>(el, "height")?;
        for c in el.children().filter(|n| n.is_element()) {
            match c.tag_name().name() {
                "eye" => eye = Some(self.vec3(c)?),
                "lookat" => look_at = Some(self.vec3(c)?),
                "up" => up = Some(self.vec3(c)?),
                "matrix" => matrix = Some(self.matrix(c)?),
                "fovy" => fovy = Some(self.value_num(c)?),
                "width" => width = Some(self.value_num(c)?),
                "height" => height = Some(self.value_num(c)?),
                other => {
                    return Err(self.err(
                        c,
                        format!(
                            "unexpected element <{other}> in <camera>: expected one of eye, lookat, up, matrix, fovy, width, height{}",
                            suggest(other, ["eye", "lookat", "up", "matrix", "fovy", "width", "height"])
                        ),
                    ))
                }
            }
        }
        let need = |what: &str| self.err(el, format!("<camera> has no {what}"));
        let with_matrix = matrix.is_some();
        let cam = CameraDesc {
            eye: if with_matrix { eye.unwrap_or_default() } else { eye.ok_or_else(|| need("<eye>"))? },
            look_at: if with_matrix {
                look_at.unwrap_or([0.0, 0.0, -1.0])
            } else {
                look_at.ok_or_else(|| need("<lookat>"))?
            },
            up: if with_matrix { up.unwrap_or([0.0, 1.0, 0.0]) } else { up.ok_or_else(|| need("<up>"))? },
            matrix,
            fovy: fovy.ok_or_else(|| need("fovy"))?,
            width: width.ok_or_else(|| need("width"))?,
            height: height.ok_or_else(|| need("height"))?,
            aperture: self.opt_num(el, "aperture")?.unwrap_or(0.0),
            focus_distance: self.opt_num(el, "focus_distance")?,
            filter: Default::default(),
            medium: el.attribute("medium").map(str::to_string),
        };
        if !(cam.fovy > 0.0 && cam.fovy < 180.0) {
            return Err(self.err(el, format!("fovy {} is out of range: expected degrees in (0, 180)", cam.fovy)));
        }
        if cam.width == 0 || cam.height == 0 {
            return Err(self.err(el, "width and height must be positive"));
        }
        let (e, l, u) = (glam::Vec3::from(cam.eye), glam::Vec3::from(cam.look_at), glam::Vec3::from(cam.up));
        let f = l - e;
        if !with_matrix && (!(f.length_squared() > 0.0) || !(f.cross(u).length_squared() > 0.0)) {
            return Err(self.err(el, "degenerate camera: eye equals lookat, or up is parallel to the view direction"));
        }
        Ok(cam)
    }

    fn light(&self, el: Node) -> Result<LightDesc> {
        if let Some(kind) = el.attribute("type") {
            self.check_attrs(el, &["type"])?;
            return Ok(LightDesc::Named(NamedDesc {
                kind: kind.to_string(),
                params: self.params(el)?,
                origin: Origin::at(self.loc(el)),
            }));
        }
        self.check_attrs(el, &["mtlname", "radiance", "two_sided"])?;
        let material = el
            .attribute("mtlname")
            .ok_or_else(|| self.err(el, "<light> has no mtlname attribute: expected the MTL material that emits"))?
            .trim()
            .to_string();
        let rad_text = el
            .attribute("radiance")
            .ok_or_else(|| self.err(el, "<light> has no radiance attribute: expected \"r, g, b\""))?;
        let loc = self.attr_loc(el, "radiance");
        let v = parse_list(rad_text, &loc)?;
        let radiance = match v.as_slice() {
            [r, g, b] => Rgb::new(*r, *g, *b),
            [x] => Rgb::splat(*x),
            _ => return Err(Error::at(loc, format!("radiance has {} numbers: expected 3 (r, g, b)", v.len()))),
        };
        if !radiance.is_finite() || radiance.0.iter().any(|&c| c < 0.0) {
            return Err(Error::at(loc, "radiance must be finite and non-negative"));
        }
        let two_sided = match el.attribute("two_sided") {
            None => false,
            Some("true") | Some("1") => true,
            Some("false") | Some("0") => false,
            Some(o) => {
                return Err(Error::at(
                    self.attr_loc(el, "two_sided"),
                    format!("two_sided='{o}': expected true or false"),
                ))
            }
        };
        Ok(LightDesc::Area { material, radiance, two_sided, origin: Origin::at(self.loc(el)) })
    }

    fn check_attrs(&self, el: Node, allowed: &[&str]) -> Result<()> {
        for a in el.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(Error::at(
                    self.loc_at(a.range().start),
                    format!(
                        "unknown attribute '{}' on <{}>: expected one of {}{}",
                        a.name(),
                        el.tag_name().name(),
                        allowed.join(", "),
                        suggest(a.name(), allowed.iter().copied())
                    ),
                ));
            }
        }
        Ok(())
    }

    fn opt_num<T: std::str::FromStr>(&self, el: Node, name: &str) -> Result<Option<T>> {
        match el.attribute(name) {
            None => Ok(None),
            Some(s) => s.trim().parse().map(Some).map_err(|_| {
                Error::at(self.attr_loc(el, name), format!("{name}=\"{s}\" is not a valid {}", type_word::<T>()))
            }),
        }
    }

    /// `<x value="..."/>` (2021 dialect).
    fn value_num<T: std::str::FromStr>(&self, el: Node) -> Result<T> {
        match self.opt_num(el, "value")? {
            Some(v) => Ok(v),
            None => Err(self.err(el, format!("<{}> has no value attribute", el.tag_name().name()))),
        }
    }

    /// `<eye x= y= z=/>` or `<eye value="x, y, z"/>`.
    fn vec3(&self, el: Node) -> Result<[f32; 3]> {
        self.check_attrs(el, &["x", "y", "z", "value"])?;
        let name = el.tag_name().name();
        let v = if let Some(s) = el.attribute("value") {
            let loc = self.attr_loc(el, "value");
            let v = parse_list(s, &loc)?;
            if v.len() != 3 {
                return Err(Error::at(loc, format!("<{name} value=\"{s}\"> has {} numbers: expected 3", v.len())));
            }
            [v[0], v[1], v[2]]
        } else {
            let mut out = [0.0; 3];
            for (i, k) in ["x", "y", "z"].iter().enumerate() {
                out[i] = self.opt_num(el, k)?.ok_or_else(|| self.err(el, format!("<{name}> has no {k} attribute")))?;
            }
            out
        };
        if v.iter().any(|c| !c.is_finite()) {
            return Err(self.err(el, format!("<{name}> has a non-finite coordinate")));
        }
        Ok(v)
    }
}

fn type_word<T>() -> &'static str {
    let n = std::any::type_name::<T>();
    if n.contains("f32") || n.contains("f64") {
        "number"
    } else {
        "non-negative integer"
    }
}

/// Numbers separated by commas and/or whitespace (the files use ",", ", ",
/// line breaks and trailing spaces).
fn parse_list(s: &str, loc: &Location) -> Result<Vec<f32>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f32>().map_err(|_| Error::at(loc.clone(), format!("'{t}' is not a number (in \"{}\")", s.trim())))
        })
        .collect()
}

/// NAME.obj beside NAME.xml, else the folder's only .obj.
pub fn find_obj(xml: &Path) -> Result<PathBuf> {
    let same = xml.with_extension("obj");
    if same.is_file() {
        return Ok(same);
    }
    let dir = xml.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut objs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj")))
        .collect();
    objs.sort();
    match objs.len() {
        1 => Ok(objs.pop().unwrap()),
        0 => Err(Error::at(
            Location::file(xml),
            format!("no geometry: expected {} or a single .obj file in {}", same.display(), dir.display()),
        )),
        n => Err(Error::at(
            Location::file(xml),
            format!("{} is missing and {} holds {n} .obj files: expected exactly one", same.display(), dir.display()),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<crate::desc::SceneDesc> {
        // find_obj needs a folder with an OBJ: use a temp dir.
        let dir = std::env::temp_dir().join(format!("caustic-xml-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("s.obj"), "").unwrap();
        let path = dir.join("s.xml");
        let mut desc = parse_xml(s, &path)?;
        add_homework_obj(&mut desc, &path)?;
        desc.into_scene(&path)
    }

    #[test]
    fn reads_the_2022_dialect_with_crlf_and_multiline_radiance() {
        let s = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\r\n<camera type=\"perspective\" width=\"1280\" height=\"720\" fovy=\"42.9957\">\r\n\t<eye x=\"1\" y=\"2\" z=\"3\"/> \r\n\t<lookat x=\"0\" y=\"2\" z=\"0\"/>\r\n\t<up x=\"0.0\" y=\"1.0\" z=\"0.0\"/>\r\n</camera>\r\n<light mtlname=\"leftLight\" radiance=\"2.74,\r\n                2.15,\r\n  0.92 \"/>";
        let d = parse(s).unwrap();
        assert_eq!(d.camera.eye, [1.0, 2.0, 3.0]);
        assert_eq!((d.camera.width, d.camera.height, d.camera.fovy), (1280, 720, 42.9957));
        match &d.lights[0] {
            LightDesc::Area { material, radiance, two_sided, .. } => {
                assert_eq!(material, "leftLight");
                assert_eq!(*radiance, Rgb::new(2.74, 2.15, 0.92));
                assert!(!two_sided);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn reads_the_2021_dialect() {
        let s = "<?xml version=\"1.0\"?>\n<camera type=\"perspective\">\n\t<eye value=\" 0.0, 2.0, 15.0\"/>\n\t<lookat value=\"0, 1.69521, 14.0476\"/>\n\t<up value=\"0.0,0.952421,-0.304787\"/>\n\t<fovy value=\"27.3909\"/>\n\t<width value=\"1200\"/>\n\t<height value=\"900\"/>\n</camera>\n<light mtlname=\"Light3\" radiance=\"11.1111, 11.1111, 11.1111 \"/>";
        let d = parse(s).unwrap();
        assert_eq!(d.camera.eye, [0.0, 2.0, 15.0]);
        assert_eq!((d.camera.width, d.camera.height), (1200, 900));
        assert_eq!(d.lights.len(), 1);
    }

    #[test]
    fn errors_name_line_column_and_expectation() {
        let s = "<?xml version=\"1.0\"?>\n<camera type=\"perspective\" width=\"12x\" height=\"7\" fovy=\"40\">\n</camera>\n";
        let e = parse(s).unwrap_err().to_string();
        assert!(e.contains("s.xml:2:35") && e.contains("width=\"12x\" is not a valid non-negative integer"), "{e}");

        let s = "<camera width=\"1\" height=\"1\" fovy=\"40\"><eye x=\"0\" y=\"0\" z=\"0\"/><lookt x=\"0\" y=\"0\" z=\"1\"/></camera>";
        let e = parse(s).unwrap_err().to_string();
        assert!(e.contains(":1:64") && e.contains("did you mean 'lookat'"), "{e}");

        let s = "<?xml version=\"1.0\"?>\n<camera>\n<eye x=\"0\" y=\"0\" z=\"0\">\n</camera>";
        let e = parse(s).unwrap_err().to_string();
        assert!(e.contains("s.xml:4:") && e.contains("malformed XML"), "{e}");

        let s = "<camera width=\"1\" height=\"1\" fovy=\"40\"><eye x=\"0\" y=\"0\" z=\"0\"/><lookat x=\"0\" y=\"0\" z=\"1\"/><up x=\"0\" y=\"1\" z=\"0\"/></camera>\n<light mtlname=\"L\" radiance=\"1, 2\"/>";
        let e = parse(s).unwrap_err().to_string();
        assert!(e.contains(":2:30") && e.contains("expected 3"), "{e}");
    }
}
