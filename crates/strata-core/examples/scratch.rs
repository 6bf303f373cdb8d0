use std::time::Instant;
use strata_core::lattice::*;
fn main() {
    let h: u32 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(9000);
    let big = LatticeParams {
        columns: 2000,
        ..LatticeParams::fig3a()
    };
    let stop = LatticeStop {
        max_height: Some(h),
        steps: None,
    };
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
