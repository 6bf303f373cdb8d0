//! A continuum run: the solver driven to its stop, with its animation, profiles and
//! checkpoints where it writes a folder, then `deposit.npy`, `deposit.png`,
//! `profile.csv`, `series.csv` and the plots.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result};
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::model::ContinuumFronts;
use strata_files::config::{Every, FrameSchedule, OutputOptions};
use strata_files::npy;
use strata_files::summary::{
    self, Conservation, ContinuumRecord, ContinuumStopReason, DepositRecord, Grains, ModelRecord,
    Range, Size,
};
use strata_files::table::{self, Profile};

use super::checkpoint::{Saved, Session, Start};
use super::driver::{drive, Checkpoints, Recorder, RunModel, Schedule};
use super::frames::{self, FrameRecorder, Framed, Frames};
use super::live::{Live, LiveRecorder};
use super::{exports, picture_options, write_file, Ended, ModelRun};
use crate::interrupt::Cancel;
use crate::progress::Progress;
use crate::render::annotate::{Annotation, Chrome};
use crate::render::deposit::{deposit_size, render_deposit, render_deposit_frame};
use crate::render::FrameBefore;
use crate::render::{CellWindow, Image, PictureOptions, Reduction};

impl RunModel for Continuum {
    const UNITS: &'static str = "time units";
    const PROGRESS_EVERY: u64 = 256;

    fn steps(&self) -> u64 {
        Continuum::steps(self)
    }

    fn at(&self) -> String {
        format!("t = {}", self.time())
    }

    fn detail(&self, stop: &ContinuumStop) -> String {
        format!("t = {:.1} of {}", self.time(), stop.time())
    }

    fn interval(every: Every) -> Option<f64> {
        match every {
            Every::Time(t) => Some(t),
            Every::Steps(_) => None,
        }
    }
}

impl Framed for Continuum {
    /// The deposit with the rolling layers on top.
    fn frame(
        &self,
        rows: u64,
        options: &PictureOptions,
        before: &mut Option<FrameBefore>,
    ) -> Image {
        let dz = self.params().deposit_dz;
        render_deposit_frame(self, dz, rows as usize, options, before)
    }

    fn frame_layout(&self, rows: u64, options: &PictureOptions) -> ((u32, u32), Annotation) {
        let params = self.params();
        let size = deposit_size(params, params.deposit_dz, rows as usize, options);
        let annotation = Annotation::deposit(
            params.dx(),
            params.deposit_dz,
            (0, params.cells),
            (0, rows),
            options.stretch,
            true,
        );
        (size, annotation)
    }

    /// The time to two decimals: frames fall on the first step at or past each multiple
    /// of their interval.
    fn frame_note(&self) -> String {
        format!("t = {:.2}", self.time())
    }

    fn front_now(&self) -> f64 {
        self.front_position()
    }
}

/// `deposit.png`: the deposit of `model` drawn with `options` (its window, if any), in its
/// frame of axes and legend where `output` annotates pictures.
pub(crate) fn deposit_picture(
    model: &Continuum,
    output: &OutputOptions,
    options: &PictureOptions,
) -> Image {
    let (params, dz) = (model.params(), model.params().deposit_dz);
    let drawn = render_deposit(model, dz, false, None, options);
    if !output.annotate {
        return drawn;
    }
    let all_rows = (0, model.deposit().rows(dz).max(1) as u64);
    let (cells, rows) = options.window.map_or(((0, params.cells), all_rows), |w| {
        (w.columns, w.rows.unwrap_or(all_rows))
    });
    let annotation = Annotation::deposit(params.dx(), dz, cells, rows, options.stretch, false);
    Chrome::new((drawn.width, drawn.height), &annotation).frame(&drawn, None)
}

/// `profiles.csv`: the surface at every multiple of `output.profile_every`.
struct Profiles {
    out: BufWriter<std::fs::File>,
    path: PathBuf,
    schedule: Schedule,
}

impl Recorder<Continuum> for Profiles {
    fn due(&self, model: &Continuum) -> bool {
        self.schedule.due(model.time())
    }

    fn record(&mut self, model: &Continuum) -> Result<()> {
        self.schedule.pass(model.time());
        table::write_profile_rows(&mut self.out, &Profile::of(model), Some(model.time()))
            .with_context(|| format!("cannot write {}", self.path.display()))
    }

    fn save(&mut self, saved: &mut Saved) -> Result<()> {
        self.out
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        let length = self.out.get_ref().metadata()?.len();
        saved.files.push(("profiles.csv".to_string(), length));
        Ok(())
    }
}

/// Runs a continuum model from `start` to `stop`: into `session`'s folder where there is
/// one, else in memory, drawing nothing.
pub(super) fn run(
    session: Option<&Session>,
    params: &ContinuumParams,
    stop: &ContinuumStop,
    progress: Progress,
    start: Start<Continuum>,
    cancel: &Cancel,
    live: Option<(&dyn Live, &OutputOptions)>,
) -> Result<ModelRun> {
    let mut files = Vec::new();
    if session.is_some() {
        files.extend(["deposit.npy".to_string(), "profile.csv".to_string()]);
    }
    let dz = params.deposit_dz;
    // `"auto"`: `max_frames` frames up to the stop.
    let frame_every = session.and_then(|s| match s.output.frames_every {
        Some(FrameSchedule::Every(Every::Time(t))) if s.output.pictures => Some(t),
        Some(FrameSchedule::Auto(_)) if s.output.pictures => {
            Some(stop.time() / f64::from(s.output.max_frames))
        }
        _ => None,
    });
    let frame_options =
        session.map(|s| picture_options(s.output, s.output.frame_pixels, Reduction::Mean));
    let (model, fronts, frames, had_profiles) = match start {
        Start::Fresh => {
            let model = Continuum::new(params.clone());
            let frames = match (session, &frame_options, frame_every) {
                (Some(session), Some(options), Some(_)) => {
                    let rows = canvas_rows(params, stop);
                    let (size, _) = frames::layout(&model, session.output, rows as u64, options);
                    Some(Frames::create(
                        session.dir,
                        session.output,
                        (size, rows as u64),
                        2,
                        &mut files,
                    )?)
                }
                _ => None,
            };
            (model, ContinuumFronts::default(), frames, false)
        }
        Start::Resumed {
            run, files: saved, ..
        } => {
            let t = run.model.time();
            if t > stop.time() {
                anyhow::bail!(
                    "the checkpoint is at t = {t}, past stop.time = {}: a run can be continued \
                     or extended, not shortened",
                    stop.time()
                );
            }
            let had_profiles = saved.iter().any(|(name, _)| name == "profiles.csv");
            let frames = Frames::reopen(
                session,
                saved,
                run.frames,
                2,
                frame_every.is_some(),
                &mut files,
            )?;
            (run.model, run.record, frames, had_profiles)
        }
    };
    let t0 = model.time();
    let mut frames = match (frames, frame_every, frame_options, session) {
        (Some(frames), Some(every), Some(options), Some(session)) => Some(FrameRecorder::new(
            frames,
            Schedule::new(every, t0),
            options,
            &model,
            session.output,
        )),
        _ => None,
    };
    let mut profiles = match (session, session.and_then(|s| s.output.profile_every)) {
        (Some(session), Some(every)) => {
            files.push("profiles.csv".into());
            let path = session.dir.file("profiles.csv");
            let file = if had_profiles {
                std::fs::OpenOptions::new().append(true).open(&path)
            } else {
                std::fs::File::create(&path)
            }
            .with_context(|| format!("cannot write {}", path.display()))?;
            let mut out = BufWriter::new(file);
            if !had_profiles {
                table::write_profile_header(&mut out, true)?;
            }
            Some(Profiles {
                out,
                path,
                schedule: Schedule::new(every, t0),
            })
        }
        _ => None,
    };
    let checkpoints = Checkpoints::of::<Continuum>(session, t0);
    let mut recorders: Vec<&mut dyn Recorder<Continuum>> = Vec::new();
    if let Some(frames) = frames.as_mut() {
        recorders.push(frames);
    }
    let mut live = live.map(|(live, output)| {
        LiveRecorder::new(live, &model, stop, output, canvas_rows(params, stop) as u64)
    });
    if let Some(live) = live.as_mut() {
        recorders.push(live);
    }
    if let Some(profiles) = profiles.as_mut() {
        recorders.push(profiles);
    }
    let ran = drive(
        model,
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
            every: frame_every.map(Every::Time),
            count: recorder.frames.finish()?,
        }),
        None => None,
    };
    if let Some(mut profiles) = profiles {
        profiles
            .out
            .flush()
            .with_context(|| format!("cannot write {}", profiles.path.display()))?;
    }

    let (model, fronts) = (&ran.model, &ran.record);
    let deposit = model.deposit();
    let mut picture = None;
    if let Some(session) = session {
        let (dir, output) = (session.dir, session.output);
        write_file(&dir.file("deposit.npy"), |out| {
            npy::write_deposit(out, deposit, dz)
        })?;
        write_file(&dir.file("profile.csv"), |out| {
            table::write_profile(out, &Profile::of(model))
        })?;
        if output.pictures {
            let options = PictureOptions {
                window: output.window.map(|w| {
                    // The cells and rows that hold the window, at least one of each.
                    let cells = |[a, b]: [f64; 2], size: f64, most: usize| {
                        let lo = ((a / size).floor() as usize).min(most - 1);
                        (lo, ((b / size).ceil() as usize).clamp(lo + 1, most))
                    };
                    let rows = |[a, b]: [f64; 2]| {
                        let lo = (a / dz).floor() as u64;
                        (lo, ((b / dz).ceil() as u64).max(lo + 1))
                    };
                    CellWindow {
                        columns: w
                            .x
                            .map_or((0, params.cells), |x| cells(x, params.dx(), params.cells)),
                        rows: w.h.map(rows),
                    }
                }),
                ..picture_options(output, output.picture_pixels, Reduction::Mean)
            };
            let drawn = deposit_picture(model, output, &options);
            crate::render::write_png(&dir.file("deposit.png"), &drawn)?;
            files.insert(1, "deposit.png".to_string());
            picture = Some(Size {
                width: drawn.width,
                height: drawn.height,
            });
        }
    }

    let volumes = model.volumes();
    let (dt_min, dt_max) = model.dt_range();
    let record = ContinuumRecord {
        steps: model.steps(),
        time: model.time(),
        grains: Grains::of(
            volumes.poured.to_vec(),
            volumes.static_.to_vec(),
            volumes.rolling.to_vec(),
            volumes.outflow.to_vec(),
        ),
        conservation: Conservation {
            relative_imbalance: volumes.imbalance(),
        },
        deposit_dz: dz,
        deposit: DepositRecord {
            rows: deposit.rows(dz),
            cells: params.cells,
            layers: deposit.layer_count(),
        },
        dt: Range {
            min: dt_min,
            max: dt_max,
        },
        cell_updates: model.cell_updates(),
        front: Some(fronts.segregation.summary(params.length)),
        stop_reason: if ran.interrupted {
            ContinuumStopReason::Interrupted
        } else {
            ContinuumStopReason::Time
        },
    };
    if let Some(session) = session {
        exports::write(session.dir, exports::CONTINUUM, model, fronts, &mut files)?;
    }
    let findings = strata_core::analysis::continuum_findings(
        deposit,
        model.h(),
        model.dx(),
        params.r1_0 + params.r2_0,
        params.v,
        Some(&fronts.kink),
    );
    if let Some(session) = session {
        if session.output.pictures {
            super::plot_findings(
                session.dir,
                &mut files,
                &findings,
                &fronts.kink,
                super::ProfilePlot {
                    x_of: &|i| (i as f64 + 0.5) * model.dx(),
                    fractions: None,
                },
                ("x", "t"),
            )?;
        }
    }
    let headline = format!(
        "{}, t = {}, {} steps, grains conserved to {:.1e}",
        super::describe(&findings),
        model.time(),
        model.steps(),
        volumes.imbalance()
    );
    if let Some(session) = session {
        session.last_checkpoint(&ran)?;
    }
    Ok(ModelRun {
        interrupted: ran.interrupted,
        record: ModelRecord::Continuum(record),
        findings,
        picture,
        frames: frame_count,
        files,
        headline,
        simulation_time: ran.simulation_time,
        ended: Ended::Continuum {
            continuum: Box::new(ran.model),
            fronts: ran.record,
        },
    })
}

/// Rows of `dz` every animation frame shows: the mean height poured by the end, plus the
/// rise of the steepest repose slope over half the length (a pile of that slope about its
/// mean height), plus the inflow thickness.
fn canvas_rows(params: &ContinuumParams, stop: &ContinuumStop) -> usize {
    let poured = params.v * (params.r1_0 + params.r2_0) * stop.time();
    let top = poured / params.length
        + params.steepest_angle() * params.length / 2.0
        + params.r1_0
        + params.r2_0;
    (top / params.deposit_dz).ceil().max(1.0) as usize
}
