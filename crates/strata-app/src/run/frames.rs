//! A run's animation: `dynamics.gif` written as the run goes (and numbered PNGs if
//! asked), resumable from a checkpoint, and the recorder that draws its frames at their
//! schedule for either model.

use std::path::PathBuf;

use anyhow::{Context, Result};
use strata_files::checkpoint::FramesState;
use strata_files::config::OutputOptions;

use super::checkpoint::{restore_files, Saved, Session};
use super::driver::{Recorder, RunModel, Schedule};
use crate::output::OutputDir;
use crate::render::annotate::{Annotation, Chrome};
use crate::render::{self, FrameBefore, GifWriter, Image, PictureOptions};

/// A model whose state the animation draws.
pub trait Framed {
    /// The frame of the run now, `rows` rows high (rolling grains or layers included);
    /// `before` is what the model kept of the frame before (drawn the same without it).
    fn frame(&self, rows: u64, options: &PictureOptions, before: &mut Option<FrameBefore>)
        -> Image;

    /// The size of the frames `rows` rows high, and what is written around them.
    fn frame_layout(&self, rows: u64, options: &PictureOptions) -> ((u32, u32), Annotation);

    /// What a frame of the run now says of it: its step or its time.
    fn frame_note(&self) -> String;

    /// The front of the rolling stream now (the kink): the column from 1 (0 with no
    /// stream), or `x`.
    fn front_now(&self) -> f64;
}

/// The size of the animation's frames `rows` rows high drawn with `options`, and the
/// frame around them where the run annotates its pictures (`output.annotate`).
pub fn layout(
    model: &impl Framed,
    output: &OutputOptions,
    rows: u64,
    options: &PictureOptions,
) -> ((u32, u32), Option<Chrome>) {
    let (size, annotation) = model.frame_layout(rows, options);
    if !output.annotate {
        return (size, None);
    }
    let chrome = Chrome::new(size, &annotation);
    (chrome.size(), Some(chrome))
}

/// Draws the animation's frames of a model, `rows` high: the model's picture with
/// `options`, in its frame (with the step or time) where the run annotates its pictures;
/// the animation and the live view both draw through one.
pub struct FrameDrawer {
    options: PictureOptions,
    rows: u64,
    /// The frame around each picture; none for bare pictures.
    chrome: Option<Chrome>,
    /// What the model kept of the frame before.
    before: Option<FrameBefore>,
}

impl FrameDrawer {
    /// Frames of `model` `rows` high, drawn with `options`, annotated as `output` says.
    pub fn new(
        model: &impl Framed,
        output: &OutputOptions,
        rows: u64,
        options: PictureOptions,
    ) -> Self {
        let (_, chrome) = layout(model, output, rows, &options);
        FrameDrawer {
            options,
            rows,
            chrome,
            before: None,
        }
    }

    /// The frame of `model` now.
    pub fn draw(&mut self, model: &impl Framed) -> Image {
        let frame = model.frame(self.rows, &self.options, &mut self.before);
        match &self.chrome {
            Some(chrome) => chrome.frame(&frame, Some(&model.frame_note())),
            None => frame,
        }
    }
}

/// Draws a frame of the run at every multiple of `schedule` until the animation is full.
pub struct FrameRecorder {
    pub frames: Frames,
    pub schedule: Schedule,
    drawer: FrameDrawer,
}

impl FrameRecorder {
    /// Records into `frames` at `schedule`, drawing `model`'s frames with `options`, in
    /// their frame where `output` annotates pictures.
    pub fn new(
        frames: Frames,
        schedule: Schedule,
        options: PictureOptions,
        model: &impl Framed,
        output: &OutputOptions,
    ) -> Self {
        let drawer = FrameDrawer::new(model, output, frames.state.rows, options);
        FrameRecorder {
            frames,
            schedule,
            drawer,
        }
    }
}

impl<M: RunModel + Framed> Recorder<M> for FrameRecorder {
    fn due(&self, model: &M) -> bool {
        self.schedule.due(model.position()) && self.frames.open()
    }

    fn record(&mut self, model: &M) -> Result<()> {
        self.schedule.pass(model.position());
        let frame = self.drawer.draw(model);
        self.frames.add(frame, || model.at())
    }

    fn save(&mut self, saved: &mut Saved) -> Result<()> {
        saved.files.extend(self.frames.files()?);
        saved.frames = Some(self.frames.state());
        Ok(())
    }
}

/// Frames of an animation: an animated GIF written as the run goes, and numbered PNGs if
/// asked; at most `output.max_frames`.
pub struct Frames {
    gif: GifWriter,
    pngs: Option<PathBuf>,
    max_frames: u32,
    /// The frames so far and the canvas, as a checkpoint holds them.
    state: FramesState,
}

impl Frames {
    /// Opens `dynamics.gif` (and `frames/`) in `dir`, for frames of `width x height` showing
    /// `rows` rows of a pile of `species` species (the continuum's: 2); adds their names
    /// to `files`.
    pub fn create(
        dir: &OutputDir,
        output: &OutputOptions,
        ((width, height), rows): ((u32, u32), u64),
        species: usize,
        files: &mut Vec<String>,
    ) -> Result<Frames> {
        let state = FramesState {
            count: 0,
            width,
            height,
            rows,
        };
        Self::resume(dir, output, state, species, &[], files)
    }

    /// Reopens the animation of a resumed run at its checkpoint: `state.count` frames,
    /// `written` its bytes then (the frame PNGs are back in the folder already); with
    /// nothing written, a new animation.
    pub fn resume(
        dir: &OutputDir,
        output: &OutputOptions,
        state: FramesState,
        species: usize,
        written: &[u8],
        files: &mut Vec<String>,
    ) -> Result<Frames> {
        files.push("dynamics.gif".into());
        let pngs = if output.frame_pngs {
            files.push("frames/".into());
            Some(dir.subfolder("frames")?)
        } else {
            None
        };
        let delay = u16::try_from(output.frame_delay).unwrap_or(u16::MAX);
        let (path, size) = (dir.file("dynamics.gif"), (state.width, state.height));
        let colours = render::lattice_colours(species);
        let gif = if written.is_empty() {
            GifWriter::create(&path, size.0, size.1, delay, &colours)?
        } else {
            GifWriter::resume(&path, size, delay, &colours, written)?
        };
        Ok(Frames {
            gif,
            pngs,
            max_frames: output.max_frames,
            state,
        })
    }

    /// A resumed run's files put back into `session`'s folder from what its checkpoint
    /// `saved`, and its animation reopened where the checkpoint's `state` left it, if
    /// `wanted` (the run records frames); `None` for a run kept in memory.
    pub fn reopen(
        session: Option<&Session>,
        saved: Vec<(String, Vec<u8>)>,
        state: Option<FramesState>,
        species: usize,
        wanted: bool,
        files: &mut Vec<String>,
    ) -> Result<Option<Frames>> {
        let Some(session) = session else {
            return Ok(None);
        };
        let gif = restore_files(session.dir, saved)?;
        match (state, gif) {
            (Some(state), Some(gif)) if wanted => {
                let (dir, output) = (session.dir, session.output);
                Frames::resume(dir, output, state, species, &gif, files).map(Some)
            }
            _ => Ok(None),
        }
    }

    /// The frames so far and the canvas, for a checkpoint.
    pub fn state(&self) -> FramesState {
        self.state
    }

    /// The animation's files and their lengths so far, for a checkpoint.
    pub fn files(&mut self) -> Result<Vec<(String, u64)>> {
        let mut files = vec![("dynamics.gif".to_string(), self.gif.written()?)];
        if let Some(folder) = &self.pngs {
            for k in 1..=self.state.count {
                let name = format!("{k:05}.png");
                let path = folder.join(&name);
                let length = std::fs::metadata(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?
                    .len();
                files.push((format!("frames/{name}"), length));
            }
        }
        Ok(files)
    }

    /// Whether another frame may be recorded.
    pub fn open(&self) -> bool {
        self.state.count < self.max_frames
    }

    /// Adds a frame; `when` says where the run is, for the warning at the last one.
    pub fn add(&mut self, frame: Image, when: impl FnOnce() -> String) -> Result<()> {
        self.state.count += 1;
        if let Some(folder) = &self.pngs {
            render::write_png(&folder.join(format!("{:05}.png", self.state.count)), &frame)?;
        }
        self.gif.add_frame(frame)?;
        if self.state.count == self.max_frames {
            eprintln!(
                "strata: warning: recorded the maximum of {} frames (output.max_frames) at {}; \
                 the rest of the run is not in the animation (output.frames_every = \"auto\" \
                 spreads the frames over the whole run)",
                self.max_frames,
                when()
            );
        }
        Ok(())
    }

    /// Closes the animation; returns the number of frames.
    pub fn finish(self) -> Result<u32> {
        self.gif.finish()?;
        Ok(self.state.count)
    }
}
