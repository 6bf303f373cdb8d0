//! The resampling of a lattice picture, in packed fixed-point colours: the vertical
//! geometry of the box filter ([`Vertical`]: exact integer areas, so a column's mean colour
//! over an output row is exact until one rounding) and the horizontal resampling of the
//! column profiles with fractional weights ([`Resampler`]), which redraws only the pixels
//! that take from a column whose colour changed. `pile` drives both.

use std::ops::Range;

/// A colour as three 21-bit fields of a `u64` (red lowest), each holding the 8-bit value
/// in fixed point with [`FRACTION_BITS`] fraction bits. Weighted sums of such colours with
/// weights summing to `1 << WEIGHT_BITS` stay within the fields, so the three channels are
/// resampled by one multiply-add (SWAR).
pub(super) type Packed = u64;

/// Fraction bits of a [`Packed`] channel.
pub(super) const FRACTION_BITS: u32 = 4;
/// Bits of the horizontal weights of [`Taps::Two`]: the two weights of a pixel sum to
/// `1 << WEIGHT_BITS`.
const WEIGHT_BITS: u32 = 9;
/// Width of a [`Packed`] field; a channel times a weight sum fits in it.
pub(super) const FIELD_BITS: u32 = 21;
const _: () = assert!(8 + FRACTION_BITS + WEIGHT_BITS <= FIELD_BITS);

/// Packs three channels, each already in fixed point.
pub(super) const fn pack(c: [u64; 3]) -> Packed {
    c[0] | c[1] << FIELD_BITS | c[2] << (2 * FIELD_BITS)
}

/// Fraction bits of the reciprocal of the output row height in the vertical means:
/// `(sum * reciprocal) >> RECIPROCAL_BITS` with `sum` at most `255` output rows' worth, so
/// the product stays below 2^53.
const RECIPROCAL_BITS: u32 = 40;

/// Vertical geometry. Heights are measured up from the bottom of the canvas, in units of
/// `g / height` of a row, `g` the greatest common divisor of the picture height and the
/// canvas rows: a row spans `unit = height / g` units and an output row `pixel = rows /
/// g`. Every overlap is an integer (a multiple of `g` in units of `1 / height`), and the
/// sums of overlap times colour are exact (in `u64`) until the one multiplication by
/// `reciprocal` per channel of a mixed pixel.
pub(super) struct Vertical {
    /// The number of output rows.
    pub(super) height: u64,
    pub(super) unit: u64,
    pub(super) pixel: u64,
    /// `g * round(2^(FRACTION_BITS + RECIPROCAL_BITS) / rows)`, so that the mean of a sum
    /// `s` in these units is `(s * reciprocal + half) >> RECIPROCAL_BITS`: exactly the
    /// mean of the sum `g * s` in units of `1 / height` with the reciprocal of `rows`.
    reciprocal: u64,
    half: u64,
    /// Whether the three channels of a sum over an output row fit the fields of one
    /// [`Packed`] (`255 * pixel < 2^FIELD_BITS`).
    pub(super) packed_sums: bool,
}

impl Vertical {
    /// The geometry of `height` output rows over `rows` canvas rows.
    pub(super) fn new(rows: u64, height: usize) -> Self {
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
    pub(super) fn mean(&self, sums: [u64; 3]) -> Packed {
        // The mean rounds to at most 255 << FRACTION_BITS: it stays in its field.
        pack(sums.map(|s| (s * self.reciprocal + self.half) >> RECIPROCAL_BITS))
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

    /// The colour of largest weight among the taps of pixel (or group) `x`, `cur` holding
    /// the pure colour of every column in the output row; ties go to the leftmost.
    #[inline]
    fn dominant(&self, x: usize, cur: &[Packed]) -> [u8; 3] {
        match self {
            Taps::Two(two) => {
                let (i, j, a, b) = two[x];
                unpack(cur[if a >= b { i } else { j } as usize])
            }
            Taps::Many { start, taps } => {
                // The distinct colours of the taps (at most one per colour code) and their
                // weights.
                let mut weights = [(0 as Packed, 0u64); 32];
                let (mut n, mut best) = (0, 0);
                for &(i, w) in &taps[start[x]..start[x + 1]] {
                    let p = cur[i as usize];
                    let k = weights[..n]
                        .iter()
                        .position(|e| e.0 == p)
                        .unwrap_or_else(|| {
                            weights[n] = (p, 0);
                            n += 1;
                            n - 1
                        });
                    weights[k].1 += u64::from(w);
                    if weights[k].1 > weights[best].1 {
                        best = k;
                    }
                }
                unpack(weights[best].0)
            }
        }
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

/// The colour of a [`Packed`] pure colour (its fraction bits 0).
#[inline(always)]
fn unpack(p: Packed) -> [u8; 3] {
    [0, 1, 2].map(|c| (p >> (c * FIELD_BITS + FRACTION_BITS)) as u8)
}

/// The horizontal resampling in groups of consecutive pixels that have the same taps
/// (one group a pixel when downsampling; the pixels inside one column when upscaling).
pub(super) struct Resampler {
    /// The taps of each group.
    taps: Taps,
    /// Group `g` covers pixels `bounds[g]..bounds[g + 1]`.
    bounds: Vec<u32>,
    /// The groups that take from column `i`: `groups_of[i].0..groups_of[i].1`; they rise
    /// with `i`.
    groups_of: Vec<(u32, u32)>,
    /// Take the colour of largest weight ([`super::Reduction::Dominant`]), not the mean.
    dominant: bool,
}

impl Resampler {
    /// The groups of `width` output pixels over `columns` columns, each the mean of its
    /// columns or, `dominant`, the colour of largest weight among them.
    pub(super) fn new(columns: usize, width: usize, dominant: bool) -> Self {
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
            dominant,
        }
    }

    /// Sets the colour of the columns of `changes` (in column order) in `cur`, the colour
    /// of every column in the row, and redraws in `row`, one picture row, the groups that
    /// take from them.
    #[inline(never)]
    pub(super) fn redraw(&self, changes: &[(u32, Packed)], cur: &mut [Packed], row: &mut [u8]) {
        match &self.taps {
            taps if self.dominant => self.redraw_with(changes, cur, |gs, cur| {
                for g in gs {
                    self.fill(g, taps.dominant(g, cur), row);
                }
            }),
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
