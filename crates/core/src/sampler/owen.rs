//! Owen scrambling by hashing (Burley 2020, "Practical Hash-based Owen
//! Scrambling", JCGT 9(4); hash constants from Vegdahl 2021, "Building a
//! better LK hash", which removes a bias of Laine & Karras' original: see
//! the `fair_coins` test).
//!
//! A value is a 32-bit fixed-point fraction, most significant bit first.
//! Nested uniform (Owen) scrambling flips each bit depending on the bits
//! above it only, so two values that share their first `j` bits still share
//! them after scrambling and still differ in bit `j + 1`: every elementary
//! interval is mapped onto an elementary interval of the same size, and a
//! (t, m, s)-net stays one. Randomising a net this way keeps it unbiased and
//! keeps its convergence rate (Owen 1997).
//!
//! The hash works on the bit-reversed value: there, "bits above" are the low
//! bits, and additions, multiplications by an odd number and `x ^= x * even`
//! change bit `i` only as a function of bits `0..i` (they are T-functions).
//! Each step is a bijection, so the whole map is a permutation of `u32`.
//!
//! | input | meaning |
//! |---|---|
//! | `v` | a 32-bit fraction (value = `v / 2^32`), or a sample index (see below) |
//! | `seed` | selects one of the 2^32 scrambles; independent seeds give independent-looking scrambles |
//!
//! Applied to a sample *index* (Burley's shuffle) the same function maps
//! `0..2^k` onto one aligned block `c 2^k..(c + 1) 2^k` for every `k` at
//! once: the low `k` output bits depend on the whole input, but the bits from
//! `k` up depend only on input bits from `k` up, which are zero there.

/// Nested uniform scramble of the fraction `v` (see the module doc).
#[inline]
pub fn owen_scramble(v: u32, seed: u32) -> u32 {
    owen_scramble_reversed(v.reverse_bits(), seed)
}

/// The same, given the fraction bit-reversed (its first digit in bit 0),
/// the form in which a Sobol' generator produces it; saves a reversal.
#[inline]
pub fn owen_scramble_reversed(v_reversed: u32, seed: u32) -> u32 {
    laine_karras(v_reversed, seed).reverse_bits()
}

/// [`owen_scramble_reversed`] of two values with their own seeds, the
/// same results: both bit reversals are one 64-bit reversal (x86 has no
/// bit-reverse instruction, so each costs a dozen).
#[inline]
pub fn owen_scramble_reversed_pair([x, y]: [u32; 2], [seed_x, seed_y]: [u32; 2]) -> [u32; 2] {
    let both = (((laine_karras(y, seed_y) as u64) << 32) | laine_karras(x, seed_x) as u64).reverse_bits();
    [(both >> 32) as u32, both as u32]
}

/// A seeded T-function permutation: bit `i` of the result depends on bits
/// `0..=i` of `x` only.
#[inline]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pcg32;

    /// Length of the common prefix of two values, most significant bit first.
    fn common_prefix(a: u32, b: u32) -> u32 {
        (a ^ b).leading_zeros()
    }

    /// The bits after the first `j + 1`.
    fn below(j: u32) -> u32 {
        u32::MAX.checked_shr(j + 1).unwrap_or(0)
    }

    #[test]
    fn the_pair_scrambles_each_value_as_alone() {
        let mut r = Pcg32::new(8, 3);
        for _ in 0..100_000 {
            let (v, s) = ([r.next_u32(), r.next_u32()], [r.next_u32(), r.next_u32()]);
            let alone = [owen_scramble_reversed(v[0], s[0]), owen_scramble_reversed(v[1], s[1])];
            assert_eq!(owen_scramble_reversed_pair(v, s), alone);
        }
    }

    #[test]
    fn scrambling_keeps_common_prefixes_exactly() {
        let mut r = Pcg32::new(7, 0);
        for _ in 0..100_000 {
            let (a, b, s) = (r.next_u32(), r.next_u32(), r.next_u32());
            // A partner sharing exactly the first j bits (all of them for j = 32).
            let j = r.next_u32() % 33;
            let b = if j == 32 { a } else { a ^ (1u32 << (31 - j)) ^ (b & below(j)) };
            assert_eq!(common_prefix(a, b), j, "test setup");
            assert_eq!(common_prefix(owen_scramble(a, s), owen_scramble(b, s)), j);
        }
    }

    #[test]
    fn scrambling_is_a_permutation_of_every_aligned_block() {
        // 0..2^k maps onto an aligned block of size 2^k, permuted: this is
        // what makes the index shuffle keep prefixes of a (0, 2)-sequence nets.
        for seed in [0u32, 1, 0xdead_beef, 0x8000_0000, 12345] {
            for k in [0u32, 1, 3, 8, 12] {
                let n = 1u32 << k;
                let block = owen_scramble(0, seed) >> k;
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let o = owen_scramble(i, seed);
                    assert_eq!(o >> k, block, "seed {seed:#x} k {k} i {i}");
                    assert!(!seen[(o & (n - 1)) as usize]);
                    seen[(o & (n - 1)) as usize] = true;
                }
            }
        }
    }

    /// Two values that differ in bit `j` only: below it, an Owen scramble
    /// draws fresh fair coins for each, so every lower bit of the two
    /// outputs agrees with probability 1/2. Weak scrambles fail: `x + seed`
    /// or a plain XOR keep the lower bits equal; Laine & Karras' original
    /// constants give p = 0.25 two bits below the difference.
    #[test]
    fn bits_below_the_first_difference_are_fair_coins() {
        let mut r = Pcg32::new(11, 3);
        let trials = 20_000;
        for j in [0u32, 1, 4, 10, 20] {
            let mut agree = [0u32; 32];
            for _ in 0..trials {
                let a = r.next_u32();
                let b = a ^ (1u32 << (31 - j));
                let s = r.next_u32();
                let x = owen_scramble(a, s) ^ owen_scramble(b, s);
                for (c, n) in agree.iter_mut().enumerate() {
                    *n += ((x >> (31 - c)) & 1 == 0) as u32;
                }
            }
            for (c, &n) in agree.iter().enumerate().skip(j as usize + 1).take(16) {
                let p = n as f64 / trials as f64;
                // 4.5 standard deviations of a fair coin over 20,000 trials.
                assert!((p - 0.5).abs() < 4.5 * 0.5 / (trials as f64).sqrt(), "prefix {j}, bit {c}: p = {p}");
            }
        }
    }
}
