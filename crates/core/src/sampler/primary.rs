//! `Primary`: the values of a vector, one per dimension, for Markov chain
//! methods that mutate the sample itself (primary sample space MLT, Kelemen
//! et al. 2002). Dimension d is `values[d]`; dimensions past the vector's
//! end are hashed from (seed, dimension), so a chain that mutates only the
//! first dimensions still gets fresh independent values beyond them each
//! time it changes the seed. Not a registry entry: an integrator makes it.

use super::to_unit;
use crate::math::hash_u64;

#[derive(Clone, Debug, Default)]
pub struct PrimarySampler {
    pub values: Vec<f32>,
    /// Keys the values past `values`.
    pub seed: u64,
    dim: u32,
}

impl PrimarySampler {
    pub fn new(values: Vec<f32>, seed: u64) -> PrimarySampler {
        PrimarySampler { values, seed, dim: 0 }
    }

    #[inline]
    pub fn restart(&mut self) {
        self.dim = 0;
    }

    #[inline]
    pub fn set_dimension(&mut self, dim: u32) {
        self.dim = dim;
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let d = self.dim;
        self.dim += 1;
        match self.values.get(d as usize) {
            Some(&v) => v,
            None => to_unit(hash_u64(self.seed ^ hash_u64(d as u64)) as u32),
        }
    }

    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_1d(), self.next_1d()]
    }
}
