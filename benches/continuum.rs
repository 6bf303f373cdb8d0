//! Continuum speed: `cargo bench --bench continuum`.
//!
//! The paper's Fig. 6a (examples/fig6a.toml: 400 cells to t = 800), deposit recorded (the
//! speed target of docs/performance.md), throughput in cell updates.

use divan::counter::ItemsCount;
use divan::Bencher;
use strata_core::continuum::Continuum;
use strata_files::config::{Model, RunConfig};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn fig6a_400_cells(bencher: Bencher) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fig6a.toml");
    let Ok(Model::Continuum { params, stop }) =
        RunConfig::load(&path, &[]).map(RunConfig::into_model)
    else {
        panic!("examples/fig6a.toml: not a valid continuum run");
    };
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
