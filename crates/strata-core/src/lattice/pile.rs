//! Compact storage of the static pile: one run-length encoded stack per column.
//!
//! Piles are layered, so a column is a short list of runs `(species, length)` rather than
//! one byte per grain. Grains are only ever added on top in the lattice model, which makes
//! the runs an append-only list.

use super::Cell;

/// Bits of a run word that hold its length; the four bits above hold the cell code (up to
/// 10 with nine species and the substrate).
const LEN_BITS: u32 = 28;
const LEN_MASK: u32 = (1 << LEN_BITS) - 1;

/// The static grains of every column, bottom to top, run-length encoded.
///
/// The top run of each column is kept apart, in a flat array, so that stacking a grain on a
/// surface of its own species (by far the most common case) touches no list.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Pile {
    /// `K`, the number of species: the cell codes are `1..=K`, and `K + 1` for substrate.
    species: usize,
    /// `runs[i]`: the runs of column `i` below its top run, bottom first.
    runs: Vec<Vec<u32>>,
    /// Height of every column, then a 0 that is never written: the floor beyond the last
    /// column, `h_{L+1}` of an open edge.
    heights: Vec<u32>,
    /// The top run of every column (`0`, an empty run, for a bare floor).
    top_runs: Vec<u32>,
}

/// A run word: `code << 28 | length`.
#[inline(always)]
pub(super) fn run_code(word: u32) -> u8 {
    (word >> LEN_BITS) as u8
}

impl Pile {
    /// Whether the pile is one of `columns` columns whose heights are those of their runs.
    pub(super) fn fits(&self, columns: usize, species: usize) -> bool {
        let length = |w: u32| u64::from(w & LEN_MASK);
        self.species == species
            && self.runs.len() == columns
            && self.top_runs.len() == columns
            && self.heights.len() == columns + 1
            && self.heights[columns] == 0
            && (0..columns).all(|i| {
                let below: u64 = self.runs[i].iter().map(|&w| length(w)).sum();
                below + length(self.top_runs[i]) == u64::from(self.heights[i])
            })
    }

    /// `columns` columns of a run of `species` species, each holding `substrate` grains of
    /// substrate.
    pub fn new(columns: usize, substrate: u32, species: usize) -> Self {
        let mut pile = Pile {
            species,
            runs: vec![Vec::new(); columns],
            heights: vec![0; columns + 1],
            top_runs: vec![0; columns],
        };
        for i in 0..columns {
            pile.push(i, Cell::Substrate, substrate);
        }
        pile
    }

    /// The pile of a raster laid out as `pile.npy` is (row-major `[rows, columns]`, row 0
    /// the bottom, the codes of [`Cell::code`] for `species` species); each column is read
    /// up to its first empty cell.
    pub fn from_raster(rows: usize, columns: usize, cells: &[u8], species: usize) -> Self {
        let mut pile = Pile::new(columns, 0, species);
        for i in 0..columns {
            for z in 0..rows {
                match Cell::from_code(cells[z * columns + i], species) {
                    Cell::Empty => break,
                    cell => pile.push(i, cell, 1),
                }
            }
        }
        pile
    }

    /// The number of species of a raster that comes with no run to say (a `pile.npy` read
    /// alone): its largest code is taken as the substrate's, `K + 1`, within 2 to 9 species.
    pub fn species_in(cells: &[u8]) -> usize {
        let top = cells.iter().copied().max().unwrap_or(0);
        usize::from(top)
            .saturating_sub(1)
            .clamp(super::MIN_SPECIES, super::MAX_SPECIES)
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.runs.len()
    }

    /// `K`, the number of species of the run.
    pub fn species(&self) -> usize {
        self.species
    }

    /// Height of every column (static grains, substrate included).
    #[inline]
    pub fn heights(&self) -> &[u32] {
        &self.heights[..self.columns()]
    }

    /// The heights and, after them, the floor beyond the last column (0): the downhill
    /// neighbour of column `i` is entry `i + 1`.
    #[inline]
    pub(super) fn heights_to_edge(&self) -> &[u32] {
        &self.heights
    }

    /// The top cell of column `i` (`Cell::Empty` for a bare floor).
    #[inline]
    pub fn top(&self, i: usize) -> Cell {
        Cell::from_code(run_code(self.top_runs[i]), self.species)
    }

    /// The top run word of column `i`.
    #[inline]
    pub(super) fn top_run(&self, i: usize) -> u32 {
        self.top_runs[i]
    }

    /// Height of the tallest column.
    pub fn max_height(&self) -> u32 {
        self.heights().iter().copied().max().unwrap_or(0)
    }

    /// Stacks `count` grains of `cell` on column `i`.
    pub fn push(&mut self, i: usize, cell: Cell, count: u32) {
        if count == 0 {
            return;
        }
        self.heights[i] += count;
        let code = cell.code(self.species);
        let (mut top, mut left) = (self.top_runs[i], count);
        if run_code(top) == code {
            let add = (LEN_MASK - (top & LEN_MASK)).min(left);
            top += add;
            left -= add;
        }
        while left > 0 {
            if top & LEN_MASK > 0 {
                self.runs[i].push(top);
            }
            let len = left.min(LEN_MASK);
            top = u32::from(code) << LEN_BITS | len;
            left -= len;
        }
        self.top_runs[i] = top;
    }

    /// Where a grain stopped at column `last` (a wall) comes to rest: the first column
    /// `j`, from `last` uphill, that stands at most its repose slope above its uphill
    /// neighbour, `h_j - h_{j-1} <= slope(top code of j)`; column 1 (index 0) holds
    /// whatever reaches it.
    pub(super) fn resting_column(&self, last: usize, slope: impl Fn(u8) -> u32) -> usize {
        let h = &self.heights;
        let mut j = last;
        while j > 0 && h[j] > h[j - 1] + slope(run_code(self.top_runs[j])) {
            j -= 1;
        }
        j
    }

    /// The surface, for the lattice's inner loop: heights and top runs as plain slices.
    pub(super) fn surface(&mut self) -> Surface<'_> {
        Surface {
            heights: &mut self.heights,
            top_runs: &mut self.top_runs,
            runs: &mut self.runs,
        }
    }

    /// Number of runs of column `i`.
    fn runs_in(&self, i: usize) -> usize {
        self.runs[i].len() + usize::from(self.top_runs[i] & LEN_MASK > 0)
    }

    /// Run `j` (bottom first) of column `i`, as `(code, length)`.
    fn run(&self, i: usize, j: usize) -> (u8, u32) {
        let w = self.runs[i].get(j).copied().unwrap_or(self.top_runs[i]);
        (run_code(w), w & LEN_MASK)
    }

    /// The runs of column `i`, bottom first, as `(cell, length)`.
    pub fn column_runs(&self, i: usize) -> impl Iterator<Item = (Cell, u32)> + '_ {
        (0..self.runs_in(i)).map(move |j| {
            let (code, len) = self.run(i, j);
            (Cell::from_code(code, self.species), len)
        })
    }

    /// Cell code at height `z` (0 = bottom) of column `i`; `Cell::Empty` above the top.
    pub fn cell(&self, i: usize, z: u32) -> Cell {
        let mut base = 0;
        for (cell, len) in self.column_runs(i) {
            if z < base + len {
                return cell;
            }
            base += len;
        }
        Cell::Empty
    }

    /// Number of grains of each code in the whole pile, indexed by [`Cell::code`]
    /// (`K + 2` entries: empty, the species, substrate).
    pub fn census(&self) -> Vec<u64> {
        let mut n = vec![0u64; self.species + 2];
        for i in 0..self.columns() {
            for j in 0..self.runs_in(i) {
                let (code, len) = self.run(i, j);
                n[usize::from(code).min(self.species + 1)] += u64::from(len);
            }
        }
        n
    }

    /// Total number of runs: the storage the pile takes, in 4-byte words.
    pub fn run_count(&self) -> usize {
        (0..self.columns()).map(|i| self.runs_in(i)).sum()
    }

    /// Streams the pile as a raster, bottom row first, in bands of at most `band` rows.
    ///
    /// `emit` receives row-major bytes (`rows * columns`, codes of [`Cell::code`]), so a pile of
    /// any height is written with memory for one band only.
    pub fn for_each_band<E>(
        &self,
        band: usize,
        mut emit: impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let width = self.columns();
        let height = self.max_height() as usize;
        let band = band.max(1);
        let mut buf = vec![0u8; band.min(height.max(1)) * width];
        // Per column: index of the first run not yet wholly written, and its bottom height.
        let mut cursor = vec![(0usize, 0usize); width];
        let mut lo = 0;
        while lo < height {
            let hi = (lo + band).min(height);
            let rows = hi - lo;
            let buf = &mut buf[..rows * width];
            buf.fill(0);
            for (i, (run, base)) in cursor.iter_mut().enumerate() {
                let count = self.runs_in(i);
                while *run < count {
                    let (code, len) = self.run(i, *run);
                    let len = len as usize;
                    let (a, b) = ((*base).max(lo), (*base + len).min(hi));
                    for z in a..b {
                        buf[(z - lo) * width + i] = code;
                    }
                    if *base + len > hi {
                        break;
                    }
                    *base += len;
                    *run += 1;
                }
            }
            emit(buf)?;
            lo = hi;
        }
        Ok(())
    }

    /// The whole pile as a row-major raster `[max_height, columns]`, row 0 the bottom.
    pub fn to_raster(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.max_height() as usize * self.columns());
        let collected = self.for_each_band(1024, |rows| {
            out.extend_from_slice(rows);
            Ok::<(), std::convert::Infallible>(())
        });
        match collected {
            Ok(()) => out,
            Err(never) => match never {},
        }
    }
}

/// The pile's surface, borrowed for the inner loop of a lattice step.
pub(super) struct Surface<'a> {
    /// As [`Pile::heights_to_edge`]: the last entry, the floor beyond the edge, stays 0.
    pub heights: &'a mut [u32],
    pub top_runs: &'a mut [u32],
    pub runs: &'a mut [Vec<u32>],
}

/// Stacks one grain of cell code `code` on a column whose top run is `top` (column `i` of
/// `runs`, the height kept by the caller); returns the new top run.
#[inline(always)]
pub(super) fn stack_one(runs: &mut [Vec<u32>], i: usize, top: u32, code: u8) -> u32 {
    if run_code(top) == code && top & LEN_MASK < LEN_MASK {
        top + 1
    } else {
        new_run(runs, i, top, code)
    }
}

/// Closes the top run `top` of column `i`; returns a new one-grain run of cell code `code`.
#[cold]
#[inline(never)]
fn new_run(runs: &mut [Vec<u32>], i: usize, top: u32, code: u8) -> u32 {
    if top & LEN_MASK > 0 {
        runs[i].push(top);
    }
    u32::from(code) << LEN_BITS | 1
}
