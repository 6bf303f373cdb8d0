//! The random draws of a lattice run (random pouring and rough grains, docs/model.md,
//! "Noisy pouring"), pinned down so that a seed gives the same pile on every machine.
//!
//! The generator is PCG32 (PCG-XSH-RR 64/32, O'Neill 2014) from `rand_pcg`, started as the
//! reference `pcg32_srandom(seed, 0xa02bdbf7bb3c0a7)` does. A number in `0..n` is drawn from
//! its 32-bit outputs by Lemire's multiply-and-reject rule (ACM TOMACS 2019): take
//! `m = x * n` in 64 bits; while the low 32 bits of `m` are below `2^32 mod n`, draw `x`
//! again; the number is the high 32 bits of `m`. Both models draw through this type, in the
//! order docs/model.md gives.

use rand_pcg::rand_core::Rng;
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// The stream selector of the reference PCG32 (`pcg32_srandom`'s default sequence).
const STREAM: u64 = 0x0a02_bdbf_7bb3_c0a7;

/// The draws of one run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Draws(Pcg32);

impl Draws {
    pub fn new(seed: u64) -> Self {
        Draws(Pcg32::new(seed, STREAM))
    }

    /// A number in `0..n`, every one equally likely (`n >= 1`).
    #[inline]
    pub fn below(&mut self, n: u32) -> u32 {
        let mut m = u64::from(self.0.next_u32()) * u64::from(n);
        if (m as u32) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u32) < threshold {
                m = u64::from(self.0.next_u32()) * u64::from(n);
            }
        }
        (m >> 32) as u32
    }

    /// A shift of a repose slope: an integer in `-q..=q`, every one equally likely.
    #[inline]
    pub fn shift(&mut self, q: u32) -> i64 {
        i64::from(self.below(2 * q + 1)) - i64::from(q)
    }

    /// The species of one grain of a random pour: `a` with probability `pour[a] / total`
    /// (`total` the sum of `pour`, at least 1), by where a draw in `0..total` falls among
    /// the running sums of `pour`.
    #[inline]
    pub fn species(&mut self, pour: &[u32], total: u32) -> usize {
        let mut j = self.below(total);
        for (a, &n) in pour.iter().enumerate() {
            if j < n {
                return a;
            }
            j -= n;
        }
        pour.len() - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The generator is the reference pcg32: the first outputs of `pcg32_srandom(42, 54)`
    /// are those printed by the PCG reference's `pcg32-demo`.
    #[test]
    fn pcg32_is_the_reference_one() {
        let mut rng = Pcg32::new(42, 54);
        let first: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
        assert_eq!(
            first,
            [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]
        );
    }

    #[test]
    fn draws_fall_in_range_and_cover_it() {
        let mut draws = Draws::new(7);
        let mut seen = [0u32; 5];
        for _ in 0..5000 {
            let s = draws.shift(2);
            assert!((-2..=2).contains(&s));
            seen[(s + 2) as usize] += 1;
        }
        assert!(seen.iter().all(|&n| (850..1150).contains(&n)), "{seen:?}");
        let mut counts = [0u32; 3];
        for _ in 0..6000 {
            counts[draws.species(&[1, 0, 2], 3)] += 1;
        }
        assert_eq!(counts[1], 0);
        assert!((1800..2200).contains(&counts[0]), "{counts:?}");
    }
}
