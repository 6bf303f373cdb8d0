//! A lattice run: the automaton with progress and frames, then `pile.npy`, `pile.png`.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use std::io::Write;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use strata_core::analysis::StepFronts;
use strata_core::lattice::{Lattice, LatticeParams, LatticeStop, StopReason};
use strata_core::Observer;
use strata_files::config::{Every, FrameSchedule, ResolvedStop};
use strata_files::npy;
use strata_files::summary::{self, Grains, LatticeRecord, ModelRecord, PileRecord, Size};

use super::{
    picture_options, restore_files, write_file, Frames, FramesState, ModelRun, SavedState, Session,
    Snapshot, Start,
};
use crate::progress::{Position, Progress};
use crate::render::{self, CellWindow, PictureOptions, Reduction};

/// A lattice run's checkpointed state: the model, the front of its rolling stream after
/// every step so far, its animation.
#[derive(Deserialize)]
pub(super) struct LatticeState {
    lattice: Lattice,
    fronts: Vec<u32>,
    frames: Option<FramesState>,
}

/// [`LatticeState`] borrowed from a running run: the same encoding, nothing copied.
#[derive(Serialize)]
struct LatticeStateRef<'a> {
    lattice: &'a Lattice,
    fronts: &'a [u32],
    frames: Option<FramesState>,
}

impl SavedState for LatticeState {
    type Params = LatticeParams;

    fn check(&self, params: &LatticeParams) -> Result<()> {
        anyhow::ensure!(
            self.lattice.params() == params,
            "its model's parameters are not those of its configuration"
        );
        anyhow::ensure!(
            self.fronts.len() as u64 == self.lattice.steps(),
            "its record of the front does not cover its steps"
        );
        Ok(self.lattice.check()?)
    }
}

pub(super) fn run(
    session: &Session,
    params: &LatticeParams,
    stop: &LatticeStop,
    progress: Progress,
    start: Start<LatticeState>,
) -> Result<ModelRun> {
    let (dir, output) = (session.dir, session.output);
    let mut files = vec!["pile.npy".to_string()];
    let (mut lattice, fronts, frames) = match start {
        Start::Fresh => {
            let frames = match output.frames_every {
                Some(_) if output.pictures => {
                    let options = picture_options(output, output.frame_pixels, Reduction::Mean);
                    let rows = frame_rows(params, stop);
                    let size = render::canvas_size(params.columns, rows, &options);
                    Some(Frames::create(
                        dir,
                        output,
                        (size, rows.into()),
                        params.species(),
                        &mut files,
                    )?)
                }
                _ => None,
            };
            (Lattice::new(params.clone()), Vec::new(), frames)
        }
        Start::Resumed {
            state,
            files: saved,
            was,
        } => {
            refuse_shortening(&state.lattice, stop, &was)?;
            let gif = restore_files(dir, saved)?;
            let frames = match (state.frames, gif) {
                (Some(frames), Some(gif)) => Some(Frames::resume(
                    dir,
                    output,
                    frames,
                    params.species(),
                    &gif,
                    &mut files,
                )?),
                _ => None,
            };
            (state.lattice, state.fronts, frames)
        }
    };
    let frames = match (frames, output.frames_every) {
        (Some(frames), Some(schedule)) => Some(FrameRecorder {
            rows: frames.state().rows as u32,
            frames,
            every: frame_interval(schedule, params, stop, output.max_frames),
            options: picture_options(output, output.frame_pixels, Reduction::Mean),
        }),
        _ => None,
    };
    let checkpoint_every = match output.checkpoint_every {
        Some(Every::Steps(k)) => Some(k),
        _ => None,
    };
    let mut progress = progress;
    progress.begin(
        Position {
            fraction: lattice.fraction_done(stop),
            done: lattice.steps() as f64,
        },
        "steps",
    );
    let mut observer = RunObserver {
        progress,
        frames,
        stop: *stop,
        error: None,
        fronts,
        session,
        checkpoint_every,
        recording: Duration::ZERO,
    };
    let start = Instant::now();
    let reason = lattice.run(stop, &mut observer);
    // The steps and the front recorded after each: not the frames, checkpoints and
    // progress recorded between them.
    let simulated = start.elapsed().saturating_sub(observer.recording);
    observer.progress.finish(reason != StopReason::Interrupted);
    if let Some(error) = observer.error.take() {
        return Err(error);
    }
    // The final checkpoint, from which a finished run is extended or an interrupted one
    // resumed, holds the animation as it is before its trailer.
    let final_snapshot = observer.snapshot()?;
    let frame_count = match observer.frames {
        Some(recorder) => Some((recorder.frames.finish()?, recorder.every)),
        None => None,
    };

    let pile = lattice.pile();
    write_file(&dir.file("pile.npy"), |out| npy::write_pile(out, pile))?;
    let picture = if output.pictures {
        let options = PictureOptions {
            window: output.window.map(|w| CellWindow {
                columns: w
                    .columns
                    .map_or((0, params.columns), |[a, b]| (a as usize - 1, b as usize)),
                rows: w.rows.map(|[c, d]| (c, d)),
            }),
            ..picture_options(output, output.picture_pixels, Reduction::Dominant)
        };
        let picture = render::render_pile(pile, None, None, &options);
        render::write_png(&dir.file("pile.png"), &picture)?;
        files.insert(1, "pile.png".to_string());
        Some(Size {
            width: picture.width,
            height: picture.height,
        })
    } else {
        None
    };

    let census = lattice.census();
    let record = LatticeRecord {
        steps: lattice.steps(),
        stop_reason: reason,
        grains: Grains::of(
            census.poured.clone(),
            census.static_.clone(),
            census.rolling.clone(),
            census.outflow.clone(),
        ),
        substrate_grains: params.columns as u64 * u64::from(params.substrate),
        pile: PileRecord {
            columns: params.columns,
            height: pile.max_height(),
            height_at_column_1: pile.heights()[0],
            runs: pile.run_count(),
        },
    };
    let frames = frame_count.map(|(count, every)| summary::Frames {
        every: Some(Every::Steps(every)),
        count,
    });
    // The kink: the downstream end of the rolling stream, every step, streamed (a run of
    // millions of steps writes tens of MB).
    write_file(&dir.file("series.csv"), |out| {
        // Millions of rows of two integers: formatted by hand, a few times faster than
        // through `write!`.
        let mut line = Vec::with_capacity(48);
        out.write_all(b"step,front\n")?;
        for (step, &front) in observer.fronts.iter().enumerate() {
            line.clear();
            push_decimal(&mut line, step as u64 + 1);
            line.push(b',');
            push_decimal(&mut line, u64::from(front));
            line.push(b'\n');
            out.write_all(&line)?;
        }
        Ok(())
    })?;
    files.push("series.csv".into());
    let front = StepFronts(std::mem::take(&mut observer.fronts));
    let flux = params.flux() as f64;
    let findings = strata_core::analysis::lattice_run(pile, Some(&front), flux);
    if output.pictures {
        super::plot_findings(dir, &mut files, &findings, &front, 1.0, ("column", "step"))?;
    }
    session.checkpoint(
        "lattice",
        format!("step {}", lattice.steps()),
        &Snapshot {
            state: LatticeStateRef {
                lattice: &lattice,
                fronts: &front.0,
                frames: final_snapshot.state,
            },
            files: final_snapshot.files,
        },
    )?;
    let headline = format!(
        "{}, {} steps, {} static grains, stopped by {}",
        super::describe(&findings),
        lattice.steps(),
        census.static_.iter().sum::<u64>(),
        match reason {
            StopReason::MaxHeight => "max_height",
            StopReason::Steps => "steps",
            StopReason::Interrupted => "an interruption",
        }
    );
    Ok(ModelRun {
        interrupted: reason == StopReason::Interrupted,
        record: ModelRecord::Lattice(record),
        findings,
        picture,
        frames,
        files,
        headline,
        simulation_time: simulated.as_secs_f64(),
    })
}

/// Fails unless a run to `stop` would have come to `lattice`, a checkpoint of a run to
/// `was`, without stopping before: a run is continued or extended, never shortened. Column
/// 1 only grows, and the stop is checked before each step, so a run to `was` stood below
/// its own `max_height` until the checkpoint's last step; of a lower `max_height` that
/// column 1 has reached, it cannot be told whether the run would have stopped earlier.
fn refuse_shortening(lattice: &Lattice, stop: &LatticeStop, was: &ResolvedStop) -> Result<()> {
    let steps = lattice.steps();
    if let Some(limit) = stop.steps().filter(|&limit| limit < steps) {
        anyhow::bail!(
            "the checkpoint is at step {steps}, past stop.steps = {limit}: a run can be \
             continued or extended, not shortened"
        );
    }
    let h1 = lattice.pile().heights()[0];
    if let Some(limit) = stop.max_height() {
        let raised = was.max_height.is_some_and(|before| limit >= before);
        if h1 >= limit && !raised {
            anyhow::bail!(
                "the checkpoint is at step {steps}, where column 1 is {h1} high, at or past \
                 stop.max_height = {limit}: a run can be continued or extended, not shortened"
            );
        }
    }
    Ok(())
}

/// Appends the decimal digits of `n`.
fn push_decimal(out: &mut Vec<u8>, mut n: u64) {
    let mut digits = [0u8; 20];
    let mut k = digits.len();
    loop {
        k -= 1;
        digits[k] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[k..]);
}

/// Steps between frames: `frames_every`, or for `"auto"` the steps of the run (at most
/// [`run_steps`]) over `max_frames`, rounded up so the frames cover the whole run.
fn frame_interval(
    schedule: FrameSchedule,
    params: &LatticeParams,
    stop: &LatticeStop,
    max_frames: u32,
) -> u64 {
    match schedule {
        FrameSchedule::Every(Every::Steps(k)) => k,
        FrameSchedule::Every(Every::Time(_)) | FrameSchedule::Auto(_) => run_steps(params, stop)
            .div_ceil(u64::from(max_frames))
            .max(1),
    }
}

/// The steps of a run, from its stop: `stop.steps`, or fewer, those a wall pile takes to
/// bring column 1 to `max_height`. A pile of apex height `h` (above the substrate) and
/// slope `s` holds `h^2 / (2 s)` grains while its toe is short of the far wall, `L h - s
/// L^2 / 2` after; `s` is taken as the smallest repose slope less the slope noise, so that
/// a run no flatter than that ends within the estimate (erring towards frames that cover
/// the whole run, fewer of them). The same on every machine: a resumed run gets the same.
fn run_steps(params: &LatticeParams, stop: &LatticeStop) -> u64 {
    let by_height = stop.max_height().map(|h| {
        let apex = f64::from(h.saturating_sub(params.substrate));
        let smallest = params.slopes.iter().flatten().copied().min().unwrap_or(0);
        let s = f64::from(smallest.saturating_sub(params.slope_noise));
        let l = params.columns as f64;
        let grains = if apex <= s * l {
            apex * apex / (2.0 * s)
        } else {
            l * apex - s * l * l / 2.0
        };
        (grains / params.flux() as f64).ceil() as u64
    });
    // A stop has one limit or both.
    match (by_height, stop.steps()) {
        (Some(a), Some(b)) => a.min(b),
        (a, b) => a.or(b).unwrap_or(1),
    }
}

/// Rows every animation frame shows: the tallest the pile can get, plus a packet.
fn frame_rows(params: &LatticeParams, stop: &LatticeStop) -> u32 {
    let pour = params.flux();
    let l = params.columns as u64;
    let by_height = stop.max_height().map(|h| u64::from(h) + 2);
    let by_steps = stop.steps().map(|s| {
        // A pile of A grains at slope at most s + 1 is no taller than its triangle (before
        // it reaches the wall) or its trapezoid (after).
        let grains = s.saturating_mul(pour) as f64;
        let slope = f64::from(params.max_slope()) + 1.0;
        let triangle = (2.0 * grains * slope).sqrt();
        let trapezoid = grains / l as f64 + slope * l as f64 / 2.0;
        u64::from(params.substrate) + triangle.min(trapezoid).min(grains).ceil() as u64
    });
    let rows = match (by_height, by_steps) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => u64::from(params.substrate),
    };
    (rows + pour).min(u64::from(u32::MAX)) as u32
}

/// Progress, frames, checkpoints and the position of the kink, seen after every step; an
/// interruption stops the run after the step.
struct RunObserver<'a> {
    progress: Progress,
    frames: Option<FrameRecorder>,
    stop: LatticeStop,
    error: Option<anyhow::Error>,
    /// Per step, the column (from 1) of the downstream end of the rolling stream; 0 when
    /// nothing rolls.
    fronts: Vec<u32>,
    session: &'a Session<'a>,
    checkpoint_every: Option<u64>,
    /// Time spent recording (frames, checkpoints, progress), not simulating.
    recording: Duration,
}

impl RunObserver<'_> {
    /// The animation's part of a checkpoint now.
    fn snapshot(&mut self) -> Result<Snapshot<Option<FramesState>>> {
        Ok(match &mut self.frames {
            Some(recorder) => Snapshot {
                state: Some(recorder.frames.state()),
                files: recorder.frames.files()?,
            },
            None => Snapshot {
                state: None,
                files: Vec::new(),
            },
        })
    }

    fn checkpoint(&mut self, lattice: &Lattice) -> Result<()> {
        let frames = self.snapshot()?;
        self.session
            .checkpoint(
                "lattice",
                format!("step {}", lattice.steps()),
                &Snapshot {
                    state: LatticeStateRef {
                        lattice,
                        fronts: &self.fronts,
                        frames: frames.state,
                    },
                    files: frames.files,
                },
            )
            .context("cannot write the checkpoint")?;
        Ok(())
    }
}

impl Observer<Lattice> for RunObserver<'_> {
    fn after_step(&mut self, lattice: &Lattice) -> ControlFlow<()> {
        let steps = lattice.steps();
        self.fronts
            .push(lattice.front().map_or(0, |i| i as u32 + 1));
        if let Some(frames) = self.frames.as_mut().filter(|f| f.due(steps)) {
            let begun = Instant::now();
            let added = frames.add(lattice);
            self.recording += begun.elapsed();
            if let Err(e) = added {
                self.error = Some(e);
                return ControlFlow::Break(());
            }
        }
        if crate::interrupt::requested() {
            return ControlFlow::Break(());
        }
        if self
            .checkpoint_every
            .is_some_and(|k| steps.is_multiple_of(k))
        {
            let begun = Instant::now();
            let written = self.checkpoint(lattice);
            self.recording += begun.elapsed();
            if let Err(e) = written {
                self.error = Some(e);
                return ControlFlow::Break(());
            }
        }
        // The estimate reads the whole pile: only for a progress that is shown.
        if steps.is_multiple_of(4096) && self.progress.is_shown() {
            let begun = Instant::now();
            let at = Position {
                fraction: lattice.fraction_done(&self.stop),
                done: steps as f64,
            };
            let h1 = lattice.pile().heights()[0];
            self.progress
                .update(at, || format!("step {steps}, h1 = {h1}"));
            self.recording += begun.elapsed();
        }
        ControlFlow::Continue(())
    }
}

/// Records the pile, rolling grains included, every `every` steps.
struct FrameRecorder {
    frames: Frames,
    every: u64,
    rows: u32,
    options: PictureOptions,
}

impl FrameRecorder {
    /// Whether a frame is to be recorded after step `steps`.
    fn due(&self, steps: u64) -> bool {
        steps.is_multiple_of(self.every) && self.frames.open()
    }

    /// Records the frame of the pile now.
    fn add(&mut self, lattice: &Lattice) -> Result<()> {
        let frame = render::render_pile(
            lattice.pile(),
            Some(lattice.rolling()),
            Some(self.rows),
            &self.options,
        );
        self.frames
            .add(&frame, || format!("step {}", lattice.steps()))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn decimals() {
        let mut out = Vec::new();
        for n in [0, 7, 10, 1234567890, u64::MAX] {
            super::push_decimal(&mut out, n);
            out.push(b' ');
        }
        assert_eq!(out, b"0 7 10 1234567890 18446744073709551615 ");
    }
}
