//! The registries of every kind of named object, in one place: what a
//! scene build looks names up in, what a plugin's `build` fills, and what
//! `caustic plugins` lists.

use crate::bxdf::BxdfRegistry;
use crate::error::Result;
use crate::integrator::IntegratorRegistry;
use crate::light::LightRegistry;
use crate::light_sampler::LightSamplerRegistry;
use crate::medium::MediumRegistry;
use crate::registry::Registry;
use crate::sampler::SamplerRegistry;
use crate::texture::TextureRegistry;

/// One registry per kind of named object.
pub struct Registries {
    pub bxdfs: BxdfRegistry,
    pub textures: TextureRegistry,
    pub lights: LightRegistry,
    pub integrators: IntegratorRegistry,
    pub samplers: SamplerRegistry,
    pub light_samplers: LightSamplerRegistry,
    pub media: MediumRegistry,
}

impl Registries {
    pub fn empty() -> Registries {
        Registries {
            bxdfs: Registry::new("bxdf"),
            textures: Registry::new("texture"),
            lights: Registry::new("light"),
            integrators: Registry::new("integrator"),
            samplers: Registry::new("sampler"),
            light_samplers: Registry::new("light_sampler"),
            media: Registry::new("medium"),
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
        crate::sampler::register_builtins(&mut self.samplers)?;
        crate::light_sampler::register_builtins(&mut self.light_samplers)?;
        crate::medium::register_builtins(&mut self.media)?;
        Ok(())
    }

    /// Adds every entry of `other` (a plugin's), with `origin`, all or
    /// nothing: a name registered on both sides is an error and nothing is
    /// added. Returns `(kind, name)` of what was added.
    pub fn merge(&mut self, other: Registries, origin: &str) -> Result<Vec<(&'static str, String)>> {
        // Destructured so that a new kind of registry cannot be forgotten.
        let Registries { bxdfs, textures, lights, integrators, samplers, light_samplers, media } = other;
        self.bxdfs.clash(&bxdfs, origin)?;
        self.textures.clash(&textures, origin)?;
        self.lights.clash(&lights, origin)?;
        self.integrators.clash(&integrators, origin)?;
        self.samplers.clash(&samplers, origin)?;
        self.light_samplers.clash(&light_samplers, origin)?;
        self.media.clash(&media, origin)?;
        let mut added = Vec::new();
        let mut note = |kind: &'static str, names: Vec<String>| added.extend(names.into_iter().map(|n| (kind, n)));
        note(self.bxdfs.kind(), self.bxdfs.absorb(bxdfs, origin));
        note(self.textures.kind(), self.textures.absorb(textures, origin));
        note(self.lights.kind(), self.lights.absorb(lights, origin));
        note(self.integrators.kind(), self.integrators.absorb(integrators, origin));
        note(self.samplers.kind(), self.samplers.absorb(samplers, origin));
        note(self.light_samplers.kind(), self.light_samplers.absorb(light_samplers, origin));
        note(self.media.kind(), self.media.absorb(media, origin));
        Ok(added)
    }
}
