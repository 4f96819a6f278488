//! Samplers: the numbers in [0, 1) that integrators turn into film
//! positions, lens points, light and BSDF samples.
//!
//! **Contract** (DESIGN.md). A value is a pure function of (seed, pixel,
//! sample index, dimension): no state survives from one sample to the next,
//! nothing depends on the thread, the tile order, the pass size or the
//! render's total sample count. So an image is the same on any thread
//! count, and samples N..M of one render are exactly samples N..M of a
//! longer one (sharded renders merge bit for bit).
//!
//! | name | parameters | values |
//! |---|---|---|
//! | `sobol` (default) | `stratified_dims` = 1024 | padded Owen-scrambled Sobol' (Burley 2020), [`sobol`] |
//! | `independent` | none | PCG32 per (seed, pixel, index), caustic's values before samplers, [`independent`] |
//!
//! **Use.** One sampler per thread (clone it; it is a few words, nothing is
//! allocated). Per sample: [`Sampler::start_pixel_sample`], then
//! [`Sampler::pixel_2d`] (dimensions 0 and 1), then [`Sampler::next_1d`] /
//! [`Sampler::next_2d`], which take one and two dimensions in order.
//! [`Sampler::set_dimension`] jumps to a dimension, so that a draw has the
//! same dimension in every sample of a pixel even when earlier draws were
//! skipped; [`layout`] is the path tracer's allocation. The `independent`
//! sampler ignores jumps (see its doc).
//!
//! Built-ins dispatch through the enum; a plugin sampler would be one more
//! variant holding a `Box<dyn ...>` (DESIGN.md: `dyn` is for plugins only).

pub mod independent;
pub mod layout;
mod owen;
pub mod primary;
pub mod sobol;

#[cfg(test)]
pub(crate) mod tests;

pub use independent::IndependentSampler;
pub use owen::owen_scramble;
pub use primary::PrimarySampler;
pub use sobol::{sobol_2d, SobolSampler, DEFAULT_STRATIFIED_DIMS};

use crate::error::Result;
use crate::math::hash_u64;
use crate::registry::{builtin, param, ParamKind, ParamValue, Registry};

/// Registry names of the built-ins, the default first.
pub const NAMES: [&str; 2] = ["sobol", "independent"];

#[derive(Clone, Debug)]
pub enum Sampler {
    Independent(IndependentSampler),
    Sobol(SobolSampler),
    /// Values from a vector an integrator holds (Markov chains over sample
    /// space); no pixel or index enters them.
    Primary(PrimarySampler),
}

impl Sampler {
    pub fn independent(seed: u64) -> Sampler {
        Sampler::Independent(IndependentSampler::new(seed))
    }

    /// `stratified_dims`: dimensions below it are stratified; the default is
    /// [`DEFAULT_STRATIFIED_DIMS`].
    pub fn sobol(seed: u64, stratified_dims: u32) -> Sampler {
        Sampler::Sobol(SobolSampler::new(seed, stratified_dims))
    }

    /// The same sampler for another seed (a render's seed is known per
    /// pass, the sampler's kind when the scene is built).
    pub fn with_seed(&self, seed: u64) -> Sampler {
        match self {
            Sampler::Independent(_) => Sampler::independent(seed),
            Sampler::Sobol(s) => Sampler::sobol(seed, s.stratified_dims),
            Sampler::Primary(p) => Sampler::Primary(PrimarySampler::new(p.values.clone(), seed)),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Independent(_) => "independent",
            Sampler::Sobol(_) => "sobol",
            Sampler::Primary(_) => "primary",
        }
    }

    pub fn seed(&self) -> u64 {
        match self {
            Sampler::Independent(s) => s.seed,
            Sampler::Sobol(s) => s.seed,
            Sampler::Primary(p) => p.seed,
        }
    }

    /// Starts sample `index` of `pixel` at dimension 0.
    #[inline]
    pub fn start_pixel_sample(&mut self, pixel: [u32; 2], index: u32) {
        match self {
            Sampler::Independent(s) => s.start_pixel_sample(pixel, index),
            Sampler::Sobol(s) => s.start_pixel_sample(pixel, index),
            Sampler::Primary(p) => p.restart(),
        }
    }

    /// The film position within the pixel: dimensions 0 and 1. Call it
    /// first, right after [`Sampler::start_pixel_sample`].
    #[inline]
    pub fn pixel_2d(&mut self) -> [f32; 2] {
        self.set_dimension(layout::PIXEL);
        self.next_2d()
    }

    /// One value; takes one dimension.
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.next_1d(),
            Sampler::Sobol(s) => s.next_1d(),
            Sampler::Primary(p) => p.next_1d(),
        }
    }

    /// Two values stratified together; always takes two dimensions.
    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        match self {
            Sampler::Independent(s) => s.next_2d(),
            Sampler::Sobol(s) => s.next_2d(),
            Sampler::Primary(p) => p.next_2d(),
        }
    }

    /// The next draw takes dimension `dim` (ignored by `independent`).
    #[inline]
    pub fn set_dimension(&mut self, dim: u32) {
        match self {
            Sampler::Independent(_) => {}
            Sampler::Sobol(s) => s.set_dimension(dim),
            Sampler::Primary(p) => p.set_dimension(dim),
        }
    }
}

/// Sampler factories take no context: the seed is the render's, given per
/// pass through [`Sampler::with_seed`].
pub type SamplerRegistry = Registry<Sampler, ()>;

/// The default when a scene names none.
pub const DEFAULT: &str = NAMES[0];

/// Why the sampler entries have no conformance cases: `sampler::tests`
/// checks the contract (purity, nets, uniformity, decorrelation) on both.
const TESTED: &str = "the sampler tests check every built-in against the contract";

pub fn register_builtins(r: &mut SamplerRegistry) -> Result<()> {
    let dims = param(
        "stratified_dims",
        ParamKind::Int,
        ParamValue::Int(DEFAULT_STRATIFIED_DIMS as i64),
        "dimensions stratified; later ones draw hashed independent values",
    )
    .range(0.0, u32::MAX as f64);
    r.register(
        "sobol",
        builtin(
            "padded Owen-scrambled Sobol' (Burley 2020): stratified 1D and 2D draws, independent of spp",
            vec![dims],
            |p, _| Ok(Sampler::sobol(0, p.int("stratified_dims") as u32)),
        )
        .exempt(TESTED),
    )?;
    r.register(
        "independent",
        builtin(
            "independent uniform values: PCG32 per (seed, pixel, sample), caustic's values before samplers",
            vec![],
            |_, _| Ok(Sampler::independent(0)),
        )
        .exempt(TESTED),
    )
}

/// `sobol` with seed 0 and its default parameters.
impl Default for Sampler {
    fn default() -> Sampler {
        Sampler::sobol(0, DEFAULT_STRATIFIED_DIMS)
    }
}

/// The per-pixel key, as caustic seeded its per-pixel streams before
/// samplers existed (kept so `independent` reproduces those values).
#[inline]
pub(crate) fn pixel_key(seed: u64, [x, y]: [u32; 2]) -> u64 {
    hash_u64(seed ^ hash_u64(((y as u64) << 32) | x as u64))
}

/// The top 24 bits as a float in [0, 1); never 1.0 (as `Pcg32::next_f32`).
#[inline]
pub(crate) fn to_unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}
