//! The lattice rule written as plainly as possible: every column visited every step, the
//! start-of-step heights copied, the packets shifted by copying, one cell per grain.
//!
//! It shares no code with [`super::Lattice`] beyond the parameters and the generator of
//! the draws, so the two checking each other means something; the benchmarks quote the
//! fast one's speed against it.

use super::draw::Draws;
use super::{Cell, LatticeParams, LatticeStop, Pouring};
use crate::flow::{Boundary, Regime};

/// A direct implementation of the lattice rule of docs/model.md.
#[derive(Clone, Debug)]
pub struct PlainLattice {
    params: LatticeParams,
    draws: Draws,
    /// `cells[i]`: column `i`, bottom first.
    cells: Vec<Vec<Cell>>,
    /// `rolling[a][i]`: rolling grains of species `a` at column `i`.
    rolling: Vec<Vec<u64>>,
    pub steps: u64,
    pub poured: Vec<u64>,
    pub static_: Vec<u64>,
    pub outflow: Vec<u64>,
}

impl PlainLattice {
    pub fn new(params: LatticeParams) -> Self {
        let (l, k) = (params.columns, params.species());
        PlainLattice {
            draws: Draws::new(params.seed),
            cells: vec![vec![Cell::Substrate; params.substrate as usize]; l],
            rolling: vec![vec![0; l]; k],
            steps: 0,
            poured: vec![0; k],
            static_: vec![0; k],
            outflow: vec![0; k],
            params,
        }
    }

    /// Column `i` of the pile, bottom first.
    pub fn column(&self, i: usize) -> &[Cell] {
        &self.cells[i]
    }

    /// Rolling grains of each species at column `i`.
    pub fn rolling(&self, i: usize) -> Vec<u64> {
        self.rolling.iter().map(|r| r[i]).collect()
    }

    /// Repose slope of a rolling grain of species `a` on the top of column `i`: substrate
    /// and the bare floor are the largest species.
    fn slope(&self, a: usize, i: usize) -> i64 {
        let k = self.params.species();
        let b = match self.cells[i].last() {
            Some(Cell::Grain(b)) => usize::from(*b),
            _ => k - 1,
        };
        i64::from(self.params.s(a, b))
    }

    pub fn step(&mut self) {
        let (l, k) = (self.params.columns, self.params.species());
        let thick = self.params.regime == Regime::Thick;
        let wall = self.params.boundary == Boundary::Wall;
        let epsilon = u64::from(self.params.epsilon);
        let noise = self.params.slope_noise;

        match self.params.pouring {
            Pouring::Packets => {
                for a in 0..k {
                    self.rolling[a][0] += u64::from(self.params.pour[a]);
                    self.poured[a] += u64::from(self.params.pour[a]);
                }
            }
            Pouring::Random => {
                let total: u32 = self.params.pour.iter().sum();
                for _ in 0..total {
                    let a = self.draws.species(&self.params.pour, total);
                    self.rolling[a][0] += 1;
                    self.poured[a] += 1;
                }
            }
        }

        let start: Vec<i64> = self.cells.iter().map(|c| c.len() as i64).collect();
        for i in 0..l {
            if i == l - 1 && wall {
                // Each grain rests on the wall column, or rolls back uphill to the first
                // column no more than its repose slope above its uphill neighbour.
                for a in 0..k {
                    for _ in 0..self.rolling[a][i] {
                        let mut j = i;
                        while j > 0
                            && self.cells[j].len() as i64
                                > self.cells[j - 1].len() as i64 + self.slope(a, j)
                        {
                            j -= 1;
                        }
                        self.cells[j].push(Cell::Grain(a as u8));
                    }
                    self.static_[a] += self.rolling[a][i];
                    self.rolling[a][i] = 0;
                }
                continue;
            }
            let next = if i + 1 < l { start[i + 1] } else { 0 };
            let at_start: Vec<u64> = self.rolling.iter().map(|r| r[i]).collect();
            for a in 0..k {
                let smaller: u64 = at_start[..a].iter().sum();
                let meets = !thick || a == 0 || smaller < epsilon;
                if self.rolling[a][i] >= 1 && meets {
                    let shift = if noise > 0 {
                        self.draws.shift(noise)
                    } else {
                        0
                    };
                    if self.cells[i].len() as i64 - next <= self.slope(a, i) + shift {
                        self.cells[i].push(Cell::Grain(a as u8));
                        self.rolling[a][i] -= 1;
                        self.static_[a] += 1;
                    }
                }
            }
        }
        for a in 0..k {
            if !wall {
                self.outflow[a] += self.rolling[a][l - 1];
            }
            for i in (1..l).rev() {
                self.rolling[a][i] = self.rolling[a][i - 1];
            }
            self.rolling[a][0] = 0;
        }
        self.steps += 1;
    }

    /// Steps until a stop limit is reached.
    pub fn run(&mut self, stop: &LatticeStop) {
        loop {
            let h1 = self.cells[0].len() as u64;
            if stop.max_height().is_some_and(|m| h1 >= u64::from(m))
                || stop.steps().is_some_and(|s| self.steps >= s)
            {
                return;
            }
            self.step();
        }
    }

    /// The pile as `pile.npy` lays it out: row-major `[max height, L]`, row 0 the bottom.
    pub fn to_raster(&self) -> Vec<u8> {
        let (l, k) = (self.params.columns, self.params.species());
        let height = self.cells.iter().map(Vec::len).max().unwrap_or(0);
        let mut out = vec![0; height * l];
        for (i, column) in self.cells.iter().enumerate() {
            for (z, &cell) in column.iter().enumerate() {
                out[z * l + i] = cell.code(k);
            }
        }
        out
    }
}
