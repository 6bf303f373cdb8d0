//! The cellular automaton of paper section II, exactly as docs/model.md pins it down.
//!
//! Grains are poured at column 1 (index 0 here); each step every packet of rolling grains
//! meets the surface of its column once, then moves one column downhill. A rolling grain of
//! species `a` stops on a surface of species `b` when the local slope `h_i - h_{i+1}` is at
//! most the generalized repose slope `s_ab`.
//!
//! [`Lattice`] is the fast implementation used everywhere; [`plain::PlainLattice`] is the
//! rule written as directly as possible, kept as the oracle the fast one is tested against
//! and as the baseline of the benchmarks.

pub mod pile;
pub mod plain;

use serde::{Deserialize, Serialize};

use crate::flow::{require, Boundary, InvalidParams, InvalidState, Regime};
pub use crate::flow::{LARGE, SMALL};
use crate::Observer;
pub use pile::Pile;

/// What a cell of the pile holds; the discriminants are the codes of `pile.npy`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Cell {
    Empty = 0,
    Small = 1,
    Large = 2,
    Substrate = 3,
}

impl Cell {
    /// The cell of a `pile.npy` code (codes above 3 do not occur and read as substrate).
    pub fn from_code(code: u8) -> Cell {
        match code {
            0 => Cell::Empty,
            1 => Cell::Small,
            2 => Cell::Large,
            _ => Cell::Substrate,
        }
    }
}

/// The parameters of a lattice run as given (the `[lattice]` table of a run file), not yet
/// checked: [`LatticeParams::new`] turns them into a run description.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatticeSpec {
    /// `L`, the number of columns.
    pub columns: usize,
    pub regime: Regime,
    /// `N1`, small grains poured per step.
    #[serde(rename = "N1")]
    pub n1: u32,
    /// `N2`, large grains poured per step.
    #[serde(rename = "N2")]
    pub n2: u32,
    /// Thick flow: a large grain meets the surface only if fewer than `epsilon` small
    /// grains were in its packet at the start of the step.
    pub epsilon: u32,
    /// Generalized repose slopes `s_ab` of a rolling `a` on a surface of `b`.
    pub s11: u32,
    pub s12: u32,
    pub s21: u32,
    pub s22: u32,
    /// Layers of substrate under every column at the start.
    pub substrate: u32,
    pub boundary: Boundary,
}

/// Fewest columns of a lattice: the pouring column and the one it empties into.
pub const MIN_COLUMNS: usize = 2;

/// A checked description of a lattice run: its values are those of a [`LatticeSpec`]
/// (read through `Deref`, as `params.n1`), and [`LatticeParams::new`] is the only way to
/// make one, so a silo of fewer than two columns (whose last column would be its first)
/// cannot be built.
///
/// Read back (from a checkpoint) through [`LatticeParams::new`], so the check holds there too.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "LatticeSpec", into = "LatticeSpec")]
pub struct LatticeParams(LatticeSpec);

impl TryFrom<LatticeSpec> for LatticeParams {
    type Error = InvalidParams;

    fn try_from(spec: LatticeSpec) -> Result<Self, InvalidParams> {
        LatticeParams::new(spec)
    }
}

impl From<LatticeParams> for LatticeSpec {
    fn from(params: LatticeParams) -> LatticeSpec {
        params.0
    }
}

impl LatticeParams {
    /// Checks `spec`: at least [`MIN_COLUMNS`] columns.
    pub fn new(spec: LatticeSpec) -> Result<Self, InvalidParams> {
        if spec.columns < MIN_COLUMNS {
            return Err(InvalidParams::new(
                "columns",
                format!("is {}; a silo needs at least {MIN_COLUMNS}", spec.columns),
            ));
        }
        Ok(LatticeParams(spec))
    }

    /// The values, to change some and check them again.
    pub fn to_spec(&self) -> LatticeSpec {
        self.0.clone()
    }

    /// Repose slope of a rolling grain of `species` on a surface cell, by cell code.
    /// Substrate and the bare floor count as large.
    fn slopes_by_code(&self, species: usize) -> [u32; 4] {
        let (on_small, on_large) = if species == SMALL {
            (self.s11, self.s12)
        } else {
            (self.s21, self.s22)
        };
        [on_large, on_small, on_large, on_large]
    }

    /// The largest of the four repose slopes.
    pub fn max_slope(&self) -> u32 {
        self.s11.max(self.s12).max(self.s21).max(self.s22)
    }
}

impl std::ops::Deref for LatticeParams {
    type Target = LatticeSpec;

    fn deref(&self) -> &LatticeSpec {
        &self.0
    }
}

/// When a lattice run ends (the `[stop]` table): at least one limit is set, which
/// [`LatticeStop::new`] ensures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LatticeStop {
    #[serde(skip_serializing_if = "Option::is_none")]
    max_height: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    steps: Option<u64>,
}

impl LatticeStop {
    /// Stop once column 1 holds `max_height` grains (substrate included; checked before
    /// each step's pour), or after `steps` steps, whichever comes first.
    pub fn new(max_height: Option<u32>, steps: Option<u64>) -> Result<Self, InvalidParams> {
        if max_height.is_none() && steps.is_none() {
            return Err(InvalidParams::new(
                "steps",
                "a lattice run needs max_height and/or steps to end",
            ));
        }
        Ok(LatticeStop { max_height, steps })
    }

    /// Stop after this many steps only.
    pub const fn after_steps(steps: u64) -> Self {
        LatticeStop {
            max_height: None,
            steps: Some(steps),
        }
    }

    /// Stop once column 1 holds this many grains only.
    pub const fn at_height(max_height: u32) -> Self {
        LatticeStop {
            max_height: Some(max_height),
            steps: None,
        }
    }

    pub fn max_height(&self) -> Option<u32> {
        self.max_height
    }

    pub fn steps(&self) -> Option<u64> {
        self.steps
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    MaxHeight,
    Steps,
    /// The observer asked to stop: the run was interrupted before its stop.
    Interrupted,
}

/// Grain counts per species (`[small, large]`), the invariant `poured = static + rolling +
/// outflow` holding exactly for each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Census {
    pub poured: [u64; 2],
    pub static_: [u64; 2],
    pub rolling: [u64; 2],
    pub outflow: [u64; 2],
}

/// How one packet meets the surface of its column (docs/model.md, the step's capture): the one
/// place the capture and screening rules are written, for every column but a wall.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct CaptureRule {
    /// `slopes[species][code]`: repose slope of a rolling grain of `species` on a surface
    /// cell of that code.
    slopes: [[u32; 4]; 2],
    thick: bool,
    epsilon: u32,
}

impl CaptureRule {
    fn new(params: &LatticeParams) -> Self {
        CaptureRule {
            slopes: [params.slopes_by_code(SMALL), params.slopes_by_code(LARGE)],
            thick: params.regime == Regime::Thick,
            epsilon: params.epsilon,
        }
    }

    /// Percolation: whether a packet that held `r1` small grains at the start of the step
    /// screens its large grains from the surface (thick flow, `r1 >= epsilon`).
    #[inline(always)]
    fn screens(&self, r1: u32) -> bool {
        self.thick && r1 >= self.epsilon
    }

    /// Whether a column of height `h` and top cell code `top`, whose downhill neighbour had
    /// height `below` at the start of the step, stops a rolling grain of `species`:
    /// `h - below <= s_{species, top}`.
    #[inline(always)]
    fn traps(&self, species: usize, h: u32, below: u32, top: u8) -> bool {
        h <= below + self.slopes[species][usize::from(top)]
    }
}

/// The cell a grain of `species` makes in the pile.
const GRAIN: [Cell; 2] = [Cell::Small, Cell::Large];

/// Height of the floor downhill of column `i`, `h_{i+1}`, from heights that run to the
/// edge ([`Pile::heights_to_edge`]): 0 past the last column (an open edge; a wall column
/// never asks).
#[inline(always)]
fn below(heights_to_edge: &[u32], i: usize) -> u32 {
    heights_to_edge[i + 1]
}

/// Rolling packets in a frame that moves with the flow: column `i` lives at
/// `buf[base + i]`, so advection is `base -= 1` and no packet is copied.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Packets {
    /// `(r1, r2)` per slot; every slot outside the window `base..base + L` is empty.
    buf: Vec<[u32; 2]>,
    base: usize,
    columns: usize,
}

impl Packets {
    fn new(columns: usize) -> Self {
        // Room for `columns` steps of advection before the window is moved back.
        Packets {
            buf: vec![[0; 2]; 2 * columns],
            base: columns,
            columns,
        }
    }

    #[inline]
    fn window(&self) -> &[[u32; 2]] {
        &self.buf[self.base..self.base + self.columns]
    }

    #[inline]
    fn window_mut(&mut self) -> &mut [[u32; 2]] {
        &mut self.buf[self.base..self.base + self.columns]
    }

    /// Moves every packet one column downhill; the last column must already be empty.
    #[inline]
    fn advect(&mut self) {
        if self.base == 0 {
            let (low, high) = self.buf.split_at_mut(self.columns);
            high.copy_from_slice(low);
            low.fill([0; 2]);
            self.base = self.columns;
        }
        self.base -= 1;
    }
}

/// A set of columns, one bit each, for skipping columns where nothing can happen.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ColumnSet {
    words: Vec<u64>,
}

impl ColumnSet {
    fn new(len: usize) -> Self {
        ColumnSet {
            words: vec![0; len.div_ceil(64)],
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, on: bool) {
        let (w, b) = (i / 64, i % 64);
        self.words[w] = set_bit(self.words[w], 1 << b, on);
    }

    /// Moves every member one column up (`i` to `i + 1`), in the first `words` words.
    #[inline]
    fn shift_up(&mut self, words: usize) {
        let mut carry = 0;
        for w in &mut self.words[..words] {
            let next = *w >> 63;
            *w = *w << 1 | carry;
            carry = next;
        }
    }
}

/// The state of a lattice run: the static pile and the rolling packets.
///
/// Besides the state the model defines, it keeps bit sets of the columns whose packet holds
/// small or large grains, whose packet screens its large grains (thick flow), and whose
/// surface would stop a small or a large grain right now ("traps"). A step then visits only
/// the columns where a grain stops, found a word at a time: a rolling packet on a column
/// that is no trap for it just moves on, and that is decided without looking at it.
///
/// The whole state serializes (a checkpoint, issue 12); [`Lattice::check`] tells whether a
/// state read back fits its parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Lattice {
    params: LatticeParams,
    pile: Pile,
    packets: Packets,
    rule: CaptureRule,
    /// `rolling[species]`: columns whose packet holds grains of `species`.
    rolling: [ColumnSet; 2],
    /// Columns whose packet screens its large grains ([`CaptureRule::screens`]).
    screened: ColumnSet,
    /// `traps[species]`: columns whose surface would stop a grain of `species` now
    /// ([`CaptureRule::traps`]). A wall column is never one: it captures everything, and is
    /// handled on its own.
    traps: [ColumnSet; 2],
    /// Words of the column sets that may hold a rolling packet.
    active_words: usize,
    steps: u64,
    poured: [u64; 2],
    static_: [u64; 2],
    outflow: [u64; 2],
}

impl Lattice {
    /// The initial state: substrate only, nothing rolling.
    pub fn new(params: LatticeParams) -> Self {
        let l = params.columns;
        let set = || ColumnSet::new(l);
        let mut lattice = Lattice {
            pile: Pile::new(l, params.substrate),
            packets: Packets::new(l),
            rule: CaptureRule::new(&params),
            rolling: [set(), set()],
            screened: set(),
            traps: [set(), set()],
            active_words: 0,
            steps: 0,
            poured: [0; 2],
            static_: [0; 2],
            outflow: [0; 2],
            params,
        };
        for i in 0..l {
            lattice.refresh_traps(i);
        }
        lattice
    }

    /// Whether a state read back (from a checkpoint) fits its parameters: every array of
    /// the length its columns ask for, the pile's heights those of its runs, the capture
    /// rule that of the parameters. A state that passes cannot index out of bounds.
    pub fn check(&self) -> Result<(), InvalidState> {
        let l = self.params.columns;
        let words = l.div_ceil(64);
        let sets = [&self.rolling[0], &self.rolling[1], &self.screened]
            .into_iter()
            .chain(&self.traps);
        require(self.pile.fits(l), "the pile")?;
        require(
            self.packets.columns == l && self.packets.buf.len() == 2 * l && self.packets.base <= l,
            "the rolling packets",
        )?;
        require(
            sets.into_iter().all(|s| s.words.len() == words) && self.active_words <= words,
            "the column sets",
        )?;
        let rule = CaptureRule::new(&self.params);
        require(
            (rule.slopes, rule.thick, rule.epsilon)
                == (self.rule.slopes, self.rule.thick, self.rule.epsilon),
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

    /// All rolling packets `[r1, r2]`, column by column (index 0 is the pouring column).
    pub fn rolling_packets(&self) -> &[[u32; 2]] {
        self.packets.window()
    }

    /// The last column (index from 0) holding rolling grains: the downstream end of the
    /// rolling stream, where the kink is. Read off the packet sets, a word at a time.
    pub fn front(&self) -> Option<usize> {
        let [small, large] = &self.rolling;
        (0..self.active_words).rev().find_map(|w| {
            let bits = small.words[w] | large.words[w];
            (bits != 0).then(|| w * 64 + 63 - bits.leading_zeros() as usize)
        })
    }

    /// Exact grain counts per species.
    pub fn census(&self) -> Census {
        let mut rolling = [0u64; 2];
        for p in self.packets.window() {
            rolling[SMALL] += u64::from(p[SMALL]);
            rolling[LARGE] += u64::from(p[LARGE]);
        }
        Census {
            poured: self.poured,
            static_: self.static_,
            rolling,
            outflow: self.outflow,
        }
    }

    /// Whether the run has reached a stop limit (checked before each step's pour).
    pub fn stop_reason(&self, stop: &LatticeStop) -> Option<StopReason> {
        if stop.max_height.is_some_and(|m| self.pile.heights()[0] >= m) {
            Some(StopReason::MaxHeight)
        } else if stop.steps.is_some_and(|s| self.steps >= s) {
            Some(StopReason::Steps)
        } else {
            None
        }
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

    /// Recomputes whether column `i` is a trap for small and for large grains (never, for a
    /// wall column).
    #[inline(always)]
    fn refresh_traps(&mut self, i: usize) {
        let wall = self.params.boundary == Boundary::Wall && i + 1 == self.params.columns;
        let heights = self.pile.heights_to_edge();
        let (h, below) = (heights[i], below(heights, i));
        let top = self.pile.top(i) as u8;
        for species in [SMALL, LARGE] {
            let trap = !wall && self.rule.traps(species, h, below, top);
            self.traps[species].set(i, trap);
        }
    }

    /// Records the packet now at column `i` in the column sets.
    #[inline(always)]
    fn mark_packet(&mut self, i: usize, packet: [u32; 2]) {
        for species in [SMALL, LARGE] {
            self.rolling[species].set(i, packet[species] > 0);
        }
        self.screened.set(i, self.rule.screens(packet[SMALL]));
    }

    /// One time step: pour, capture, advect (docs/model.md).
    pub fn step(&mut self) {
        let last = self.params.columns - 1;

        // 1. Pour.
        let (n1, n2) = (self.params.n1, self.params.n2);
        let packet = &mut self.packets.window_mut()[0];
        packet[SMALL] += n1;
        packet[LARGE] += n2;
        let packet = *packet;
        self.mark_packet(0, packet);
        self.poured[SMALL] += u64::from(n1);
        self.poured[LARGE] += u64::from(n2);
        self.active_words = self.active_words.max(1);

        // 2. Capture, uphill to downhill, at the columns where a grain stops.
        let captured = self.capture();
        for species in [SMALL, LARGE] {
            self.static_[species] += captured[species];
        }

        // The last column: a wall captures what is left of its packet (small first), an
        // open edge lets it go.
        let packet = self.packets.window()[last];
        if packet != [0, 0] {
            match self.params.boundary {
                Boundary::Wall => {
                    for species in [SMALL, LARGE] {
                        self.pile.push(last, GRAIN[species], packet[species]);
                        self.static_[species] += u64::from(packet[species]);
                    }
                    if last > 0 {
                        self.refresh_traps(last - 1);
                    }
                }
                Boundary::Open => {
                    for species in [SMALL, LARGE] {
                        self.outflow[species] += u64::from(packet[species]);
                    }
                }
            }
            self.packets.window_mut()[last] = [0; 2];
            self.mark_packet(last, [0, 0]);
        }

        // 3. Advect: the packets' frame moves, and so do the packet sets.
        self.packets.advect();
        let words = self.active_words;
        for set in self.rolling.iter_mut().chain([&mut self.screened]) {
            set.shift_up(words);
        }
        self.steps += 1;
    }

    /// Step 2 on every column but a wall: visits only the columns whose packet holds a
    /// species the surface traps (large grains only when not screened), a word of 64
    /// columns at a time. Returns the grains captured, and leaves `active_words` covering
    /// the packets after advection. An open last column is one of them, its floor downhill
    /// at height 0; what its packet keeps is the outflow.
    ///
    /// Going uphill to downhill, column `i + 1` is still as it was at the start of the step
    /// when column `i` reads its height; capturing on column `i` changes the traps of
    /// columns `i` and `i - 1` only, which the sweep has passed. A wall column never traps,
    /// so it is never visited.
    #[inline(always)]
    fn capture(&mut self) -> [u64; 2] {
        let l = self.params.columns;
        let rule = self.rule;
        let base = self.packets.base;
        let packets = &mut self.packets.buf[base..base + l];
        let surface = self.pile.surface();
        let (heights, top_runs) = (&mut surface.heights[..=l], &mut surface.top_runs[..l]);
        let runs = surface.runs;
        let words = self.screened.words.len();
        let [rolling_small, rolling_large] = &mut self.rolling;
        let rolling = [
            &mut rolling_small.words[..words],
            &mut rolling_large.words[..words],
        ];
        let screened = &mut self.screened.words[..words];
        let [traps_small, traps_large] = &mut self.traps;
        let traps = [
            &mut traps_small.words[..words],
            &mut traps_large.words[..words],
        ];
        let mut captured = [0u64; 2];
        let mut highest = 0; // last word holding a rolling packet
        for w in 0..self.active_words.min(words) {
            let mut has = [rolling[SMALL][w], rolling[LARGE][w]];
            let mut sc = screened[w];
            let mut trap = [traps[SMALL][w], traps[LARGE][w]];
            // Where a grain stops: a small one on a small trap, a large one on a large trap
            // unless its packet screens it.
            let mut stops = (has[SMALL] & trap[SMALL]) | (has[LARGE] & !sc & trap[LARGE]);
            while stops != 0 {
                let b = stops.trailing_zeros();
                stops &= stops - 1;
                let bit = 1u64 << b;
                let i = w * 64 + b as usize;
                if i >= l {
                    break; // cannot happen: no set holds a column past the last
                }
                let [mut r1, mut r2] = packets[i];
                let below = below(heights, i);
                let (mut h, mut top) = (heights[i], top_runs[i]);
                // One small grain, then one large grain on the surface the small one left.
                if has[SMALL] & bit != 0 && rule.traps(SMALL, h, below, pile::run_code(top)) {
                    top = pile::stack_one(runs, i, top, Cell::Small);
                    h += 1;
                    r1 -= 1;
                    captured[SMALL] += 1;
                }
                if has[LARGE] & !sc & bit != 0 && rule.traps(LARGE, h, below, pile::run_code(top)) {
                    top = pile::stack_one(runs, i, top, Cell::Large);
                    h += 1;
                    r2 -= 1;
                    captured[LARGE] += 1;
                }
                heights[i] = h;
                top_runs[i] = top;
                packets[i] = [r1, r2];
                // A packet only loses grains: its bits can only go off.
                let code = pile::run_code(top);
                let left = [r1, r2];
                for species in [SMALL, LARGE] {
                    has[species] = set_bit(has[species], bit, left[species] > 0);
                    trap[species] =
                        set_bit(trap[species], bit, rule.traps(species, h, below, code));
                }
                // What the packet holds now is what it holds at the start of the next step.
                sc = set_bit(sc, bit, rule.screens(r1));
                if i > 0 {
                    // Column i - 1 now has a higher neighbour: its traps can only open.
                    let (hp, code) = (heights[i - 1], pile::run_code(top_runs[i - 1]));
                    for species in [SMALL, LARGE] {
                        let opens = u64::from(rule.traps(species, hp, h, code));
                        if b > 0 {
                            trap[species] |= opens << (b - 1);
                        } else {
                            traps[species][w - 1] |= opens << 63;
                        }
                    }
                }
            }
            for species in [SMALL, LARGE] {
                rolling[species][w] = has[species];
                traps[species][w] = trap[species];
            }
            screened[w] = sc;
            if has[SMALL] | has[LARGE] != 0 {
                highest = w;
            }
        }
        // After advection the packets reach at most one word further.
        self.active_words = (highest + 2).min(words);
        captured
    }
}

/// `word` with the bits of `mask` set to `on`.
#[inline(always)]
fn set_bit(word: u64, mask: u64, on: bool) -> u64 {
    (word & !mask) | (mask * u64::from(on))
}
