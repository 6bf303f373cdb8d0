//! Lattice speed: `cargo bench --bench lattice`.
//!
//! Throughput is in column updates (steps x columns, the work the rule defines whether or
//! not a column holds rolling grains), for the fast [`Lattice`] and, side by side, the plain
//! implementation of the same rule. Figures and how to read them: docs/performance.md.

use divan::counter::ItemsCount;
use divan::Bencher;
use strata_core::lattice::plain::PlainLattice;
use strata_core::lattice::{Lattice, LatticeParams, LatticeStop};
use strata_files::config::{ModelConfig, RunConfig};
use strata_files::npy;

fn main() {
    divan::main();
}

/// The lattice of a run file of the repository.
fn load(file: &str) -> (LatticeParams, LatticeStop) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    match RunConfig::load(&path, &[]).map(RunConfig::into_model) {
        Ok(ModelConfig::Lattice { params, stop }) => (params, stop),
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

/// Three species (examples/ternary.toml): 200 columns to height 1800, 8201 steps, fast
/// and plain.
fn ternary() -> (LatticeParams, LatticeStop, u64) {
    let (params, stop) = load("examples/ternary.toml");
    (params, stop, 8201)
}

#[divan::bench(sample_count = 30)]
fn ternary_fast(bencher: Bencher) {
    let (params, stop, steps) = ternary();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = Lattice::new(params.clone());
        lattice.run(&stop, &mut ());
        assert_eq!(lattice.steps(), steps);
        lattice
    });
}

#[divan::bench(sample_count = 5)]
fn ternary_plain(bencher: Bencher) {
    let (params, stop, steps) = ternary();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = PlainLattice::new(params.clone());
        lattice.run(&stop);
        assert_eq!(lattice.steps, steps);
        lattice
    });
}

/// A random stream of rough grains (examples/fig3a-random.toml): every grain that meets
/// the surface takes a draw, so every column of the stream is visited. Fast and plain.
fn noisy() -> (LatticeParams, LatticeStop, u64) {
    let (params, stop) = load("examples/fig3a-random.toml");
    let mut lattice = Lattice::new(params.clone());
    lattice.run(&stop, &mut ());
    (params, stop, lattice.steps())
}

#[divan::bench(sample_count = 30)]
fn noisy_fast(bencher: Bencher) {
    let (params, stop, steps) = noisy();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = Lattice::new(params.clone());
        lattice.run(&stop, &mut ());
        lattice
    });
}

#[divan::bench(sample_count = 5)]
fn noisy_plain(bencher: Bencher) {
    let (params, stop, steps) = noisy();
    bencher.counter(updates(&params, steps)).bench(|| {
        let mut lattice = PlainLattice::new(params.clone());
        lattice.run(&stop);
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

/// A checkpoint of the large pile, as `strata run` writes it (the model and the front of
/// every step, encoded, checksummed, written, synced to disk and renamed into place).
#[divan::bench(sample_count = 10)]
fn large_checkpoint(bencher: Bencher) {
    use strata_files::checkpoint::{self, Header};
    let (params, stop, steps) = large();
    let mut lattice = Lattice::new(params);
    let mut fronts: Vec<u32> = Vec::new();
    struct Fronts<'a>(&'a mut Vec<u32>);
    impl strata_core::Observer<Lattice> for Fronts<'_> {
        fn after_step(&mut self, lattice: &Lattice) -> std::ops::ControlFlow<()> {
            self.0.push(lattice.front().map_or(0, |i| i as u32 + 1));
            std::ops::ControlFlow::Continue(())
        }
    }
    lattice.run(&stop, &mut Fronts(&mut fronts));
    assert_eq!(fronts.len() as u64, steps);
    let header = Header {
        version: env!("CARGO_PKG_VERSION").into(),
        model: "lattice".into(),
        config: String::new(),
        config_file: "benches/lattice-2000.toml".into(),
        position: format!("step {steps}"),
    };
    let dir = std::env::temp_dir().join(format!("strata-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(checkpoint::CHECKPOINT);
    let state = (&lattice, &fronts[..], None::<()>);
    bencher.bench(|| checkpoint::write(&path, &header, &state, &[]).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}
