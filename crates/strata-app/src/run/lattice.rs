//! A lattice run: the automaton driven to its stop, with its animation and checkpoints
//! where it writes a folder, then `pile.npy`, `pile.png`, `series.csv` and the plots.

use anyhow::Result;
use strata_core::analysis::StepFronts;
use strata_core::lattice::{Lattice, LatticeParams, LatticeStop, StopReason};
use strata_core::model::Model;
use strata_files::config::{Every, FrameSchedule, OutputOptions, ResolvedStop};
use strata_files::npy;
use strata_files::summary::{self, Grains, LatticeRecord, ModelRecord, PileRecord, Size};

use super::checkpoint::{Session, Start};
use super::driver::{drive, Checkpoints, Recorder, RunModel, Schedule};
use super::frames::{self, FrameRecorder, Framed, Frames};
use super::live::{Live, LiveRecorder};
use super::{exports, picture_options, write_file, Ended, ModelRun};
use crate::interrupt::Cancel;
use crate::progress::Progress;
use crate::render::annotate::{Annotation, Chrome};
use crate::render::{self, CellWindow, FrameBefore, Image, PictureOptions, Reduction};

impl RunModel for Lattice {
    const UNITS: &'static str = "steps";
    // The estimate of the fraction done reads the whole pile.
    const PROGRESS_EVERY: u64 = 4096;

    fn steps(&self) -> u64 {
        Lattice::steps(self)
    }

    fn at(&self) -> String {
        format!("step {}", self.steps())
    }

    fn detail(&self, _: &LatticeStop) -> String {
        let h1 = self.pile().heights()[0];
        format!("step {}, h1 = {h1}", self.steps())
    }

    fn interval(every: Every) -> Option<f64> {
        match every {
            Every::Steps(k) => Some(k as f64),
            Every::Time(_) => None,
        }
    }
}

impl Framed for Lattice {
    /// The pile with its rolling grains.
    fn frame(&self, rows: u64, options: &PictureOptions, _: &mut Option<FrameBefore>) -> Image {
        let rows = u32::try_from(rows).unwrap_or(u32::MAX);
        render::render_pile(self.pile(), Some(self.rolling()), Some(rows), options)
    }

    fn frame_layout(&self, rows: u64, options: &PictureOptions) -> ((u32, u32), Annotation) {
        let (columns, species) = (self.params().columns, self.params().species());
        let canvas = u32::try_from(rows).unwrap_or(u32::MAX);
        let annotation = Annotation::lattice(
            species,
            (0, columns),
            (0, rows),
            options.stretch,
            true,
            self.params().substrate > 0,
        );
        (render::canvas_size(columns, canvas, options), annotation)
    }

    fn frame_note(&self) -> String {
        self.at()
    }

    fn front_now(&self) -> f64 {
        self.front().map_or(0.0, |i| i as f64 + 1.0)
    }
}

/// `pile.png`: the pile of `lattice` drawn with `options` (its window, if any), in its
/// frame of axes and legend where `output` annotates pictures.
fn pile_picture(lattice: &Lattice, output: &OutputOptions, options: &PictureOptions) -> Image {
    let (pile, params) = (lattice.pile(), lattice.params());
    let drawn = render::render_pile(pile, None, None, options);
    if !output.annotate {
        return drawn;
    }
    let (c0, c1) = options.window.map_or((0, params.columns), |w| w.columns);
    let rows = options.window.and_then(|w| w.rows).unwrap_or_else(|| {
        let top = pile.heights()[c0..c1].iter().max().copied().unwrap_or(0);
        (0, u64::from(top).max(1))
    });
    let annotation = Annotation::lattice(
        params.species(),
        (c0, c1),
        rows,
        options.stretch,
        false,
        params.substrate > 0,
    );
    Chrome::new((drawn.width, drawn.height), &annotation).frame(&drawn, None)
}

/// Runs a lattice from `start` to `stop`: into `session`'s folder where there is one, else
/// in memory, drawing nothing.
pub(super) fn run(
    session: Option<&Session>,
    params: &LatticeParams,
    stop: &LatticeStop,
    progress: Progress,
    start: Start<Lattice>,
    cancel: &Cancel,
    live: Option<(&dyn Live, &OutputOptions)>,
) -> Result<ModelRun> {
    let mut files = Vec::new();
    if session.is_some() {
        files.push("pile.npy".to_string());
    }
    let frame_options =
        session.map(|s| picture_options(s.output, s.output.frame_pixels, Reduction::Mean));
    let (lattice, fronts, frames) = match start {
        Start::Fresh => {
            let lattice = Lattice::new(params.clone());
            let frames = match (session, &frame_options) {
                (Some(session), Some(options))
                    if session.output.pictures && session.output.frames_every.is_some() =>
                {
                    let rows = frame_rows(params, stop);
                    let (size, _) = frames::layout(&lattice, session.output, rows.into(), options);
                    Some(Frames::create(
                        session.dir,
                        session.output,
                        (size, rows.into()),
                        params.species(),
                        &mut files,
                    )?)
                }
                _ => None,
            };
            (lattice, StepFronts::default(), frames)
        }
        Start::Resumed {
            run,
            files: saved,
            was,
        } => {
            refuse_shortening(&run.model, stop, &was)?;
            let frames = Frames::reopen(
                session,
                saved,
                run.frames,
                params.species(),
                true,
                &mut files,
            )?;
            (run.model, run.record, frames)
        }
    };
    let position = lattice.position();
    let mut frames = match (frames, session, frame_options) {
        (Some(frames), Some(session), Some(options)) => {
            let every = session.output.frames_every.map_or(1, |schedule| {
                frame_interval(schedule, params, stop, session.output.max_frames)
            });
            Some(FrameRecorder::new(
                frames,
                Schedule::new(every as f64, position),
                options,
                &lattice,
                session.output,
            ))
        }
        _ => None,
    };
    let checkpoints = Checkpoints::of::<Lattice>(session, position);
    let mut recorders: Vec<&mut dyn Recorder<Lattice>> = Vec::new();
    if let Some(frames) = frames.as_mut() {
        recorders.push(frames);
    }
    let mut live = live.map(|(live, output)| {
        LiveRecorder::new(
            live,
            &lattice,
            stop,
            output,
            frame_rows(params, stop).into(),
        )
    });
    if let Some(live) = live.as_mut() {
        recorders.push(live);
    }
    let ran = drive(
        lattice,
        fronts,
        stop,
        &mut recorders,
        progress,
        checkpoints,
        cancel,
    )?;
    drop(recorders);
    let frame_count = match frames {
        Some(recorder) => Some(summary::Frames {
            every: Some(Every::Steps(recorder.schedule.every() as u64)),
            count: recorder.frames.finish()?,
        }),
        None => None,
    };
    let reason = match ran.model.stop_reason(stop) {
        _ if ran.interrupted => StopReason::Interrupted,
        Some(reason) => reason,
        None => StopReason::Interrupted,
    };
    let (lattice, front) = (&ran.model, &ran.record);
    let pile = lattice.pile();
    let mut picture = None;
    if let Some(session) = session {
        let (dir, output) = (session.dir, session.output);
        write_file(&dir.file("pile.npy"), |out| npy::write_pile(out, pile))?;
        if output.pictures {
            let options = PictureOptions {
                window: output.window.map(|w| CellWindow {
                    columns: w
                        .columns
                        .map_or((0, params.columns), |[a, b]| (a as usize - 1, b as usize)),
                    rows: w.rows.map(|[c, d]| (c, d)),
                }),
                ..picture_options(output, output.picture_pixels, Reduction::Dominant)
            };
            let drawn = pile_picture(lattice, output, &options);
            render::write_png(&dir.file("pile.png"), &drawn)?;
            files.insert(1, "pile.png".to_string());
            picture = Some(Size {
                width: drawn.width,
                height: drawn.height,
            });
        }
        exports::write(dir, exports::LATTICE, lattice, front, &mut files)?;
    }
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
    let flux = params.flux() as f64;
    let findings = strata_core::analysis::lattice_findings(pile, Some(front), flux);
    if let Some(session) = session {
        if session.output.pictures {
            // Columns numbered from 1, as the run file numbers them.
            let fractions = strata_core::analysis::species_fractions(pile);
            super::plot_findings(
                session.dir,
                &mut files,
                &findings,
                front,
                super::ProfilePlot {
                    x_of: &|i| (i + 1) as f64,
                    fractions: Some(&fractions),
                },
                ("column", "step"),
            )?;
        }
        session.last_checkpoint(&ran)?;
    }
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
        interrupted: ran.interrupted,
        record: ModelRecord::Lattice(record),
        findings,
        picture,
        frames: frame_count,
        files,
        headline,
        simulation_time: ran.simulation_time,
        ended: Ended::Lattice {
            lattice: Box::new(ran.model),
            fronts: ran.record,
        },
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
