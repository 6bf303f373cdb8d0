//! What a lattice run is given: its parameters as written ([`LatticeSpec`]), checked
//! ([`LatticeParams`]), its stop ([`LatticeStop`]) and why it ended ([`StopReason`]).

use serde::{Deserialize, Serialize};

use super::{CODES, MAX_SPECIES, MIN_SPECIES};
use crate::flow::{Boundary, InvalidParams, Regime};

/// How grains are poured at column 1 (the `pouring` key).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pouring {
    /// `N_a` grains of each species `a`, every step (the paper's).
    #[default]
    Packets,
    /// `N = N_1 + ... + N_K` grains every step, each of species `a` with probability
    /// `N_a / N`, drawn from the run's generator.
    Random,
}

/// The parameters of a lattice run as given (the `[lattice]` table of a run file), not yet
/// checked: [`LatticeParams::new`] turns them into a run description. Species are numbered
/// from 0 (the smallest; species 1 of the paper and of the run file's keys). Its default is
/// a blank to fill in, not a run.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatticeSpec {
    /// `L`, the number of columns.
    pub columns: usize,
    pub regime: Regime,
    /// `N1 .. NK`: grains of each species poured per step; its length is the number of
    /// species `K`.
    pub pour: Vec<u32>,
    /// Thick flow: a grain of species `a > 1` meets the surface only if fewer than
    /// `epsilon` grains of the smaller species were in its packet at the start of the step.
    pub epsilon: u32,
    /// `slopes[a][b]`, the generalized repose slope `s_ab` of a rolling `a` on a surface of
    /// `b` (`K x K`).
    pub slopes: Vec<Vec<u32>>,
    /// Layers of substrate under every column at the start.
    pub substrate: u32,
    pub boundary: Boundary,
    pub pouring: Pouring,
    /// Seed of the generator of random pouring and slope noise.
    pub seed: u64,
    /// `q`: every interacting grain's threshold `s_ab` is shifted by an integer drawn
    /// uniformly from `-q..=q` (0: smooth grains, no draws).
    pub slope_noise: u32,
}

impl LatticeSpec {
    /// A two-species run poured in packets, with the paper's keys: `pour = [N1, N2]`,
    /// `slopes = [[s11, s12], [s21, s22]]`.
    pub fn binary(
        columns: usize,
        regime: Regime,
        pour: [u32; 2],
        epsilon: u32,
        slopes: [[u32; 2]; 2],
        substrate: u32,
        boundary: Boundary,
    ) -> Self {
        LatticeSpec {
            columns,
            regime,
            pour: pour.to_vec(),
            epsilon,
            slopes: slopes.iter().map(|row| row.to_vec()).collect(),
            substrate,
            boundary,
            pouring: Pouring::Packets,
            seed: 1,
            slope_noise: 0,
        }
    }
}

/// Fewest columns of a lattice: the pouring column and the one it empties into.
pub const MIN_COLUMNS: usize = 2;

/// A checked description of a lattice run: its values are those of a [`LatticeSpec`]
/// (read through `Deref`, as `params.columns`), and [`LatticeParams::new`] is the only way
/// to make one, so a silo of fewer than two columns (whose last column would be its first)
/// or a slope matrix of the wrong size cannot be built.
///
/// Read back (from a checkpoint) through [`LatticeParams::new`], so the check holds there too.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "LatticeSpec", into = "LatticeSpec")]
pub struct LatticeParams(LatticeSpec);

impl TryFrom<LatticeSpec> for LatticeParams {
    type Error = InvalidParams;

    fn try_from(spec: LatticeSpec) -> Result<Self, InvalidParams> {
        LatticeParams::new(spec)
    }
}

impl From<LatticeParams> for LatticeSpec {
    fn from(params: LatticeParams) -> LatticeSpec {
        params.0
    }
}

impl LatticeParams {
    /// Checks `spec`: at least [`MIN_COLUMNS`] columns, [`MIN_SPECIES`] to [`MAX_SPECIES`]
    /// species, a `K x K` slope matrix, something poured.
    pub fn new(spec: LatticeSpec) -> Result<Self, InvalidParams> {
        let k = spec.pour.len();
        if spec.columns < MIN_COLUMNS {
            return Err(InvalidParams::new(
                "columns",
                format!("is {}; a silo needs at least {MIN_COLUMNS}", spec.columns),
            ));
        }
        if !(MIN_SPECIES..=MAX_SPECIES).contains(&k) {
            return Err(InvalidParams::new(
                "species",
                format!("is {k}; from {MIN_SPECIES} to {MAX_SPECIES} species are modelled"),
            ));
        }
        if spec.slopes.len() != k || spec.slopes.iter().any(|row| row.len() != k) {
            return Err(InvalidParams::new(
                "slopes",
                format!("must be {k} x {k}, one s_ab for every pair of species"),
            ));
        }
        let poured: u64 = spec.pour.iter().map(|&n| u64::from(n)).sum();
        if poured == 0 {
            return Err(InvalidParams::new(
                "N1",
                "and every other N_a are 0: nothing would be poured",
            ));
        }
        if poured > u64::from(u32::MAX) {
            return Err(InvalidParams::new(
                "N1",
                "and the other N_a pour more than 2^32 grains a step",
            ));
        }
        Ok(LatticeParams(spec))
    }

    /// The values, to change some and check them again.
    pub fn to_spec(&self) -> LatticeSpec {
        self.0.clone()
    }

    /// An upper estimate of the bytes a lattice holds with `grains` grains in its pile:
    /// per column, its height, top run, list of runs and rolling packet (64 bytes); per
    /// grain, at most a run word (4 bytes, for a pile whose every grain starts a run).
    pub fn memory_bound(&self, grains: u64) -> u64 {
        (self.columns as u64)
            .saturating_mul(64)
            .saturating_add(grains.saturating_mul(4))
    }

    /// `K`, the number of species.
    #[inline]
    pub fn species(&self) -> usize {
        self.pour.len()
    }

    /// `s_ab` (species from 0).
    #[inline]
    pub fn s(&self, a: usize, b: usize) -> u32 {
        self.slopes[a][b]
    }

    /// Grains poured per step, `N_1 + ... + N_K`.
    pub fn flux(&self) -> u64 {
        self.pour.iter().map(|&n| u64::from(n)).sum()
    }

    /// Repose slope of a rolling grain of species `a` on a surface cell, by cell code:
    /// substrate and the bare floor count as the largest species.
    pub(super) fn slopes_by_code(&self, a: usize) -> [u32; CODES] {
        let k = self.species();
        let largest = self.slopes[a][k - 1];
        std::array::from_fn(|code| {
            if (1..=k).contains(&code) {
                self.slopes[a][code - 1]
            } else {
                largest
            }
        })
    }

    /// The largest repose slope.
    pub fn max_slope(&self) -> u32 {
        self.slopes.iter().flatten().copied().max().unwrap_or(0)
    }
}

impl std::ops::Deref for LatticeParams {
    type Target = LatticeSpec;

    fn deref(&self) -> &LatticeSpec {
        &self.0
    }
}

/// When a lattice run ends (the `[stop]` table): at least one limit is set, which
/// [`LatticeStop::new`] ensures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LatticeStop {
    #[serde(skip_serializing_if = "Option::is_none")]
    max_height: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    steps: Option<u64>,
}

impl LatticeStop {
    /// Stop once column 1 holds `max_height` grains (substrate included; checked before
    /// each step's pour), or after `steps` steps, whichever comes first.
    pub fn new(max_height: Option<u32>, steps: Option<u64>) -> Result<Self, InvalidParams> {
        if max_height.is_none() && steps.is_none() {
            return Err(InvalidParams::new(
                "steps",
                "a lattice run needs max_height and/or steps to end",
            ));
        }
        Ok(LatticeStop { max_height, steps })
    }

    /// Stop after this many steps only.
    pub const fn after_steps(steps: u64) -> Self {
        LatticeStop {
            max_height: None,
            steps: Some(steps),
        }
    }

    /// Stop once column 1 holds this many grains only.
    pub const fn at_height(max_height: u32) -> Self {
        LatticeStop {
            max_height: Some(max_height),
            steps: None,
        }
    }

    pub fn max_height(&self) -> Option<u32> {
        self.max_height
    }

    pub fn steps(&self) -> Option<u64> {
        self.steps
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    MaxHeight,
    Steps,
    /// The observer asked to stop: the run was interrupted before its stop.
    Interrupted,
}
