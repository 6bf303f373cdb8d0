//! The cellular automaton of paper section II, exactly as docs/model.md pins it down, for
//! two species (the paper's) or up to nine, poured in packets or at random.
//!
//! Grains are poured at column 1 (index 0 here); each step every packet of rolling grains
//! meets the surface of its column once, then moves one column downhill. A rolling grain of
//! species `a` stops on a surface of species `b` when the local slope `h_i - h_{i+1}` is at
//! most the generalized repose slope `s_ab` (shifted by a random integer for rough grains).
//!
//! [`Lattice`] is the fast implementation used everywhere; [`plain::PlainLattice`] is the
//! rule written as directly as possible, kept as the oracle the fast one is tested against
//! and as the baseline of the benchmarks.

pub mod draw;
mod params;
pub mod pile;
pub mod plain;

use serde::{Deserialize, Serialize};

use crate::flow::{require, Boundary, InvalidState, Regime};
pub use crate::flow::{LARGE, SMALL};
use crate::Observer;
use draw::Draws;
pub use params::{LatticeParams, LatticeSpec, LatticeStop, Pouring, StopReason, MIN_COLUMNS};
pub use pile::Pile;

/// Fewest species of a lattice run (the paper's two).
pub const MIN_SPECIES: usize = 2;
/// Most species of a lattice run: their cell codes, with the substrate's, fit a digit.
pub const MAX_SPECIES: usize = 9;
/// Room for the cell codes (0 empty, `1..=K` the species, `K + 1` substrate): all 16 values
/// of a run word's 4 code bits, so that a code read off a run indexes a table unchecked.
const CODES: usize = 16;

/// What a cell of the pile holds. Its code in `pile.npy` depends on the number of species
/// `K` of the run ([`Cell::code`]): 0 empty, `a + 1` a grain of species `a` (from 0, the
/// smallest), `K + 1` substrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cell {
    Empty,
    /// A grain of a species, numbered from 0 (the smallest) to `K - 1` (the largest).
    Grain(u8),
    /// Substrate: it behaves as the largest species, and is kept apart for pictures and
    /// counts.
    Substrate,
}

impl Cell {
    /// A small grain (species 1 of the paper).
    pub const SMALL: Cell = Cell::Grain(SMALL as u8);
    /// A large grain of a two-species run (species 2 of the paper).
    pub const LARGE: Cell = Cell::Grain(LARGE as u8);

    /// The `pile.npy` code of this cell in a run of `species` species.
    #[inline]
    pub fn code(self, species: usize) -> u8 {
        match self {
            Cell::Empty => 0,
            Cell::Grain(a) => a + 1,
            Cell::Substrate => species as u8 + 1,
        }
    }

    /// The cell of a `pile.npy` code in a run of `species` species (codes above `K + 1` do
    /// not occur and read as substrate).
    #[inline]
    pub fn from_code(code: u8, species: usize) -> Cell {
        match code {
            0 => Cell::Empty,
            c if usize::from(c) <= species => Cell::Grain(c - 1),
            _ => Cell::Substrate,
        }
    }

    /// The species of a grain (`None` for empty and substrate cells).
    pub fn species(self) -> Option<usize> {
        match self {
            Cell::Grain(a) => Some(usize::from(a)),
            _ => None,
        }
    }
}

/// Grain counts per species (one entry per species, the smallest first), the invariant
/// `poured = static + rolling + outflow` holding exactly for each.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Census {
    pub poured: Vec<u64>,
    pub static_: Vec<u64>,
    pub rolling: Vec<u64>,
    pub outflow: Vec<u64>,
}

/// `body` for each species `a` in `0..K`, written out species by species, so that the
/// step's per-species words (`[u64; K]` arrays) stay in registers with `a` a constant in
/// each copy (a `for` loop over them kept them in memory and cost a third of the speed).
macro_rules! each_species {
    ($k:expr, |$a:ident| $body:expr) => {
        each_species!(@ $k, $a, $body, 0 1 2 3 4 5 6 7 8)
    };
    (@ $k:expr, $a:ident, $body:expr, $($n:literal)*) => {
        $(
            if $n < $k {
                let $a: usize = $n;
                $body;
            }
        )*
    };
}

/// How one packet meets the surface of its column (docs/model.md, the step's capture): the one
/// place the capture and screening rules are written, for every column but a wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
struct CaptureRule {
    /// `slopes[a][code]`: repose slope of a rolling grain of species `a` on a surface cell
    /// of that code.
    slopes: [[u32; CODES]; MAX_SPECIES],
    thick: bool,
    epsilon: u32,
    /// `q` of the slope noise (0: none).
    noise: u32,
}

impl CaptureRule {
    fn new(params: &LatticeParams) -> Self {
        let mut slopes = [[0; CODES]; MAX_SPECIES];
        for (a, row) in slopes.iter_mut().enumerate().take(params.species()) {
            *row = params.slopes_by_code(a);
        }
        CaptureRule {
            slopes,
            thick: params.regime == Regime::Thick,
            epsilon: params.epsilon,
            noise: params.slope_noise,
        }
    }

    /// Percolation: whether a packet that held `smaller` grains of the species smaller than
    /// `a` at the start of the step screens its grains of `a` from the surface (thick flow,
    /// `a > 1`, `smaller >= epsilon`).
    #[inline(always)]
    fn screens(&self, a: usize, smaller: u64) -> bool {
        self.thick && a > 0 && smaller >= u64::from(self.epsilon)
    }

    /// Whether a column of height `h` and top cell code `top`, whose downhill neighbour had
    /// height `below` at the start of the step, stops a rolling grain of species `a`:
    /// `h - below <= s_{a, top}`.
    #[inline(always)]
    fn traps(&self, a: usize, h: u32, below: u32, top: u8) -> bool {
        h <= below + self.slopes[a][usize::from(top)]
    }

    /// As [`CaptureRule::traps`], the threshold shifted by `shift`: `h - below <= s + shift`.
    #[inline(always)]
    fn traps_shifted(&self, a: usize, h: u32, below: u32, top: u8, shift: i64) -> bool {
        i64::from(h) <= i64::from(below) + i64::from(self.slopes[a][usize::from(top)]) + shift
    }
}

/// Rolling packets in a frame that moves with the flow: column `i` lives at slot
/// `base + i`, so advection is `base -= 1` and no packet is copied. A slot is `K` counts,
/// one per species.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Packets {
    /// `K` counts per slot; every slot outside the window `base..base + L` is empty.
    buf: Vec<u32>,
    base: usize,
    columns: usize,
    species: usize,
}

impl Packets {
    fn new(columns: usize, species: usize) -> Self {
        // Room for `columns` steps of advection before the window is moved back.
        Packets {
            buf: vec![0; 2 * columns * species],
            base: columns,
            columns,
            species,
        }
    }

    /// The counts of the window, `K` per column.
    #[inline]
    fn window(&self) -> &[u32] {
        let k = self.species;
        &self.buf[self.base * k..(self.base + self.columns) * k]
    }

    /// The packet at column `i`.
    #[inline]
    fn at(&mut self, i: usize) -> &mut [u32] {
        let (k, j) = (self.species, self.base + i);
        &mut self.buf[j * k..(j + 1) * k]
    }

    /// Moves every packet one column downhill; the last column must already be empty.
    #[inline]
    fn advect(&mut self) {
        if self.base == 0 {
            let (low, high) = self.buf.split_at_mut(self.columns * self.species);
            high.copy_from_slice(low);
            low.fill(0);
            self.base = self.columns;
        }
        self.base -= 1;
    }
}

/// A set of columns for each species, one bit a column, for skipping columns where nothing
/// can happen. Word `w` of every species lies together: `words[w * K + a]` holds columns
/// `64 w .. 64 w + 63` of species `a`, so that a step loads a word of all species at once.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ColumnSets {
    words: Vec<u64>,
    species: usize,
}

impl ColumnSets {
    fn new(len: usize, species: usize) -> Self {
        ColumnSets {
            words: vec![0; len.div_ceil(64) * species],
            species,
        }
    }

    /// Whether these are the sets of `species` species over `words` words.
    fn fits(&self, words: usize, species: usize) -> bool {
        self.species == species && self.words.len() == words * species
    }

    #[inline(always)]
    fn set(&mut self, i: usize, a: usize, on: bool) {
        let (w, b) = (i / 64 * self.species + a, i % 64);
        self.words[w] = set_bit(self.words[w], 1 << b, on);
    }

    /// Word `w` of the union of the species' sets.
    #[inline]
    fn union(&self, w: usize) -> u64 {
        let k = self.species;
        self.words[w * k..(w + 1) * k].iter().fold(0, |u, &x| u | x)
    }

    /// Moves every member one column up (`i` to `i + 1`), in the first `words` words of
    /// each of the `K` species from `first` on (the sets of the species before it are
    /// empty).
    #[inline(always)]
    fn shift_up<const K: usize>(&mut self, words: usize, first: usize) {
        let (chunks, _) = self.words.as_chunks_mut::<K>();
        let mut carry = [0u64; K];
        for chunk in chunks.iter_mut().take(words) {
            each_species!(K, |a| if a >= first {
                let next = chunk[a] >> 63;
                chunk[a] = chunk[a] << 1 | carry[a];
                carry[a] = next;
            });
        }
    }
}

/// The state of a lattice run: the static pile, the rolling packets and the generator.
///
/// Besides the state the model defines, it keeps bit sets, one per species, of the columns
/// whose packet holds grains of that species, whose packet screens them (thick flow), and
/// whose surface would stop one right now ("traps"). A step then visits only the columns
/// where a grain stops, found a word at a time: a rolling packet on a column that is no
/// trap for it just moves on, and that is decided without looking at it. With slope noise
/// every grain that meets the surface takes a draw, so every column where one does is
/// visited.
///
/// The whole state serializes (a checkpoint: docs/reliability.md); [`Lattice::check`] tells whether a
/// state read back fits its parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Lattice {
    params: LatticeParams,
    pile: Pile,
    packets: Packets,
    rule: CaptureRule,
    draws: Draws,
    /// Species `a`: columns whose packet holds grains of `a`.
    rolling: ColumnSets,
    /// Species `a`: columns whose packet screens its grains of `a`
    /// ([`CaptureRule::screens`]; never those of species 0).
    screened: ColumnSets,
    /// Species `a`: columns whose surface would stop a grain of `a` now
    /// ([`CaptureRule::traps`]). A wall column is never one: it captures everything, and is
    /// handled on its own.
    traps: ColumnSets,
    /// Words of the column sets that may hold a rolling packet.
    active_words: usize,
    steps: u64,
    poured: Vec<u64>,
    static_: Vec<u64>,
    outflow: Vec<u64>,
}

impl Lattice {
    /// The initial state: substrate only, nothing rolling.
    pub fn new(params: LatticeParams) -> Self {
        let (l, k) = (params.columns, params.species());
        let sets = || ColumnSets::new(l, k);
        let mut lattice = Lattice {
            pile: Pile::new(l, params.substrate, k),
            packets: Packets::new(l, k),
            rule: CaptureRule::new(&params),
            draws: Draws::new(params.seed),
            rolling: sets(),
            screened: sets(),
            traps: sets(),
            active_words: 0,
            steps: 0,
            poured: vec![0; k],
            static_: vec![0; k],
            outflow: vec![0; k],
            params,
        };
        for i in 0..l {
            lattice.refresh_traps(i);
        }
        lattice
    }

    /// Whether a state read back (from a checkpoint) fits its parameters: every array of
    /// the length its columns and species ask for, the pile's heights those of its runs,
    /// the capture rule that of the parameters. A state that passes cannot index out of
    /// bounds.
    pub fn check(&self) -> Result<(), InvalidState> {
        let (l, k) = (self.params.columns, self.params.species());
        let words = l.div_ceil(64);
        require(self.pile.fits(l, k), "the pile")?;
        let p = &self.packets;
        require(
            p.columns == l && p.species == k && p.buf.len() == 2 * l * k && p.base <= l,
            "the rolling packets",
        )?;
        let sets = [&self.rolling, &self.screened, &self.traps];
        require(
            sets.iter().all(|s| s.fits(words, k)) && self.active_words <= words,
            "the column sets",
        )?;
        require(
            [&self.poured, &self.static_, &self.outflow]
                .iter()
                .all(|c| c.len() == k),
            "the grain counts",
        )?;
        require(
            CaptureRule::new(&self.params) == self.rule,
            "the capture rule",
        )
    }

    pub fn params(&self) -> &LatticeParams {
        &self.params
    }

    pub fn pile(&self) -> &Pile {
        &self.pile
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// All rolling packets, column by column (index 0 is the pouring column), each the
    /// counts of the `K` species.
    pub fn rolling_packets(&self) -> std::slice::ChunksExact<'_, u32> {
        self.rolling().chunks_exact(self.params.species())
    }

    /// The rolling packets as one slice: `K` counts per column, column 1 first.
    pub fn rolling(&self) -> &[u32] {
        self.packets.window()
    }

    /// The downstream end of the rolling stream, where the kink is: the last column (index
    /// from 0) of the first unbroken run of columns holding rolling grains, counted from
    /// the pouring column. Grains that roll on past an empty column (stragglers of a random
    /// or rough stream that the kink let through) are ahead of the stream, not its end.
    /// Read off the packet sets, a word at a time.
    pub fn front(&self) -> Option<usize> {
        let bits = |w: usize| self.rolling.union(w);
        let words = self.active_words;
        let w = (0..words).find(|&w| bits(w) != 0)?;
        // Ones from the first rolling column on; the stream ends before the first zero.
        let first = bits(w).trailing_zeros();
        let ones = (bits(w) >> first).trailing_ones();
        if ones < 64 - first {
            return Some(w * 64 + (first + ones) as usize - 1);
        }
        // The stream runs to the end of this word and on.
        for v in w + 1..words {
            let ones = bits(v).trailing_ones();
            if ones < 64 {
                return Some(v * 64 + ones as usize - 1);
            }
        }
        Some(words * 64 - 1)
    }

    /// Exact grain counts per species.
    pub fn census(&self) -> Census {
        let mut rolling = vec![0u64; self.params.species()];
        for packet in self.rolling_packets() {
            for (total, &n) in rolling.iter_mut().zip(packet) {
                *total += u64::from(n);
            }
        }
        Census {
            poured: self.poured.clone(),
            static_: self.static_.clone(),
            rolling,
            outflow: self.outflow.clone(),
        }
    }

    /// Whether the run has reached a stop limit (checked before each step's pour).
    pub fn stop_reason(&self, stop: &LatticeStop) -> Option<StopReason> {
        if stop
            .max_height()
            .is_some_and(|m| self.pile.heights()[0] >= m)
        {
            Some(StopReason::MaxHeight)
        } else if stop.steps().is_some_and(|s| self.steps >= s) {
            Some(StopReason::Steps)
        } else {
            None
        }
    }

    /// The fraction of the run to `stop` done, as work (steps, grains poured), for progress
    /// and its remaining time: `steps` done of `stop.steps()`, or for `max_height` the
    /// static grains `g` against those the pile will hold at that height `H`, whichever
    /// stop is nearer. The pile grows alike in shape while its toe has not reached the far
    /// side: its grains grow as the square of its height `h` at column 1 (`g H^2 / h^2`
    /// at `H`) until its toe, `e` columns out now, reaches the `L`-th, at the height
    /// `h L / e`; from there on its whole surface rises together, `L` grains a row. (`h`
    /// grows in jumps of a layer pair as the kink completes one, so the estimate wavers by
    /// about `wavelength / H`.)
    pub fn fraction_done(&self, stop: &LatticeStop) -> f64 {
        let by_steps = stop.steps().map_or(0.0, |s| self.steps as f64 / s as f64);
        let by_height = stop.max_height().map_or(0.0, |max| {
            let substrate = self.params.substrate;
            let heights = self.pile.heights();
            let g = self.static_.iter().sum::<u64>() as f64;
            let h = f64::from(heights[0].saturating_sub(substrate));
            let e = heights.iter().take_while(|&&z| z > substrate).count() as f64;
            if g <= 0.0 || h <= 0.0 {
                return 0.0;
            }
            let (l, target) = (heights.len() as f64, f64::from(max - substrate));
            // The height at which the toe reaches the far side, and the grains then.
            let spanning = (h * l / e).max(h);
            let needed = if target <= spanning {
                g * (target / h).powi(2)
            } else {
                g * (spanning / h).powi(2) + l * (target - spanning)
            };
            g / needed
        });
        by_steps.max(by_height).clamp(0.0, 1.0)
    }

    /// Steps until a stop limit is reached, showing every step to `observer`.
    pub fn run(&mut self, stop: &LatticeStop, observer: &mut impl Observer<Self>) -> StopReason {
        loop {
            if let Some(reason) = self.stop_reason(stop) {
                return reason;
            }
            self.step();
            if observer.after_step(self).is_break() {
                return StopReason::Interrupted;
            }
        }
    }

    /// Recomputes whether column `i` is a trap for each species (never, for a wall column).
    #[inline(always)]
    fn refresh_traps(&mut self, i: usize) {
        let wall = self.params.boundary == Boundary::Wall && i + 1 == self.params.columns;
        let heights = self.pile.heights_to_edge();
        let (h, below) = (heights[i], heights[i + 1]);
        let top = pile::run_code(self.pile.top_run(i));
        for a in 0..self.params.species() {
            self.traps
                .set(i, a, !wall && self.rule.traps(a, h, below, top));
        }
    }

    /// Records the packet now at column `i` in the column sets, for `K` species.
    // The last species' count of smaller grains is left unread (`each_species!`).
    #[allow(unused_assignments)]
    #[inline(always)]
    fn mark_packet<const K: usize>(&mut self, i: usize) {
        let mut smaller = 0u64;
        let base = self.packets.base;
        let packet = &self.packets.buf[(base + i) * K..(base + i + 1) * K];
        let (w, bit) = (i / 64 * K, 1u64 << (i % 64));
        let (rolling, screened) = (&mut self.rolling.words, &mut self.screened.words);
        each_species!(K, |a| {
            rolling[w + a] = set_bit(rolling[w + a], bit, packet[a] > 0);
            screened[w + a] = set_bit(screened[w + a], bit, self.rule.screens(a, smaller));
            smaller += u64::from(packet[a]);
        });
    }

    /// One time step: pour, capture, advect (docs/model.md).
    pub fn step(&mut self) {
        if self.rule.noise > 0 {
            self.step_species::<true>();
        } else {
            self.step_species::<false>();
        }
    }

    /// A step for the run's number of species, with or without slope noise: compiled for
    /// each, so that the loops over the species unroll.
    #[inline(always)]
    fn step_species<const NOISY: bool>(&mut self) {
        match self.params.species() {
            2 => self.step_for::<2, NOISY>(),
            3 => self.step_for::<3, NOISY>(),
            4 => self.step_for::<4, NOISY>(),
            5 => self.step_for::<5, NOISY>(),
            6 => self.step_for::<6, NOISY>(),
            7 => self.step_for::<7, NOISY>(),
            8 => self.step_for::<8, NOISY>(),
            _ => self.step_for::<9, NOISY>(),
        }
    }

    /// One time step of `K` species.
    // The last species' count of smaller grains is left unread: `each_species!` writes
    // the loop out.
    #[allow(unused_assignments)]
    #[inline(never)]
    fn step_for<const K: usize, const NOISY: bool>(&mut self) {
        // 1. Pour.
        let packet = self.packets.at(0);
        match self.params.pouring {
            Pouring::Packets => {
                let pour = &self.params.pour[..K];
                each_species!(K, |a| {
                    packet[a] += pour[a];
                    self.poured[a] += u64::from(pour[a]);
                });
            }
            Pouring::Random => {
                let total = self.params.flux() as u32;
                for _ in 0..total {
                    let a = self.draws.species(&self.params.pour, total);
                    packet[a] += 1;
                    self.poured[a] += 1;
                }
            }
        }
        self.mark_packet::<K>(0);
        self.active_words = self.active_words.max(1);

        // 2. Capture, uphill to downhill, at the columns where a grain stops.
        self.capture::<K, NOISY>();

        // The last column: a wall stops what is left of its packet (species 1 first), an
        // open edge lets it go.
        let last = self.params.columns - 1;
        if self.packets.at(last).iter().any(|&n| n > 0) {
            match self.params.boundary {
                Boundary::Wall => self.settle_at_wall(),
                Boundary::Open => {
                    for a in 0..K {
                        let n = std::mem::take(&mut self.packets.at(last)[a]);
                        self.outflow[a] += u64::from(n);
                    }
                }
            }
            self.mark_packet::<K>(last);
        }

        // 3. Advect: the packets' frame moves, and so do the packet sets.
        self.packets.advect();
        let words = self.active_words;
        self.rolling.shift_up::<K>(words, 0);
        // Species 0 is never screened.
        self.screened.shift_up::<K>(words, 1);
        self.steps += 1;
    }

    /// The wall column's packet, after every other column has captured (docs/model.md, "The
    /// wall"): each grain, species 1 first, rests on the wall column unless that stands
    /// more than its repose slope above its uphill neighbour; then it rolls back uphill,
    /// down the reversed slope, to the first column that holds it ([`Pile::resting_column`]).
    /// No screening and no draws: every grain stops.
    fn settle_at_wall(&mut self) {
        let last = self.params.columns - 1;
        let mut lowest = last;
        for a in 0..self.params.species() {
            let n = std::mem::take(&mut self.packets.at(last)[a]);
            let slopes = self.rule.slopes[a];
            for _ in 0..n {
                let j = self
                    .pile
                    .resting_column(last, |code| slopes[usize::from(code)]);
                self.pile.push(j, Cell::Grain(a as u8), 1);
                lowest = lowest.min(j);
            }
            self.static_[a] += u64::from(n);
        }
        // Columns `lowest..=last` may have grown: their traps and those of the column
        // above them change.
        for i in lowest.saturating_sub(1)..last {
            self.refresh_traps(i);
        }
    }

    /// Step 2 on every column but a wall, for `K` species: visits only the columns whose
    /// packet holds a species the surface traps (and that its packet does not screen), a
    /// word of 64 columns at a time, or with slope noise every column where a grain meets
    /// the surface. Adds the grains captured to the counts, and leaves `active_words`
    /// covering the packets after advection. An open last column is one of them, its floor
    /// downhill at height 0; what its packet keeps is the outflow.
    ///
    /// Going uphill to downhill, column `i + 1` is still as it was at the start of the step
    /// when column `i` reads its height; capturing on column `i` changes the traps of
    /// columns `i` and `i - 1` only, which the sweep has passed. A wall column never traps,
    /// so it is never visited (it never draws, either).
    // The last species' count of smaller grains is left unread: `each_species!` writes
    // the loop out.
    #[allow(unused_assignments)]
    #[inline(always)]
    fn capture<const K: usize, const NOISY: bool>(&mut self) {
        let l = self.params.columns;
        let rule = self.rule;
        // Without noise a grain is visited only on a trap; with it, wherever it interacts
        // (but on a wall, which captures without a draw).
        let everywhere = if NOISY { u64::MAX } else { 0 };
        let wall = (self.params.boundary == Boundary::Wall).then_some(l - 1);
        let base = self.packets.base;
        let packets = &mut self.packets.buf[base * K..(base + l) * K];
        let surface = self.pile.surface();
        let (heights, top_runs) = (&mut surface.heights[..=l], &mut surface.top_runs[..l]);
        let runs = surface.runs;
        let draws = &mut self.draws;
        let words = l.div_ceil(64);
        // The sets, a word of every species at a time.
        let rolling = self.rolling.words.as_chunks_mut::<K>().0;
        let screened = self.screened.words.as_chunks_mut::<K>().0;
        let traps = self.traps.words.as_chunks_mut::<K>().0;
        let words = words
            .min(rolling.len())
            .min(screened.len())
            .min(traps.len());
        let mut captured = [0u64; K];
        let mut highest = 0; // last word holding a rolling packet
        for w in 0..self.active_words.min(words) {
            let mut has = rolling[w];
            let mut sc = screened[w];
            // Species 0 is never screened (known here, it costs no register).
            sc[0] = 0;
            let mut trap = traps[w];
            // Where a grain meets the surface (and, without noise, stops).
            let reach = match wall {
                Some(c) if c / 64 == w => everywhere & !(1 << (c % 64)),
                _ => everywhere,
            };
            let mut stops = 0;
            each_species!(K, |a| {
                stops |= has[a] & !sc[a] & (trap[a] | reach);
            });
            while stops != 0 {
                let b = stops.trailing_zeros();
                stops &= stops - 1;
                let bit = 1u64 << b;
                let i = w * 64 + b as usize;
                if i >= l {
                    break; // cannot happen: no set holds a column past the last
                }
                let packet = &mut packets[i * K..(i + 1) * K];
                let below = heights[i + 1];
                let (start, mut top) = (heights[i], top_runs[i]);
                let mut h = start;
                // One grain of each species in turn, each on the surface the one before
                // it left.
                each_species!(K, |a| if (has[a] & !sc[a]) & bit != 0 {
                    let code = pile::run_code(top);
                    let stops = if NOISY {
                        rule.traps_shifted(a, h, below, code, draws.shift(rule.noise))
                    } else {
                        rule.traps(a, h, below, code)
                    };
                    if stops {
                        top = pile::stack_one(runs, i, top, a as u8 + 1);
                        h += 1;
                        packet[a] -= 1;
                        captured[a] += 1;
                    }
                });
                heights[i] = h;
                top_runs[i] = top;
                // A packet only loses grains: its bits can only go off. What it holds now
                // is what it holds at the start of the next step.
                let code = pile::run_code(top);
                let mut smaller = 0u64;
                each_species!(K, |a| {
                    has[a] = set_bit(has[a], bit, packet[a] > 0);
                    trap[a] = set_bit(trap[a], bit, rule.traps(a, h, below, code));
                    sc[a] = set_bit(sc[a], bit, rule.screens(a, smaller));
                    smaller += u64::from(packet[a]);
                });
                if i > 0 && h != start {
                    // Column i - 1 now has a higher neighbour: its traps can only open.
                    let (hp, code) = (heights[i - 1], pile::run_code(top_runs[i - 1]));
                    each_species!(K, |a| {
                        let opens = u64::from(rule.traps(a, hp, h, code));
                        if b > 0 {
                            trap[a] |= opens << (b - 1);
                        } else {
                            traps[w - 1][a] |= opens << 63;
                        }
                    });
                }
            }
            let mut any = 0;
            each_species!(K, |a| {
                rolling[w][a] = has[a];
                screened[w][a] = sc[a];
                traps[w][a] = trap[a];
                any |= has[a];
            });
            if any != 0 {
                highest = w;
            }
        }
        // After advection the packets reach at most one word further.
        self.active_words = (highest + 2).min(words);
        for (total, n) in self.static_.iter_mut().zip(captured) {
            *total += n;
        }
    }
}

/// `word` with the bits of `mask` set to `on`.
#[inline(always)]
fn set_bit(word: u64, mask: u64, on: bool) -> u64 {
    (word & !mask) | (mask * u64::from(on))
}
