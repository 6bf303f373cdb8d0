//! Animated GIFs: [`GifWriter`] writes the frames of a run as it goes, each quantized to
//! one fixed palette ([`Palette`]) that holds the pure colours of a picture exactly.

use std::borrow::Cow;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{path_error, with_path, Image};

/// Levels of each channel in the palette's colour cube.
const CUBE_LEVELS: [u8; 5] = [0, 64, 128, 191, 255];
const CUBE_SIDE: usize = CUBE_LEVELS.len();
/// Most pure colours a palette holds: those of a pile of nine species.
const MAX_PURE: usize = 20;

/// The palette of a GIF and an O(1) map from RGB to its nearest entry.
///
/// Layout: the pure colours of the pictures (six for two species, up to [`MAX_PURE`]), a
/// 5x5x5 colour cube, and a ramp of greys between black and white filling the rest
/// (grey-black-white mixes are the common mixed shades of a pile).
struct Palette {
    colours: [[u8; 3]; 256],
    /// The pure colours, `colours[..pure.len()]`.
    pure: Vec<[u8; 3]>,
    /// Palette index of the first cube entry.
    cube_start: usize,
    /// Nearest grey entry of the palette to each grey level (pure entries win ties).
    grey: [u8; 256],
    /// Nearest cube level to each channel value.
    cube: [u8; 256],
}

impl Palette {
    /// The palette whose first entries are `pure` (at most [`MAX_PURE`]).
    fn new(pure: &[[u8; 3]]) -> Self {
        let pure = &pure[..pure.len().min(MAX_PURE)];
        let cube_start = pure.len();
        let ramp_start = cube_start + CUBE_SIDE * CUBE_SIDE * CUBE_SIDE;
        // Levels of the grey ramp: `k * 255 / (ramp + 1)` for `k = 1..=ramp`.
        let ramp = 256 - ramp_start;
        let mut colours = [[0u8; 3]; 256];
        colours[..cube_start].copy_from_slice(pure);
        for r in 0..CUBE_SIDE {
            for g in 0..CUBE_SIDE {
                for b in 0..CUBE_SIDE {
                    colours[cube_start + (r * CUBE_SIDE + g) * CUBE_SIDE + b] =
                        [CUBE_LEVELS[r], CUBE_LEVELS[g], CUBE_LEVELS[b]];
                }
            }
        }
        for k in 0..ramp {
            let v = ((k + 1) as f64 * 255.0 / (ramp + 1) as f64).round();
            colours[ramp_start + k] = [v as u8; 3];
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
            pure: pure.to_vec(),
            cube_start,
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
        if let Some(k) = self.pure.iter().position(|&p| p == c) {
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
        let in_cube = (self.cube_start + (r * CUBE_SIDE + g) * CUBE_SIDE + b) as u8;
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
    encoder: ::gif::Encoder<Sink>,
    path: PathBuf,
    width: u16,
    height: u16,
    delay_centis: u16,
    palette: Palette,
    /// Palette indices of the frame being written.
    indices: Vec<u8>,
}

/// The file under the encoder, which passes over the first `skip` bytes written to it: a
/// resumed animation's file already holds the header the new encoder writes first.
struct Sink {
    out: BufWriter<File>,
    skip: usize,
    /// Bytes in the file, once flushed.
    length: u64,
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let skipped = self.skip.min(buf.len());
        self.skip -= skipped;
        let n = self.out.write(&buf[skipped..])?;
        self.length += n as u64;
        Ok(skipped + n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// An error of the GIF encoder as an `io::Error` that names `path`.
fn gif_error(path: &Path, e: ::gif::EncodingError) -> io::Error {
    match e {
        ::gif::EncodingError::Io(e) => with_path(path, e),
        e => path_error(path, io::ErrorKind::InvalidData, e),
    }
}

impl GifWriter {
    /// Creates the file and writes the header: a `width x height` GIF whose frames show
    /// for `delay_centis` hundredths of a second each and which loops forever, its palette
    /// exact for the colours `pure` (those of [`super::lattice_colours`]).
    pub fn create(
        path: &Path,
        width: u32,
        height: u32,
        delay_centis: u16,
        pure: &[[u8; 3]],
    ) -> io::Result<Self> {
        Self::resume(path, (width, height), delay_centis, pure, &[])
    }

    /// Reopens an animation whose file held `written` (header and frames, no trailer) when
    /// it was checkpointed: the file gets those bytes back, and frames go on after them.
    pub fn resume(
        path: &Path,
        (width, height): (u32, u32),
        delay_centis: u16,
        pure: &[[u8; 3]],
        written: &[u8],
    ) -> io::Result<Self> {
        let side = |v: u32| u16::try_from(v).ok().filter(|&v| v > 0);
        let (Some(w), Some(h)) = (side(width), side(height)) else {
            return Err(path_error(
                path,
                io::ErrorKind::InvalidInput,
                format_args!("a GIF is 1 to 65535 pixels a side, not {width} x {height}"),
            ));
        };
        let palette = Palette::new(pure);
        // What a new encoder writes before the first frame; a resumed file holds it already.
        let header = if written.is_empty() {
            0
        } else {
            let mut header = Vec::new();
            let mut encoder = ::gif::Encoder::new(&mut header, w, h, &palette.bytes())
                .map_err(|e| gif_error(path, e))?;
            encoder
                .set_repeat(::gif::Repeat::Infinite)
                .map_err(|e| gif_error(path, e))?;
            drop(encoder.into_inner());
            // Closing the encoder added the trailer, which is no part of the header.
            header.pop();
            if !written.starts_with(&header) {
                return Err(path_error(
                    path,
                    io::ErrorKind::InvalidData,
                    "the checkpointed animation does not start as this one would",
                ));
            }
            header.len()
        };
        let mut file = File::create(path).map_err(|e| with_path(path, e))?;
        file.write_all(written).map_err(|e| with_path(path, e))?;
        let sink = Sink {
            out: BufWriter::new(file),
            skip: header,
            length: written.len() as u64,
        };
        let mut writer = GifWriter {
            encoder: ::gif::Encoder::new(sink, w, h, &palette.bytes())
                .map_err(|e| gif_error(path, e))?,
            path: path.to_path_buf(),
            width: w,
            height: h,
            delay_centis,
            palette,
            indices: Vec::with_capacity(usize::from(w) * usize::from(h)),
        };
        let repeat = writer.encoder.set_repeat(::gif::Repeat::Infinite);
        repeat.map_err(|e| gif_error(path, e))?;
        Ok(writer)
    }

    /// The bytes of the animation so far, all on disk (no trailer: frames may follow).
    pub fn written(&mut self) -> io::Result<u64> {
        self.encoder
            .get_mut()
            .flush()
            .map_err(|e| with_path(&self.path, e))?;
        Ok(self.encoder.get_ref().length)
    }

    /// Appends a frame; it must have the size the GIF was created with.
    pub fn add_frame(&mut self, image: &Image) -> io::Result<()> {
        image.check(&self.path)?;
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
        // A row like the one above it (most rows of a picture) takes that row's indices;
        // other pixels are looked up in the palette, once for a run of one colour.
        let width = usize::from(self.width);
        let mut above: &[u8] = &[];
        let mut last = ([0u8; 3], self.palette.index([0; 3]));
        for row in image.rgb.chunks_exact(3 * width) {
            if row == above {
                self.indices
                    .extend_from_within(self.indices.len() - width..);
                continue;
            }
            for p in row.chunks_exact(3) {
                let c = [p[0], p[1], p[2]];
                if c != last.0 {
                    last = (c, self.palette.index(c));
                }
                self.indices.push(last.1);
            }
            above = row;
        }
        let frame = ::gif::Frame {
            width: self.width,
            height: self.height,
            delay: self.delay_centis,
            buffer: Cow::Borrowed(&self.indices),
            ..::gif::Frame::default()
        };
        let written = self.encoder.write_frame(&frame);
        written.map_err(|e| gif_error(&self.path, e))
    }

    /// Writes the trailer and flushes the file.
    pub fn finish(self) -> io::Result<()> {
        let path = self.path;
        let mut sink = self.encoder.into_inner().map_err(|e| with_path(&path, e))?;
        sink.flush().map_err(|e| with_path(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use strata_core::lattice::{Cell, Pile};

    use super::super::tests::{temp_path, unscaled};
    use super::super::{lattice_colours, render_pile, SUBSTRATE_COLOUR};
    use super::*;

    #[test]
    fn frames_take_the_palette_entry_of_each_pixel() {
        // Rows repeated (their indices are copied) and rows that are not.
        let path = temp_path("indices.gif");
        let rows = [
            [SUBSTRATE_COLOUR, [10, 20, 30], [10, 20, 30], [200, 100, 10]],
            [SUBSTRATE_COLOUR, [10, 20, 30], [10, 20, 30], [200, 100, 10]],
            [[90; 3], [10, 20, 30], [10, 20, 30], [200, 100, 10]],
            [[90; 3], [10, 20, 30], [10, 20, 30], [200, 100, 10]],
            [SUBSTRATE_COLOUR, [10, 20, 30], [10, 20, 30], [200, 100, 10]],
        ];
        let image = Image {
            width: 4,
            height: 5,
            rgb: rows.iter().flatten().flatten().copied().collect(),
        };
        let mut gif = GifWriter::create(&path, 4, 5, 1, &lattice_colours(2)).unwrap();
        gif.add_frame(&image).unwrap();
        let expect: Vec<u8> = rows
            .iter()
            .flatten()
            .map(|&c| gif.palette.index(c))
            .collect();
        assert_eq!(gif.indices, expect);
        gif.finish().unwrap();
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn palette_is_exact_for_pure_colours() {
        for species in 3..=9 {
            let pure = lattice_colours(species);
            let palette = Palette::new(&pure);
            for c in pure {
                assert_eq!(palette.colours[usize::from(palette.index(c))], c);
            }
        }
        let palette = Palette::new(&lattice_colours(2));
        let bytes = palette.bytes();
        assert_eq!(bytes.len(), 768);
        for c in lattice_colours(2) {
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
        let mut pile = Pile::new(20, 1, 2);
        let opts = unscaled();
        let mut gif = GifWriter::create(&path, 20, 10, 5, &lattice_colours(2)).unwrap();
        for step in 0..3 {
            pile.push(step, Cell::LARGE, 3);
            let rolling = vec![1; 40];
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
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::RGBA);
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

        let too_wide = GifWriter::create(&temp_path("wide.gif"), 70_000, 10, 5, &[]);
        assert_eq!(too_wide.err().unwrap().kind(), io::ErrorKind::InvalidInput);
    }
}
