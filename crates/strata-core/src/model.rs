//! What a run driver needs of a model, whichever it is: a step towards the run's stop, where
//! the run stands against it, the sample of the kink's front each step adds to the run's
//! record, and a check of a state read back from a checkpoint (which holds the model
//! through its serde derives). The application's one run driver is written against this
//! trait; [`Lattice`] and [`Continuum`] implement it.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::analysis::{KinkRecord, StepFronts};
use crate::continuum::{Continuum, ContinuumParams, ContinuumStop};
use crate::flow::InvalidState;
use crate::lattice::{Lattice, LatticeParams, LatticeStop};
use crate::segregation::SegregationRecord;

/// A model a run steps to its stop.
pub trait Model: Clone + Serialize + DeserializeOwned {
    /// `"lattice"` or `"continuum"`, as checkpoints and messages name the model.
    const NAME: &'static str;
    type Params: PartialEq;
    type Stop;
    /// The run's record of its fronts, a sample per step or per interval of time
    /// ([`Model::sample`]); what the analysis reads the kink off, and `series.csv`.
    type Record: Clone + Default + Serialize + DeserializeOwned;

    fn params(&self) -> &Self::Params;

    /// Whether the run has come to `stop` (asked before each step).
    fn reached(&self, stop: &Self::Stop) -> bool;

    /// Whether the next step may be the last before `stop`: the continuum's, which is
    /// shortened to land on `stop.time`. A run keeps its state from before that step for
    /// the checkpoint that extends it, as if it had never stopped there.
    fn lands(&self, stop: &Self::Stop) -> bool;

    /// One step towards `stop`.
    fn advance(&mut self, stop: &Self::Stop);

    /// How far the run has gone in the unit its schedules count (steps, or simulated time);
    /// it grows with every step.
    fn position(&self) -> f64;

    /// The fraction of the run to `stop` done, for progress.
    fn fraction_done(&self, stop: &Self::Stop) -> f64;

    /// Adds to `record` what this step shows of the fronts.
    fn sample(&self, record: &mut Self::Record);

    /// Whether a state read back fits its own parameters and arrays.
    fn check(&self) -> Result<(), InvalidState>;

    /// Whether a record read back with the state is one of its run: as long as its steps
    /// ask for, its columns of one length.
    fn check_record(&self, record: &Self::Record) -> Result<(), InvalidState>;
}

impl Model for Lattice {
    const NAME: &'static str = "lattice";
    type Params = LatticeParams;
    type Stop = LatticeStop;
    type Record = StepFronts;

    fn params(&self) -> &LatticeParams {
        Lattice::params(self)
    }

    fn reached(&self, stop: &LatticeStop) -> bool {
        self.stop_reason(stop).is_some()
    }

    /// A lattice's stop is asked before each step: its last step is like any other.
    fn lands(&self, _: &LatticeStop) -> bool {
        false
    }

    fn advance(&mut self, _: &LatticeStop) {
        self.step();
    }

    fn position(&self) -> f64 {
        self.steps() as f64
    }

    fn fraction_done(&self, stop: &LatticeStop) -> f64 {
        Lattice::fraction_done(self, stop)
    }

    fn sample(&self, record: &mut StepFronts) {
        record.0.push(self.front().map_or(0, |i| i as u32 + 1));
    }

    fn check(&self) -> Result<(), InvalidState> {
        Lattice::check(self)
    }

    fn check_record(&self, record: &StepFronts) -> Result<(), InvalidState> {
        if record.0.len() as u64 == self.steps() {
            Ok(())
        } else {
            Err(InvalidState(
                "its record of the front does not cover its steps".into(),
            ))
        }
    }
}

/// A continuum run's record: the kink's front and the segregation front, sampled together
/// at the spacing in time of [`Continuum::sample_due`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct ContinuumFronts {
    pub kink: KinkRecord,
    pub segregation: SegregationRecord,
}

impl Model for Continuum {
    const NAME: &'static str = "continuum";
    type Params = ContinuumParams;
    type Stop = ContinuumStop;
    type Record = ContinuumFronts;

    fn params(&self) -> &ContinuumParams {
        Continuum::params(self)
    }

    fn reached(&self, stop: &ContinuumStop) -> bool {
        self.time() >= stop.time()
    }

    fn lands(&self, stop: &ContinuumStop) -> bool {
        self.time() + self.longest_step() >= stop.time()
    }

    fn advance(&mut self, stop: &ContinuumStop) {
        self.step_towards(stop.time());
    }

    fn position(&self) -> f64 {
        self.time()
    }

    fn fraction_done(&self, stop: &ContinuumStop) -> f64 {
        self.time() / stop.time()
    }

    fn sample(&self, record: &mut ContinuumFronts) {
        record.kink.sample(self);
        record.segregation.sample(self);
    }

    fn check(&self) -> Result<(), InvalidState> {
        Continuum::check(self)
    }

    fn check_record(&self, record: &ContinuumFronts) -> Result<(), InvalidState> {
        let (kink, segregation) = (&record.kink, &record.segregation);
        if kink.times.len() == kink.fronts.len()
            && segregation.times.len() == segregation.positions.len()
            && kink.times.len() == segregation.times.len()
        {
            Ok(())
        } else {
            Err(InvalidState(
                "its records of the fronts do not agree".into(),
            ))
        }
    }
}
