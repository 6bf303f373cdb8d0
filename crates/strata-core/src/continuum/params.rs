//! What a continuum run is given: its parameters as written ([`ContinuumSpec`]), checked
//! ([`ContinuumParams`], with the estimate of the memory a run needs), and its stop
//! ([`ContinuumStop`]).

use serde::{Deserialize, Serialize};

use crate::flow::{Boundary, InvalidParams, Regime};

/// Fewest cells of a continuum grid.
pub const MIN_CELLS: usize = 2;
/// The Courant numbers accepted: at most 1, the largest stable step; at least 0.01, a
/// hundred times the steps of the largest one, as far as a study of the step's limit needs
/// to go (docs/numerics.md goes to 0.05).
pub const COURANT_RANGE: (f64, f64) = (0.01, 1.0);

/// The parameters of a continuum run as given (the `[continuum]` table of a run file), not
/// yet checked: [`ContinuumParams::new`] turns them into a run description. Its default is
/// a blank to fill in, not a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContinuumSpec {
    /// `L`, the length of the silo, in units of `v / g`.
    pub length: f64,
    /// Grid cells.
    pub cells: usize,
    pub regime: Regime,
    /// Inflow thickness of small rolling grains at `x = 0`, `R1^0`.
    #[serde(rename = "R1_0")]
    pub r1_0: f64,
    /// Inflow thickness of large rolling grains, `R2^0`.
    #[serde(rename = "R2_0")]
    pub r2_0: f64,
    /// Thick flow: percolation where `R1 > epsilon`.
    pub epsilon: f64,
    /// Rolling speed.
    pub v: f64,
    /// Generalized repose angles `theta_ab` (tangents) of a rolling `a` on a surface of `b`.
    pub theta11: f64,
    pub theta12: f64,
    pub theta21: f64,
    pub theta22: f64,
    /// Collision rates `gamma_ab`.
    pub g11: f64,
    pub g22: f64,
    pub g12: f64,
    pub g21: f64,
    pub boundary: Boundary,
    /// Courant number: every step takes this fraction of the largest stable step.
    pub courant: f64,
    /// Height of a row of the exported deposit.
    pub deposit_dz: f64,
    /// Deposits whose compositions differ by at most this are merged into one layer.
    pub deposit_tolerance: f64,
}

/// A checked description of a continuum run: its values are those of a [`ContinuumSpec`]
/// (read through `Deref`, as `params.theta11`), and [`ContinuumParams::new`] is the only
/// way to make one, so a run whose grid, speed, rates or time step would break the solver
/// cannot be built.
///
/// Read back (from a checkpoint) through [`ContinuumParams::new`], so the checks hold there
/// too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ContinuumSpec", into = "ContinuumSpec")]
pub struct ContinuumParams(ContinuumSpec);

impl TryFrom<ContinuumSpec> for ContinuumParams {
    type Error = InvalidParams;

    fn try_from(spec: ContinuumSpec) -> Result<Self, InvalidParams> {
        ContinuumParams::new(spec)
    }
}

impl From<ContinuumParams> for ContinuumSpec {
    fn from(params: ContinuumParams) -> ContinuumSpec {
        params.0
    }
}

impl ContinuumParams {
    /// Checks `spec`: a positive length on at least two cells, a positive speed, finite
    /// angles, finite non-negative inflows, rates and `epsilon`, a Courant number in
    /// [`COURANT_RANGE`], a positive `deposit_dz` and a tolerance in `[0, 1]`. (No inflow at all is a
    /// valid model, run from an initial state.)
    pub fn new(spec: ContinuumSpec) -> Result<Self, InvalidParams> {
        let bad = |key, message: &str| Err(InvalidParams::new(key, message));
        let finite_at_least_0 = [
            ("R1_0", spec.r1_0),
            ("R2_0", spec.r2_0),
            ("epsilon", spec.epsilon),
            ("g11", spec.g11),
            ("g22", spec.g22),
            ("g12", spec.g12),
            ("g21", spec.g21),
        ];
        let finite = [
            ("theta11", spec.theta11),
            ("theta12", spec.theta12),
            ("theta21", spec.theta21),
            ("theta22", spec.theta22),
        ];
        if !(spec.length.is_finite() && spec.length > 0.0) {
            return bad("length", "must be a finite number above 0");
        }
        if spec.cells < MIN_CELLS {
            return Err(InvalidParams::new(
                "cells",
                format!("must be at least {MIN_CELLS}"),
            ));
        }
        if !(spec.v.is_finite() && spec.v > 0.0) {
            return bad("v", "must be a finite number above 0");
        }
        if let Some((key, _)) = finite.iter().find(|(_, x)| !x.is_finite()) {
            return bad(key, "must be a finite number");
        }
        if let Some((key, _)) = finite_at_least_0
            .iter()
            .find(|(_, x)| !(x.is_finite() && *x >= 0.0))
        {
            return bad(key, "must be a finite number, at least 0");
        }
        let (min, max) = COURANT_RANGE;
        if !(min..=max).contains(&spec.courant) {
            return Err(InvalidParams::new(
                "courant",
                format!("must be from {min} to {max}"),
            ));
        }
        if !(spec.deposit_dz.is_finite() && spec.deposit_dz > 0.0) {
            return bad("deposit_dz", "must be a finite number above 0");
        }
        if !(0.0..=1.0).contains(&spec.deposit_tolerance) {
            return bad("deposit_tolerance", "must be from 0 to 1");
        }
        Ok(ContinuumParams(spec))
    }

    /// The values, to change some and check them again.
    pub fn to_spec(&self) -> ContinuumSpec {
        self.0.clone()
    }

    /// Cell width `dx = L / cells`.
    pub fn dx(&self) -> f64 {
        self.length / self.cells as f64
    }

    /// About the rows of `deposit_dz` that the deposit of a run to time `time` reaches:
    /// the mean height poured, plus the steepest slope over the length.
    pub fn deposit_rows(&self, time: f64) -> f64 {
        let poured = self.v * (self.r1_0 + self.r2_0) * time;
        let top = poured / self.length + self.steepest_angle() * self.length;
        top / self.deposit_dz + 1.0
    }

    /// An upper estimate of the bytes a run to time `time` holds: per cell, the fields and
    /// the solver's scratch (160 bytes); per cell and row of the deposit as exported, its
    /// raster and what is drawn and measured from it (20 bytes).
    pub fn memory_bound(&self, time: f64) -> u64 {
        let bytes = self.cells as f64 * (160.0 + 20.0 * self.deposit_rows(time));
        bytes.min(u64::MAX as f64) as u64
    }
}

impl ContinuumSpec {
    /// The steepest of the four repose angles: no surface stays steeper for long.
    pub fn steepest_angle(&self) -> f64 {
        self.theta11
            .max(self.theta12)
            .max(self.theta21)
            .max(self.theta22)
    }
}

impl std::ops::Deref for ContinuumParams {
    type Target = ContinuumSpec;

    fn deref(&self) -> &ContinuumSpec {
        &self.0
    }
}

/// When a continuum run ends (the `[stop]` table).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContinuumStop {
    time: f64,
}

impl ContinuumStop {
    /// Stop at simulated time `time`, a finite number above 0.
    pub fn new(time: f64) -> Result<Self, InvalidParams> {
        if time.is_finite() && time > 0.0 {
            Ok(ContinuumStop { time })
        } else {
            Err(InvalidParams::new(
                "time",
                "must be a finite number above 0",
            ))
        }
    }

    /// Simulated time at the end.
    pub fn time(&self) -> f64 {
        self.time
    }
}
