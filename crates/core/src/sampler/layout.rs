//! How the path tracer spends dimensions. Stratification lines up across
//! the samples of a pixel only if the same dimension means the same thing
//! in every sample, so each use has a fixed place, whether or not a given
//! path makes that draw (a specular hit skips light sampling; Russian
//! roulette starts at `rr_depth`). The integrator jumps to the place with
//! [`Sampler::set_dimension`](super::Sampler::set_dimension) before each
//! group of draws.
//!
//! | dimensions | draw | when |
//! |---|---|---|
//! | 0, 1 | film position in the pixel, [`Sampler::pixel_2d`](super::Sampler::pixel_2d) | always |
//! | 2, 3 | lens position | thin-lens cameras only (kept free otherwise) |
//! | `b + 0` | light choice (1D): BDPT's; in `path` and `volpath`, the point's first number for a light chosen with probability below [`REUSE_MIN_PMF`](crate::integrator::REUSE_MIN_PMF) | bounce with light sampling |
//! | `b + 1, b + 2` | point on the light (2D); in `path` and `volpath` the first number also chooses the light ([`choose_light`](crate::integrator::choose_light)) | same |
//! | `b + 3` | BSDF lobe (1D) | bounce that samples a BxDF of more than one lobe ([`BxdfModel::chooses_lobe`](crate::bxdf::BxdfModel::chooses_lobe)) |
//! | `b + 4, b + 5` | BSDF direction (2D) | same |
//! | `b + 6` | Russian roulette (1D) | after the BSDF sample, once `depth >= rr_depth` |
//!
//! with `b = 4 + 7 * depth`, `depth` counting scattering events before this
//! vertex (0 at the first hit). Past the sampler's stratified dimensions a
//! draw gets hashed independent values; nothing else changes.

/// Film position in the pixel (2D).
pub const PIXEL: u32 = 0;
/// Lens position (2D).
pub const LENS: u32 = 2;
/// First dimension of bounce 0.
pub const FIRST_BOUNCE: u32 = 4;
/// Dimensions per bounce.
pub const PER_BOUNCE: u32 = 7;

/// Where `volpath` draws the 2D seed of the stream its medium decisions
/// (free-flight distances, collision events, the hero channel) come from:
/// a null-collision walk takes as many numbers as it meets collisions, so
/// they cannot have fixed dimensions. Far past the stratified dimensions:
/// hashed independent values.
pub const MEDIUM_STREAM: u32 = 1 << 30;

/// A draw within a bounce; the value is its offset from the bounce's base.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Slot {
    LightChoice = 0,
    Light = 1,
    Lobe = 3,
    Bsdf = 4,
    Roulette = 6,
}

/// The dimension of `slot` at the vertex after `depth` scattering events.
#[inline]
pub const fn bounce(depth: u32, slot: Slot) -> u32 {
    FIRST_BOUNCE + depth * PER_BOUNCE + slot as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_tile_the_bounces_without_overlap() {
        // Every dimension from 0 up to a deep bounce is used exactly once.
        let mut used = vec![0u32; (FIRST_BOUNCE + 10 * PER_BOUNCE) as usize];
        for d in [PIXEL, PIXEL + 1, LENS, LENS + 1] {
            used[d as usize] += 1;
        }
        for depth in 0..10 {
            for (slot, width) in
                [(Slot::LightChoice, 1), (Slot::Light, 2), (Slot::Lobe, 1), (Slot::Bsdf, 2), (Slot::Roulette, 1)]
            {
                for k in 0..width {
                    used[(bounce(depth, slot) + k) as usize] += 1;
                }
            }
        }
        assert!(used.iter().all(|&n| n == 1), "{used:?}");
    }
}
