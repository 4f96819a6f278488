//! `independent`: uniform random numbers, one PCG32 stream per (seed,
//! pixel, sample index). No parameters.
//!
//! The values are exactly those caustic drew before it had samplers: stream
//! `Pcg32::new(pixel_key(seed, pixel), index)`, drawn in order. Jumps
//! between dimensions ([`super::Sampler::set_dimension`]) are ignored: the
//! values are independent, so which position a draw takes changes nothing
//! about the estimate (a draw skipped, as a one-lobe BxDF's lobe number
//! is, shifts the later ones). Here "dimension" means the count of values
//! drawn so far in this sample.

use super::pixel_key;
use crate::math::Pcg32;

/// See the module doc. Construct with [`super::Sampler::independent`].
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    pub(super) seed: u64,
    rng: Pcg32,
}

impl IndependentSampler {
    pub fn new(seed: u64) -> IndependentSampler {
        IndependentSampler { seed, rng: Pcg32::new(pixel_key(seed, [0, 0]), 0) }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, pixel: [u32; 2], index: u32) {
        self.rng = Pcg32::new(pixel_key(self.seed, pixel), index as u64);
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }

    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        self.rng.next_2d()
    }
}
