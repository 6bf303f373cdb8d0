use std::time::Instant;
use strata_core::lattice::*;
fn main() {
    let big = LatticeParams {
        columns: 2000,
        ..LatticeParams::fig3a()
    };
    let stop = LatticeStop {
        max_height: Some(9000),
        steps: None,
    };
    for _ in 0..3 {
        let t = Instant::now();
        let mut l = Lattice::new(big.clone());
        l.run(&stop, &mut ());
        println!(
            "big {} steps {:?} {:?} runs {}",
            l.steps(),
            l.census(),
            t.elapsed(),
            l.pile().run_count()
        );
    }
}
