//! Which copy of the solver's sweeps runs (`sweep_kernel!` in the parent module): by
//! default the widest vectors the processor has.

use std::sync::atomic::{AtomicU8, Ordering};

/// The vector instructions the solver's sweeps are compiled for. Every level gives the same
/// results, bit for bit; only the speed differs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// The target's baseline (SSE2 on x86-64: two `f64` per vector).
    Baseline = 1,
    /// x86-64 with AVX2 (four).
    Avx2 = 2,
    /// x86-64 with AVX-512 F (eight).
    Avx512 = 3,
}

/// The level chosen by [`use_simd`]; 0 for the widest the processor has.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

impl Simd {
    /// The widest level the processor has (the standard library caches the detection).
    pub fn detected() -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Baseline
    }

    /// The levels the processor can run, narrowest first.
    pub fn available() -> Vec<Simd> {
        [Simd::Baseline, Simd::Avx2, Simd::Avx512]
            .into_iter()
            .filter(|&level| level <= Simd::detected())
            .collect()
    }

    /// The level the sweeps use now.
    #[inline]
    pub fn current() -> Simd {
        match CHOSEN.load(Ordering::Relaxed) {
            1 => Simd::Baseline,
            2 => Simd::Avx2,
            3 => Simd::Avx512,
            _ => Simd::detected(),
        }
    }
}

/// Makes every continuum run in the process use the sweeps of `level`, or (`None`, the
/// default) the widest the processor has: to measure or test the others. Panics where the
/// processor lacks `level`.
pub fn use_simd(level: Option<Simd>) {
    if let Some(level) = level {
        assert!(level <= Simd::detected(), "this processor has no {level:?}");
    }
    CHOSEN.store(level.map_or(0, |level| level as u8), Ordering::Relaxed);
}
