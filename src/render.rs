//! Pictures of the pile: PNG stills and GIF animations.
//!
//! [`render_pile`] works from the pile's runs, not from a raster: each column's runs are
//! swept once, bottom up, against the output rows they overlap (a box filter with exact
//! integer areas), and the column profiles are then resampled horizontally with
//! fractional weights. The sweep only reports the output rows where a column's mean
//! colour changes (a run that covers many rows is one step), and each picture row is the
//! row below it, copied, with only the pixels that take from a changed column redrawn. A
//! pile of millions of cells therefore costs about one pass over its runs, plus a copy of
//! the picture, plus a few operations per pixel that differs from the one below it.

use std::borrow::Cow;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use strata_core::lattice::{Cell, Pile};

/// Colour of an empty cell (and of the canvas above the pile).
pub const EMPTY_COLOUR: [u8; 3] = [255, 255, 255];
/// Colour of a static small grain.
pub const SMALL_COLOUR: [u8; 3] = [160, 160, 160];
/// Colour of a static large grain.
pub const LARGE_COLOUR: [u8; 3] = [0, 0, 0];
/// Colour of the substrate.
pub const SUBSTRATE_COLOUR: [u8; 3] = [140, 90, 40];
/// Colour of rolling small grains.
pub const ROLLING_SMALL_COLOUR: [u8; 3] = [40, 110, 230];
/// Colour of rolling large grains.
pub const ROLLING_LARGE_COLOUR: [u8; 3] = [215, 30, 30];

/// The colour a static cell is drawn in.
pub const fn cell_colour(cell: Cell) -> [u8; 3] {
    match cell {
        Cell::Empty => EMPTY_COLOUR,
        Cell::Small => SMALL_COLOUR,
        Cell::Large => LARGE_COLOUR,
        Cell::Substrate => SUBSTRATE_COLOUR,
    }
}

/// Picture settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureOptions {
    /// Width of one column in units of the height of one row (horizontal stretch), > 0. A
    /// lattice pile has slopes of 2 to 7 rows per column; stretching by ~8 makes it look
    /// like the experiment's pile.
    pub stretch: f64,
    /// Longest side of the picture in pixels, at most (larger piles are downsampled).
    pub max_pixels: u32,
    /// Smallest long side: small piles are scaled up to at least this (so a 50-column pile
    /// is legible).
    pub min_pixels: u32,
}

/// An RGB picture, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height` pixels, row-major, 3 bytes (R, G, B) each.
    pub rgb: Vec<u8>,
}

/// A colour as three 21-bit fields of a `u64` (red lowest), each holding the 8-bit value
/// in fixed point with [`FRACTION_BITS`] fraction bits. Weighted sums of such colours with
/// weights summing to `1 << WEIGHT_BITS` stay within the fields, so the three channels are
/// resampled by one multiply-add (SWAR).
type Packed = u64;

/// Fraction bits of a [`Packed`] channel.
const FRACTION_BITS: u32 = 4;
/// Bits of the horizontal weights of [`Taps::Two`]: the two weights of a pixel sum to
/// `1 << WEIGHT_BITS`.
const WEIGHT_BITS: u32 = 9;
/// Width of a [`Packed`] field; a channel times a weight sum fits in it.
const FIELD_BITS: u32 = 21;
const _: () = assert!(8 + FRACTION_BITS + WEIGHT_BITS <= FIELD_BITS);

/// Packs three channels, each already in fixed point.
const fn pack(c: [u64; 3]) -> Packed {
    c[0] | c[1] << FIELD_BITS | c[2] << (2 * FIELD_BITS)
}

/// Colour codes of the vertical sweep: the [`Cell`] codes, then the two rolling species.
const ROLLING_SMALL_CODE: u8 = 4;
const ROLLING_LARGE_CODE: u8 = 5;

/// The colours by code (padded to 8 entries, so that `code & 7` indexes it).
const CODE_COLOURS: [[u8; 3]; 8] = [
    cell_colour(Cell::Empty),
    cell_colour(Cell::Small),
    cell_colour(Cell::Large),
    cell_colour(Cell::Substrate),
    ROLLING_SMALL_COLOUR,
    ROLLING_LARGE_COLOUR,
    EMPTY_COLOUR,
    EMPTY_COLOUR,
];

/// The colours by code, packed.
const CODE_PACKED: [Packed; 8] = {
    let mut packed = [0; 8];
    let mut k = 0;
    while k < 8 {
        let [r, g, b] = CODE_COLOURS[k];
        packed[k] = pack([
            (r as u64) << FRACTION_BITS,
            (g as u64) << FRACTION_BITS,
            (b as u64) << FRACTION_BITS,
        ]);
        k += 1;
    }
    packed
};

/// Size `(width, height)` in pixels of the picture of `columns` columns and `rows` rows
/// (the size of every frame of an animation whose canvas holds `rows` rows).
pub fn canvas_size(columns: usize, rows: u32, opts: &PictureOptions) -> (u32, u32) {
    picture_size(columns as f64 * opts.stretch, f64::from(rows.max(1)), opts)
}

/// Output size `(width, height)` of a logical picture `w0 x h0` under `opts`.
fn picture_size(w0: f64, h0: f64, opts: &PictureOptions) -> (u32, u32) {
    let long = w0.max(h0);
    let scale = if long > f64::from(opts.max_pixels) {
        f64::from(opts.max_pixels) / long
    } else if long < f64::from(opts.min_pixels) && long > 0.0 {
        f64::from(opts.min_pixels) / long
    } else {
        1.0
    };
    let side = |v: f64| (v * scale).round().clamp(1.0, f64::from(u32::MAX)) as u32;
    (side(w0), side(h0))
}

/// A value no [`Packed`] colour takes (bit 63 lies above the three fields): "no colour
/// given out yet".
const NO_COLOUR: Packed = u64::MAX;

/// Fraction bits of the reciprocal of the output row height in the vertical means:
/// `(sum * reciprocal) >> RECIPROCAL_BITS` with `sum` at most `255` output rows' worth, so
/// the product stays below 2^53.
const RECIPROCAL_BITS: u32 = 40;

/// The colours by code as [`Packed`] fields but not in fixed point: while
/// `255 * pixel < 2^FIELD_BITS`, `overlap * CODE_RAW[code]` sums the three channels of
/// the runs over an output row at once.
const CODE_RAW: [Packed; 8] = {
    let mut packed = [0; 8];
    let mut k = 0;
    while k < 8 {
        let [r, g, b] = CODE_COLOURS[k];
        packed[k] = pack([r as u64, g as u64, b as u64]);
        k += 1;
    }
    packed
};

/// Vertical geometry. Heights are measured up from the bottom of the canvas, in units of
/// `g / height` of a row, `g` the greatest common divisor of the picture height and the
/// canvas rows: a row spans `unit = height / g` units and an output row `pixel = rows /
/// g`. Every overlap is an integer (a multiple of `g` in units of `1 / height`), and the
/// sums of overlap times colour are exact (in `u64`) until the one multiplication by
/// `reciprocal` per channel of a mixed pixel.
struct Vertical {
    /// The number of output rows.
    height: u64,
    unit: u64,
    pixel: u64,
    /// `g * round(2^(FRACTION_BITS + RECIPROCAL_BITS) / rows)`, so that the mean of a sum
    /// `s` in these units is `(s * reciprocal + half) >> RECIPROCAL_BITS`: exactly the
    /// mean of the sum `g * s` in units of `1 / height` with the reciprocal of `rows`.
    reciprocal: u64,
    half: u64,
    /// Whether the three channels of a sum over an output row fit the fields of one
    /// [`Packed`] (`255 * pixel < 2^FIELD_BITS`).
    packed_sums: bool,
}

impl Vertical {
    fn new(rows: u64, height: usize) -> Self {
        let mut g = (height as u64, rows);
        while g.1 != 0 {
            g = (g.1, g.0 % g.1);
        }
        let g = g.0;
        let reciprocal = ((1u64 << (FRACTION_BITS + RECIPROCAL_BITS)) + rows / 2) / rows;
        let pixel = rows / g;
        Vertical {
            height: height as u64,
            unit: height as u64 / g,
            pixel,
            reciprocal: reciprocal * g,
            half: 1u64 << (RECIPROCAL_BITS - 1),
            packed_sums: pixel < (1 << FIELD_BITS) / 255,
        }
    }

    /// The mean colour of a sum over an output row.
    #[inline(always)]
    fn mean(&self, sums: [u64; 3]) -> Packed {
        // The mean rounds to at most 255 << FRACTION_BITS: it stays in its field.
        pack(sums.map(|s| (s * self.reciprocal + self.half) >> RECIPROCAL_BITS))
    }
}

/// The vertical sweep of one column: its runs (colour codes and lengths, bottom up, the
/// rolling packet last) swept against the output rows, bottom up, a band of output rows
/// at a time. Output row `j` counts from the bottom and spans units `j * pixel..(j + 1) *
/// pixel`; the profile of the column is the mean colour over each.
struct ColumnSweep<I> {
    runs: I,
    /// The run under way: colour code and top, in units; colour is given out up to the
    /// bottom of the next output row.
    code: u8,
    end: u64,
    /// The colour of the column in the last output row swept.
    last: Packed,
}

impl<I: Iterator<Item = (u8, u32)>> ColumnSweep<I> {
    fn new(runs: I) -> Self {
        ColumnSweep {
            runs,
            code: Cell::Empty as u8,
            end: 0,
            last: NO_COLOUR,
        }
    }

    /// Output rows `j..j1` of column `i`, in the band of output rows `j0..j1`: each row
    /// where the column's colour differs from the row below is posted to `changes[row -
    /// j0]` as `(i, colour)`. Returns the next row where the colour may change (at least
    /// `j1`): the rows up to it have the colour of the last row swept. A run that covers
    /// many output rows costs one step, not one per row. `PACKED`: sum the channels
    /// packed ([`Vertical::packed_sums`]).
    #[inline(always)]
    fn sweep<const PACKED: bool>(
        &mut self,
        i: u32,
        mut j: usize,
        (j0, j1): (usize, usize),
        v: &Vertical,
        changes: &mut [Vec<(u32, Packed)>],
    ) -> usize {
        let (mut code, mut end, mut last) = (self.code, self.end, self.last);
        let runs = &mut self.runs;
        // Moves on to the next run, which starts at `pos`.
        let mut next_run = |pos: u64| match runs.next() {
            Some((code, len)) => (code, pos + u64::from(len) * v.unit),
            None => (Cell::Empty as u8, u64::MAX),
        };
        while j < j1 {
            let bottom = j as u64 * v.pixel;
            let top = bottom + v.pixel;
            let (value, next) = if end >= top {
                // One run covers this output row and all those below the one its top is
                // in.
                let next = (end / v.pixel).min(v.height) as usize;
                (CODE_PACKED[usize::from(code & 7)], next)
            } else {
                let mut pos = bottom;
                let value = if PACKED {
                    let mut sum: Packed = 0;
                    while end < top {
                        sum += (end - pos) * CODE_RAW[usize::from(code & 7)];
                        pos = end;
                        (code, end) = next_run(pos);
                    }
                    sum += (top - pos) * CODE_RAW[usize::from(code & 7)];
                    const MASK: u64 = (1 << FIELD_BITS) - 1;
                    v.mean([0, 1, 2].map(|c| sum >> (c * FIELD_BITS) & MASK))
                } else {
                    let mut sums = [0u64; 3];
                    let add = |sums: &mut [u64; 3], overlap: u64, code: u8| {
                        let c = CODE_COLOURS[usize::from(code & 7)];
                        for (s, c) in sums.iter_mut().zip(c) {
                            *s += overlap * u64::from(c);
                        }
                    };
                    while end < top {
                        add(&mut sums, end - pos, code);
                        pos = end;
                        (code, end) = next_run(pos);
                    }
                    add(&mut sums, top - pos, code);
                    v.mean(sums)
                };
                (value, j + 1)
            };
            if value != last {
                changes[j - j0].push((i, value));
                last = value;
            }
            j = next;
        }
        (self.code, self.end, self.last) = (code, end, last);
        j
    }
}

/// Sweeps every column over the band of output rows `band` (see [`ColumnSweep::sweep`]);
/// `resume[i]`: the next row where the colour of column `i` may change.
#[inline(never)]
fn sweep_band<I: Iterator<Item = (u8, u32)>, const PACKED: bool>(
    sweeps: &mut [ColumnSweep<I>],
    resume: &mut [usize],
    band: (usize, usize),
    v: &Vertical,
    changes: &mut [Vec<(u32, Packed)>],
) {
    for (i, (sweep, resume)) in sweeps.iter_mut().zip(resume).enumerate() {
        if *resume < band.1 {
            *resume = sweep.sweep::<PACKED>(i as u32, *resume, band, v, changes);
        }
    }
}

/// Horizontal resampling: which columns make up each output pixel, with what weights.
enum Taps {
    /// At most two columns a pixel: `(first, second, weight of first, weight of second)`,
    /// the weights summing to `1 << WEIGHT_BITS`; resampled packed.
    Two(Vec<(u32, u32, u32, u32)>),
    /// Any number: the taps of pixel `x` are `taps[start[x]..start[x + 1]]`, the weights
    /// summing to `1 << MANY_WEIGHT_BITS`; resampled channel by channel, in `u64`.
    Many {
        start: Vec<usize>,
        taps: Vec<(u32, u32)>,
    },
}

/// Bits of the weights of [`Taps::Many`]: fine, since with many columns a pixel the
/// rounding errors of the weights add up.
const MANY_WEIGHT_BITS: u32 = 20;

impl Taps {
    /// `width` output pixels over `columns` columns, box filter.
    fn new(columns: usize, width: usize) -> Self {
        // Pixel `x` spans `[x * columns, (x + 1) * columns)`, column `i` spans
        // `[i * width, (i + 1) * width)`: integer units of `1 / (columns * width)`.
        let (c, w) = (columns as u64, width as u64);
        let full = 1u64 << MANY_WEIGHT_BITS;
        let mut start = Vec::with_capacity(width + 1);
        let mut taps: Vec<(u32, u32)> = Vec::with_capacity(width + columns);
        for x in 0..w {
            start.push(taps.len());
            let (left, right) = (x * c, (x + 1) * c);
            // Weights from the rounded cumulative overlap, so that they sum to `full`.
            let mut done = 0u64;
            for i in left / w..right.div_ceil(w).min(c) {
                let covered = right.min((i + 1) * w) - left;
                let cumulative =
                    (u128::from(covered) * u128::from(full) + u128::from(c / 2)) / u128::from(c);
                let cumulative = cumulative as u64;
                if cumulative > done {
                    taps.push((i as u32, (cumulative - done) as u32));
                    done = cumulative;
                }
            }
            debug_assert_eq!(done, full);
        }
        start.push(taps.len());
        if start.windows(2).all(|s| s[1] - s[0] <= 2) {
            let shift = MANY_WEIGHT_BITS - WEIGHT_BITS;
            let two = start
                .windows(2)
                .map(|s| {
                    let (i, a) = taps[s[0]];
                    let j = if s[1] - s[0] == 2 {
                        taps[s[0] + 1].0
                    } else {
                        i
                    };
                    let a = (a + (1 << (shift - 1))) >> shift;
                    let b = (1 << WEIGHT_BITS) - a;
                    // A tap of weight 0 adds exactly 0, and `a * p + b * p` is
                    // `(a + b) * p`: one column a pixel, whatever the split.
                    if i == j || b == 0 {
                        (i, i, 1 << WEIGHT_BITS, 0)
                    } else if a == 0 {
                        (j, j, 1 << WEIGHT_BITS, 0)
                    } else {
                        (i, j, a, b)
                    }
                })
                .collect();
            Taps::Two(two)
        } else {
            Taps::Many { start, taps }
        }
    }

    /// Number of pixels (or groups).
    fn len(&self) -> usize {
        match self {
            Taps::Two(two) => two.len(),
            Taps::Many { start, .. } => start.len() - 1,
        }
    }

    /// The first and the last column pixel `x` takes from.
    fn columns(&self, x: usize) -> (usize, usize) {
        match self {
            Taps::Two(two) => (two[x].0 as usize, two[x].1 as usize),
            Taps::Many { start, taps } => {
                (taps[start[x]].0 as usize, taps[start[x + 1] - 1].0 as usize)
            }
        }
    }

    /// Whether pixels `x` and `y` have the same taps.
    fn same(&self, x: usize, y: usize) -> bool {
        match self {
            Taps::Two(two) => two[x] == two[y],
            Taps::Many { start, taps } => {
                taps[start[x]..start[x + 1]] == taps[start[y]..start[y + 1]]
            }
        }
    }

    /// The taps of the pixels `firsts` only (the first pixel of each group).
    fn select(&self, firsts: &[usize]) -> Self {
        match self {
            Taps::Two(two) => Taps::Two(firsts.iter().map(|&x| two[x]).collect()),
            Taps::Many { start, taps } => {
                let mut new_start = Vec::with_capacity(firsts.len() + 1);
                let mut new_taps = Vec::new();
                for &x in firsts {
                    new_start.push(new_taps.len());
                    new_taps.extend_from_slice(&taps[start[x]..start[x + 1]]);
                }
                new_start.push(new_taps.len());
                Taps::Many {
                    start: new_start,
                    taps: new_taps,
                }
            }
        }
    }

    /// The colour of a pixel of [`Taps::Two`] with taps `(i, j, a, b)`.
    #[inline(always)]
    fn two_colour((i, j, a, b): (u32, u32, u32, u32), cur: &[Packed]) -> [u8; 3] {
        // The weighted sum has FRACTION_BITS + WEIGHT_BITS fraction bits: add a half in
        // every field, then take the integer part of each.
        const SHIFT: u32 = FRACTION_BITS + WEIGHT_BITS;
        const HALF: Packed = pack([1 << (SHIFT - 1); 3]);
        let (p, q) = (cur[i as usize], cur[j as usize]);
        let v = u64::from(a) * p + u64::from(b) * q + HALF;
        [
            (v >> SHIFT) as u8,
            (v >> (FIELD_BITS + SHIFT)) as u8,
            (v >> (2 * FIELD_BITS + SHIFT)) as u8,
        ]
    }

    /// The colour of pixel (or group) `x`, `cur` holding the colour of every column in
    /// the output row.
    #[inline]
    fn colour(&self, x: usize, cur: &[Packed]) -> [u8; 3] {
        match self {
            Taps::Two(two) => Taps::two_colour(two[x], cur),
            Taps::Many { start, taps } => {
                const SHIFT: u32 = FRACTION_BITS + MANY_WEIGHT_BITS;
                const MASK: u64 = (1 << FIELD_BITS) - 1;
                let mut acc = [1u64 << (SHIFT - 1); 3];
                for &(i, w) in &taps[start[x]..start[x + 1]] {
                    let p = cur[i as usize];
                    for (k, a) in acc.iter_mut().enumerate() {
                        *a += u64::from(w) * (p >> (k as u32 * FIELD_BITS) & MASK);
                    }
                }
                acc.map(|a| (a >> SHIFT) as u8)
            }
        }
    }
}

/// The horizontal resampling in groups of consecutive pixels that have the same taps
/// (one group a pixel when downsampling; the pixels inside one column when upscaling).
struct Resampler {
    /// The taps of each group.
    taps: Taps,
    /// Group `g` covers pixels `bounds[g]..bounds[g + 1]`.
    bounds: Vec<u32>,
    /// The groups that take from column `i`: `groups_of[i].0..groups_of[i].1`; they rise
    /// with `i`.
    groups_of: Vec<(u32, u32)>,
}

impl Resampler {
    fn new(columns: usize, width: usize) -> Self {
        let pixels = Taps::new(columns, width);
        let mut firsts = Vec::new();
        for x in 0..pixels.len() {
            if x == 0 || !pixels.same(x - 1, x) {
                firsts.push(x);
            }
        }
        let taps = pixels.select(&firsts);
        let mut bounds: Vec<u32> = firsts.iter().map(|&x| x as u32).collect();
        bounds.push(width as u32);
        let mut groups_of = vec![(u32::MAX, 0); columns];
        for g in 0..taps.len() {
            let (first, last) = taps.columns(g);
            let g = g as u32;
            for range in &mut groups_of[first..=last] {
                *range = (range.0.min(g), range.1.max(g + 1));
            }
        }
        Resampler {
            taps,
            bounds,
            groups_of,
        }
    }

    /// Sets the colour of the columns of `changes` (in column order) in `cur`, the colour
    /// of every column in the row, and redraws in `row`, one picture row, the groups that
    /// take from them.
    #[inline(never)]
    fn redraw(&self, changes: &[(u32, Packed)], cur: &mut [Packed], row: &mut [u8]) {
        match &self.taps {
            // One pixel a group: no bounds to look up.
            Taps::Two(two) if two.len() * 3 == row.len() => {
                self.redraw_with(changes, cur, |gs, cur| {
                    let pixels = row[3 * gs.start..3 * gs.end].chunks_exact_mut(3);
                    for (px, &t) in pixels.zip(&two[gs]) {
                        let [r, g, b] = Taps::two_colour(t, cur);
                        (px[0], px[1], px[2]) = (r, g, b);
                    }
                })
            }
            Taps::Two(two) => self.redraw_with(changes, cur, |gs, cur| {
                for g in gs {
                    self.fill(g, Taps::two_colour(two[g], cur), row);
                }
            }),
            taps => self.redraw_with(changes, cur, |gs, cur| {
                for g in gs {
                    self.fill(g, taps.colour(g, cur), row);
                }
            }),
        }
    }

    /// Sets the colours of `changes` in `cur` and calls `draw` on the runs of consecutive
    /// groups that take from their columns, each group once (the groups rise with the
    /// column), after the colours it takes from are set.
    #[inline(always)]
    fn redraw_with(
        &self,
        changes: &[(u32, Packed)],
        cur: &mut [Packed],
        mut draw: impl FnMut(Range<usize>, &[Packed]),
    ) {
        let mut groups = 0..0;
        for &(i, value) in changes {
            cur[i as usize] = value;
            let (lo, hi) = self.groups_of[i as usize];
            let (lo, hi) = (lo as usize, hi as usize);
            if lo >= hi {
                continue;
            }
            if lo > groups.end {
                // No later column feeds the groups so far.
                draw(groups, cur);
                groups = lo..hi;
            } else {
                groups.end = groups.end.max(hi);
            }
        }
        draw(groups, cur);
    }

    /// Fills the pixels of group `g` in `row` with `colour`.
    #[inline(always)]
    fn fill(&self, g: usize, colour: [u8; 3], row: &mut [u8]) {
        let (x0, x1) = (self.bounds[g] as usize, self.bounds[g + 1] as usize);
        for px in row[3 * x0..3 * x1].chunks_exact_mut(3) {
            px.copy_from_slice(&colour);
        }
    }
}

/// The most colour changes a band of output rows may post (`columns` a row at most): the
/// band's change lists stay in cache.
const BAND_CHANGES: usize = 1 << 16;

/// Draws a pile: large grains black, small grey, substrate brown, empty white. With
/// `rolling`, each column's rolling small grains are drawn (in their own colour, e.g. a
/// blue) stacked on top of the column's surface and its rolling large grains (another
/// colour, e.g. red) on top of those, so the stream and the kink where it stops are
/// visible. `canvas_rows`: if Some(n), the picture covers rows 0..n (taller content is
/// clipped at the top, shorter leaves white space), so that all frames of an animation
/// share one size; if None, it covers up to the tallest column (including rolling grains
/// when drawn).
///
/// Geometry: the logical picture is `columns * stretch` wide and `rows` tall; one factor
/// scales both axes so that the long side is at most `max_pixels` and at least
/// `min_pixels`. Each pixel is the area-weighted mean colour of the cells it overlaps.
///
/// Panics if `opts.stretch` is not a positive finite number.
pub fn render_pile(
    pile: &Pile,
    rolling: Option<&[[u32; 2]]>,
    canvas_rows: Option<u32>,
    opts: &PictureOptions,
) -> Image {
    render_pile_tuned(pile, rolling, canvas_rows, opts, Tuning::default())
}

/// Choices that change how [`render_pile`] works, not what it draws (tests vary them).
#[derive(Clone, Copy, Debug, Default)]
struct Tuning {
    /// Output rows a band (default: [`BAND_CHANGES`] over the columns).
    band: Option<usize>,
    /// Sum the channels of a mixed pixel apart even where they fit one [`Packed`].
    wide_sums: bool,
}

/// [`render_pile`], tuned.
fn render_pile_tuned(
    pile: &Pile,
    rolling: Option<&[[u32; 2]]>,
    canvas_rows: Option<u32>,
    opts: &PictureOptions,
    tuning: Tuning,
) -> Image {
    assert!(
        opts.stretch.is_finite() && opts.stretch > 0.0,
        "picture stretch must be positive, not {}",
        opts.stretch
    );
    let columns = pile.columns();
    let packet = |i: usize| rolling.and_then(|r| r.get(i).copied()).unwrap_or([0, 0]);
    let rows = match canvas_rows {
        Some(n) => u64::from(n),
        None => (0..columns)
            .map(|i| {
                let [small, large] = packet(i);
                u64::from(pile.heights()[i]) + u64::from(small) + u64::from(large)
            })
            .max()
            .unwrap_or(0),
    }
    .max(1);
    let (width, height) = match canvas_rows {
        Some(n) => canvas_size(columns, n, opts),
        None => picture_size(columns as f64 * opts.stretch, rows as f64, opts),
    };
    let (w, h) = (width as usize, height as usize);
    if columns == 0 {
        let rgb = vec![255; w * h * 3];
        return Image { width, height, rgb };
    }

    // The picture is made bottom up, a band of output rows at a time. Every column is
    // swept over the band first: a change list for each output row names the columns
    // whose mean colour differs from the row below (along a run, none does). Each picture
    // row is then the one below it, copied, with the pixels that take from a changed
    // column redrawn.
    let resampler = Resampler::new(columns, w);
    let vertical = Vertical::new(rows, h);
    let mut sweeps: Vec<_> = (0..columns)
        .map(|i| {
            let [small, large] = packet(i);
            let runs = pile
                .column_runs(i)
                .map(|(cell, len)| (cell as u8, len))
                .chain([(ROLLING_SMALL_CODE, small), (ROLLING_LARGE_CODE, large)]);
            ColumnSweep::new(runs)
        })
        .collect();
    let mut resume = vec![0; columns];
    let band = tuning.band.unwrap_or(BAND_CHANGES / columns).clamp(1, h);
    let mut changes: Vec<Vec<(u32, Packed)>> = vec![Vec::new(); band];
    let mut cur: Vec<Packed> = vec![0; columns];
    let stride = 3 * w;
    let mut rgb = vec![0u8; stride * h];
    for j0 in (0..h).step_by(band) {
        let j1 = (j0 + band).min(h);
        if vertical.packed_sums && !tuning.wide_sums {
            sweep_band::<_, true>(&mut sweeps, &mut resume, (j0, j1), &vertical, &mut changes);
        } else {
            sweep_band::<_, false>(&mut sweeps, &mut resume, (j0, j1), &vertical, &mut changes);
        }
        for (j, list) in (j0..j1).zip(&mut changes) {
            // Output row `j` from the bottom is picture row `y`; the first one changes in
            // every column, so that all of it is drawn.
            let y = h - 1 - j;
            if j > 0 {
                rgb.copy_within((y + 1) * stride..(y + 2) * stride, y * stride);
            }
            resampler.redraw(list, &mut cur, &mut rgb[y * stride..(y + 1) * stride]);
            list.clear();
        }
    }
    Image { width, height, rgb }
}

/// An `io::Error` of `kind` whose message names `path`.
fn path_error(path: &Path, kind: io::ErrorKind, what: impl std::fmt::Display) -> io::Error {
    io::Error::new(kind, format!("{}: {what}", path.display()))
}

fn with_path(path: &Path, e: io::Error) -> io::Error {
    path_error(path, e.kind(), e)
}

/// Checks that `image` holds `width * height` RGB pixels.
fn check_image(path: &Path, image: &Image) -> io::Result<()> {
    let expected = (image.width as usize)
        .checked_mul(image.height as usize)
        .and_then(|n| n.checked_mul(3));
    if image.width == 0 || image.height == 0 || expected != Some(image.rgb.len()) {
        return Err(path_error(
            path,
            io::ErrorKind::InvalidInput,
            format_args!(
                "image of {} x {} pixels has {} bytes of RGB",
                image.width,
                image.height,
                image.rgb.len()
            ),
        ));
    }
    Ok(())
}

/// Writes an RGB PNG (8-bit, fast compression) atomically enough: to `path` directly;
/// errors as io::Error with the path in the message.
pub fn write_png(path: &Path, image: &Image) -> io::Result<()> {
    check_image(path, image)?;
    let file = File::create(path).map_err(|e| with_path(path, e))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), image.width, image.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let png_error = |e: png::EncodingError| with_path(path, e.into());
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&image.rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    Ok(())
}

/// Levels of each channel in the palette's colour cube.
const CUBE_LEVELS: [u8; 5] = [0, 64, 128, 191, 255];
const CUBE_SIDE: usize = CUBE_LEVELS.len();
/// The pure colours, first in the palette so that they map exactly to themselves.
const PURE_COLOURS: [[u8; 3]; 6] = [
    EMPTY_COLOUR,
    SMALL_COLOUR,
    LARGE_COLOUR,
    SUBSTRATE_COLOUR,
    ROLLING_SMALL_COLOUR,
    ROLLING_LARGE_COLOUR,
];
/// Palette index of the first cube entry and of the first grey-ramp entry.
const CUBE_START: usize = PURE_COLOURS.len();
const RAMP_START: usize = CUBE_START + CUBE_SIDE * CUBE_SIDE * CUBE_SIDE;
/// Levels of the grey ramp: `k * 255 / (RAMP_LEN + 1)` for `k = 1..=RAMP_LEN`.
const RAMP_LEN: usize = 256 - RAMP_START;

/// The fixed palette of every GIF and an O(1) map from RGB to its nearest entry.
///
/// Layout: the six pure colours, a 5x5x5 colour cube, and a ramp of 125 greys between
/// black and white (grey-black-white mixes are the common mixed shades of a pile).
struct Palette {
    colours: [[u8; 3]; 256],
    /// Nearest grey entry of the palette to each grey level (pure entries win ties).
    grey: [u8; 256],
    /// Nearest cube level to each channel value.
    cube: [u8; 256],
}

impl Palette {
    fn new() -> Self {
        let mut colours = [[0u8; 3]; 256];
        colours[..CUBE_START].copy_from_slice(&PURE_COLOURS);
        for r in 0..CUBE_SIDE {
            for g in 0..CUBE_SIDE {
                for b in 0..CUBE_SIDE {
                    colours[CUBE_START + (r * CUBE_SIDE + g) * CUBE_SIDE + b] =
                        [CUBE_LEVELS[r], CUBE_LEVELS[g], CUBE_LEVELS[b]];
                }
            }
        }
        for k in 0..RAMP_LEN {
            let v = ((k + 1) as f64 * 255.0 / (RAMP_LEN + 1) as f64).round();
            colours[RAMP_START + k] = [v as u8; 3];
        }
        let nearest = |v: u8, candidates: &mut dyn Iterator<Item = (usize, u8)>| {
            let mut best = (u8::MAX, 0);
            for (index, level) in candidates {
                let d = v.abs_diff(level);
                if d < best.0 {
                    best = (d, index);
                }
            }
            best.1 as u8
        };
        let mut grey = [0u8; 256];
        let mut cube = [0u8; 256];
        for v in 0..=255u8 {
            grey[usize::from(v)] = nearest(
                v,
                &mut colours
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c[0] == c[1] && c[1] == c[2])
                    .map(|(i, c)| (i, c[0])),
            );
            cube[usize::from(v)] = nearest(v, &mut CUBE_LEVELS.iter().copied().enumerate());
        }
        Palette {
            colours,
            grey,
            cube,
        }
    }

    /// The palette as GIF wants it: `[r, g, b, r, g, b, ...]`.
    fn bytes(&self) -> Vec<u8> {
        self.colours.iter().flatten().copied().collect()
    }

    /// Index of the entry nearest to `c`: exact for the pure colours, the nearer of the
    /// nearest grey and the nearest cube entry otherwise.
    #[inline]
    fn index(&self, c: [u8; 3]) -> u8 {
        if c[0] == c[1] && c[1] == c[2] {
            return self.grey[usize::from(c[0])];
        }
        if let Some(k) = PURE_COLOURS.iter().position(|&p| p == c) {
            return k as u8;
        }
        let distance = |e: u8| {
            let p = self.colours[usize::from(e)];
            (0..3)
                .map(|k| {
                    let d = i32::from(c[k]) - i32::from(p[k]);
                    d * d
                })
                .sum::<i32>()
        };
        let [r, g, b] = c.map(|v| usize::from(self.cube[usize::from(v)]));
        let in_cube = (CUBE_START + (r * CUBE_SIDE + g) * CUBE_SIDE + b) as u8;
        let mean = (u32::from(c[0]) + u32::from(c[1]) + u32::from(c[2]) + 1) / 3;
        let in_ramp = self.grey[mean as usize];
        if distance(in_ramp) < distance(in_cube) {
            in_ramp
        } else {
            in_cube
        }
    }
}

/// An animated GIF written frame by frame as the run goes (frames must all be the same
/// size, the size of the first frame).
pub struct GifWriter {
    encoder: gif::Encoder<BufWriter<File>>,
    path: PathBuf,
    width: u16,
    height: u16,
    delay_centis: u16,
    palette: Palette,
    /// Palette indices of the frame being written.
    indices: Vec<u8>,
}

impl GifWriter {
    fn gif_error(&self, e: gif::EncodingError) -> io::Error {
        match e {
            gif::EncodingError::Io(e) => with_path(&self.path, e),
            e => path_error(&self.path, io::ErrorKind::InvalidData, e),
        }
    }

    /// Creates the file and writes the header: a `width x height` GIF whose frames show
    /// for `delay_centis` hundredths of a second each and which loops forever.
    pub fn create(path: &Path, width: u32, height: u32, delay_centis: u16) -> io::Result<Self> {
        let side = |v: u32| u16::try_from(v).ok().filter(|&v| v > 0);
        let (Some(w), Some(h)) = (side(width), side(height)) else {
            return Err(path_error(
                path,
                io::ErrorKind::InvalidInput,
                format_args!("a GIF is 1 to 65535 pixels a side, not {width} x {height}"),
            ));
        };
        let file = File::create(path).map_err(|e| with_path(path, e))?;
        let palette = Palette::new();
        let mut writer = GifWriter {
            encoder: match gif::Encoder::new(BufWriter::new(file), w, h, &palette.bytes()) {
                Ok(encoder) => encoder,
                Err(gif::EncodingError::Io(e)) => return Err(with_path(path, e)),
                Err(e) => return Err(path_error(path, io::ErrorKind::InvalidData, e)),
            },
            path: path.to_path_buf(),
            width: w,
            height: h,
            delay_centis,
            palette,
            indices: Vec::with_capacity(usize::from(w) * usize::from(h)),
        };
        if let Err(e) = writer.encoder.set_repeat(gif::Repeat::Infinite) {
            return Err(writer.gif_error(e));
        }
        Ok(writer)
    }

    /// Appends a frame; it must have the size the GIF was created with.
    pub fn add_frame(&mut self, image: &Image) -> io::Result<()> {
        check_image(&self.path, image)?;
        if (image.width, image.height) != (u32::from(self.width), u32::from(self.height)) {
            return Err(path_error(
                &self.path,
                io::ErrorKind::InvalidInput,
                format_args!(
                    "frame of {} x {} pixels in a GIF of {} x {}",
                    image.width, image.height, self.width, self.height
                ),
            ));
        }
        self.indices.clear();
        let mut last = ([0u8; 3], self.palette.index([0; 3]));
        for p in image.rgb.chunks_exact(3) {
            let c = [p[0], p[1], p[2]];
            if c != last.0 {
                last = (c, self.palette.index(c));
            }
            self.indices.push(last.1);
        }
        let frame = gif::Frame {
            width: self.width,
            height: self.height,
            delay: self.delay_centis,
            buffer: Cow::Borrowed(&self.indices),
            ..gif::Frame::default()
        };
        let written = self.encoder.write_frame(&frame);
        written.map_err(|e| self.gif_error(e))
    }

    /// Writes the trailer and flushes the file.
    pub fn finish(self) -> io::Result<()> {
        let path = self.path;
        let mut out = self.encoder.into_inner().map_err(|e| with_path(&path, e))?;
        out.flush().map_err(|e| with_path(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(image: &Image, x: u32, y: u32) -> [u8; 3] {
        let o = ((y * image.width + x) * 3) as usize;
        [image.rgb[o], image.rgb[o + 1], image.rgb[o + 2]]
    }

    /// No scaling at all: one pixel per cell.
    fn unscaled() -> PictureOptions {
        PictureOptions {
            stretch: 1.0,
            max_pixels: 10_000,
            min_pixels: 1,
        }
    }

    fn temp_path(name: &str) -> PathBuf {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!(
            "strata-render-test-{}-{n}-{name}",
            std::process::id()
        ))
    }

    #[test]
    fn tiny_pile_has_exact_colours() {
        // Column 0: substrate, 2 small, 1 large; column 1: substrate, 1 small; column 2: bare.
        let mut pile = Pile::new(3, 1);
        pile.push(0, Cell::Small, 2);
        pile.push(0, Cell::Large, 1);
        pile.push(1, Cell::Small, 1);
        let image = render_pile(&pile, None, None, &unscaled());
        assert_eq!((image.width, image.height), (3, 4));
        assert_eq!(image.rgb.len(), 3 * 4 * 3);
        // Row 0 is the top (height 3).
        let expect = [
            [LARGE_COLOUR, EMPTY_COLOUR, EMPTY_COLOUR],
            [SMALL_COLOUR, EMPTY_COLOUR, EMPTY_COLOUR],
            [SMALL_COLOUR, SMALL_COLOUR, EMPTY_COLOUR],
            [SUBSTRATE_COLOUR, SUBSTRATE_COLOUR, SUBSTRATE_COLOUR],
        ];
        for (y, row) in expect.iter().enumerate() {
            for (x, &c) in row.iter().enumerate() {
                assert_eq!(pixel(&image, x as u32, y as u32), c, "pixel ({x}, {y})");
            }
        }

        // A fixed canvas: taller leaves white on top, shorter clips the top.
        let tall = render_pile(&pile, None, Some(6), &unscaled());
        assert_eq!((tall.width, tall.height), (3, 6));
        assert_eq!(pixel(&tall, 0, 0), EMPTY_COLOUR);
        assert_eq!(pixel(&tall, 0, 1), EMPTY_COLOUR);
        assert_eq!(pixel(&tall, 0, 2), LARGE_COLOUR);
        assert_eq!(pixel(&tall, 2, 5), SUBSTRATE_COLOUR);
        let short = render_pile(&pile, None, Some(2), &unscaled());
        assert_eq!((short.width, short.height), (3, 2));
        assert_eq!(pixel(&short, 0, 0), SMALL_COLOUR);
        assert_eq!(pixel(&short, 0, 1), SUBSTRATE_COLOUR);
    }

    #[test]
    fn upscaled_cells_stay_crisp() {
        let mut pile = Pile::new(4, 1);
        pile.push(0, Cell::Large, 3);
        pile.push(1, Cell::Small, 2);
        // Logical 8 x 4 (stretch 2), scaled up to a long side of 40: 5 pixels per row.
        let opts = PictureOptions {
            stretch: 2.0,
            max_pixels: 1000,
            min_pixels: 40,
        };
        let image = render_pile(&pile, None, None, &opts);
        assert_eq!((image.width, image.height), (40, 20));
        // Cell centres: column i at x = 10 i + 5, height z at y = 5 (3 - z) + 2.
        let at = |i: u32, z: u32| pixel(&image, 10 * i + 5, 5 * (3 - z) + 2);
        assert_eq!(at(0, 0), SUBSTRATE_COLOUR);
        assert_eq!(at(0, 3), LARGE_COLOUR);
        assert_eq!(at(1, 2), SMALL_COLOUR);
        assert_eq!(at(1, 3), EMPTY_COLOUR);
        assert_eq!(at(3, 1), EMPTY_COLOUR);
        // Every pixel is a pure colour: cell edges fall on pixel edges.
        for p in image.rgb.chunks_exact(3) {
            let c = [p[0], p[1], p[2]];
            assert!(PURE_COLOURS.contains(&c), "mixed pixel {c:?}");
        }
    }

    #[test]
    fn downsampling_mixes_layers() {
        // Alternating single layers of large and small grains, 64 rows, 8 columns.
        let mut pile = Pile::new(8, 0);
        for i in 0..8 {
            for _ in 0..32 {
                pile.push(i, Cell::Large, 1);
                pile.push(i, Cell::Small, 1);
            }
        }
        let opts = PictureOptions {
            stretch: 1.0,
            max_pixels: 16,
            min_pixels: 1,
        };
        let image = render_pile(&pile, None, None, &opts);
        assert_eq!((image.width, image.height), (2, 16));
        let mixed = ((f32::from(LARGE_COLOUR[0]) + f32::from(SMALL_COLOUR[0])) / 2.0).round() as u8;
        for p in image.rgb.chunks_exact(3) {
            assert_eq!(p, [mixed; 3]);
        }

        // Alternating columns, 62 a pixel (the rounding of many weights must not add up).
        let mut pile = Pile::new(16 * 62, 0);
        for i in 0..16 * 62 {
            pile.push(i, [Cell::Large, Cell::Small][i % 2], 10);
        }
        let image = render_pile(&pile, None, None, &opts);
        assert_eq!((image.width, image.height), (16, 1));
        for p in image.rgb.chunks_exact(3) {
            assert_eq!(p, [mixed; 3]);
        }
    }

    #[test]
    fn rolling_grains_sit_on_the_surface() {
        let mut pile = Pile::new(3, 1);
        pile.push(0, Cell::Small, 2);
        let rolling = [[0, 0], [2, 1], [0, 0]];
        let image = render_pile(&pile, Some(&rolling), None, &unscaled());
        // Column 0 is 3 tall, column 1 holds 1 + 2 + 1 = 4.
        assert_eq!((image.width, image.height), (3, 4));
        assert_eq!(pixel(&image, 1, 3), SUBSTRATE_COLOUR);
        assert_eq!(pixel(&image, 1, 2), ROLLING_SMALL_COLOUR);
        assert_eq!(pixel(&image, 1, 1), ROLLING_SMALL_COLOUR);
        assert_eq!(pixel(&image, 1, 0), ROLLING_LARGE_COLOUR);
        assert_eq!(pixel(&image, 0, 0), EMPTY_COLOUR);
        assert_eq!(pixel(&image, 0, 1), SMALL_COLOUR);
        assert_eq!(pixel(&image, 2, 2), EMPTY_COLOUR);
        // Without `rolling` the picture is the static pile only.
        let bare = render_pile(&pile, None, None, &unscaled());
        assert_eq!(bare.height, 3);
        assert!(!bare
            .rgb
            .chunks_exact(3)
            .any(|p| p == ROLLING_SMALL_COLOUR || p == ROLLING_LARGE_COLOUR));
    }

    #[test]
    fn picture_sizes() {
        let opts = PictureOptions {
            stretch: 8.0,
            max_pixels: 2000,
            min_pixels: 400,
        };
        // 2000 columns x 9000 rows: 16000 x 9000 logical, scaled by 1/8.
        assert_eq!(picture_size(16000.0, 9000.0, &opts), (2000, 1125));
        // 50 columns x 30 rows: 400 x 30 logical, already at the minimum.
        assert_eq!(picture_size(400.0, 30.0, &opts), (400, 30));
        // 10 columns x 5 rows: 80 x 5, scaled up by 5.
        assert_eq!(picture_size(80.0, 5.0, &opts), (400, 25));
        // Very flat: the short side is at least one pixel.
        assert_eq!(picture_size(16000.0, 1.0, &opts), (2000, 1));
    }

    /// The box filter computed directly, cell by cell, in `f64`.
    fn reference(pile: &Pile, rolling: &[[u32; 2]], rows: u32, width: u32, height: u32) -> Image {
        let columns = pile.columns();
        let colour = |i: usize, z: u32| {
            let h = pile.heights()[i];
            let [small, large] = rolling[i];
            if z < h {
                cell_colour(pile.cell(i, z))
            } else if z < h + small {
                ROLLING_SMALL_COLOUR
            } else if z < h + small + large {
                ROLLING_LARGE_COLOUR
            } else {
                EMPTY_COLOUR
            }
        };
        let (sx, sy) = (
            columns as f64 / f64::from(width),
            f64::from(rows) / f64::from(height),
        );
        let overlap = |a0: f64, a1: f64, b0: f64, b1: f64| (a1.min(b1) - a0.max(b0)).max(0.0);
        let mut rgb = Vec::new();
        for y in 0..height {
            for x in 0..width {
                let (x0, x1) = (f64::from(x) * sx, f64::from(x + 1) * sx);
                let (t0, t1) = (f64::from(y) * sy, f64::from(y + 1) * sy);
                let mut acc = [0.0f64; 3];
                for i in 0..columns {
                    for t in 0..rows {
                        let a = overlap(x0, x1, i as f64, i as f64 + 1.0)
                            * overlap(t0, t1, f64::from(t), f64::from(t) + 1.0);
                        if a > 0.0 {
                            let c = colour(i, rows - 1 - t);
                            for k in 0..3 {
                                acc[k] += a * f64::from(c[k]);
                            }
                        }
                    }
                }
                rgb.extend(acc.map(|v| (v / (sx * sy)).round() as u8));
            }
        }
        Image { width, height, rgb }
    }

    #[test]
    fn matches_a_direct_box_filter() {
        let mut seed = 7u64;
        let mut random = |n: u32| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % u64::from(n)) as u32
        };
        // Cases with several columns a pixel, with several pixels a row.
        let (mut narrow, mut tall) = (0, 0);
        for case in 0..40 {
            let columns = 1 + random(12) as usize;
            let mut pile = Pile::new(columns, random(3));
            let mut rolling = vec![[0; 2]; columns];
            for (i, packet) in rolling.iter_mut().enumerate() {
                for _ in 0..random(6) {
                    let cell = [Cell::Small, Cell::Large][random(2) as usize];
                    pile.push(i, cell, 1 + random(4));
                }
                *packet = [random(3), random(3)];
            }
            let opts = PictureOptions {
                stretch: [0.3, 1.0, 2.5, 8.0][case % 4],
                max_pixels: 8 + random(40),
                min_pixels: 1 + random(30),
            };
            let canvas = [None, Some(5 + random(20))][case / 4 % 2];
            let image = render_pile(&pile, Some(&rolling), canvas, &opts);
            let rows = canvas.unwrap_or_else(|| {
                (0..columns)
                    .map(|i| pile.heights()[i] + rolling[i][0] + rolling[i][1])
                    .max()
                    .unwrap()
                    .max(1)
            });
            narrow += usize::from((image.width as usize) < columns);
            tall += usize::from(image.height > rows);
            let expect = reference(&pile, &rolling, rows, image.width, image.height);
            for (k, (a, b)) in image.rgb.iter().zip(&expect.rgb).enumerate() {
                assert!(
                    a.abs_diff(*b) <= 1,
                    "case {case}: byte {k} is {a}, directly {b} ({} x {})",
                    image.width,
                    image.height
                );
            }
        }
        assert!(narrow > 0 && tall > 0, "{narrow} narrow, {tall} tall cases");
    }

    /// A pile of `columns` columns of random layers (1 to `layer` grains) up to about
    /// `height` rows, and a random rolling packet on each column.
    fn random_pile(
        seed: &mut u64,
        columns: usize,
        height: u32,
        layer: u32,
    ) -> (Pile, Vec<[u32; 2]>) {
        let mut random = |n: u32| {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*seed >> 33) % u64::from(n)) as u32
        };
        let mut pile = Pile::new(columns, random(3));
        let mut rolling = vec![[0; 2]; columns];
        for (i, packet) in rolling.iter_mut().enumerate() {
            let top = random(height + 1);
            while pile.heights()[i] < top {
                let cell = [Cell::Small, Cell::Large][random(2) as usize];
                pile.push(i, cell, 1 + random(layer));
            }
            *packet = [random(4), random(4)];
        }
        (pile, rolling)
    }

    #[test]
    fn bands_and_sums_do_not_change_the_picture() {
        let mut seed = 11u64;
        for case in 0..24 {
            let columns = [1, 3, 17, 40][case % 4];
            let (pile, rolling) = random_pile(&mut seed, columns, 300, [1, 6, 40][case % 3]);
            let opts = PictureOptions {
                stretch: [0.5, 1.0, 3.0, 8.0][case / 4 % 4],
                max_pixels: [30, 90, 400][case % 3],
                min_pixels: [1, 200][case / 12],
            };
            let canvas = [None, Some(120), Some(700)][case % 3];
            let rolling = [None, Some(rolling.as_slice())][case / 3 % 2];
            let image = render_pile(&pile, rolling, canvas, &opts);
            for band in [1, 2, 3, 7] {
                for wide_sums in [false, true] {
                    let tuning = Tuning {
                        band: Some(band),
                        wide_sums,
                    };
                    let other = render_pile_tuned(&pile, rolling, canvas, &opts, tuning);
                    assert!(other == image, "case {case}, band {band}, wide {wide_sums}");
                }
            }
        }
    }

    #[test]
    fn tall_canvas_sums_channel_by_channel() {
        // 9001 canvas rows over 40 output rows: an output row spans 9001 units of 1/40 row,
        // too many for the packed sums.
        assert!(!Vertical::new(9001, 40).packed_sums);
        assert!(Vertical::new(9000, 40).packed_sums);
        let mut seed = 5u64;
        let (pile, rolling) = random_pile(&mut seed, 3, 9001, 60);
        for stretch in [8.0, 300.0] {
            let opts = PictureOptions {
                stretch,
                max_pixels: 40,
                min_pixels: 1,
            };
            let image = render_pile(&pile, Some(&rolling), Some(9001), &opts);
            assert_eq!(image.height, 40);
            let expect = reference(&pile, &rolling, 9001, image.width, image.height);
            for (k, (a, b)) in image.rgb.iter().zip(&expect.rgb).enumerate() {
                assert!(a.abs_diff(*b) <= 1, "byte {k} is {a}, directly {b}");
            }
        }
    }

    #[test]
    fn palette_is_exact_for_pure_colours() {
        let palette = Palette::new();
        let bytes = palette.bytes();
        assert_eq!(bytes.len(), 768);
        for c in PURE_COLOURS {
            let k = usize::from(palette.index(c));
            assert_eq!(palette.colours[k], c);
        }
        // Greys land within a level or two; other colours on a near cube entry.
        for v in 0..=255u8 {
            let g = palette.colours[usize::from(palette.index([v; 3]))];
            assert_eq!(g[0], g[1]);
            assert!(g[0].abs_diff(v) <= 1, "grey {v} -> {g:?}");
        }
        let c = palette.colours[usize::from(palette.index([200, 100, 10]))];
        assert_eq!(c, [191, 128, 0]);
    }

    #[test]
    fn gif_with_three_frames() {
        let path = temp_path("three.gif");
        let mut pile = Pile::new(20, 1);
        let opts = unscaled();
        let mut gif = GifWriter::create(&path, 20, 10, 5).unwrap();
        for step in 0..3 {
            pile.push(step, Cell::Large, 3);
            let rolling = vec![[1, 1]; 20];
            let image = render_pile(&pile, Some(&rolling), Some(10), &opts);
            gif.add_frame(&image).unwrap();
        }
        let wrong = render_pile(&pile, None, Some(11), &opts);
        assert_eq!(
            gif.add_frame(&wrong).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
        gif.finish().unwrap();

        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"GIF89a"));
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(bytes.as_slice()).unwrap();
        assert_eq!((decoder.width(), decoder.height()), (20, 10));
        let mut frames = 0;
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            assert_eq!(frame.delay, 5);
            let last = &frame.buffer[frame.buffer.len() - 4..];
            assert_eq!(last[..3], SUBSTRATE_COLOUR);
            frames += 1;
        }
        assert_eq!(frames, 3);
        std::fs::remove_file(&path).unwrap();

        let too_wide = GifWriter::create(&temp_path("wide.gif"), 70_000, 10, 5);
        assert_eq!(too_wide.err().unwrap().kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn png_decodes_back() {
        let path = temp_path("pile.png");
        let mut pile = Pile::new(30, 2);
        pile.push(3, Cell::Small, 7);
        let image = render_pile(&pile, None, None, &unscaled());
        write_png(&path, &image).unwrap();
        let decoder = png::Decoder::new(File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (image.width, image.height));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], image.rgb.as_slice());
        std::fs::remove_file(&path).unwrap();

        let missing = temp_path("no-such-dir").join("pile.png");
        let err = write_png(&missing, &image).unwrap_err();
        assert!(err.to_string().contains("no-such-dir"), "{err}");
    }
}
