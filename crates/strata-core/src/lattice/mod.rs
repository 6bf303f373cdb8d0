//! The cellular automaton of paper section II, exactly as `MODEL.md` section 1 pins it down.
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

use crate::flow::{Boundary, InvalidParams, Regime};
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
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(transparent)]
pub struct LatticeParams(LatticeSpec);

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
    /// The observer asked to stop.
    Stopped,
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

/// How one packet meets the surface of its column (`MODEL.md` section 1, step 2).
#[derive(Clone, Copy, Debug)]
struct CaptureRule {
    s1: [u32; 4],
    s2: [u32; 4],
    thick: bool,
    epsilon: u32,
}

impl CaptureRule {
    /// One small grain, then one large grain (seeing the surface the small one left), try
    /// to stop on column `i` whose downhill neighbour had height `below` at the start of the
    /// step. Returns what is left of the packet.
    #[inline(always)]
    fn apply(
        &self,
        pile: &mut Pile,
        i: usize,
        below: u32,
        [r1, r2]: [u32; 2],
        captured: &mut [u64; 2],
    ) -> [u32; 2] {
        let mut left = [r1, r2];
        if r1 > 0 && pile.heights()[i] <= below + self.s1[pile.top(i) as usize] {
            pile.push(i, Cell::Small, 1);
            left[SMALL] -= 1;
            captured[SMALL] += 1;
        }
        // Percolation: in thick flow the packet's small grains screen the large ones.
        let screened = self.thick && r1 >= self.epsilon;
        if r2 > 0 && !screened && pile.heights()[i] <= below + self.s2[pile.top(i) as usize] {
            pile.push(i, Cell::Large, 1);
            left[LARGE] -= 1;
            captured[LARGE] += 1;
        }
        left
    }
}

/// Rolling packets in a frame that moves with the flow: column `i` lives at
/// `buf[base + i]`, so advection is `base -= 1` and no packet is copied.
#[derive(Clone, Debug)]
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
#[derive(Clone, Debug)]
struct Columns {
    words: Vec<u64>,
}

impl Columns {
    fn new(columns: usize) -> Self {
        Columns {
            words: vec![0; columns.div_ceil(64)],
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, on: bool) {
        let (w, b) = (i / 64, i % 64);
        self.words[w] = (self.words[w] & !(1 << b)) | (u64::from(on) << b);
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
#[derive(Clone, Debug)]
pub struct Lattice {
    params: LatticeParams,
    pile: Pile,
    packets: Packets,
    rule: CaptureRule,
    /// Columns whose packet holds small grains, large grains, or `>= epsilon` small grains.
    has_small: Columns,
    has_large: Columns,
    screens: Columns,
    /// Columns whose surface would stop a small grain, a large grain, now.
    traps_small: Columns,
    traps_large: Columns,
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
        let mut lattice = Lattice {
            pile: Pile::new(l, params.substrate),
            packets: Packets::new(l),
            rule: CaptureRule {
                s1: params.slopes_by_code(SMALL),
                s2: params.slopes_by_code(LARGE),
                thick: params.regime == Regime::Thick,
                epsilon: params.epsilon,
            },
            has_small: Columns::new(l),
            has_large: Columns::new(l),
            screens: Columns::new(l),
            traps_small: Columns::new(l),
            traps_large: Columns::new(l),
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
        (0..self.active_words).rev().find_map(|w| {
            let bits = self.has_small.words[w] | self.has_large.words[w];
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
                return StopReason::Stopped;
            }
        }
    }

    /// Height of the floor downhill of column `i`: column `i + 1`, or 0 past an open edge.
    #[inline(always)]
    fn below(&self, i: usize) -> u32 {
        self.pile.heights().get(i + 1).copied().unwrap_or(0)
    }

    /// Recomputes whether column `i` is a trap for small and for large grains. The wall
    /// column is never marked: it captures everything, and is handled on its own.
    #[inline(always)]
    fn refresh_traps(&mut self, i: usize) {
        let wall = self.params.boundary == Boundary::Wall && i + 1 == self.params.columns;
        let h = self.pile.heights()[i];
        let below = self.below(i);
        let top = self.pile.top(i) as usize;
        self.traps_small
            .set(i, !wall && h <= below + self.rule.s1[top]);
        self.traps_large
            .set(i, !wall && h <= below + self.rule.s2[top]);
    }

    /// Records the packet now at column `i` in the column sets.
    #[inline(always)]
    fn mark_packet(&mut self, i: usize, [r1, r2]: [u32; 2]) {
        self.has_small.set(i, r1 > 0);
        self.has_large.set(i, r2 > 0);
        self.screens
            .set(i, self.rule.thick && r1 >= self.rule.epsilon);
    }

    /// One time step: pour, capture, advect (`MODEL.md` section 1).
    pub fn step(&mut self) {
        let l = self.params.columns;
        let last = l - 1;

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
        let captured = self.capture_interior();
        let mut captured_last = [0u64; 2];

        // The last column: a wall captures everything, an open edge (floor height 0 beyond
        // it) lets what is left go.
        let packet = self.packets.window()[last];
        if packet != [0, 0] {
            match self.params.boundary {
                Boundary::Wall => {
                    self.pile.push(last, Cell::Small, packet[SMALL]);
                    self.pile.push(last, Cell::Large, packet[LARGE]);
                    captured_last = packet.map(u64::from);
                }
                Boundary::Open => {
                    let left = self
                        .rule
                        .apply(&mut self.pile, last, 0, packet, &mut captured_last);
                    self.outflow[SMALL] += u64::from(left[SMALL]);
                    self.outflow[LARGE] += u64::from(left[LARGE]);
                }
            }
            self.packets.window_mut()[last] = [0; 2];
            self.mark_packet(last, [0, 0]);
            self.refresh_traps(last);
            if last > 0 {
                self.refresh_traps(last - 1);
            }
        }
        for species in [SMALL, LARGE] {
            self.static_[species] += captured[species] + captured_last[species];
        }

        // 3. Advect: the packets' frame moves, and so do the packet sets.
        self.packets.advect();
        let words = self.active_words;
        self.has_small.shift_up(words);
        self.has_large.shift_up(words);
        self.screens.shift_up(words);
        self.steps += 1;
    }

    /// Step 2 on every column but the last: visits only the columns whose packet holds a
    /// species the surface traps (large grains only when not screened), a word of 64
    /// columns at a time. Returns the grains captured, and leaves `active_words` covering
    /// the packets after advection.
    ///
    /// Going uphill to downhill, column `i + 1` is still as it was at the start of the step
    /// when column `i` reads its height; capturing on column `i` changes the traps of
    /// columns `i` and `i - 1` only, which the sweep has passed. The small grain's capture
    /// is read straight off the sets; the large grain's is decided after it.
    #[inline(always)]
    fn capture_interior(&mut self) -> [u64; 2] {
        let l = self.params.columns;
        let last = l - 1;
        let CaptureRule { s1, s2, .. } = self.rule;
        // Screening ends once fewer than epsilon small grains are left (never set in thin
        // flow, so clearing it there changes nothing).
        let epsilon = self.rule.epsilon;
        let base = self.packets.base;
        let packets = &mut self.packets.buf[base..base + l];
        let surface = self.pile.surface();
        let (heights, top_runs) = (&mut surface.heights[..l], &mut surface.top_runs[..l]);
        let runs = surface.runs;
        let words = self.has_small.words.len();
        let has_small = &mut self.has_small.words[..words];
        let has_large = &mut self.has_large.words[..words];
        let screens = &mut self.screens.words[..words];
        let traps_small = &mut self.traps_small.words[..words];
        let traps_large = &mut self.traps_large.words[..words];
        // Repose slopes by run word: the code is the word's top two bits.
        let slope = |s: &[u32; 4], run: u32| s[usize::from(pile::run_code(run))];
        let mut captured = [0u64; 2];
        let mut highest = 0; // last word holding a rolling packet
        for w in 0..self.active_words.min(words) {
            let (mut hs, mut hl, mut sc) = (has_small[w], has_large[w], screens[w]);
            let (mut t1, mut t2) = (traps_small[w], traps_large[w]);
            let mut stops = (hs & t1) | (hl & !sc & t2);
            if w == last / 64 {
                stops &= !(1 << (last % 64)); // the last column is handled on its own
            }
            while stops != 0 {
                let b = stops.trailing_zeros();
                stops &= stops - 1;
                let bit = 1u64 << b;
                let i = w * 64 + b as usize;
                if i >= last {
                    break; // cannot happen: the last column is masked out above
                }
                let [mut r1, mut r2] = packets[i];
                let below = heights[i + 1];
                let mut h = heights[i];
                let mut top = top_runs[i];
                if hs & t1 & bit != 0 {
                    top = pile::stack_one(runs, i, top, Cell::Small);
                    h += 1;
                    r1 -= 1;
                    captured[SMALL] += 1;
                }
                if hl & !sc & bit != 0 && h <= below + slope(&s2, top) {
                    top = pile::stack_one(runs, i, top, Cell::Large);
                    h += 1;
                    r2 -= 1;
                    captured[LARGE] += 1;
                }
                heights[i] = h;
                top_runs[i] = top;
                packets[i] = [r1, r2];
                // A packet only loses grains: its bits can only go off.
                if r1 == 0 {
                    hs &= !bit;
                }
                if r2 == 0 {
                    hl &= !bit;
                }
                if r1 < epsilon {
                    sc &= !bit;
                }
                t1 = set_bit(t1, bit, h <= below + slope(&s1, top));
                t2 = set_bit(t2, bit, h <= below + slope(&s2, top));
                if i > 0 {
                    // Column i - 1 now has a higher neighbour: its traps can only open.
                    let (hp, tp) = (heights[i - 1], top_runs[i - 1]);
                    let trap1 = u64::from(hp <= h + slope(&s1, tp));
                    let trap2 = u64::from(hp <= h + slope(&s2, tp));
                    if b > 0 {
                        t1 |= trap1 << (b - 1);
                        t2 |= trap2 << (b - 1);
                    } else {
                        traps_small[w - 1] |= trap1 << 63;
                        traps_large[w - 1] |= trap2 << 63;
                    }
                }
            }
            has_small[w] = hs;
            has_large[w] = hl;
            screens[w] = sc;
            traps_small[w] = t1;
            traps_large[w] = t2;
            if hs | hl != 0 {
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
