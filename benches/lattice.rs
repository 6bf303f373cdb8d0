//! Lattice speed: `cargo bench --bench lattice`.
//!
//! Throughput is in column updates (steps x columns, the work the rule defines whether or
//! not a column holds rolling grains), for the fast [`Lattice`] and, side by side, the plain
//! implementation of the same rule. Figures and how to read them: docs/performance.md.

use divan::counter::ItemsCount;
use divan::Bencher;
use strata_core::lattice::plain::PlainLattice;
use strata_core::lattice::{Lattice, LatticeParams, LatticeStop};
use strata_files::config::{Model, RunConfig};
use strata_files::npy;

fn main() {
    divan::main();
}

/// The lattice of a run file of the repository.
fn load(file: &str) -> (LatticeParams, LatticeStop) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    match RunConfig::load(&path, &[]).map(RunConfig::into_model) {
        Ok(Model::Lattice { params, stop }) => (params, stop),
        _ => panic!("{file}: not a valid lattice run"),
    }
}

/// The reference vector (examples/fig3a.toml, docs/model.md): 200 columns to height 900,
/// 3694 steps.
fn reference() -> (LatticeParams, LatticeStop, u64) {
    let (params, stop) = load("examples/fig3a.toml");
    (params, stop, 3694)
}

/// The speed target (benches/lattice-2000.toml): Fig. 3a's slopes on 2000 columns to
/// height 9000 (6.9 million grains).
fn large() -> (LatticeParams, LatticeStop, u64) {
    let (params, stop) = load("benches/lattice-2000.toml");
    (params, stop, 344_109)
}

fn updates(params: &LatticeParams, steps: u64) -> ItemsCount {
    ItemsCount::new(steps * params.columns as u64)
}

#[divan::bench(sample_count = 30)]
fn reference_fast(bencher: Bencher) {
    let (params, stop, steps) = reference();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = Lattice::new(params.clone());
        lattice.run(&stop, &mut ());
        assert_eq!(lattice.steps(), steps);
        lattice
    });
}

#[divan::bench(sample_count = 10)]
fn reference_plain(bencher: Bencher) {
    let (params, stop, steps) = reference();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = PlainLattice::new(params.clone());
        lattice.run(&stop);
        assert_eq!(lattice.steps, steps);
        lattice
    });
}

#[divan::bench(sample_count = 10)]
fn large_fast(bencher: Bencher) {
    let (params, stop, steps) = large();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = Lattice::new(params.clone());
        lattice.run(&stop, &mut ());
        assert_eq!(lattice.steps(), steps);
        lattice
    });
}

#[divan::bench(sample_count = 2)]
fn large_plain(bencher: Bencher) {
    let (params, stop, steps) = large();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = PlainLattice::new(params.clone());
        lattice.run(&stop);
        assert_eq!(lattice.steps, steps);
        lattice
    });
}

/// Writing `pile.npy` for the large pile (18 million cells).
#[divan::bench(sample_count = 10)]
fn large_export(bencher: Bencher) {
    let (params, stop, _) = large();
    let mut lattice = Lattice::new(params);
    lattice.run(&stop, &mut ());
    let cells = lattice.pile().max_height() as u64 * lattice.pile().columns() as u64;
    bencher.counter(ItemsCount::new(cells)).bench(|| {
        let mut bytes = Vec::with_capacity(cells as usize + 128);
        npy::write_pile(&mut bytes, lattice.pile()).unwrap();
        bytes
    });
}
