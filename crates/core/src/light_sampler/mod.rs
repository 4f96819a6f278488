//! Light samplers: which light next-event estimation samples from a
//! shading point.
//!
//! **Contract** (DESIGN.md). A light sampler gives
//! [`LightSampler::sample`]`(p, n, u) -> (light, pmf)` and
//! [`LightSampler::pmf`]`(p, n, light)`, and the two agree exactly (the
//! same float operations in the same order): the path tracer's MIS weight
//! on an emitter its BSDF sample hit uses the pmf the sampler would have
//! used from the vertex the ray left. `p` is the shading point and `n` its
//! shading normal, or zero where there is none (a point in a medium).
//! Callers with no shading point at all (a light path's first vertex) use
//! the point-free power choice, `Scene::emission_sampler`.
//! The pmf over all lights sums to 1 at every point where any light can
//! reach it, and is 0 for a light the sampler never picks there.
//!
//! | name | parameters | choice |
//! |---|---|---|
//! | `bvh` (default above two lights) | none | a light BVH (Conty Estevez & Kulla 2018, pbrt-v4's `BVHLightSampler`): importance from distance, orientation and the point's normal ([`bvh`]) |
//! | `power` | none | in proportion to emitted power, the same everywhere |
//! | `uniform` | none | every light alike |
//!
//! A scene that names none gets `bvh`, except a scene of at most
//! [`POWER_AT_MOST`] lights (a quad light), which gets `power`
//! ([`LightSamplerKind::default_for`]). At equal time the BVH has 0.2x
//! `power`'s relMSE on `scenes/many-lights.ron`, 0.53-0.80x on
//! `veach-mis` and 0.86x on the staircase; on the Cornell boxes (one
//! two-triangle light) its error per sample is `power`'s and it costs
//! 6-7% of the samples/s (docs/many-lights.md).
//!
//! Built-ins dispatch through the enum, like samplers; a plugin light
//! sampler would be one more variant (not offered yet: the registry maps
//! names to built-in kinds).
//!
//! Emission sampling (a light path's first vertex: BDPT, MLT) has no
//! shading point and always uses [`PowerLightSampler`], which every scene
//! carries as `Scene::emission_sampler` beside the chosen one.

pub mod bvh;
mod power;

pub use bvh::{BvhLightSampler, LightBounds};
pub use power::PowerLightSampler;

use crate::error::Result;
use crate::light::{Light, SceneSphere};
use crate::math::{Vec3, ONE_MINUS_EPSILON};
use crate::registry::{builtin, Registry};

/// What a registry entry makes: the kind, built for a scene's lights by
/// [`LightSampler::build`] (lights change on every rebuild, the choice of
/// sampler only when the scene says so).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightSamplerKind {
    Power,
    Uniform,
    Bvh,
}

impl LightSamplerKind {
    /// Every built-in, the default first.
    pub const ALL: [LightSamplerKind; 3] = [LightSamplerKind::Bvh, LightSamplerKind::Power, LightSamplerKind::Uniform];

    /// Its registry name (the one place each is spelled).
    pub const fn name(self) -> &'static str {
        match self {
            LightSamplerKind::Power => "power",
            LightSamplerKind::Uniform => "uniform",
            LightSamplerKind::Bvh => "bvh",
        }
    }

    /// What `caustic plugins` says of it.
    pub const fn doc(self) -> &'static str {
        match self {
            LightSamplerKind::Bvh => "a light BVH (Conty Estevez & Kulla 2018, as pbrt-v4): importance from distance, orientation cone and the point's normal",
            LightSamplerKind::Power => "in proportion to each light's emitted power, the same at every point",
            LightSamplerKind::Uniform => "every light with the same probability",
        }
    }
}

/// Registry names of the built-ins, the default first.
pub const NAMES: [&str; 3] =
    [LightSamplerKind::ALL[0].name(), LightSamplerKind::ALL[1].name(), LightSamplerKind::ALL[2].name()];

/// Scenes of at most this many lights that name no light sampler get
/// `power`: two triangles of one quad light are where a BVH only costs.
pub const POWER_AT_MOST: usize = 2;

impl LightSamplerKind {
    /// What a scene that names no light sampler gets, as the settings
    /// line says it: [`LightSamplerKind::default_for`] in words.
    pub fn default_rule() -> String {
        format!(
            "{}, or {} for at most {POWER_AT_MOST} lights",
            LightSamplerKind::ALL[0].name(),
            LightSamplerKind::Power.name()
        )
    }

    /// The light sampler of a scene of `lights` lights that names none.
    pub fn default_for(lights: usize) -> LightSamplerKind {
        if lights <= POWER_AT_MOST {
            LightSamplerKind::Power
        } else {
            LightSamplerKind::ALL[0]
        }
    }
}

impl std::str::FromStr for LightSamplerKind {
    type Err = String;
    /// A built-in's registry name (what a tool that has no registries,
    /// such as a bench variant, names one by).
    fn from_str(s: &str) -> std::result::Result<LightSamplerKind, String> {
        LightSamplerKind::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| {
            format!(
                "unknown light sampler '{s}': expected one of {}{}",
                NAMES.join(", "),
                crate::error::suggest(s, NAMES)
            )
        })
    }
}

pub type LightSamplerRegistry = Registry<LightSamplerKind, ()>;

#[derive(Clone, Debug)]
pub enum LightSampler {
    Power(PowerLightSampler),
    Uniform(UniformLightSampler),
    Bvh(BvhLightSampler),
}

impl LightSampler {
    pub fn build(kind: LightSamplerKind, lights: &[Light], sphere: &SceneSphere) -> LightSampler {
        match kind {
            LightSamplerKind::Power => LightSampler::Power(PowerLightSampler::new(lights, sphere)),
            LightSamplerKind::Uniform => LightSampler::Uniform(UniformLightSampler::new(lights.len())),
            LightSamplerKind::Bvh => LightSampler::Bvh(BvhLightSampler::new(lights, sphere)),
        }
    }

    pub fn kind(&self) -> LightSamplerKind {
        match self {
            LightSampler::Power(_) => LightSamplerKind::Power,
            LightSampler::Uniform(_) => LightSamplerKind::Uniform,
            LightSampler::Bvh(_) => LightSamplerKind::Bvh,
        }
    }

    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Its name, and for `bvh` the tree's size and depth.
    pub fn describe(&self) -> String {
        match self {
            LightSampler::Bvh(s) => format!("bvh ({} nodes, depth {})", s.len(), s.depth()),
            s => s.name().to_string(),
        }
    }

    /// No light can ever be chosen (no lights, or none that emits).
    pub fn is_empty(&self) -> bool {
        match self {
            LightSampler::Power(s) => s.is_empty(),
            LightSampler::Uniform(s) => s.is_empty(),
            LightSampler::Bvh(s) => s.is_empty(),
        }
    }

    /// A light for the shading point `p` with shading normal `n` (zero for
    /// none), and the probability it was chosen; `None` when no light can
    /// be chosen there.
    #[inline]
    pub fn sample(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32)> {
        self.choose(p, n, u).map(|(light, pmf, _)| (light, pmf))
    }

    /// [`LightSampler::sample`], with `u` stretched back to [0, 1) over
    /// the chosen light's share of it: given the choice, uniform and
    /// independent of it, so the same number can go on to pick the point
    /// on the light ("sample reuse", as Mitsuba 3 picks an emitter). With
    /// a stratified `u`, the points then stay stratified over the lights
    /// together instead of being a random subset per light.
    #[inline]
    pub fn choose(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32, f32)> {
        match self {
            LightSampler::Power(s) => s.choose(u),
            LightSampler::Uniform(s) => s.choose(u),
            LightSampler::Bvh(s) => s.choose(p, n, u),
        }
    }

    /// [`LightSampler::sample`] for each of `us` into `out` (the same
    /// answers bit for bit); the BVH answers them in one descent.
    pub fn sample_many(&self, p: Vec3, n: Vec3, us: &[f32], out: &mut [Option<(usize, f32)>]) {
        match self {
            LightSampler::Bvh(s) => s.sample_many(p, n, us, out),
            s => {
                for (o, &u) in out.iter_mut().zip(us) {
                    *o = s.sample(p, n, u);
                }
            }
        }
    }

    /// The probability that [`LightSampler::sample`] at (`p`, `n`) picks
    /// `light`.
    #[inline]
    pub fn pmf(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        match self {
            LightSampler::Power(s) => s.pmf(light),
            LightSampler::Uniform(s) => s.pmf(light),
            LightSampler::Bvh(s) => s.pmf(p, n, light),
        }
    }
}

/// Every light with the same probability, emitting or not.
#[derive(Clone, Copy, Debug, Default)]
pub struct UniformLightSampler {
    count: usize,
}

impl UniformLightSampler {
    pub fn new(count: usize) -> UniformLightSampler {
        UniformLightSampler { count }
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Index and probability of the chosen light.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        self.choose(u).map(|(i, p, _)| (i, p))
    }

    /// Index, probability and the remapped `u` ([`LightSampler::choose`]).
    #[inline]
    pub fn choose(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.count == 0 {
            return None;
        }
        let scaled = u * self.count as f32;
        let i = (scaled as usize).min(self.count - 1);
        Some((i, 1.0 / self.count as f32, (scaled - i as f32).clamp(0.0, ONE_MINUS_EPSILON)))
    }

    #[inline]
    pub fn pmf(&self, light: usize) -> f32 {
        if light < self.count {
            1.0 / self.count as f32
        } else {
            0.0
        }
    }
}

/// Why the entries have no registry conformance cases: the light sampler
/// tests check every built-in against the contract.
const TESTED: &str = "the light sampler tests check every built-in against the contract";

pub fn register_builtins(r: &mut LightSamplerRegistry) -> Result<()> {
    for kind in LightSamplerKind::ALL {
        r.register(kind.name(), builtin(kind.doc(), vec![], move |_, _| Ok(kind)).exempt(TESTED))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
