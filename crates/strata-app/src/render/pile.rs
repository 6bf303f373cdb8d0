//! Pictures of a lattice pile, stills and animation frames: [`render_pile`].
//!
//! [`render_pile`] works from the pile's runs, not from a raster: each column's runs are
//! swept once, bottom up, against the output rows they overlap (a box filter with exact
//! integer areas), and the column profiles are then resampled horizontally with
//! fractional weights. The sweep only reports the output rows where a column's mean
//! colour changes (a run that covers many rows is one step), and each picture row is the
//! row below it, copied, with only the pixels that take from a changed column redrawn. A
//! pile of millions of cells therefore costs about one pass over its runs, plus a copy of
//! the picture, plus a few operations per pixel that differs from the one below it.

use strata_core::lattice::Pile;

use super::resample::{pack, Packed, Resampler, Vertical, FIELD_BITS, FRACTION_BITS};
use super::{
    canvas_size, lattice_colours, picture_size, Image, PictureOptions, Reduction, EMPTY_COLOUR,
};

/// The runs of a column from height `r0` up: those below dropped, the one across cut.
fn above(runs: impl Iterator<Item = (u8, u32)>, r0: u64) -> impl Iterator<Item = (u8, u32)> {
    let mut top = 0u64;
    runs.filter_map(move |(code, n)| {
        let bottom = top;
        top += u64::from(n);
        (top > r0).then(|| (code, (top - bottom.max(r0)) as u32))
    })
}

/// Colour codes of the vertical sweep: the cell codes of a pile of `K` species
/// ([`Cell::code`]), then the rolling grains of each species, `K + 2 + a`; under 32.
const CODES: usize = 32;

/// The colours of a picture by colour code ([`lattice_colours`], padded with white to
/// [`CODES`] entries, so that `code & 31` indexes them), plain and as [`Packed`] fields.
struct CodeColours {
    colours: [[u8; 3]; CODES],
    /// Packed in fixed point.
    packed: [Packed; CODES],
    /// Packed but not in fixed point: while `255 * pixel < 2^FIELD_BITS`, `overlap *
    /// raw[code]` sums the three channels of the runs over an output row at once.
    raw: [Packed; CODES],
}

impl CodeColours {
    fn new(species: usize) -> Self {
        let mut colours = [EMPTY_COLOUR; CODES];
        for (c, colour) in colours.iter_mut().zip(lattice_colours(species)) {
            *c = colour;
        }
        let packed = |shift: u32| colours.map(|c| pack(c.map(|v| u64::from(v) << shift)));
        CodeColours {
            colours,
            packed: packed(FRACTION_BITS),
            raw: packed(0),
        }
    }
}

/// A value no [`Packed`] colour takes (bit 63 lies above the three fields): "no colour
/// given out yet".
const NO_COLOUR: Packed = u64::MAX;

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
            code: 0,
            end: 0,
            last: NO_COLOUR,
        }
    }

    /// Output rows `j..j1` of column `i`, in the band of output rows `j0..j1`: each row
    /// where the column's colour differs from the row below is posted to `changes[row -
    /// j0]` as `(i, colour)`. Returns the next row where the colour may change (at least
    /// `j1`): the rows up to it have the colour of the last row swept. A run that covers
    /// many output rows costs one step, not one per row. `DOMINANT`: the colour of the code
    /// covering most of the row ([`Reduction::Dominant`]), else the mean; `PACKED`: sum the
    /// channels of the mean packed ([`Vertical::packed_sums`]).
    #[inline(always)]
    fn sweep<const DOMINANT: bool, const PACKED: bool>(
        &mut self,
        i: u32,
        mut j: usize,
        (j0, j1): (usize, usize),
        v: &Vertical,
        palette: &CodeColours,
        changes: &mut [Vec<(u32, Packed)>],
    ) -> usize {
        let (mut code, mut end, mut last) = (self.code, self.end, self.last);
        let runs = &mut self.runs;
        // Moves on to the next run, which starts at `pos`.
        let mut next_run = |pos: u64| match runs.next() {
            Some((code, len)) => (code, pos + u64::from(len) * v.unit),
            None => (0, u64::MAX),
        };
        while j < j1 {
            let bottom = j as u64 * v.pixel;
            let top = bottom + v.pixel;
            let (value, next) = if end >= top {
                // One run covers this output row and all those below the one its top is
                // in.
                let next = (end / v.pixel).min(v.height) as usize;
                (palette.packed[usize::from(code & 31)], next)
            } else {
                let mut pos = bottom;
                let value = if DOMINANT {
                    // The code covering most of the row; codes recur where layers are
                    // thinner than it.
                    let mut cover = [0u64; CODES];
                    let mut best = (0, code);
                    let mut add = |overlap: u64, code: u8| {
                        let c = &mut cover[usize::from(code & 31)];
                        *c += overlap;
                        if *c > best.0 {
                            best = (*c, code);
                        }
                    };
                    while end < top {
                        add(end - pos, code);
                        pos = end;
                        (code, end) = next_run(pos);
                    }
                    add(top - pos, code);
                    palette.packed[usize::from(best.1 & 31)]
                } else if PACKED {
                    let mut sum: Packed = 0;
                    while end < top {
                        sum += (end - pos) * palette.raw[usize::from(code & 31)];
                        pos = end;
                        (code, end) = next_run(pos);
                    }
                    sum += (top - pos) * palette.raw[usize::from(code & 31)];
                    const MASK: u64 = (1 << FIELD_BITS) - 1;
                    v.mean([0, 1, 2].map(|c| sum >> (c * FIELD_BITS) & MASK))
                } else {
                    let mut sums = [0u64; 3];
                    let add = |sums: &mut [u64; 3], overlap: u64, code: u8| {
                        let c = palette.colours[usize::from(code & 31)];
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
fn sweep_band<I: Iterator<Item = (u8, u32)>, const DOMINANT: bool, const PACKED: bool>(
    sweeps: &mut [ColumnSweep<I>],
    resume: &mut [usize],
    band: (usize, usize),
    v: &Vertical,
    palette: &CodeColours,
    changes: &mut [Vec<(u32, Packed)>],
) {
    for (i, (sweep, resume)) in sweeps.iter_mut().zip(resume).enumerate() {
        if *resume < band.1 {
            *resume = sweep.sweep::<DOMINANT, PACKED>(i as u32, *resume, band, v, palette, changes);
        }
    }
}

/// The most colour changes a band of output rows may post (`columns` a row at most): the
/// band's change lists stay in cache.
const BAND_CHANGES: usize = 1 << 16;

/// Draws a pile in the colours of [`lattice_colours`]: for two species large grains black,
/// small grey, substrate brown, empty white. With `rolling` (the rolling packets, `K`
/// counts per column), each column's rolling grains are drawn stacked on top of the
/// column's surface, the smallest species first (for two species small ones blue, large
/// ones red), so the stream and the kink where it stops are visible. `canvas_rows`: if Some(n), the picture covers rows 0..n (taller content is
/// clipped at the top, shorter leaves white space), so that all frames of an animation
/// share one size; if None, it covers up to the tallest column (including rolling grains
/// when drawn).
///
/// Geometry: the logical picture is `columns * stretch` wide and `rows` tall; one factor
/// scales both axes so that the long side is at most `max_pixels` and at least
/// `min_pixels`. Each pixel is the area-weighted mean colour of the cells it overlaps, or
/// the colour covering most of it ([`Reduction`]).
///
/// Panics if `opts.stretch` is not a positive finite number.
pub fn render_pile(
    pile: &Pile,
    rolling: Option<&[u32]>,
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
    rolling: Option<&[u32]>,
    canvas_rows: Option<u32>,
    opts: &PictureOptions,
    tuning: Tuning,
) -> Image {
    assert!(
        opts.stretch.is_finite() && opts.stretch > 0.0,
        "picture stretch must be positive, not {}",
        opts.stretch
    );
    let k = pile.species();
    // The columns drawn, and the rows from `r0` up.
    let (c0, c1) = opts.window.map_or((0, pile.columns()), |w| w.columns);
    let columns = c1 - c0;
    let palette = CodeColours::new(k);
    let empty = vec![0; k];
    let packet = |i: usize| {
        rolling
            .and_then(|r| r.get(i * k..(i + 1) * k))
            .unwrap_or(&empty)
    };
    let window_rows = opts.window.and_then(|w| w.rows);
    let r0 = window_rows.map_or(0, |r| r.0);
    let rows = match (window_rows, canvas_rows) {
        (Some((r0, r1)), _) => r1 - r0,
        (None, Some(n)) => u64::from(n),
        (None, None) => (c0..c1)
            .map(|i| {
                let rolling: u64 = packet(i).iter().map(|&n| u64::from(n)).sum();
                u64::from(pile.heights()[i]) + rolling
            })
            .max()
            .unwrap_or(0),
    }
    .max(1);
    let (width, height) = match (window_rows, canvas_rows) {
        (None, Some(n)) => canvas_size(columns, n, opts),
        _ => picture_size(columns as f64 * opts.stretch, rows as f64, opts),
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
    let resampler = Resampler::new(columns, w, opts.reduction == Reduction::Dominant);
    let vertical = Vertical::new(rows, h);
    let mut sweeps: Vec<_> = (c0..c1)
        .map(|i| {
            let runs = pile
                .column_runs(i)
                .map(move |(cell, len)| (cell.code(k), len))
                .chain(
                    packet(i)
                        .iter()
                        .enumerate()
                        .map(move |(a, &n)| ((k + 2 + a) as u8, n)),
                );
            ColumnSweep::new(above(runs, r0))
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
        let band = (j0, j1);
        let sweep = if opts.reduction == Reduction::Dominant {
            sweep_band::<_, true, false>
        } else if vertical.packed_sums && !tuning.wide_sums {
            sweep_band::<_, false, true>
        } else {
            sweep_band::<_, false, false>
        };
        sweep(
            &mut sweeps,
            &mut resume,
            band,
            &vertical,
            &palette,
            &mut changes,
        );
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

#[cfg(test)]
mod tests {
    use strata_core::lattice::Cell;

    use super::super::tests::cell_colour;
    use super::super::tests::{flat, options, pixel, unscaled};
    use super::super::{
        LARGE_COLOUR, ROLLING_LARGE_COLOUR, ROLLING_SMALL_COLOUR, SMALL_COLOUR, SUBSTRATE_COLOUR,
    };
    use super::*;

    #[test]
    fn tiny_pile_has_exact_colours() {
        // Column 0: substrate, 2 small, 1 large; column 1: substrate, 1 small; column 2: bare.
        let mut pile = Pile::new(3, 1, 2);
        pile.push(0, Cell::SMALL, 2);
        pile.push(0, Cell::LARGE, 1);
        pile.push(1, Cell::SMALL, 1);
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
    fn a_window_draws_its_cells_only() {
        // Column 0: substrate, 2 small, 1 large; column 1: substrate, 1 small; column 2: bare.
        let mut pile = Pile::new(3, 1, 2);
        pile.push(0, Cell::SMALL, 2);
        pile.push(0, Cell::LARGE, 1);
        pile.push(1, Cell::SMALL, 1);
        let window = |columns, rows| PictureOptions {
            window: Some(super::super::CellWindow { columns, rows }),
            ..unscaled()
        };
        // Columns 0 and 1, rows 2 to 4: above the pile is white.
        let image = render_pile(&pile, None, None, &window((0, 2), Some((2, 5))));
        assert_eq!((image.width, image.height), (2, 3));
        let expect = [
            [EMPTY_COLOUR, EMPTY_COLOUR],
            [LARGE_COLOUR, EMPTY_COLOUR],
            [SMALL_COLOUR, EMPTY_COLOUR],
        ];
        for (y, row) in expect.iter().enumerate() {
            for (x, &c) in row.iter().enumerate() {
                assert_eq!(pixel(&image, x as u32, y as u32), c, "pixel ({x}, {y})");
            }
        }
        // Columns 1 and 2 to their top.
        let image = render_pile(&pile, None, None, &window((1, 3), None));
        assert_eq!((image.width, image.height), (2, 2));
        assert_eq!(pixel(&image, 0, 0), SMALL_COLOUR);
        assert_eq!(pixel(&image, 1, 1), SUBSTRATE_COLOUR);
    }

    #[test]
    fn upscaled_cells_stay_crisp() {
        let mut pile = Pile::new(4, 1, 2);
        pile.push(0, Cell::LARGE, 3);
        pile.push(1, Cell::SMALL, 2);
        // Logical 8 x 4 (stretch 2), scaled up to a long side of 40: 5 pixels per row.
        let opts = options(2.0, 1000, 40);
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
            assert!(lattice_colours(2).contains(&c), "mixed pixel {c:?}");
        }
    }

    #[test]
    fn downsampling_mixes_layers() {
        // Alternating single layers of large and small grains, 64 rows, 8 columns.
        let mut pile = Pile::new(8, 0, 2);
        for i in 0..8 {
            for _ in 0..32 {
                pile.push(i, Cell::LARGE, 1);
                pile.push(i, Cell::SMALL, 1);
            }
        }
        let opts = options(1.0, 16, 1);
        let image = render_pile(&pile, None, None, &opts);
        assert_eq!((image.width, image.height), (2, 16));
        let mixed = ((f32::from(LARGE_COLOUR[0]) + f32::from(SMALL_COLOUR[0])) / 2.0).round() as u8;
        for p in image.rgb.chunks_exact(3) {
            assert_eq!(p, [mixed; 3]);
        }

        // Alternating columns, 62 a pixel (the rounding of many weights must not add up).
        let mut pile = Pile::new(16 * 62, 0, 2);
        for i in 0..16 * 62 {
            pile.push(i, [Cell::LARGE, Cell::SMALL][i % 2], 10);
        }
        let image = render_pile(&pile, None, None, &opts);
        assert_eq!((image.width, image.height), (16, 1));
        for p in image.rgb.chunks_exact(3) {
            assert_eq!(p, [mixed; 3]);
        }
    }

    /// The options of a dominant-colour picture.
    fn dominant(stretch: f64, max_pixels: u32) -> PictureOptions {
        PictureOptions {
            reduction: Reduction::Dominant,
            ..options(stretch, max_pixels, 1)
        }
    }

    #[test]
    fn dominant_colours_are_pure() {
        // Alternating layers 3 rows thick under pixels 2 rows high, 3 columns a pixel.
        let mut pile = Pile::new(12, 0, 2);
        for i in 0..12 {
            for _ in 0..10 {
                pile.push(i, Cell::LARGE, 3);
                pile.push(i, Cell::SMALL, 3);
            }
        }
        let image = render_pile(&pile, None, None, &dominant(1.0, 30));
        assert_eq!((image.width, image.height), (6, 30));
        // Bottom up, rows 2j, 2j + 1: L L, L S (a tie: the lower), S S, then again.
        for y in 0..30 {
            let expect = [LARGE_COLOUR, LARGE_COLOUR, SMALL_COLOUR][(29 - y as usize) % 3];
            for x in 0..6 {
                assert_eq!(pixel(&image, x, y), expect, "pixel ({x}, {y})");
            }
        }
        // Columns: two large, one small a pixel; the large win.
        let mut pile = Pile::new(30, 0, 2);
        for i in 0..30 {
            pile.push(i, [Cell::LARGE, Cell::LARGE, Cell::SMALL][i % 3], 4);
        }
        let image = render_pile(&pile, None, None, &dominant(1.0, 10));
        assert_eq!((image.width, image.height), (10, 1));
        assert!(image.rgb.chunks_exact(3).all(|p| p == LARGE_COLOUR));
    }

    /// Runs of dark pixels along picture column `x` of a two-species pile: pixels within a
    /// quarter of the contrast of black or of grey, those between skipped.
    fn dark_runs(image: &Image, x: u32) -> usize {
        let (dark, light) = (SMALL_COLOUR[0] / 4, SMALL_COLOUR[0] / 4 * 3);
        let mut last = None;
        let mut runs = 0;
        for y in (0..image.height).rev() {
            let c = pixel(image, x, y);
            if c[0] != c[1] || c[1] != c[2] {
                continue;
            }
            let is_dark = match c[0] {
                v if v < dark => true,
                v if v > light && v <= SMALL_COLOUR[0] => false,
                _ => continue,
            };
            runs += usize::from(is_dark && last != Some(true));
            last = Some(is_dark);
        }
        runs
    }

    /// Large layers of column `i`: runs of large grains at least `thinnest` thick, once
    /// the thinner runs (streaks) of either species are left out.
    fn large_layers(pile: &Pile, i: usize, thinnest: u32) -> usize {
        let mut last = None;
        let mut layers = 0;
        for (cell, n) in pile.column_runs(i) {
            if n < thinnest || cell == Cell::Substrate {
                continue;
            }
            layers += usize::from(cell == Cell::LARGE && last != Some(Cell::LARGE));
            last = Some(cell);
        }
        layers
    }

    /// Fig. 3a's layers, about 50 rows thick, under pixels of 50 rows (`pile.png` of an
    /// 8000-column pile 1200 pixels wide): along the verticals the dominant colour keeps
    /// 88% of them, the mean (a grey of moiré) 9%.
    #[test]
    fn dominant_colours_keep_the_layers_of_fig3a() {
        use strata_core::flow::{Boundary, Regime};
        use strata_core::lattice::{Lattice, LatticeParams, LatticeSpec, LatticeStop, Pouring};
        let params = LatticeParams::new(LatticeSpec {
            columns: 400,
            regime: Regime::Thick,
            pour: vec![10, 10],
            epsilon: 1,
            slopes: vec![vec![4, 7], vec![2, 5]],
            substrate: 1,
            boundary: Boundary::Wall,
            pouring: Pouring::Packets,
            seed: 1,
            slope_noise: 0,
        });
        let mut lattice = Lattice::new(params.unwrap());
        lattice.run(&LatticeStop::at_height(1800), &mut ());
        let pile = lattice.pile();
        let wavelength = strata_core::analysis::of_pile(pile).layering.wavelength;
        assert!((90.0..110.0).contains(&wavelength), "{wavelength}");
        let [mean, dominant] = [options(8.0, 64, 1), dominant(8.0, 64)].map(|opts| {
            let image = render_pile(pile, None, None, &opts);
            assert_eq!(image.height, 36);
            let (mut seen, mut layers) = (0, 0);
            for x in (0..image.width / 2).step_by(4) {
                let i = ((x as f64 + 0.5) / f64::from(image.width) * 400.0) as usize;
                seen += dark_runs(&image, x);
                layers += large_layers(pile, i, (wavelength / 5.0) as u32);
            }
            seen as f64 / layers as f64
        });
        assert!(dominant >= 0.8, "dominant: {dominant} of the layers");
        assert!(mean < 0.2, "mean: {mean} of the layers");
    }

    #[test]
    fn rolling_grains_sit_on_the_surface() {
        let mut pile = Pile::new(3, 1, 2);
        pile.push(0, Cell::SMALL, 2);
        let rolling = [[0, 0], [2, 1], [0, 0]];
        let image = render_pile(&pile, Some(&flat(&rolling)), None, &unscaled());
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
    fn three_species_and_their_rolling_grains_take_their_colours() {
        let mut pile = Pile::new(2, 1, 3);
        pile.push(0, Cell::Grain(0), 1);
        pile.push(0, Cell::Grain(1), 1);
        pile.push(0, Cell::Grain(2), 1);
        let rolling = [0, 0, 0, 1, 1, 1];
        let image = render_pile(&pile, Some(&rolling), None, &unscaled());
        assert_eq!((image.width, image.height), (2, 4));
        let colours = lattice_colours(3);
        let column = |x: u32| {
            (0..4)
                .rev()
                .map(|y| pixel(&image, x, y))
                .collect::<Vec<_>>()
        };
        // Bottom up: substrate, then species 1, 2, 3 (codes 4, 1, 2, 3).
        assert_eq!(column(0), [colours[4], colours[1], colours[2], colours[3]]);
        // Substrate, then a rolling grain of each species (codes 5, 6, 7).
        assert_eq!(column(1), [colours[4], colours[5], colours[6], colours[7]]);
        assert_eq!(cell_colour(Cell::Substrate, 3), SUBSTRATE_COLOUR);
        assert_eq!(colours[5], ROLLING_SMALL_COLOUR);
        assert_eq!(colours[7], ROLLING_LARGE_COLOUR);
    }

    /// A pseudo-random number below `n`, from the linear congruential generator `seed`.
    fn below(seed: &mut u64, n: u32) -> u32 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 33) % u64::from(n)) as u32
    }

    /// The box filter computed directly, cell by cell, in `f64`.
    fn reference(pile: &Pile, rolling: &[[u32; 2]], rows: u32, width: u32, height: u32) -> Image {
        let columns = pile.columns();
        let colour = |i: usize, z: u32| {
            let h = pile.heights()[i];
            let [small, large] = rolling[i];
            if z < h {
                cell_colour(pile.cell(i, z), 2)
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
        let mut random = |n: u32| below(&mut seed, n);
        // Cases with several columns a pixel, with several pixels a row.
        let (mut narrow, mut tall) = (0, 0);
        for case in 0..40 {
            let columns = 1 + random(12) as usize;
            let mut pile = Pile::new(columns, random(3), 2);
            let mut rolling = vec![[0; 2]; columns];
            for (i, packet) in rolling.iter_mut().enumerate() {
                for _ in 0..random(6) {
                    let cell = [Cell::SMALL, Cell::LARGE][random(2) as usize];
                    pile.push(i, cell, 1 + random(4));
                }
                *packet = [random(3), random(3)];
            }
            let opts = options(
                [0.3, 1.0, 2.5, 8.0][case % 4],
                8 + random(40),
                1 + random(30),
            );
            let canvas = [None, Some(5 + random(20))][case / 4 % 2];
            let image = render_pile(&pile, Some(&flat(&rolling)), canvas, &opts);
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
        let mut random = |n: u32| below(seed, n);
        let mut pile = Pile::new(columns, random(3), 2);
        let mut rolling = vec![[0; 2]; columns];
        for (i, packet) in rolling.iter_mut().enumerate() {
            let top = random(height + 1);
            while pile.heights()[i] < top {
                let cell = [Cell::SMALL, Cell::LARGE][random(2) as usize];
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
            let stretch = [0.5, 1.0, 3.0, 8.0][case / 4 % 4];
            let opts = options(stretch, [30, 90, 400][case % 3], [1, 200][case / 12]);
            let canvas = [None, Some(120), Some(700)][case % 3];
            let rolling = flat(&rolling);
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
            let opts = options(stretch, 40, 1);
            let image = render_pile(&pile, Some(&flat(&rolling)), Some(9001), &opts);
            assert_eq!(image.height, 40);
            let expect = reference(&pile, &rolling, 9001, image.width, image.height);
            for (k, (a, b)) in image.rgb.iter().zip(&expect.rgb).enumerate() {
                assert!(a.abs_diff(*b) <= 1, "byte {k} is {a}, directly {b}");
            }
        }
    }
}
