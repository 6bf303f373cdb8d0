//! Animated GIFs: [`GifWriter`] writes the frames of a run as it goes, each quantized to
//! one fixed palette ([`Palette`]) that holds the pure colours of a picture exactly. A frame
//! after the first is written as the rectangle that holds what changed since the frame
//! before, its unchanged pixels transparent over that frame: a pile changes near its
//! surface, and the encoder's work goes as the pixels it is given.

use std::borrow::Cow;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread;

use super::{differing, path_error, with_path, Image};

/// Levels of each channel in the palette's colour cube.
const CUBE_LEVELS: [u8; 5] = [0, 64, 128, 191, 255];
const CUBE_SIDE: usize = CUBE_LEVELS.len();
/// Most pure colours a palette holds: those of a pile of nine species.
const MAX_PURE: usize = 20;
/// The palette entry no colour maps to: the pixels of a frame that show the frame before.
const TRANSPARENT: u8 = 255;

/// The palette of a GIF and an O(1) map from RGB to its nearest entry.
///
/// Layout: the pure colours of the pictures (six for two species, up to [`MAX_PURE`]), a
/// 5x5x5 colour cube, a ramp of greys between black and white filling the rest
/// (grey-black-white mixes are the common mixed shades of a pile), and the last entry,
/// [`TRANSPARENT`], which no colour maps to.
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
        let ramp = usize::from(TRANSPARENT) - ramp_start;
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
                &mut colours[..usize::from(TRANSPARENT)]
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
/// size, the size of the first frame). The compression and the writing go on in a thread
/// of their own, frame after frame in order, while the run goes on.
pub struct GifWriter {
    /// The thread that encodes; `None` once it has stopped.
    worker: Option<Worker>,
    path: PathBuf,
    width: u16,
    height: u16,
    delay_centis: u16,
    palette: Palette,
    /// Palette indices of the frame being written.
    indices: Vec<u8>,
    /// Palette indices of the frame shown before it (empty before the first frame).
    shown: Vec<u8>,
    /// The RGB pixels of the frame before, where known (not after a resume): a row that
    /// has not changed takes that frame's indices unlooked-up.
    shown_rgb: Vec<u8>,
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

/// What the encoding thread is asked to do.
enum Job {
    /// Compress and write a frame.
    Frame(::gif::Frame<'static>),
    /// Flush the file and answer with its length.
    Flush(mpsc::Sender<io::Result<u64>>),
}

/// The encoding thread and the queue of its jobs.
struct Worker {
    jobs: mpsc::SyncSender<Job>,
    thread: thread::JoinHandle<io::Result<::gif::Encoder<Sink>>>,
}

impl Worker {
    /// Starts the thread that does the jobs on `encoder`, a few frames queued at most.
    fn start(mut encoder: ::gif::Encoder<Sink>, path: PathBuf) -> Worker {
        let (jobs, queue) = mpsc::sync_channel::<Job>(2);
        let thread = thread::spawn(move || {
            for job in queue {
                match job {
                    Job::Frame(frame) => encoder
                        .write_frame(&frame)
                        .map_err(|e| gif_error(&path, e))?,
                    Job::Flush(answer) => {
                        let flushed = encoder.get_mut().flush();
                        let length = flushed.map(|()| encoder.get_ref().length);
                        let _ = answer.send(length.map_err(|e| with_path(&path, e)));
                    }
                }
            }
            Ok(encoder)
        });
        Worker { jobs, thread }
    }

    /// Waits for the thread to end (its queue closed) and hands back its encoder, or the
    /// error that stopped it.
    fn stop(self, path: &Path) -> io::Result<::gif::Encoder<Sink>> {
        drop(self.jobs);
        match self.thread.join() {
            Ok(ended) => ended,
            Err(_) => Err(path_error(
                path,
                io::ErrorKind::Other,
                "the GIF encoder failed",
            )),
        }
    }
}

/// An error of the GIF encoder as an `io::Error` that names `path`.
fn gif_error(path: &Path, e: ::gif::EncodingError) -> io::Error {
    match e {
        ::gif::EncodingError::Io(e) => with_path(path, e),
        e => path_error(path, io::ErrorKind::InvalidData, e),
    }
}

/// The palette indices shown after the last frame of `written` (a GIF of `size` without
/// its trailer, as checkpointed), each frame drawn over the one before; empty where it has
/// no frame.
fn last_frame(written: &[u8], (width, height): (u16, u16)) -> io::Result<Vec<u8>> {
    if written.is_empty() {
        return Ok(Vec::new());
    }
    let with_trailer = [written, &[0x3B]].concat();
    let mut options = ::gif::DecodeOptions::new();
    options.set_color_output(::gif::ColorOutput::Indexed);
    let invalid = |e: ::gif::DecodingError| io::Error::new(io::ErrorKind::InvalidData, e);
    let mut decoder = options
        .read_info(with_trailer.as_slice())
        .map_err(invalid)?;
    let w = usize::from(width);
    let mut shown = Vec::new();
    while let Some(frame) = decoder.read_next_frame().map_err(invalid)? {
        if shown.is_empty() {
            shown = vec![TRANSPARENT; w * usize::from(height)];
        }
        let (left, top) = (usize::from(frame.left), usize::from(frame.top));
        let fw = usize::from(frame.width);
        for (y, row) in frame.buffer.chunks_exact(fw).enumerate() {
            let start = (top + y) * w + left;
            let Some(out) = shown.get_mut(start..start + fw) else {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    "a frame reaches beyond the picture",
                ));
            };
            for (o, &i) in out.iter_mut().zip(row) {
                if frame.transparent != Some(i) {
                    *o = i;
                }
            }
        }
    }
    Ok(shown)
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
        let mut encoder =
            ::gif::Encoder::new(sink, w, h, &palette.bytes()).map_err(|e| gif_error(path, e))?;
        let repeat = encoder.set_repeat(::gif::Repeat::Infinite);
        repeat.map_err(|e| gif_error(path, e))?;
        Ok(GifWriter {
            worker: Some(Worker::start(encoder, path.to_path_buf())),
            path: path.to_path_buf(),
            width: w,
            height: h,
            delay_centis,
            palette,
            indices: Vec::with_capacity(usize::from(w) * usize::from(h)),
            shown: last_frame(written, (w, h)).map_err(|e| with_path(path, e))?,
            shown_rgb: Vec::new(),
        })
    }

    /// Hands `job` to the encoding thread; the error that stopped it, if it has stopped.
    fn send(&mut self, job: Job) -> io::Result<()> {
        let sent = match &self.worker {
            Some(worker) => worker.jobs.send(job).is_ok(),
            None => false,
        };
        if sent {
            Ok(())
        } else {
            Err(self.stopped())
        }
    }

    /// The error that stopped the encoding thread.
    fn stopped(&mut self) -> io::Error {
        match self.worker.take().map(|worker| worker.stop(&self.path)) {
            Some(Err(e)) => e,
            _ => path_error(
                &self.path,
                io::ErrorKind::BrokenPipe,
                "the GIF encoder has stopped",
            ),
        }
    }

    /// The bytes of the animation so far, all on disk (no trailer: frames may follow).
    pub fn written(&mut self) -> io::Result<u64> {
        let (answer, length) = mpsc::channel();
        self.send(Job::Flush(answer))?;
        match length.recv() {
            Ok(length) => length,
            Err(_) => Err(self.stopped()),
        }
    }

    /// Appends a frame; it must have the size the GIF was created with. The writer keeps
    /// it, to compare the next frame with.
    pub fn add_frame(&mut self, image: Image) -> io::Result<()> {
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
        self.index(&image);
        let frame = match self.changed() {
            None => ::gif::Frame {
                width: self.width,
                height: self.height,
                buffer: Cow::Owned(self.indices.clone()),
                ..::gif::Frame::default()
            },
            Some((left, top, width, height)) => {
                let mut rect = Vec::with_capacity(width * height);
                let w = usize::from(self.width);
                for y in top..top + height {
                    let row = y * w + left..y * w + left + width;
                    let (new, old) = (&self.indices[row.clone()], &self.shown[row]);
                    rect.extend(
                        new.iter()
                            .zip(old)
                            .map(|(&n, &o)| if n == o { TRANSPARENT } else { n }),
                    );
                }
                ::gif::Frame {
                    left: left as u16,
                    top: top as u16,
                    width: width as u16,
                    height: height as u16,
                    buffer: Cow::Owned(rect),
                    transparent: Some(TRANSPARENT),
                    ..::gif::Frame::default()
                }
            }
        };
        let frame = ::gif::Frame {
            delay: self.delay_centis,
            dispose: ::gif::DisposalMethod::Keep,
            ..frame
        };
        self.send(Job::Frame(frame))?;
        std::mem::swap(&mut self.indices, &mut self.shown);
        self.shown_rgb = image.rgb;
        Ok(())
    }

    /// The palette indices of `image` into `indices`. A row as it was in the frame before
    /// takes that frame's indices, a row like the one above it that row's; other pixels are
    /// looked up in the palette, once for a run of one colour.
    fn index(&mut self, image: &Image) {
        let width = usize::from(self.width);
        self.indices.resize(width * usize::from(self.height), 0);
        let mut last = ([0u8; 3], self.palette.index([0; 3]));
        let rows = image.rgb.chunks_exact(3 * width);
        for (y, row) in rows.enumerate() {
            let (done, rest) = self.indices.split_at_mut(y * width);
            let out = &mut rest[..width];
            let before = self.shown_rgb.get(y * 3 * width..(y + 1) * 3 * width);
            if before == Some(row) {
                out.copy_from_slice(&self.shown[y * width..(y + 1) * width]);
            } else if y > 0 && image.rgb[(y - 1) * 3 * width..y * 3 * width] == *row {
                out.copy_from_slice(&done[(y - 1) * width..]);
            } else {
                for (index, p) in out.iter_mut().zip(row.chunks_exact(3)) {
                    let c = [p[0], p[1], p[2]];
                    if c != last.0 {
                        last = (c, self.palette.index(c));
                    }
                    *index = last.1;
                }
            }
        }
    }

    /// The rectangle `(left, top, width, height)` of the pixels whose indices differ from
    /// the frame shown before (at least one pixel); `None` for the first frame.
    fn changed(&self) -> Option<(usize, usize, usize, usize)> {
        if self.shown.is_empty() {
            return None;
        }
        let width = usize::from(self.width);
        let rows = self
            .indices
            .chunks_exact(width)
            .zip(self.shown.chunks_exact(width));
        let (mut left, mut right, mut top, mut bottom) = (width, 0, usize::MAX, 0);
        for (y, (new, old)) in rows.enumerate() {
            // Most rows are as they were: compared at memory speed first.
            if new == old {
                continue;
            }
            if let Some((first, last)) = differing(new, old) {
                (left, right) = (left.min(first), right.max(last));
                (top, bottom) = (top.min(y), y);
            }
        }
        if top == usize::MAX {
            // Nothing changed: one transparent pixel keeps the frame's time.
            return Some((0, 0, 1, 1));
        }
        Some((left, top, right + 1 - left, bottom + 1 - top))
    }

    /// Writes the trailer and flushes the file.
    pub fn finish(mut self) -> io::Result<()> {
        let Some(worker) = self.worker.take() else {
            return Err(self.stopped());
        };
        let encoder = worker.stop(&self.path)?;
        let mut sink = encoder.into_inner().map_err(|e| with_path(&self.path, e))?;
        sink.flush().map_err(|e| with_path(&self.path, e))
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
        gif.index(&image);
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
            gif.add_frame(image).unwrap();
        }
        let wrong = render_pile(&pile, None, Some(11), &opts);
        assert_eq!(
            gif.add_frame(wrong).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
        gif.finish().unwrap();

        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"GIF89a"));
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(bytes.as_slice()).unwrap();
        assert_eq!((decoder.width(), decoder.height()), (20, 10));
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            assert_eq!(frame.delay, 5);
        }
        let shown = shown_frames(&path);
        assert_eq!(shown.len(), 3);
        for frame in shown {
            // The bottom right pixel is substrate.
            assert_eq!(frame[frame.len() - 3..], SUBSTRATE_COLOUR);
        }
        std::fs::remove_file(&path).unwrap();

        let too_wide = GifWriter::create(&temp_path("wide.gif"), 70_000, 10, 5, &[]);
        assert_eq!(too_wide.err().unwrap().kind(), io::ErrorKind::InvalidInput);
    }

    /// Frames of a pile-like picture: a few colours, and between frames changes here and
    /// there (none, one pixel in a corner, a band, everything), mixed shades among them.
    fn changing_frames(width: u32, height: u32) -> Vec<Image> {
        let colours = lattice_colours(3);
        let mut seed = 7u64;
        let mut next = move |n: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % n
        };
        let mut rgb: Vec<u8> = (0..width * height)
            .flat_map(|_| colours[next(colours.len() as u64) as usize])
            .collect();
        let mut frames = Vec::new();
        for k in 0..12u32 {
            let pixels = (width * height) as usize;
            let changes: Vec<usize> = match k % 4 {
                0 => Vec::new(),
                1 => vec![pixels - 1],
                2 => (0..40).map(|_| next(pixels as u64) as usize).collect(),
                _ => (0..pixels).collect(),
            };
            for p in changes {
                let c = if next(3) == 0 {
                    [next(256) as u8, next(256) as u8, next(256) as u8]
                } else {
                    colours[next(colours.len() as u64) as usize]
                };
                rgb[3 * p..3 * p + 3].copy_from_slice(&c);
            }
            frames.push(Image {
                width,
                height,
                rgb: rgb.clone(),
            });
        }
        frames
    }

    /// Every frame of the GIF at `path` as shown: each drawn over the one before.
    fn shown_frames(path: &Path) -> Vec<Vec<u8>> {
        let bytes = std::fs::read(path).unwrap();
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(bytes.as_slice()).unwrap();
        let w = usize::from(decoder.width());
        let mut canvas = vec![0u8; 3 * w * usize::from(decoder.height())];
        let mut shown = Vec::new();
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            assert_eq!(frame.dispose, ::gif::DisposalMethod::Keep);
            let (left, top) = (usize::from(frame.left), usize::from(frame.top));
            for (y, row) in frame
                .buffer
                .chunks_exact(4 * usize::from(frame.width))
                .enumerate()
            {
                for (x, p) in row.chunks_exact(4).enumerate() {
                    if p[3] != 0 {
                        let at = 3 * ((top + y) * w + left + x);
                        canvas[at..at + 3].copy_from_slice(&p[..3]);
                    }
                }
            }
            shown.push(canvas.clone());
        }
        shown
    }

    #[test]
    fn frames_of_changes_decode_to_exactly_the_frames_given() {
        let (width, height) = (37, 23);
        let frames = changing_frames(width, height);
        let path = temp_path("changes.gif");
        let pure = lattice_colours(3);
        let mut gif = GifWriter::create(&path, width, height, 4, &pure).unwrap();
        let palette = Palette::new(&pure);
        let expected: Vec<Vec<u8>> = frames
            .iter()
            .map(|f| {
                f.rgb
                    .chunks_exact(3)
                    .flat_map(|p| palette.colours[usize::from(palette.index([p[0], p[1], p[2]]))])
                    .collect()
            })
            .collect();
        for frame in frames.clone() {
            gif.add_frame(frame).unwrap();
        }
        gif.finish().unwrap();
        let shown = shown_frames(&path);
        assert_eq!(shown.len(), frames.len());
        for (k, (shown, expected)) in shown.iter().zip(&expected).enumerate() {
            assert!(shown == expected, "frame {k} is not shown as given");
        }
        // The pure colours are shown exactly.
        for (frame, shown) in frames.iter().zip(&shown) {
            for (p, q) in frame.rgb.chunks_exact(3).zip(shown.chunks_exact(3)) {
                if pure.iter().any(|c| c == p) {
                    assert_eq!(p, q);
                }
            }
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_resumed_gif_is_the_gif_written_at_once() {
        let (width, height) = (29, 17);
        let frames = changing_frames(width, height);
        let pure = lattice_colours(3);
        let whole = temp_path("whole.gif");
        let mut gif = GifWriter::create(&whole, width, height, 4, &pure).unwrap();
        for frame in frames.clone() {
            gif.add_frame(frame).unwrap();
        }
        gif.finish().unwrap();
        for stop in [1, 5, 6] {
            let path = temp_path("resumed.gif");
            let mut gif = GifWriter::create(&path, width, height, 4, &pure).unwrap();
            for frame in frames[..stop].iter().cloned() {
                gif.add_frame(frame).unwrap();
            }
            let length = gif.written().unwrap() as usize;
            drop(gif);
            let written = std::fs::read(&path).unwrap()[..length].to_vec();
            let mut gif = GifWriter::resume(&path, (width, height), 4, &pure, &written).unwrap();
            for frame in frames[stop..].iter().cloned() {
                gif.add_frame(frame).unwrap();
            }
            gif.finish().unwrap();
            assert!(
                std::fs::read(&path).unwrap() == std::fs::read(&whole).unwrap(),
                "resumed after {stop} frames"
            );
            std::fs::remove_file(&path).unwrap();
        }
        std::fs::remove_file(&whole).unwrap();
    }
}
