//! Pictures of a continuum pile: the recorded deposit, small grains grey, large black,
//! shades between for mixtures, white where there is none; for animation frames, the rolling
//! layers `R1` (blue) and `R2` (red) stacked on the surface.

use strata_core::continuum::{Continuum, ContinuumParams};

use super::{
    canvas_size, differing, Image, PictureOptions, EMPTY_COLOUR, LARGE_COLOUR,
    ROLLING_LARGE_COLOUR, ROLLING_SMALL_COLOUR, SMALL_COLOUR,
};

/// Colour of a deposit of small-grain fraction `phi1` (NaN: no deposit).
fn deposit_colour(phi1: f32) -> [f32; 3] {
    if phi1.is_nan() {
        return EMPTY_COLOUR.map(f32::from);
    }
    let p = phi1.clamp(0.0, 1.0);
    [0, 1, 2].map(|k| f32::from(LARGE_COLOUR[k]) * (1.0 - p) + f32::from(SMALL_COLOUR[k]) * p)
}

/// The picture of `continuum`'s deposit, recorded in rows of `dz`. With `rolling`, the
/// rolling layers are drawn on the surface; `canvas_rows` fixes the rows shown (frames of
/// one animation share it), else the picture covers the deposit.
pub fn render_deposit(
    continuum: &Continuum,
    dz: f64,
    rolling: bool,
    canvas_rows: Option<usize>,
    opts: &PictureOptions,
) -> Image {
    let deposit = continuum.deposit();
    let cells = continuum.params().cells;
    let rows = canvas_rows.unwrap_or_else(|| deposit.rows(dz)).max(1);
    let window = opts.window.map(|w| {
        let (r0, r1) = w.rows.unwrap_or((0, rows as u64));
        (w.columns, (r0 as usize, r1 as usize))
    });
    let raster = colours(continuum, dz, window.map_or(rows, |(_, (_, r1))| r1));
    if let Some(((c0, c1), (r0, r1))) = window {
        // The picture of the window alone.
        let raster: Vec<[f32; 3]> = (r0..r1)
            .flat_map(|row| raster[row * cells + c0..row * cells + c1].iter().copied())
            .collect();
        let (width, height) = canvas_size(
            c1 - c0,
            (r1 - r0).min(u32::MAX as usize) as u32,
            &PictureOptions {
                stretch: opts.stretch * continuum.params().dx() / dz,
                ..*opts
            },
        );
        return resample(
            &raster,
            c1 - c0,
            r1 - r0,
            width as usize,
            height as usize,
            None,
        );
    }
    draw_whole(continuum, dz, rows, raster, rolling, opts, None).image
}

/// An animation frame drawn before, and the raster it was drawn from: pixel rows whose
/// raster rows are unchanged are copied from it (below the surface, most of them).
pub struct FrameBefore {
    raster: Vec<[f32; 3]>,
    image: Image,
}

/// An animation frame of `continuum`: its deposit in `rows` rows of `dz` with the rolling
/// layers on top, the same picture as [`render_deposit`] draws, drawn from `before` where
/// it has not changed; `before` then holds this frame.
pub fn render_deposit_frame(
    continuum: &Continuum,
    dz: f64,
    rows: usize,
    opts: &PictureOptions,
    before: &mut Option<FrameBefore>,
) -> Image {
    let rows = rows.max(1);
    let raster = colours(continuum, dz, rows);
    let drawn = draw_whole(continuum, dz, rows, raster, true, opts, before.as_ref());
    let image = drawn.image.clone();
    *before = Some(drawn);
    image
}

/// The colours of the deposit's first `rows` rows of `dz`, every cell of each.
fn colours(continuum: &Continuum, dz: f64, rows: usize) -> Vec<[f32; 3]> {
    let phi = continuum.deposit().raster(dz, rows);
    phi.iter().map(|&p| deposit_colour(p)).collect()
}

/// The picture of the whole deposit from its colours `raster` (`rows` rows of `dz`), with
/// the rolling layers on the surface if `rolling`, drawn from `before` where unchanged;
/// with the raster it was drawn from.
fn draw_whole(
    continuum: &Continuum,
    dz: f64,
    rows: usize,
    mut raster: Vec<[f32; 3]>,
    rolling: bool,
    opts: &PictureOptions,
    before: Option<&FrameBefore>,
) -> FrameBefore {
    if rolling {
        draw_rolling(continuum, dz, rows, &mut raster);
    }
    let cells = continuum.params().cells;
    let (width, height) = deposit_size(continuum.params(), dz, rows, opts);
    let image = resample(
        &raster,
        cells,
        rows,
        width as usize,
        height as usize,
        before,
    );
    FrameBefore { raster, image }
}

/// The rolling layers `R1` and `R2` stacked on the surface of `raster` (`rows` rows of
/// `dz` of every cell).
fn draw_rolling(continuum: &Continuum, dz: f64, rows: usize, raster: &mut [[f32; 3]]) {
    let cells = continuum.params().cells;
    let (h, r1, r2) = (continuum.h(), continuum.r1(), continuum.r2());
    for i in 0..cells {
        for row in 0..rows {
            let z = (row as f64 + 0.5) * dz;
            let colour = if z < h[i] {
                continue;
            } else if z < h[i] + r1[i] {
                ROLLING_SMALL_COLOUR
            } else if z < h[i] + r1[i] + r2[i] {
                ROLLING_LARGE_COLOUR
            } else {
                // Above both layers, as every row higher up is.
                break;
            };
            raster[row * cells + i] = colour.map(f32::from);
        }
    }
}

/// Size in pixels of the picture of `rows` rows of `dz` of a deposit: drawn to scale (one
/// cell is `dx / dz` rows wide), times the stretch.
pub fn deposit_size(
    params: &ContinuumParams,
    dz: f64,
    rows: usize,
    opts: &PictureOptions,
) -> (u32, u32) {
    let widened = PictureOptions {
        stretch: opts.stretch * params.dx() / dz,
        ..*opts
    };
    canvas_size(params.cells, rows.min(u32::MAX as usize) as u32, &widened)
}

/// Box-filter resampling of a raster (`rows` rows of `cells`, row 0 at the bottom) to an
/// image of `width x height` (row 0 at the top): each pixel the area-weighted mean of the
/// raster cells it covers. In `f32`, unlike the exact fixed point of the lattice pictures
/// (`resample`): a deposit is shades of a continuous fraction, not a few pure colours. A
/// pixel row whose raster rows are those of `before` is copied from its picture.
fn resample(
    raster: &[[f32; 3]],
    cells: usize,
    rows: usize,
    width: usize,
    height: usize,
    before: Option<&FrameBefore>,
) -> Image {
    let before = before.filter(|b| {
        b.raster.len() == raster.len()
            && (b.image.width, b.image.height) == (width as u32, height as u32)
    });
    // The cells of raster row `row` (row 0 at the bottom).
    let span = |row: usize| (rows - 1 - row) * cells..(rows - row) * cells;
    let across = taps(cells, width);
    let down = taps(rows, height);
    let stride = width * 3;
    let mut rgb = Vec::with_capacity(stride * height);
    let mut line = vec![[0f32; 3]; cells];
    // A pixel row (or a pixel) with the taps of the one before it is that one again: an
    // upscaled picture is mostly copies.
    for (y, row_taps) in down.iter().enumerate() {
        if y > 0 && *row_taps == down[y - 1] {
            rgb.extend_from_within(rgb.len() - stride..);
            continue;
        }
        // The pixels to draw: all of them, or with a frame before, those over the cells
        // that changed since (the others are copied from it).
        let mut pixels = 0..width;
        let start = rgb.len();
        match before {
            Some(before) => {
                let (mut first, mut last) = (cells, 0);
                for &(row, _) in row_taps {
                    if let Some((a, b)) = differing(&raster[span(row)], &before.raster[span(row)]) {
                        (first, last) = (first.min(a), last.max(b));
                    }
                }
                rgb.extend_from_slice(&before.image.rgb[y * stride..(y + 1) * stride]);
                if first > last {
                    continue;
                }
                let reach = |t: &Vec<(usize, f32)>| (t[0].0, t[t.len() - 1].0);
                pixels = across.partition_point(|t| reach(t).1 < first)
                    ..across.partition_point(|t| reach(t).0 <= last);
            }
            None => rgb.resize(start + stride, 0),
        }
        if pixels.is_empty() {
            continue;
        }
        // Vertical: the raster rows under this pixel row (row 0 of the image is the top),
        // for the cells under the pixels drawn.
        let cells_drawn =
            across[pixels.start][0].0..across[pixels.end - 1].last().map_or(0, |t| t.0) + 1;
        line[cells_drawn.clone()].fill([0.0; 3]);
        for &(row, w) in row_taps {
            let src = &raster[span(row)];
            for i in cells_drawn.clone() {
                for k in 0..3 {
                    line[i][k] += w * src[i][k];
                }
            }
        }
        // Horizontal.
        let out = &mut rgb[start..start + stride];
        for x in pixels {
            let pixel_taps = &across[x];
            if x > 0 && *pixel_taps == across[x - 1] {
                out.copy_within(3 * (x - 1)..3 * x, 3 * x);
                continue;
            }
            let mut c = [0f32; 3];
            for &(i, w) in pixel_taps {
                for k in 0..3 {
                    c[k] += w * line[i][k];
                }
            }
            out[3 * x..3 * x + 3].copy_from_slice(&c.map(channel));
        }
    }
    Image {
        width: width as u32,
        height: height as u32,
        rgb,
    }
}

/// `v.round().clamp(0.0, 255.0) as u8` (checked for every `f32`), without a call to
/// `roundf`: below 255, `v - trunc(v)` is the exact fraction. The truncation saturates,
/// so NaN and negative values give 0.
#[inline]
fn channel(v: f32) -> u8 {
    if v >= 255.0 {
        return 255;
    }
    let t = v as u32;
    t as u8 + u8::from(v - t as f32 >= 0.5)
}

/// For each of `m` output pixels over `n` source cells, the cells it overlaps and their
/// weights (summing to 1). Output pixel 0 starts at source cell 0 (the top row is flipped by
/// the caller).
fn taps(n: usize, m: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = n as f64 / m as f64;
    (0..m)
        .map(|j| {
            let (a, b) = (j as f64 * scale, (j + 1) as f64 * scale);
            let first = a.floor() as usize;
            let last = (b.ceil() as usize).min(n).max(first + 1);
            (first..last)
                .map(|i| {
                    let overlap = (b.min(i as f64 + 1.0) - a.max(i as f64)).max(0.0);
                    (i, (overlap / scale) as f32)
                })
                .filter(|&(_, w)| w > 0.0)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::tests::pixel;
    use super::*;

    #[test]
    fn taps_cover_each_pixel_with_unit_weight() {
        for (n, m) in [(10, 3), (3, 10), (400, 1200), (1000, 7), (5, 5)] {
            for pixel in taps(n, m) {
                let total: f32 = pixel.iter().map(|t| t.1).sum();
                assert!((total - 1.0).abs() < 1e-5, "{n} -> {m}: {total}");
            }
        }
    }

    #[test]
    fn resampling_keeps_pure_colours_and_mixes_at_borders() {
        // Two columns, bottom row large (black), top row small (grey), scaled up 4 times.
        let black = LARGE_COLOUR.map(f32::from);
        let grey = SMALL_COLOUR.map(f32::from);
        let raster = vec![black, black, grey, grey];
        let image = resample(&raster, 2, 2, 8, 8, None);
        // The top half grey, the bottom half black.
        for y in 0..8 {
            let colour = if y < 4 { SMALL_COLOUR } else { LARGE_COLOUR };
            for x in 0..8 {
                assert_eq!(pixel(&image, x, y), colour, "pixel ({x}, {y})");
            }
        }
        // Downsampled to one pixel: the mean of the two.
        let one = resample(&raster, 2, 2, 1, 1, None);
        assert_eq!(one.rgb, vec![80, 80, 80]);
    }

    #[test]
    fn channels_round_as_f32_round_does() {
        // Every step of 1/1024 from -2 to 258, and the floats either side of it.
        for k in -2048..=258 * 1024 {
            let bits = (k as f32 / 1024.0).to_bits();
            for v in [bits.wrapping_sub(1), bits, bits + 1].map(f32::from_bits) {
                assert_eq!(channel(v), v.round().clamp(0.0, 255.0) as u8, "{v:e}");
            }
        }
        for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, -0.0] {
            assert_eq!(channel(v), v.round().clamp(0.0, 255.0) as u8, "{v:e}");
        }
    }

    #[test]
    fn colours_of_compositions() {
        assert_eq!(deposit_colour(1.0), SMALL_COLOUR.map(f32::from));
        assert_eq!(deposit_colour(0.0), LARGE_COLOUR.map(f32::from));
        assert_eq!(deposit_colour(f32::NAN), EMPTY_COLOUR.map(f32::from));
        assert_eq!(deposit_colour(0.5)[0], 80.0);
    }

    #[test]
    fn frames_drawn_from_the_frame_before_are_the_frames_drawn_afresh() {
        use strata_core::continuum::{ContinuumParams, ContinuumSpec};
        use strata_core::flow::{Boundary, Regime};
        let spec = ContinuumSpec {
            length: 20.0,
            cells: 80,
            regime: Regime::Thick,
            r1_0: 1.0,
            r2_0: 1.0,
            epsilon: 0.25,
            v: 1.0,
            theta11: 0.5,
            theta12: 0.9,
            theta21: 0.2,
            theta22: 0.6,
            g11: 1.0,
            g22: 1.0,
            g12: 0.1,
            g21: 0.1,
            boundary: Boundary::Wall,
            courant: 0.45,
            deposit_dz: 0.25,
            deposit_tolerance: 0.01,
        };
        let mut continuum = Continuum::new(ContinuumParams::new(spec).unwrap());
        let options = super::super::tests::unscaled();
        let (dz, rows) = (0.25, 120);
        let mut before = None;
        let mut unchanged_rows = 0;
        for k in 1..=12 {
            continuum.run_until(f64::from(k) * 4.0, &mut ());
            let fresh = render_deposit(&continuum, dz, true, Some(rows), &options);
            let kept = before.as_ref().map(|b: &FrameBefore| b.image.rgb.clone());
            let frame = render_deposit_frame(&continuum, dz, rows, &options, &mut before);
            assert!(frame.rgb == fresh.rgb, "frame {k}");
            let stride = 3 * frame.width as usize;
            if let Some(kept) = kept {
                unchanged_rows += frame
                    .rgb
                    .chunks_exact(stride)
                    .zip(kept.chunks_exact(stride))
                    .filter(|(a, b)| a == b)
                    .count();
            }
        }
        // Most rows were copied from the frame before (the deposit below the surface).
        assert!(unchanged_rows > 0);
    }
}
