//! Continuum speed: `cargo bench --bench continuum`.
//!
//! The paper's Fig. 6a on 400 cells to t = 800, deposit recorded (the speed target of
//! docs/performance.md), throughput in cell updates.

use divan::counter::ItemsCount;
use divan::Bencher;
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn fig6a_400_cells(bencher: Bencher) {
    let stop = ContinuumStop { time: 800.0 };
    let updates = {
        let mut model = Continuum::new(ContinuumParams::fig6a());
        model.run(&stop, &mut ());
        model.cell_updates()
    };
    bencher.counter(ItemsCount::new(updates)).bench(|| {
        let mut model = Continuum::new(ContinuumParams::fig6a());
        model.run(&stop, &mut ());
        model
    });
}
