//! The one run driver: steps either model ([`Model`]) to its stop, samples its fronts
//! after every step, lets the run's recorders (frames, profiles) and its checkpoints
//! record at their own schedules, updates its progress, and stops after the step at which
//! its [`Cancel`] token is set. What it records goes where its recorders put it; what it hands
//! back is the model and its record, in memory.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use strata_core::model::Model;
use strata_files::config::Every;

use super::checkpoint::{Saved, Session};
use crate::interrupt::Cancel;
use crate::progress::{Position, Progress};

/// What the application needs of a model beyond its physics: how it says where it is.
pub trait RunModel: Model {
    /// What [`Model::position`] counts, for the rate of the progress.
    const UNITS: &'static str;
    /// Steps between two progress updates.
    const PROGRESS_EVERY: u64;
    /// Steps taken so far.
    fn steps(&self) -> u64;
    /// Where the run is, in its own terms: `step N`, `t = T`.
    fn at(&self) -> String;
    /// Where the run is against `stop`, for the progress display.
    fn detail(&self, stop: &Self::Stop) -> String;
    /// An interval of the run file (`output.checkpoint_every`) in the unit of
    /// [`Model::position`]: steps for the lattice, time for the continuum; `None` for the
    /// other model's unit.
    fn interval(every: Every) -> Option<f64>;
}

/// Something that records a run at its own schedule (frames, profiles) and whose files a
/// checkpoint must account for.
pub trait Recorder<M> {
    /// Whether it records after the step that brought the run to `model`.
    fn due(&self, model: &M) -> bool;
    /// Records the run now.
    fn record(&mut self, model: &M) -> Result<()>;
    /// Adds to `saved` its part of a checkpoint now: its files, flushed, with their lengths.
    fn save(&mut self, saved: &mut Saved) -> Result<()>;
}

/// Multiples of an interval of [`Model::position`] at which something is recorded: after
/// the first step at or past each `k * every` (so they do not drift), never shortening a
/// step, so that what a run computes does not depend on what it records.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    every: f64,
    /// The next multiple to record at.
    next: u64,
}

impl Schedule {
    /// Every `every` from `position` on (a resumed run's): the first multiple past it.
    pub fn new(every: f64, position: f64) -> Schedule {
        let mut schedule = Schedule { every, next: 1 };
        if position > 0.0 {
            schedule.next = ((position / every).floor() as u64).max(1);
            schedule.pass(position);
        }
        schedule
    }

    /// Whether a multiple has been reached at `position`.
    pub fn due(&self, position: f64) -> bool {
        position >= self.next as f64 * self.every
    }

    /// Moves past the multiples reached at `position`.
    pub fn pass(&mut self, position: f64) {
        while self.due(position) {
            self.next += 1;
        }
    }

    pub fn every(&self) -> f64 {
        self.every
    }
}

/// A run's state at some step, kept for the checkpoint written at its end: the model,
/// its record, and what the recorders had written then.
pub struct Snapshot<M: Model> {
    pub model: M,
    pub record: M::Record,
    pub saved: Saved,
}

/// The checkpoint a run ends with: of its state at the end (what the recorders had written
/// before closing their files), or of the state before the step that landed on its stop
/// ([`Model::lands`]).
pub enum Last<M: Model> {
    End(Saved),
    BeforeLanding(Box<Snapshot<M>>),
}

/// What the driver hands back: the model and its record at the end, and how it ended.
pub struct Ran<M: Model> {
    pub model: M,
    pub record: M::Record,
    /// The cancel token stopped it before its stop.
    pub interrupted: bool,
    /// Seconds of the steps and the samples of the fronts alone: not of what was recorded.
    pub simulation_time: f64,
    /// The checkpoint to end with, where the run writes checkpoints.
    pub last: Option<Last<M>>,
}

/// Checkpoints of a run every `schedule`, and the one it ends with.
pub struct Checkpoints<'a> {
    pub session: &'a Session<'a>,
    pub schedule: Option<Schedule>,
}

impl<'a> Checkpoints<'a> {
    /// The checkpoints of a run of `M` into `session`'s folder from `position` on, every
    /// `output.checkpoint_every`; none for a run kept in memory.
    pub fn of<M: RunModel>(session: Option<&'a Session<'a>>, position: f64) -> Option<Self> {
        session.map(|session| Checkpoints {
            session,
            schedule: session
                .output
                .checkpoint_every
                .and_then(M::interval)
                .map(|every| Schedule::new(every, position)),
        })
    }
}

/// Steps `model` from where it is to `stop`, its fronts sampled into `record`, watched by
/// `recorders`, `progress` and `checkpoints` (none for a run kept in memory).
pub fn drive<M: RunModel>(
    mut model: M,
    mut record: M::Record,
    stop: &M::Stop,
    recorders: &mut [&mut dyn Recorder<M>],
    mut progress: Progress,
    mut checkpoints: Option<Checkpoints>,
    cancel: &Cancel,
) -> Result<Ran<M>> {
    progress.begin(
        Position {
            fraction: model.fraction_done(stop),
            done: model.position(),
        },
        M::UNITS,
    );
    // Time spent recording (frames, profiles, checkpoints, progress), not simulating:
    // measured only where something is recorded, so that a step costs no clock reading.
    let begun = Instant::now();
    let mut recording = Duration::ZERO;
    let mut landing = None;
    let mut interrupted = false;
    while !model.reached(stop) {
        if cancel.is_cancelled() {
            interrupted = true;
            break;
        }
        if checkpoints.is_some() && model.lands(stop) {
            let now = Instant::now();
            landing = Some(Snapshot {
                model: model.clone(),
                record: record.clone(),
                saved: save(recorders)?,
            });
            recording += now.elapsed();
        }
        model.advance(stop);
        model.sample(&mut record);
        for recorder in recorders.iter_mut() {
            if recorder.due(&model) {
                let now = Instant::now();
                recorder.record(&model)?;
                recording += now.elapsed();
            }
        }
        if let Some(checkpoints) = &mut checkpoints {
            let position = model.position();
            if let Some(schedule) = checkpoints.schedule.as_mut().filter(|s| s.due(position)) {
                schedule.pass(position);
                if !model.reached(stop) {
                    let now = Instant::now();
                    let saved = save(recorders)?;
                    checkpoints
                        .session
                        .checkpoint(&model, &record, &saved)
                        .context("cannot write the checkpoint")?;
                    recording += now.elapsed();
                }
            }
        }
        if model.steps().is_multiple_of(M::PROGRESS_EVERY) && progress.is_shown() {
            let now = Instant::now();
            let at = Position {
                fraction: model.fraction_done(stop),
                done: model.position(),
            };
            progress.update(at, || model.detail(stop));
            recording += now.elapsed();
        }
    }
    let simulated = begun.elapsed().saturating_sub(recording);
    progress.finish(!interrupted);
    let last = match checkpoints {
        None => None,
        Some(_) => Some(match landing {
            Some(snapshot) if !interrupted => Last::BeforeLanding(Box::new(snapshot)),
            _ => Last::End(save(recorders)?),
        }),
    };
    Ok(Ran {
        model,
        record,
        interrupted,
        simulation_time: simulated.as_secs_f64(),
        last,
    })
}

/// What the recorders have written now, for a checkpoint.
fn save<M>(recorders: &mut [&mut dyn Recorder<M>]) -> Result<Saved> {
    let mut saved = Saved::default();
    for recorder in recorders.iter_mut() {
        recorder.save(&mut saved)?;
    }
    Ok(saved)
}
