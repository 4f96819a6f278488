//! Participating media: the scene's `media` made through the medium
//! registry, each shape's interface (the media on its two sides) and the
//! camera's medium resolved to indices. Cheap: remade every build.

use super::geometry::RawGeometry;
use crate::desc::SceneDesc;
use crate::volume::VolumeFiles;
use caustic_core::bxdf::Material;
use caustic_core::error::{suggest, Error, ErrorKind, Result};
use caustic_core::medium::{Medium, MediumContext};
use caustic_core::registries::Registries;
use caustic_core::scene::{MediumInterface, NONE};
use std::sync::Arc;

pub(crate) struct Media {
    pub list: Vec<Medium>,
    pub names: Vec<String>,
    pub interfaces: Vec<MediumInterface>,
    /// Per shape, its index in `interfaces` (`NONE`: no boundary).
    pub shape_interface: Vec<u32>,
    pub camera: u32,
    /// Per material, the interior medium a random-walk material made
    /// (`NONE` for other materials).
    pub subsurface: Vec<u32>,
}

impl Media {
    /// The interface of a triangle in geometry slot `slot` with material
    /// `material`: a `subsurface` material's own medium inside (and the
    /// shape's exterior outside), else the shape's interface.
    pub fn of_slot(&mut self, geo: &RawGeometry, slot: u32, material: u32) -> u32 {
        let shape = geo.shape_slots.partition_point(|&s| s <= slot).saturating_sub(1);
        let own = self.shape_interface.get(shape).copied().unwrap_or(NONE);
        let Some(&inside) = self.subsurface.get(material as usize).filter(|&&m| m != NONE) else { return own };
        let exterior = self.interfaces.get(own as usize).map_or(NONE, |i| i.exterior);
        let interface = MediumInterface { interior: inside, exterior };
        self.intern(interface)
    }

    fn intern(&mut self, interface: MediumInterface) -> u32 {
        (self.interfaces.iter().position(|x| *x == interface).unwrap_or_else(|| {
            self.interfaces.push(interface);
            self.interfaces.len() - 1
        })) as u32
    }

    /// Makes the interior media of the random-walk materials (`subsurface`,
    /// a `principled` with `subsurface`).
    pub fn add_subsurface(&mut self, materials: &[Material], names: &[String]) {
        self.subsurface = materials
            .iter()
            .enumerate()
            .map(|(i, m)| match m.interior_medium() {
                Some(h) => {
                    self.list.push(Medium::Homogeneous(h));
                    self.names.push(format!("{}.interior", names.get(i).map_or("subsurface", String::as_str)));
                    (self.list.len() - 1) as u32
                }
                None => NONE,
            })
            .collect();
    }
}

pub(crate) fn build(
    desc: &SceneDesc,
    registries: &Registries,
    geo: &RawGeometry,
    volumes: &Arc<VolumeFiles>,
) -> Result<Media> {
    let ctx = MediumContext { volumes: volumes.clone() };
    let mut list = Vec::with_capacity(desc.media.len());
    let mut names: Vec<String> = Vec::with_capacity(desc.media.len());
    for m in &desc.media {
        let loc = m.origin.location();
        if names.contains(&m.name) {
            return Err(Error::new(ErrorKind::Duplicate, format!("medium '{}' is defined twice", m.name)).or_at(loc));
        }
        let mut medium = registries.media.create(&m.kind, &m.params, &ctx, &loc)?;
        // Made in world space; the scene is in render space.
        medium.translate(-geo.origin);
        list.push(medium);
        names.push(m.name.clone());
    }
    let index = |name: &Option<String>, what: &dyn Fn() -> String| -> Result<u32> {
        let Some(name) = name else { return Ok(NONE) };
        names.iter().position(|n| n == name).map(|i| i as u32).ok_or_else(|| {
            let msg = format!(
                "{} names medium '{name}', which the scene does not define{}",
                what(),
                suggest(name, names.iter().map(String::as_str))
            );
            Error::new(ErrorKind::UnknownName, msg)
        })
    };
    let mut interfaces: Vec<MediumInterface> = Vec::new();
    let mut shape_interface = Vec::with_capacity(desc.shapes.len());
    for (i, s) in desc.shapes.iter().enumerate() {
        let m = s.medium();
        if !m.is_boundary() {
            shape_interface.push(NONE);
            continue;
        }
        let what = || format!("shape {} ({})", i + 1, s.kind_name());
        let interface = MediumInterface { interior: index(&m.interior, &what)?, exterior: index(&m.exterior, &what)? };
        let at = interfaces.iter().position(|x| *x == interface).unwrap_or_else(|| {
            interfaces.push(interface);
            interfaces.len() - 1
        });
        shape_interface.push(at as u32);
    }
    let camera = index(&desc.camera.medium, &|| "the camera".to_string())?;
    Ok(Media { list, names, interfaces, shape_interface, camera, subsurface: Vec::new() })
}
