//! Pictures: lattice piles and their animation frames ([`render_pile`]), continuum
//! deposits ([`deposit::render_deposit`]) and the PNG versions of sweep plots
//! ([`Raster`]), all [`Image`]s, written as PNG ([`write_png`]) or as an animated GIF
//! ([`GifWriter`]).
//!
//! Here: the colours, the picture type, the rule for picture sizes and the errors of the
//! writers. `pile` (with `resample`) draws a lattice pile, `deposit` a continuum deposit,
//! `raster` a plot; `png` and `gif` write the files.

pub mod annotate;
pub(crate) mod deposit;
mod gif;
mod pile;
mod png;
mod raster;
mod resample;

use std::io;
use std::path::Path;

pub use self::deposit::FrameBefore;
pub use self::gif::GifWriter;
pub use self::png::{encode_png, write_png};
pub use pile::render_pile;
pub use raster::Raster;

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

/// The colours of the species of a run of three or more, species 1 (the smallest) first:
/// the viridis map from its light yellow end to its dark purple one, so that they are told
/// apart in colour and, their lightness falling steadily, in grey.
fn species_colours(species: usize) -> Vec<[u8; 3]> {
    // Viridis at 0, 1/4, 1/2, 3/4 and 1.
    const VIRIDIS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    (0..species)
        .map(|a| {
            let t = 4.0 * (1.0 - a as f64 / (species - 1) as f64);
            let k = (t as usize).min(3);
            let f = t - k as f64;
            [0, 1, 2].map(|c| (VIRIDIS[k][c] * (1.0 - f) + VIRIDIS[k + 1][c] * f).round() as u8)
        })
        .collect()
}

/// The colours of a lattice picture of `species` species, by colour code: empty, each
/// species (the smallest first), substrate, then the rolling grains of each species. Two
/// species are small grains grey and large ones black, rolling small grains blue and
/// rolling large ones red; three or more take [`species_colours`], and their rolling grains
/// go from blue to red. These are the pure colours of a picture, first in its GIF palette.
pub fn lattice_colours(species: usize) -> Vec<[u8; 3]> {
    let grains = if species == 2 {
        vec![SMALL_COLOUR, LARGE_COLOUR]
    } else {
        species_colours(species)
    };
    let rolling = (0..species).map(|a| {
        let f = a as f64 / (species - 1) as f64;
        [0, 1, 2].map(|c| {
            let (from, to) = (
                f64::from(ROLLING_SMALL_COLOUR[c]),
                f64::from(ROLLING_LARGE_COLOUR[c]),
            );
            (from * (1.0 - f) + to * f).round() as u8
        })
    });
    [EMPTY_COLOUR]
        .into_iter()
        .chain(grains)
        .chain([SUBSTRATE_COLOUR])
        .chain(rolling)
        .collect()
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
    /// How the cells under a pixel make its colour.
    pub reduction: Reduction,
    /// The part of the pile drawn; `None`, all of it.
    pub window: Option<CellWindow>,
}

/// A part of a pile, in cells: columns (or continuum cells) `columns.0..columns.1`, and
/// rows `rows.0..rows.1` (of the lattice, or of `deposit_dz`), or the whole height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellWindow {
    pub columns: (usize, usize),
    pub rows: Option<(u64, u64)>,
}

/// How a lattice picture smaller than its pile colours a pixel that covers several cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduction {
    /// The area-weighted mean colour (a box filter). Layers thinner than a pixel blend into
    /// one grey and alias into moiré; kept for animation frames, where the rolling stream is
    /// thinner than a pixel of a big pile and shows as a tint.
    Mean,
    /// The colour that covers most of the pixel: first the code covering most of each
    /// column's part of a pixel row, then the one of largest weight among the columns of the
    /// pixel (ties go to the lower, then the left one). Every pixel is a species that is
    /// there, at full contrast, and a layer at least a pixel thick keeps at least one pixel
    /// of its own, so the alternation of the layers survives any reduction that leaves them
    /// a pixel thick. For `pile.png`.
    Dominant,
}

/// An RGB picture, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height` pixels, row-major, 3 bytes (R, G, B) each.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A `width x height` picture all of `colour` (a blank canvas).
    pub fn filled(width: u32, height: u32, colour: [u8; 3]) -> Image {
        let rgb = colour.repeat(width as usize * height as usize);
        Image { width, height, rgb }
    }

    /// The three bytes of pixel `(x, y)`, which must lie in the picture.
    fn pixel_mut(&mut self, x: u32, y: u32) -> &mut [u8] {
        let at = (y as usize * self.width as usize + x as usize) * 3;
        &mut self.rgb[at..at + 3]
    }

    /// Checks that the picture holds `width * height` RGB pixels, before it is written to
    /// `path` (named in the error).
    fn check(&self, path: &Path) -> io::Result<()> {
        let expected = (self.width as usize)
            .checked_mul(self.height as usize)
            .and_then(|n| n.checked_mul(3));
        if self.width == 0 || self.height == 0 || expected != Some(self.rgb.len()) {
            return Err(path_error(
                path,
                io::ErrorKind::InvalidInput,
                format_args!(
                    "image of {} x {} pixels has {} bytes of RGB",
                    self.width,
                    self.height,
                    self.rgb.len()
                ),
            ));
        }
        Ok(())
    }
}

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

/// An `io::Error` of `kind` whose message names `path`.
fn path_error(path: &Path, kind: io::ErrorKind, what: impl std::fmt::Display) -> io::Error {
    io::Error::new(kind, format!("{}: {what}", path.display()))
}

/// `e`, its message prefixed with `path`.
/// The first and the last place where `new` and `old` (of one length) differ, if any: the
/// span of a row that an animation frame redraws.
fn differing<T: PartialEq>(new: &[T], old: &[T]) -> Option<(usize, usize)> {
    let first = new.iter().zip(old).position(|(n, o)| n != o)?;
    let from_end = new.iter().zip(old).rev().position(|(n, o)| n != o)?;
    Some((first, new.len() - 1 - from_end))
}

fn with_path(path: &Path, e: io::Error) -> io::Error {
    path_error(path, e.kind(), e)
}

#[cfg(test)]
pub(super) mod tests {
    use std::path::PathBuf;

    use super::*;

    /// The colour of pixel `(x, y)`.
    pub(super) fn pixel(image: &Image, x: u32, y: u32) -> [u8; 3] {
        let o = ((y * image.width + x) * 3) as usize;
        [image.rgb[o], image.rgb[o + 1], image.rgb[o + 2]]
    }

    /// Picture settings: a horizontal `stretch`, a long side of `min_pixels` to
    /// `max_pixels`.
    pub(super) fn options(stretch: f64, max_pixels: u32, min_pixels: u32) -> PictureOptions {
        PictureOptions {
            stretch,
            max_pixels,
            min_pixels,
            reduction: Reduction::Mean,
            window: None,
        }
    }

    /// The colour a static cell of a pile of `species` species is drawn in.
    pub(super) fn cell_colour(cell: strata_core::lattice::Cell, species: usize) -> [u8; 3] {
        lattice_colours(species)[usize::from(cell.code(species))]
    }

    /// Two-species packets `[small, large]` per column as the flat counts pictures take.
    pub(super) fn flat(packets: &[[u32; 2]]) -> Vec<u32> {
        packets.iter().flatten().copied().collect()
    }

    /// The species' colours tell three to nine species apart, and so do their greys:
    /// lightness falls from species 1 to `K`, by a visible step.
    #[test]
    fn species_colours_differ_in_grey() {
        for species in 3..=9 {
            let colours = lattice_colours(species);
            assert_eq!(colours.len(), 2 * species + 2);
            let grey = |c: [u8; 3]| {
                0.299 * f64::from(c[0]) + 0.587 * f64::from(c[1]) + 0.114 * f64::from(c[2])
            };
            let greys: Vec<f64> = colours[1..=species].iter().map(|&c| grey(c)).collect();
            for pair in greys.windows(2) {
                assert!(
                    pair[0] - pair[1] >= 18.0 / (species as f64 - 1.0).max(1.0),
                    "{species}: {greys:?}"
                );
            }
            let mut distinct = colours.clone();
            distinct.sort();
            distinct.dedup();
            assert_eq!(distinct.len(), colours.len(), "{species}: {colours:?}");
        }
        assert_eq!(lattice_colours(2)[1..3], [SMALL_COLOUR, LARGE_COLOUR]);
    }

    /// No scaling at all: one pixel per cell.
    pub(super) fn unscaled() -> PictureOptions {
        options(1.0, 10_000, 1)
    }

    /// A fresh path in the temporary folder, for a test's file.
    pub(super) fn temp_path(name: &str) -> PathBuf {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!(
            "strata-render-test-{}-{n}-{name}",
            std::process::id()
        ))
    }

    #[test]
    fn picture_sizes() {
        let opts = options(8.0, 2000, 400);
        // 2000 columns x 9000 rows: 16000 x 9000 logical, scaled by 1/8.
        assert_eq!(picture_size(16000.0, 9000.0, &opts), (2000, 1125));
        // 50 columns x 30 rows: 400 x 30 logical, already at the minimum.
        assert_eq!(picture_size(400.0, 30.0, &opts), (400, 30));
        // 10 columns x 5 rows: 80 x 5, scaled up by 5.
        assert_eq!(picture_size(80.0, 5.0, &opts), (400, 25));
        // Very flat: the short side is at least one pixel.
        assert_eq!(picture_size(16000.0, 1.0, &opts), (2000, 1));
    }
}
