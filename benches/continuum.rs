//! Continuum speed: `cargo bench --bench continuum`.
//!
//! The paper's Fig. 6a (examples/fig6a.toml: 400 cells to t = 800), deposit recorded (the
//! speed target of docs/performance.md), throughput in cell updates: with the widest vectors
//! the processor has (`fig6a_400_cells`), and with each width it has (`fig6a_by_simd`; every
//! width gives the same run, bit for bit).

use divan::counter::ItemsCount;
use divan::Bencher;
use strata_core::continuum::{use_simd, Continuum, ContinuumParams, ContinuumStop, Simd};
use strata_files::config::{ModelConfig, RunConfig};

fn main() {
    divan::main();
}

fn fig6a() -> (ContinuumParams, ContinuumStop) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fig6a.toml");
    let Ok(ModelConfig::Continuum { params, stop }) =
        RunConfig::load(&path, &[]).map(RunConfig::into_model)
    else {
        panic!("examples/fig6a.toml: not a valid continuum run");
    };
    (params, stop)
}

fn bench_fig6a(bencher: Bencher) {
    let (params, stop) = fig6a();
    let updates = {
        let mut model = Continuum::new(params.clone());
        model.run(&stop, &mut ());
        model.cell_updates()
    };
    bencher.counter(ItemsCount::new(updates)).bench(|| {
        let mut model = Continuum::new(params.clone());
        model.run(&stop, &mut ());
        model
    });
}

#[divan::bench(sample_count = 10)]
fn fig6a_400_cells(bencher: Bencher) {
    bench_fig6a(bencher);
}

#[divan::bench(sample_count = 10, args = Simd::available())]
fn fig6a_by_simd(bencher: Bencher, level: Simd) {
    use_simd(Some(level));
    bench_fig6a(bencher);
    use_simd(None);
}
