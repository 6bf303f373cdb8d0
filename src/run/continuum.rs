//! A continuum run: the solver with progress, frames and profiles at fixed times, then
//! `deposit.npy`, `deposit.png` and `profile.csv`.

use std::io::{self, Write};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use strata_core::analysis::FrontRecord;
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::front::FrontSeries;
use strata_core::Observer;
use strata_files::config::{Every, FrameSchedule};
use strata_files::npy;
use strata_files::summary::{
    self, Conservation, ContinuumRecord, ContinuumStopReason, DepositRecord, Grains, ModelRecord,
    Range, Size,
};

use super::{
    picture_options, restore_files, write_file, Frames, FramesState, ModelRun, SavedState, Session,
    Snapshot, Start,
};
use crate::progress::{Position, Progress};
use crate::render::deposit::{deposit_size, render_deposit};
use crate::render::{CellWindow, PictureOptions, Reduction};

/// Columns of `profile.csv` (and, after `t`, of `profiles.csv`).
const PROFILE_HEADER: &str = "x,h,R1,R2,phi1,theta";

/// A continuum run's checkpointed state: the model, its two fronts so far, and where its
/// schedules of frames, profiles and checkpoints stand.
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct ContinuumState {
    model: Continuum,
    record: FrontRecord,
    segregation: FrontSeries,
    /// The next multiple of `frames_every`, `profile_every`, `checkpoint_every` to record at.
    next: [u64; 3],
    frames: Option<FramesState>,
}

impl SavedState for ContinuumState {
    type Params = ContinuumParams;

    fn check(&self, params: &ContinuumParams) -> Result<()> {
        anyhow::ensure!(
            self.model.params() == params,
            "its model's parameters are not those of its configuration"
        );
        anyhow::ensure!(
            self.record.times.len() == self.record.fronts.len()
                && self.segregation.times.len() == self.segregation.positions.len()
                && self.record.times.len() == self.segregation.times.len(),
            "its records of the fronts do not agree"
        );
        Ok(self.model.check()?)
    }
}

pub(super) fn run(
    session: &Session,
    params: &ContinuumParams,
    stop: &ContinuumStop,
    progress: Progress,
    start: Start<ContinuumState>,
) -> Result<ModelRun> {
    let (dir, output) = (session.dir, session.output);
    let mut files = vec!["deposit.npy".to_string(), "profile.csv".to_string()];
    let dz = params.deposit_dz;
    // `"auto"`: `max_frames` frames up to the stop.
    let frame_every = match output.frames_every {
        Some(FrameSchedule::Every(Every::Time(t))) if output.pictures => Some(t),
        Some(FrameSchedule::Auto(_)) if output.pictures => {
            Some(stop.time() / f64::from(output.max_frames))
        }
        _ => None,
    };
    let checkpoint_every = match output.checkpoint_every {
        Some(Every::Time(t)) => Some(t),
        _ => None,
    };
    let frame_options = picture_options(output, output.frame_pixels, Reduction::Mean);
    let (mut state, mut frames, profile_prefix) = match start {
        Start::Fresh => {
            let frames = match frame_every {
                Some(_) => {
                    let rows = canvas_rows(params, stop);
                    let size = deposit_size(params, dz, rows, &frame_options);
                    Some(Frames::create(
                        dir,
                        output,
                        (size, rows as u64),
                        2,
                        &mut files,
                    )?)
                }
                None => None,
            };
            let state = ContinuumState {
                model: Continuum::new(params.clone()),
                record: FrontRecord::default(),
                segregation: FrontSeries::default(),
                next: [1; 3],
                frames: frames.as_ref().map(Frames::state),
            };
            (state, frames, false)
        }
        Start::Resumed {
            state,
            files: saved,
            ..
        } => {
            let t = state.model.time();
            if t > stop.time() {
                anyhow::bail!(
                    "the checkpoint is at t = {t}, past stop.time = {}: a run can be continued \
                     or extended, not shortened",
                    stop.time()
                );
            }
            let had_profiles = saved.iter().any(|(name, _)| name == "profiles.csv");
            let gif = restore_files(dir, saved)?;
            let frames = match (state.frames, gif) {
                (Some(frames), Some(gif)) if frame_every.is_some() => {
                    Some(Frames::resume(dir, output, frames, 2, &gif, &mut files)?)
                }
                _ => None,
            };
            (state, frames, had_profiles)
        }
    };
    let frame_rows = frames.as_ref().map_or(0, |f| f.state().rows as usize);
    let mut profiles = match output.profile_every {
        Some(_) => {
            files.push("profiles.csv".into());
            let path = dir.file("profiles.csv");
            let file = if profile_prefix {
                std::fs::OpenOptions::new().append(true).open(&path)
            } else {
                std::fs::File::create(&path)
            }
            .with_context(|| format!("cannot write {}", path.display()))?;
            let mut out = io::BufWriter::new(file);
            if !profile_prefix {
                writeln!(out, "t,{PROFILE_HEADER}")?;
            }
            Some((out, path))
        }
        None => None,
    };

    let mut progress = progress;
    let t0 = state.model.time();
    progress.begin(
        Position {
            fraction: t0 / stop.time(),
            done: t0,
        },
        "time units",
    );
    // The steps and the fronts recorded after each: not the frames, profiles, checkpoints
    // and progress recorded between them.
    let mut simulated = Duration::ZERO;
    // Frames, profiles and checkpoints are taken after the first step at or past each of
    // their times (k * interval, so they do not drift), without shortening any step: what a
    // run computes does not depend on what it records. Only the last step lands on the
    // stop; the state before it is kept, for the checkpoint that extends a finished run as
    // if it had never stopped there.
    let at = |k: u64, every: Option<f64>| every.map_or(f64::INFINITY, |e| k as f64 * e);
    let schedules = [frame_every, output.profile_every, checkpoint_every];
    let mut before_landing = None;
    let mut interrupted = false;
    while state.model.time() < stop.time() {
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
        if state.model.time() + state.model.longest_step() >= stop.time() {
            before_landing = Some(snapshot(&state, &mut frames, &mut profiles)?);
        }
        let model = &mut state.model;
        let begun = Instant::now();
        model.step_towards(stop.time());
        let _ = state.record.after_step(model);
        let _ = state.segregation.after_step(model);
        simulated += begun.elapsed();
        if model.steps() % 256 == 0 {
            let t = model.time();
            let at = Position {
                fraction: t / stop.time(),
                done: t,
            };
            progress.update(at, || format!("t = {t:.1} of {}", stop.time()));
        }
        let t = model.time();
        let due = [0, 1, 2].map(|k| t >= at(state.next[k], schedules[k]));
        if due[0] {
            if let Some(frames) = frames.as_mut().filter(|f| f.open()) {
                let frame = render_deposit(model, dz, true, Some(frame_rows), &frame_options);
                frames.add(&frame, || format!("t = {t}"))?;
            }
        }
        if due[1] {
            if let Some((out, _)) = profiles.as_mut() {
                write_profile(out, model, Some(t))?;
            }
        }
        for (next, every) in state.next.iter_mut().zip(schedules) {
            while t >= at(*next, every) {
                *next += 1;
            }
        }
        if due[2] && t < stop.time() {
            let snapshot = snapshot(&state, &mut frames, &mut profiles)?;
            session
                .checkpoint("continuum", format!("t = {t}"), &snapshot)
                .context("cannot write the checkpoint")?;
        }
    }
    progress.finish(!interrupted);
    // The final checkpoint: where the run was interrupted, or the state before the step
    // that landed on the stop.
    let final_snapshot = match before_landing {
        Some(snapshot) if !interrupted => snapshot,
        _ => snapshot(&state, &mut frames, &mut profiles)?,
    };
    let model = &state.model;
    let frame_count = match frames {
        Some(frames) => Some(frames.finish()?),
        None => None,
    };
    if let Some((mut out, path)) = profiles {
        out.flush()
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }

    let deposit = model.deposit();
    write_file(&dir.file("deposit.npy"), |out| {
        npy::write_deposit(out, deposit, dz)
    })?;
    write_file(&dir.file("profile.csv"), |out| {
        write_profile(out, model, None)
    })?;
    let picture = if output.pictures {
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
        let picture = render_deposit(model, dz, false, None, &options);
        crate::render::write_png(&dir.file("deposit.png"), &picture)?;
        files.insert(1, "deposit.png".to_string());
        Some(Size {
            width: picture.width,
            height: picture.height,
        })
    } else {
        None
    };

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
        front: Some(state.segregation.summary(params.length)),
        stop_reason: if interrupted {
            ContinuumStopReason::Interrupted
        } else {
            ContinuumStopReason::Time
        },
    };
    let frames = frame_count.map(|count| summary::Frames {
        every: frame_every.map(Every::Time),
        count,
    });
    write_file(&dir.file("series.csv"), |out| {
        writeln!(out, "t,front,segregation_front")?;
        let fronts = state.record.fronts.iter();
        let segregation = &state.segregation.positions;
        for ((t, f), s) in state.record.times.iter().zip(fronts).zip(segregation) {
            writeln!(out, "{t},{f},{s}")?;
        }
        Ok(())
    })?;
    files.push("series.csv".into());
    let findings = strata_core::analysis::continuum_run(
        deposit,
        model.h(),
        model.dx(),
        params.r1_0 + params.r2_0,
        params.v,
        Some(&state.record),
    );
    if output.pictures {
        super::plot_findings(
            dir,
            &mut files,
            &findings,
            &state.record,
            model.dx(),
            ("x", "t"),
        )?;
    }
    let headline = format!(
        "{}, t = {}, {} steps, grains conserved to {:.1e}",
        super::describe(&findings),
        model.time(),
        model.steps(),
        volumes.imbalance()
    );
    session.checkpoint(
        "continuum",
        format!("t = {}", final_snapshot.state.model.time()),
        &final_snapshot,
    )?;
    Ok(ModelRun {
        interrupted,
        record: ModelRecord::Continuum(record),
        findings,
        picture,
        frames,
        files,
        headline,
        simulation_time: simulated.as_secs_f64(),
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

/// One row per cell: `x,h,R1,R2,phi1,theta`, after `t,` when `t` is given.
fn write_profile(out: &mut impl Write, model: &Continuum, t: Option<f64>) -> io::Result<()> {
    if t.is_none() {
        writeln!(out, "{PROFILE_HEADER}")?;
    }
    for (i, theta) in model.theta().into_iter().enumerate() {
        if let Some(t) = t {
            write!(out, "{t},")?;
        }
        writeln!(
            out,
            "{},{},{},{},{},{theta}",
            model.x(i),
            model.h()[i],
            model.r1()[i],
            model.r2()[i],
            model.phi1()[i],
        )?;
    }
    Ok(())
}

/// The run's state now, for a checkpoint: the model and its records, with the lengths of
/// the animation and `profiles.csv` so far (both flushed to disk).
fn snapshot(
    state: &ContinuumState,
    frames: &mut Option<Frames>,
    profiles: &mut Option<(io::BufWriter<std::fs::File>, std::path::PathBuf)>,
) -> Result<Snapshot<ContinuumState>> {
    let mut files = match frames {
        Some(frames) => frames.files()?,
        None => Vec::new(),
    };
    if let Some((out, path)) = profiles {
        out.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        let length = out.get_ref().metadata()?.len();
        files.push(("profiles.csv".to_string(), length));
    }
    Ok(Snapshot {
        state: ContinuumState {
            frames: frames.as_ref().map(Frames::state),
            ..state.clone()
        },
        files,
    })
}
