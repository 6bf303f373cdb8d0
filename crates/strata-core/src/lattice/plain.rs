//! The lattice rule written as plainly as possible: every column visited every step, the
//! start-of-step heights copied, the packets shifted by copying, one byte per cell.
//!
//! It shares no code with [`super::Lattice`] beyond the parameters, so the two checking
//! each other means something; the benchmarks quote the fast one's speed against it.

use super::{Cell, LatticeParams, LatticeStop, LARGE, SMALL};
use crate::flow::{Boundary, Regime};

/// A direct implementation of the lattice rule of docs/model.md.
#[derive(Clone, Debug)]
pub struct PlainLattice {
    params: LatticeParams,
    /// `cells[i]`: column `i`, bottom first, as cell codes.
    cells: Vec<Vec<Cell>>,
    r1: Vec<u64>,
    r2: Vec<u64>,
    pub steps: u64,
    pub poured: [u64; 2],
    pub static_: [u64; 2],
    pub outflow: [u64; 2],
}

impl PlainLattice {
    pub fn new(params: LatticeParams) -> Self {
        let l = params.columns;
        PlainLattice {
            cells: vec![vec![Cell::Substrate; params.substrate as usize]; l],
            r1: vec![0; l],
            r2: vec![0; l],
            steps: 0,
            poured: [0; 2],
            static_: [0; 2],
            outflow: [0; 2],
            params,
        }
    }

    /// Column `i` of the pile, bottom first.
    pub fn column(&self, i: usize) -> &[Cell] {
        &self.cells[i]
    }

    /// Rolling grains `[small, large]` at column `i`.
    pub fn rolling(&self, i: usize) -> [u64; 2] {
        [self.r1[i], self.r2[i]]
    }

    /// Repose slope of a rolling grain of `species` on the top of column `i`.
    fn slope(&self, species: usize, i: usize) -> i64 {
        let on_small = self.cells[i].last() == Some(&Cell::Small);
        let p = &self.params;
        let s = match (species == SMALL, on_small) {
            (true, true) => p.s11,
            (true, false) => p.s12,
            (false, true) => p.s21,
            (false, false) => p.s22,
        };
        i64::from(s)
    }

    pub fn step(&mut self) {
        let l = self.params.columns;
        let thick = self.params.regime == Regime::Thick;
        let wall = self.params.boundary == Boundary::Wall;
        let epsilon = u64::from(self.params.epsilon);

        self.r1[0] += u64::from(self.params.n1);
        self.r2[0] += u64::from(self.params.n2);
        self.poured[SMALL] += u64::from(self.params.n1);
        self.poured[LARGE] += u64::from(self.params.n2);

        let start: Vec<i64> = self.cells.iter().map(|c| c.len() as i64).collect();
        for i in 0..l {
            if i == l - 1 && wall {
                for _ in 0..self.r1[i] {
                    self.cells[i].push(Cell::Small);
                }
                for _ in 0..self.r2[i] {
                    self.cells[i].push(Cell::Large);
                }
                self.static_[SMALL] += self.r1[i];
                self.static_[LARGE] += self.r2[i];
                self.r1[i] = 0;
                self.r2[i] = 0;
                continue;
            }
            let next = if i + 1 < l { start[i + 1] } else { 0 };
            let small_at_start = self.r1[i];
            if self.r1[i] >= 1 && self.cells[i].len() as i64 - next <= self.slope(SMALL, i) {
                self.cells[i].push(Cell::Small);
                self.r1[i] -= 1;
                self.static_[SMALL] += 1;
            }
            let meets = !thick || small_at_start < epsilon;
            if self.r2[i] >= 1 && meets && self.cells[i].len() as i64 - next <= self.slope(LARGE, i)
            {
                self.cells[i].push(Cell::Large);
                self.r2[i] -= 1;
                self.static_[LARGE] += 1;
            }
        }
        if !wall {
            self.outflow[SMALL] += self.r1[l - 1];
            self.outflow[LARGE] += self.r2[l - 1];
        }
        for i in (1..l).rev() {
            self.r1[i] = self.r1[i - 1];
            self.r2[i] = self.r2[i - 1];
        }
        self.r1[0] = 0;
        self.r2[0] = 0;
        self.steps += 1;
    }

    /// Steps until a stop limit is reached.
    pub fn run(&mut self, stop: &LatticeStop) {
        loop {
            let h1 = self.cells[0].len() as u64;
            if stop.max_height.is_some_and(|m| h1 >= u64::from(m))
                || stop.steps.is_some_and(|s| self.steps >= s)
            {
                return;
            }
            self.step();
        }
    }

    /// The pile as `pile.npy` lays it out: row-major `[max height, L]`, row 0 the bottom.
    pub fn to_raster(&self) -> Vec<u8> {
        let l = self.params.columns;
        let height = self.cells.iter().map(Vec::len).max().unwrap_or(0);
        let mut out = vec![Cell::Empty as u8; height * l];
        for (i, column) in self.cells.iter().enumerate() {
            for (z, &cell) in column.iter().enumerate() {
                out[z * l + i] = cell as u8;
            }
        }
        out
    }
}
