use strata_core::lattice::*;
use std::time::Instant;
fn main() {
    let p = LatticeParams::fig3a();
    let mut l = Lattice::new(p.clone());
    let stop = LatticeStop { max_height: Some(900), steps: None };
    l.run(&stop, &mut ());
    println!("{} {:?}", l.steps(), l.census());
    let mut pl = plain::PlainLattice::new(p);
    pl.run(&stop);
    println!("plain {} {:?} {}", pl.steps, pl.static_, pl.to_raster() == l.pile().to_raster());
    let big = LatticeParams { columns: 2000, ..LatticeParams::fig3a() };
    let stop = LatticeStop { max_height: Some(9000), steps: None };
    let t = Instant::now();
    let mut l = Lattice::new(big.clone());
    struct Count(u64);
    impl Observer for Count { fn after_step(&mut self, l: &Lattice) { self.0 += l.rolling_packets().iter().filter(|p| **p != [0,0]).count() as u64; } }
    l.run(&stop, &mut ());
    println!("big {} steps {:?} {:?} runs {}", l.steps(), l.census(), t.elapsed(), l.pile().run_count());
    let t = Instant::now();
    let r = l.pile().to_raster();
    println!("raster {:?} {}", t.elapsed(), r.len());
    let mut l = Lattice::new(big);
    let mut c = Count(0);
    l.run(&stop, &mut c);
    println!("nonempty visits {}", c.0);
}
