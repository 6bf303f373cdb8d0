//! Which copy of the solver's sweeps runs (`sweep_kernel!` in the parent module): the
//! widest vectors the processor has.

/// The instruction sets the sweeps are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Level {
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
    /// x86-64 with AVX-512 (F).
    Avx512,
}

/// The widest level the processor has (the standard library caches the detection), or in
/// tests the one [`tests::at_level`] chose for this thread.
#[inline]
pub(crate) fn level() -> Level {
    #[cfg(test)]
    if let Some(level) = tests::CHOSEN.with(|chosen| chosen.get()) {
        return level;
    }
    detected()
}

fn detected() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Level::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

#[cfg(test)]
mod tests {
    use super::{detected, Level};
    use crate::continuum::{Continuum, ContinuumParams, ContinuumSpec, InitialState};
    use crate::flow::{Boundary, Regime};
    use std::cell::Cell;

    thread_local! {
        pub(super) static CHOSEN: Cell<Option<Level>> = const { Cell::new(None) };
    }

    /// Runs `f` with the sweeps at `level` on this thread.
    fn at_level<T>(level: Level, f: impl FnOnce() -> T) -> T {
        CHOSEN.with(|chosen| chosen.set(Some(level)));
        let result = f();
        CHOSEN.with(|chosen| chosen.set(None));
        result
    }

    /// The levels this processor can run.
    fn levels() -> Vec<Level> {
        let all = [Level::Baseline, Level::Avx2, Level::Avx512];
        let best = all.iter().position(|&l| l == detected()).unwrap();
        all[..=best].to_vec()
    }

    fn params(regime: Regime, boundary: Boundary, cells: usize) -> ContinuumParams {
        ContinuumParams::new(ContinuumSpec {
            length: 50.0 * cells as f64 / 400.0,
            cells,
            regime,
            r1_0: 1.0,
            r2_0: 1.0,
            epsilon: 0.25,
            v: 1.0,
            theta11: 0.5,
            theta12: 0.9,
            theta21: 0.2,
            theta22: 0.6,
            g11: 1.0,
            g22: 1.0,
            g12: 0.1,
            g21: 0.1,
            boundary,
            courant: 0.9,
            deposit_dz: 0.125,
            deposit_tolerance: 0.01,
        })
        .unwrap()
    }

    /// Everything a run leaves, bit for bit.
    fn outcome(model: &Continuum) -> Vec<u64> {
        let fields = [model.h(), model.r1(), model.r2(), model.phi1()];
        let record = (0..model.params().cells).flat_map(|i| {
            model
                .deposit()
                .layers(i)
                .flat_map(|l| [l.thickness, l.phi1])
                .collect::<Vec<_>>()
        });
        let v = model.volumes();
        fields
            .into_iter()
            .flatten()
            .copied()
            .chain(record)
            .chain(v.static_.into_iter().chain(v.outflow))
            .chain([model.time()])
            .map(f64::to_bits)
            .collect()
    }

    /// Fig. 6a's parameters on a silo and on an open heap, thick and thin flow, from the
    /// paper's start and from a state that meets the limits (a bare floor being eroded, more
    /// capture than there is to capture): every level gives the same run.
    #[test]
    fn every_level_gives_the_same_run() {
        let levels = levels();
        for regime in [Regime::Thick, Regime::Thin] {
            for boundary in [Boundary::Wall, Boundary::Open] {
                let p = params(regime, boundary, 203);
                let n = p.cells;
                // Bare cells, cells all but bare, steps up and down; rolling layers of
                // both kinds that stop short of the end.
                let height = |i: usize| match i % 7 {
                    0 | 1 => 0.0,
                    2 => 1e-4,
                    _ => 2.0 - 0.009 * i as f64,
                };
                let steep = InitialState {
                    h: (0..n).map(height).collect(),
                    phi1: (0..n).map(|i| (i % 5) as f64 / 4.0).collect(),
                    r1: (0..n)
                        .map(|i| if i < 150 { 0.3 * (i % 3) as f64 } else { 0.0 })
                        .collect(),
                    r2: (0..n).map(|i| if i < 120 { 0.5 } else { 0.0 }).collect(),
                };
                for start in [None, Some(steep)] {
                    let run = || {
                        let mut model = match start.clone() {
                            None => Continuum::new(p.clone()),
                            Some(state) => Continuum::with_state(p.clone(), state),
                        };
                        for _ in 0..600 {
                            model.step_towards(f64::INFINITY);
                        }
                        outcome(&model)
                    };
                    let reference = at_level(Level::Baseline, run);
                    for &level in &levels[1..] {
                        assert!(
                            at_level(level, run) == reference,
                            "{level:?} differs from the baseline ({regime:?}, {boundary:?})"
                        );
                    }
                }
            }
        }
    }
}
