/// PCG32 (O'Neill): small state, good statistics, cheap to seed per pixel and
/// pass, which is what makes renders independent of the thread count.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

const MULT: u64 = 6364136223846793005;

impl Pcg32 {
    pub fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut r = Pcg32 { state: 0, inc: (stream << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(seed);
        r.next_u32();
        r
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1): 24 random mantissa bits, never 1.0.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_f32(), self.next_f32()]
    }
}

/// SplitMix64 finaliser: a strong 64-bit mix, used to derive per-pixel seeds.
#[inline]
pub fn hash_u64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E3779B97F4A7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D049BB133111EB);
    x ^ (x >> 31)
}

/// A generator seeded by the labels of what it is used for (the
/// conformance suites: adding a case leaves the others' numbers alone).
pub fn rng_for(labels: &[&str]) -> Pcg32 {
    let mut h = 0x0063_6175_7374_6963; // "caustic"
    for label in labels {
        for b in label.bytes() {
            h = hash_u64(h ^ b as u64);
        }
        h = hash_u64(h ^ 0xff);
    }
    Pcg32::new(h, hash_u64(h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_floats_have_the_right_mean_and_range() {
        let mut r = Pcg32::new(1, 2);
        let n = 1_000_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = r.next_f32();
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        let mean = sum / n as f64;
        // Standard error of the mean is 0.289/sqrt(n) = 2.9e-4.
        assert!((mean - 0.5).abs() < 1.5e-3, "{mean}");
    }

    #[test]
    fn streams_differ() {
        let mut a = Pcg32::new(1, 1);
        let mut b = Pcg32::new(1, 2);
        let same = (0..64).filter(|_| a.next_u32() == b.next_u32()).count();
        assert!(same < 4);
    }
}
