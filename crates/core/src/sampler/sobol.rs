//! `sobol`: padded, shuffled, Owen-scrambled Sobol' (Burley 2020).
//!
//! Each draw is one point of the first two Sobol' dimensions, a (0, 2)-
//! sequence in base 2, at a shuffled sample index, then Owen-scrambled per
//! coordinate. The shuffle and both scrambles are seeded by a hash of
//! (seed, pixel, dimension), so draws at different dimensions are
//! independent randomisations ("padding") and pixels are decorrelated.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `stratified_dims` | 1024 | dimensions `0..stratified_dims` are stratified; later ones draw hashed independent values |
//!
//! What this guarantees, for every pixel, dimension and `k <= 24`:
//! - a 2D draw: samples `m 2^k..(m + 1) 2^k` form a (0, k, 2)-net, one point
//!   in each of the 2^k elementary intervals of every shape `2^-a x 2^-(k-a)`.
//!   With `m = 0`, every power-of-two prefix of a render is stratified; with
//!   aligned passes or shards, each of them is too.
//! - a 1D draw (the first coordinate of the 2D draw at the same dimension):
//!   those samples fall one in each interval `[j 2^-k, (j + 1) 2^-k)`.
//! - each value is uniform in [0, 1) over the randomisation (unbiased).
//!
//! Nothing depends on the render's sample count: a value is a function of
//! (seed, pixel, index, dimension) only. Burley's shuffle is what allows
//! that: it sends `0..2^k` to an aligned block of the sequence for every
//! `k` at once, so it needs no `spp` (pbrt's padded Sobol' permutes within
//! `0..spp` instead).

use super::owen::{owen_scramble_reversed, owen_scramble_reversed_pair};
use super::{pixel_key, to_unit};
use crate::math::hash_u64;

/// See the module doc. Construct with [`super::Sampler::sobol`].
#[derive(Clone, Debug)]
pub struct SobolSampler {
    pub(super) seed: u64,
    pub(super) stratified_dims: u32,
    key: u64,
    index: u32,
    /// `index` bit-reversed, the form the index shuffle takes.
    index_reversed: u32,
    dim: u32,
}

pub const DEFAULT_STRATIFIED_DIMS: u32 = 1024;

/// SplitMix64's increment (2^64 / golden ratio), as in `hash_u64`.
const SPLITMIX_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

impl SobolSampler {
    pub fn new(seed: u64, stratified_dims: u32) -> SobolSampler {
        SobolSampler { seed, stratified_dims, key: pixel_key(seed, [0, 0]), index: 0, index_reversed: 0, dim: 0 }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, pixel: [u32; 2], index: u32) {
        self.key = pixel_key(self.seed, pixel);
        self.index = index;
        self.index_reversed = index.reverse_bits();
        self.dim = 0;
    }

    #[inline]
    pub fn set_dimension(&mut self, dim: u32) {
        self.dim = dim;
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let d = self.dim;
        self.dim = d.wrapping_add(1);
        let h = self.dim_hash(d);
        if d >= self.stratified_dims {
            return to_unit((hash_u64(h ^ self.index as u64) >> 32) as u32);
        }
        let [x, _] = sobol_2d_reversed(self.shuffled_index(h));
        to_unit(owen_scramble_reversed(x, (h >> 32) as u32))
    }

    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        let d = self.dim;
        self.dim = d.wrapping_add(2);
        let h = self.dim_hash(d);
        if d.saturating_add(1) >= self.stratified_dims {
            let r = hash_u64(h ^ self.index as u64);
            return [to_unit((r >> 32) as u32), to_unit(r as u32)];
        }
        let xy = sobol_2d_reversed(self.shuffled_index(h));
        owen_scramble_reversed_pair(xy, [(h >> 32) as u32, hash_u64(h) as u32]).map(to_unit)
    }

    /// The randomisation of one dimension of this pixel: low half shuffles
    /// the index, high half scrambles the first coordinate. It is output
    /// `dim` of SplitMix64 started at the pixel key (one finaliser).
    #[inline]
    fn dim_hash(&self, dim: u32) -> u64 {
        hash_u64(self.key.wrapping_add((dim as u64).wrapping_mul(SPLITMIX_GAMMA)))
    }

    /// Burley's shuffle: the sample index, Owen-scrambled as if it were a
    /// fraction, so that `0..2^k` lands on an aligned block (see `owen`).
    #[inline]
    fn shuffled_index(&self, h: u64) -> u32 {
        owen_scramble_reversed(self.index_reversed, h as u32)
    }
}

/// Point `i` of the first two Sobol' dimensions, each coordinate as a
/// bit-reversed 32-bit fraction (first digit in bit 0): the van der Corput
/// sequence, and the dimension whose generator matrix is Pascal's triangle
/// mod 2 (primitive polynomial x + 1, m_k = 1). Any aligned block of 2^k
/// points is a (0, k, 2)-net.
#[inline]
pub fn sobol_2d_reversed(i: u32) -> [u32; 2] {
    // Column c of Pascal's matrix has row r set iff C(c, r) is odd, iff the
    // bits of r are a subset of those of c (Lucas). So digit r is the
    // parity of the index bits c that are supersets of r: a superset-XOR
    // transform over the 5-bit positions, in five butterfly steps.
    let mut w = i;
    w ^= (w >> 1) & 0x5555_5555;
    w ^= (w >> 2) & 0x3333_3333;
    w ^= (w >> 4) & 0x0f0f_0f0f;
    w ^= (w >> 8) & 0x00ff_00ff;
    w ^= (w >> 16) & 0x0000_ffff;
    [i, w]
}

/// The same point as plain fractions (value = bits / 2^32).
pub fn sobol_2d(i: u32) -> [u32; 2] {
    sobol_2d_reversed(i).map(u32::reverse_bits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    /// The textbook definition: XOR of direction numbers v_c for the set
    /// bits c of i, with v_1 = 1/2 and v_(c+1) = v_c xor v_c / 2.
    fn sobol_dim1_by_direction_numbers(mut i: u32) -> u32 {
        let (mut v, mut x) = (1u32 << 31, 0u32);
        while i != 0 {
            if i & 1 == 1 {
                x ^= v;
            }
            i >>= 1;
            v ^= v >> 1;
        }
        x
    }

    #[test]
    fn second_dimension_matches_its_direction_numbers() {
        let first: Vec<f64> = (0..8).map(|i| sobol_2d(i)[1] as f64 / 2f64.powi(32)).collect();
        assert_eq!(first, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875]);
        let mut r = Pcg32::new(3, 4);
        for i in (0..70_000).chain((0..70_000).map(|_| r.next_u32())) {
            assert_eq!(sobol_2d(i)[1], sobol_dim1_by_direction_numbers(i), "index {i}");
        }
    }

    #[test]
    fn aligned_blocks_of_the_unscrambled_sequence_are_nets() {
        for k in 0..=14u32 {
            for block in [0u32, 1, 5, 0x1234, (u32::MAX >> k)] {
                let pts: Vec<[u32; 2]> = (0..1u32 << k).map(|j| sobol_2d((block << k) | j)).collect();
                crate::sampler::tests::assert_net_u32(&pts, k, &format!("block {block}"));
            }
        }
    }
}
