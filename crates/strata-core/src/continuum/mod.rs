//! The continuum model of paper sections III and IV: surface flows of two species in the
//! form of Boutreux and de Gennes, with the collision matrix of eq. (22, canonical1) (capture,
//! amplification, cross-amplification), thin flow, and thick flow with percolation, exactly
//! as docs/model.md writes them.
//!
//! Equations (eq. 14, R_et_h): `dR_a/dt = -v dR_a/dx + Gamma_a`, `dh/dt = -Gamma_1 - Gamma_2`.
//!
//! Discretization: finite volumes of width `dx = L / cells`, first-order upwind advection of
//! the rolling thicknesses, the local angle `theta_i = (h_i - h_{i+1}) / dx` (the downstream
//! difference, upwind for the uphill-moving kink), and explicit Euler steps whose length is
//! chosen every step from the advection and collision rates (see [`Continuum::stable_dt`]).
//! Every volume that leaves one field enters another in the same step, so grains are
//! conserved to rounding: docs/numerics.md.

/// A sweep over the cells compiled three times: for the target's baseline (on x86-64, SSE2:
/// two `f64` per vector), for AVX2 (four) and for AVX-512 (eight); the widest the processor
/// has runs ([`Simd`]). All three do the same operations in the same order (Rust never fuses
/// a multiplication and an addition, and FMA is not enabled), so they give the same results
/// bit for bit (`tests/it/plain_continuum.rs` checks it).
macro_rules! sweep_kernel {
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$attr])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn portable($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    portable($($arg),*)
                }
                #[target_feature(enable = "avx512f")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? {
                    portable($($arg),*)
                }
                match $crate::continuum::Simd::current() {
                    // SAFETY: the processor has AVX-512 F, all `avx512` needs.
                    $crate::continuum::Simd::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: the processor has AVX2, all `avx2` needs.
                    $crate::continuum::Simd::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::continuum::Simd::Baseline => {}
                }
            }
            portable($($arg),*)
        }
    };
}

pub mod deposit;
mod simd;
mod surface;
mod sweep;

use serde::{Deserialize, Serialize};

use crate::flow::{require, Boundary, InvalidParams, InvalidState, Regime};
pub use crate::flow::{LARGE, SMALL};
use crate::Observer;
pub use deposit::Deposit;
pub use simd::{use_simd, Simd};

/// Samples of the fronts' records in the time a grain rolls the silo's length (0.1 time
/// units for `L = 50`, `v = 1`: ten or more samples across a climb of the kink).
pub const SAMPLES_PER_TRANSIT: f64 = 500.0;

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

/// Volumes per species (`[small, large]`): `poured + initial = static + rolling + outflow`
/// to rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Volumes {
    pub poured: [f64; 2],
    /// What the pile and the flow held at the start (zero for the paper's start).
    pub initial: [f64; 2],
    pub static_: [f64; 2],
    pub rolling: [f64; 2],
    pub outflow: [f64; 2],
}

impl Volumes {
    /// The largest relative imbalance of the two species' budgets.
    pub fn imbalance(&self) -> f64 {
        [SMALL, LARGE]
            .iter()
            .map(|&s| {
                let inflow = self.poured[s] + self.initial[s];
                let held = self.static_[s] + self.rolling[s] + self.outflow[s];
                (inflow - held).abs() / inflow.abs().max(f64::MIN_POSITIVE)
            })
            .fold(0.0, f64::max)
    }
}

/// A state to start from other than the paper's (flat floor, nothing rolling, a surface of
/// large grains): all four fields, one value per cell. The pile below the surface is
/// recorded as one layer of the surface composition.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialState {
    pub h: Vec<f64>,
    pub phi1: Vec<f64>,
    pub r1: Vec<f64>,
    pub r2: Vec<f64>,
}

/// The exchange rates `[Gamma_1, Gamma_2]` between the rolling phase and the surface of a
/// cell (negative: capture, positive: amplification), and the largest rate of the cell
/// for the choice of the time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exchange {
    pub gamma: [f64; 2],
    /// `sum |M_ab|`: how fast the collisions change `R`.
    pub collision_rate: f64,
    /// `d(Gamma_1 + Gamma_2)/d theta`: how fast the collisions move `h`, per unit slope.
    pub slope_coupling: f64,
}

/// The collision terms of docs/model.md (the continuum model), for one cell.
impl ContinuumParams {
    /// Thick flow: percolation where `R1` exceeds this (`epsilon`); never in thin flow.
    #[inline(always)]
    fn percolation(&self) -> f64 {
        if self.regime == Regime::Thick {
            self.epsilon
        } else {
            f64::INFINITY
        }
    }

    /// Exchange rates on a surface of slope `theta` and composition `phi1` under rolling
    /// thicknesses `r1`, `r2`: thick flow's where `R1 > epsilon`, the matrix elsewhere.
    #[inline(always)]
    pub fn exchange(&self, theta: f64, phi1: f64, r1: f64, r2: f64) -> Exchange {
        // Both forms are computed and one is selected, without branches, so that a sweep
        // over the cells vectorizes; one select per value, as a choice between the two
        // structures would become a branch.
        let thick = self.percolating_exchange(theta, r1, r2);
        let thin = self.matrix_exchange(theta, phi1, r1, r2);
        let percolating = r1 > self.percolation();
        let pick = |thick: f64, thin: f64| if percolating { thick } else { thin };
        Exchange {
            gamma: [
                pick(thick.gamma[SMALL], thin.gamma[SMALL]),
                pick(thick.gamma[LARGE], thin.gamma[LARGE]),
            ],
            collision_rate: pick(thick.collision_rate, thin.collision_rate),
            slope_coupling: pick(thick.slope_coupling, thin.slope_coupling),
        }
    }

    /// Thick flow (section IV.B, eq. (29, percoUpperPart), where `R1 > epsilon`: only the small
    /// grains at the bottom of the flow meet the surface, pressed by the whole flow above
    /// them.
    #[inline(always)]
    fn percolating_exchange(&self, theta: f64, r1: f64, r2: f64) -> Exchange {
        let m = self.g11 * (theta - self.theta11);
        Exchange {
            gamma: [m * (r1 + r2), 0.0],
            collision_rate: 2.0 * m.abs(),
            slope_coupling: self.g11 * (r1 + r2),
        }
    }

    /// Thin flow, eq. (22, canonical1), and thick flow where `R1 <= epsilon`: d_a = theta -
    /// theta_a(phi), repose angles linear in the surface composition (Fig. 5). Capture
    /// (d < 0) takes the rolling grains; amplification (d > 0) takes static grains in
    /// proportion to their share.
    #[inline(always)]
    fn matrix_exchange(&self, theta: f64, phi1: f64, r1: f64, r2: f64) -> Exchange {
        let phi2 = 1.0 - phi1;
        let d1 = theta - (self.theta11 * phi1 + self.theta12 * phi2);
        let d2 = theta - (self.theta21 * phi1 + self.theta22 * phi2);
        let f11 = if d1 < 0.0 { 1.0 } else { phi1 };
        let f22 = if d2 < 0.0 { 1.0 } else { phi2 };
        // Cross-amplification: static small set rolling by rolling large, and vice versa.
        let f12 = if d2 > 0.0 { phi1 } else { 0.0 };
        let f21 = if d1 > 0.0 { phi2 } else { 0.0 };
        let (m11, m22) = (self.g11 * d1 * f11, self.g22 * d2 * f22);
        let (m12, m21) = (self.g12 * d2 * f12, self.g21 * d1 * f21);
        let (c11, c22, c12, c21) = (
            self.g11 * f11,
            self.g22 * f22,
            self.g12 * f12,
            self.g21 * f21,
        );
        Exchange {
            gamma: [m11 * r1 + m12 * r2, m21 * r1 + m22 * r2],
            collision_rate: m11.abs() + m12.abs() + m21.abs() + m22.abs(),
            slope_coupling: (c11 + c21) * r1 + (c12 + c22) * r2,
        }
    }
}

/// The composition laid down by captures `capture = [-Gamma_1, -Gamma_2]` (eq. 16, phi): the
/// captured fractions where both species are captured, pure where one is, `phi1` unchanged
/// where neither is.
#[inline(always)]
pub fn laid_composition(capture: [f64; 2], phi1: f64) -> f64 {
    // The mixture is computed whatever the case, and each choice is a select of values, so
    // that a sweep over the cells has no branch.
    let mixture = capture[SMALL] / (capture[SMALL] + capture[LARGE]);
    let small_only = if capture[LARGE] > 0.0 { mixture } else { 1.0 };
    let no_small = if capture[LARGE] > 0.0 { 0.0 } else { phi1 };
    if capture[SMALL] > 0.0 {
        small_only
    } else {
        no_small
    }
}

/// The four fields, one value per cell: rolling thicknesses `R1`, `R2`, pile height `h`,
/// surface composition `phi1`.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Fields {
    r: [Vec<f64>; 2],
    h: Vec<f64>,
    phi1: Vec<f64>,
}

/// The state of a continuum run. The whole state serializes (a checkpoint: docs/reliability.md);
/// [`Continuum::check`] tells whether a state read back fits its parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Continuum {
    params: ContinuumParams,
    dx: f64,
    fields: Fields,
    /// The fields after the step, where the step meets no limit (`sweep::unlimited_sweep`):
    /// written there, then swapped with `fields`.
    next: Fields,
    /// Scratch of one step, per cell: the exchange rates `Gamma_a`, then the rates the
    /// step applies (with the wall's capture, the capture limit and the floor).
    gamma: [Vec<f64>; 2],
    /// Scratch of one step, `cells + 1` faces: the flux `v R_a` through the left face of
    /// each cell (`v R_a^0` into the first, then the old `R_a` of the cell uphill), so that
    /// the update of a cell reads its inflow instead of carrying it from the cell before.
    flux: [Vec<f64>; 2],
    /// Scratch of one step, per cell: the largest rate of the cell (`1 / dt` of its bound).
    rate: Vec<f64>,
    /// Scratch of one step, per cell: the surface solved for where the rates depend on it
    /// ([`ContinuumParams::surface_exchange`]), NaN where the surface after the step is
    /// what the rates lay down.
    surface: Vec<f64>,
    /// Scratch of one step, a bit per cell: its record is more than a change of its top
    /// layer ([`Deposit::record_step`]).
    rest: Vec<u32>,
    deposit: Deposit,
    /// Cells at and beyond this index hold no rolling grain and do not change.
    front: usize,
    time: f64,
    steps: u64,
    cell_updates: u64,
    dt_range: (f64, f64),
    volumes: Volumes,
}

impl Continuum {
    /// The paper's start: a flat floor `h = 0`, nothing rolling, a surface of large grains.
    pub fn new(params: ContinuumParams) -> Self {
        let n = params.cells;
        let start = InitialState {
            h: vec![0.0; n],
            phi1: vec![0.0; n],
            r1: vec![0.0; n],
            r2: vec![0.0; n],
        };
        Self::with_state(params, start)
    }

    /// Starts from `state` (each field must have one value per cell).
    pub fn with_state(params: ContinuumParams, state: InitialState) -> Self {
        let n = params.cells;
        assert!(
            [&state.h, &state.phi1, &state.r1, &state.r2]
                .iter()
                .all(|f| f.len() == n),
            "an initial state needs one value per cell"
        );
        let dx = params.dx();
        let mut deposit = Deposit::new(n, params.deposit_tolerance);
        let mut initial = [0.0; 2];
        for i in 0..n {
            if state.h[i] > 0.0 {
                deposit.lay(i, state.h[i], state.phi1[i]);
            }
            initial[SMALL] += (state.h[i] * state.phi1[i] + state.r1[i]) * dx;
            initial[LARGE] += (state.h[i] * (1.0 - state.phi1[i]) + state.r2[i]) * dx;
        }
        let front = (0..n)
            .rev()
            .find(|&i| state.r1[i] > 0.0 || state.r2[i] > 0.0)
            .map_or(0, |i| i + 1);
        let volumes = Volumes {
            initial,
            static_: [
                (0..n).map(|i| state.h[i] * state.phi1[i] * dx).sum(),
                (0..n)
                    .map(|i| state.h[i] * (1.0 - state.phi1[i]) * dx)
                    .sum(),
            ],
            ..Volumes::default()
        };
        let fields = Fields {
            r: [state.r1, state.r2],
            h: state.h,
            phi1: state.phi1,
        };
        Continuum {
            dx,
            next: fields.clone(),
            fields,
            gamma: [vec![0.0; n], vec![0.0; n]],
            flux: [vec![0.0; n + 1], vec![0.0; n + 1]],
            rate: vec![0.0; n],
            surface: vec![f64::NAN; n],
            rest: vec![0; n.div_ceil(32)],
            deposit,
            front,
            time: 0.0,
            steps: 0,
            cell_updates: 0,
            dt_range: (f64::INFINITY, 0.0),
            volumes,
            params,
        }
    }

    /// Whether a state read back (from a checkpoint) fits its parameters: every field and
    /// scratch array of the length its cells ask for, the grid spacing that of the
    /// parameters. A state that passes cannot index out of bounds.
    pub fn check(&self) -> Result<(), InvalidState> {
        let n = self.params.cells;
        let fields = |f: &Fields| {
            [&f.r[0], &f.r[1], &f.h, &f.phi1]
                .iter()
                .all(|v| v.len() == n)
        };
        require(fields(&self.fields) && fields(&self.next), "the fields")?;
        require(
            self.gamma
                .iter()
                .chain([&self.rate, &self.surface])
                .all(|v| v.len() == n)
                && self.flux.iter().all(|v| v.len() == n + 1)
                && self.rest.len() == n.div_ceil(32),
            "the scratch of a step",
        )?;
        require(self.deposit.fits(n), "the deposit record")?;
        require(self.front <= n, "the front of the flow")?;
        require(self.dx == self.params.dx(), "the grid spacing")
    }

    pub fn params(&self) -> &ContinuumParams {
        &self.params
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Cell updates so far (idle cells beyond the rolling front are not updated).
    pub fn cell_updates(&self) -> u64 {
        self.cell_updates
    }

    /// Shortest and longest time step taken so far.
    pub fn dt_range(&self) -> (f64, f64) {
        self.dt_range
    }

    /// Cell centres `x_i = (i + 1/2) dx`.
    pub fn x(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dx
    }

    pub fn dx(&self) -> f64 {
        self.dx
    }

    pub fn h(&self) -> &[f64] {
        &self.fields.h
    }

    pub fn r1(&self) -> &[f64] {
        &self.fields.r[SMALL]
    }

    pub fn r2(&self) -> &[f64] {
        &self.fields.r[LARGE]
    }

    pub fn phi1(&self) -> &[f64] {
        &self.fields.phi1
    }

    pub fn deposit(&self) -> &Deposit {
        &self.deposit
    }

    /// The local angles `theta = -dh/dx` of the current state.
    pub fn theta(&self) -> Vec<f64> {
        (0..self.params.cells).map(|i| self.slope_at(i)).collect()
    }

    /// `theta_i = (h_i - h_{i+1}) / dx`; the last cell, with no downhill neighbour, takes
    /// the slope of the one before it.
    #[inline(always)]
    fn slope_at(&self, i: usize) -> f64 {
        let n = self.params.cells;
        let j = i.min(n - 2);
        (self.fields.h[j] - self.fields.h[j + 1]) / self.dx
    }

    /// The downstream end of the rolling stream, where the kink is: the right edge of the
    /// last cell whose rolling thickness `R1 + R2` is above half the inflow (the rolling
    /// layer never vanishes exactly); 0 when nothing rolls there.
    pub fn front_position(&self) -> f64 {
        let threshold = 0.5 * (self.params.r1_0 + self.params.r2_0);
        let [r1, r2] = &self.fields.r;
        let above = |i: usize| r1[i] + r2[i] > threshold;
        // Blocks of 16 cells from the wall: a block with no cell above the threshold (most,
        // below the kink) is passed with one branch-free test, which vectorizes.
        let mut end = r1.len();
        while end >= 16 {
            let start = end - 16;
            let (b1, b2): (&[f64; 16], &[f64; 16]) = (
                r1[start..end].try_into().unwrap(),
                r2[start..end].try_into().unwrap(),
            );
            if b1
                .iter()
                .zip(b2)
                .fold(false, |any, (a, b)| any | (a + b > threshold))
            {
                break;
            }
            end = start;
        }
        if let Some(i) = (0..end).rev().find(|&i| above(i)) {
            return (i + 1) as f64 * self.dx;
        }
        0.0
    }

    /// No step is longer than this: `courant dx / v`, the bound of the advection alone
    /// ([`Continuum::step_towards`] takes the smallest of all bounds).
    pub fn longest_step(&self) -> f64 {
        self.params.courant * self.dx / self.params.v
    }

    /// Whether a record last sampled at time `last` (`None`: never) takes a sample now: when
    /// the run has reached a multiple of [`Continuum::sample_interval`] not yet sampled. A
    /// record sampled through this is spaced in time, not in steps, so what is read off it
    /// (the kink's climbs, the front's swing) does not change with the grid or the time
    /// step; it takes every step when steps are longer than the interval.
    pub fn sample_due(&self, last: Option<f64>) -> bool {
        let interval = self.sample_interval();
        last.is_none_or(|last| (self.time / interval).floor() > (last / interval).floor())
    }

    /// The spacing in time of the records of the fronts: [`SAMPLES_PER_TRANSIT`] samples in
    /// the time a grain takes to roll the length of the silo, `L / v`.
    pub fn sample_interval(&self) -> f64 {
        self.params.length / (SAMPLES_PER_TRANSIT * self.params.v)
    }

    /// Volumes per species.
    pub fn volumes(&self) -> Volumes {
        let mut v = self.volumes;
        for s in [SMALL, LARGE] {
            v.rolling[s] = self.fields.r[s].iter().sum::<f64>() * self.dx;
        }
        v
    }

    /// Runs until `stop.time`, showing every step to `observer`; `true` if it got there.
    pub fn run(&mut self, stop: &ContinuumStop, observer: &mut impl Observer<Self>) -> bool {
        self.run_until(stop.time, observer)
    }

    /// Runs until time `target` exactly (the last step is shortened to land on it), showing
    /// every step to `observer`; `true` if it got there.
    pub fn run_until(&mut self, target: f64, observer: &mut impl Observer<Self>) -> bool {
        while self.time < target {
            self.step_towards(target);
            if observer.after_step(self).is_break() {
                return false;
            }
        }
        true
    }

    /// The longest stable step of the current state, times the Courant number, and what the
    /// exchange rates capture, `-sum Gamma_a` in the order of the cells (the ledger of a step
    /// that meets no limit, the last cell's wall capture not included). Each field's
    /// explicit update stays monotone (no overshoot) if, in every cell,
    /// `dt (v / dx + sum |M_ab|) <= 1` for the rolling thicknesses (advected downhill,
    /// exchanged by the collisions), and `dt c / dx <= 1` for the height, where
    /// `c = d(Gamma_1 + Gamma_2)/d theta` (about `gamma R`) is the speed at which the
    /// collisions carry `h` uphill (`dh/dt = c dh/dx +` sources). The step is `courant`
    /// times the smallest of these bounds.
    ///
    /// Leaves in the scratch of the step each cell's exchange rates, its rate and the fluxes
    /// through its faces.
    fn stable_dt(&mut self) -> (f64, [f64; 2]) {
        let n = self.params.cells;
        let active = (self.front + 1).min(n);
        let inv_dx = 1.0 / self.dx;
        let v = self.params.v;
        let Fields {
            r: [r1, r2],
            h,
            phi1,
        } = &self.fields;
        let [g1, g2] = &mut self.gamma;
        let [f1, f2] = &mut self.flux;
        (f1[0], f2[0]) = (v * self.params.r1_0, v * self.params.r2_0);
        // theta_i = (h_i - h_{i+1}) / dx in the cells with a downhill neighbour.
        let m = active.min(n - 1);
        let now = sweep::State {
            r: [&r1[..m], &r2[..m]],
            h: &h[..=m],
            phi1: &phi1[..m],
        };
        let captured = sweep::exchange_sweep(
            &self.params,
            inv_dx,
            now,
            &mut g1[..m],
            &mut g2[..m],
            &mut self.rate[..m],
            &mut self.surface[..m],
            &mut f1[1..=m],
            &mut f2[1..=m],
        );
        // The last cell takes its neighbour's slope.
        if active == n {
            let i = n - 1;
            let theta = (h[n - 2] - h[n - 1]) * inv_dx;
            let wall = if self.params.boundary == Boundary::Wall {
                [v * r1[i] * inv_dx, v * r2[i] * inv_dx]
            } else {
                [0.0; 2]
            };
            let (e, surface) = self
                .params
                .surface_exchange(theta, phi1[i], r1[i], r2[i], wall);
            self.surface[i] = surface.unwrap_or(f64::NAN);
            (g1[i], g2[i]) = (e.gamma[SMALL], e.gamma[LARGE]);
            self.rate[i] = sweep::cell_rate(&self.params, inv_dx, &e);
            (f1[n], f2[n]) = (v * r1[i], v * r2[i]);
        }
        let stable = self.params.courant / sweep::max_rate(v * inv_dx, &self.rate[..active]);
        (stable, captured)
    }

    /// One explicit step, of the stable length or to time `target`, whichever is sooner.
    ///
    /// After the exchange sweep of [`Continuum::stable_dt`]: the update of the fields, each
    /// cell independent of the others (it reads its fluxes from the scratch), vectorized;
    /// then the record, vectorized where only the top layers change, and the ledger, whose
    /// sums go in the order of the cells.
    pub fn step_towards(&mut self, target: f64) {
        let (stable, mut captured) = self.stable_dt();
        let (dt, landing) = if self.time + stable >= target {
            (target - self.time, true)
        } else {
            (stable, false)
        };
        let n = self.params.cells;
        let active = (self.front + 1).min(n);
        let inv_dx = 1.0 / self.dx;
        // The cells with a cell downhill: what leaves one enters the next.
        let m = active.min(n - 1);
        if !self.update(dt, m) {
            // A limit cut some rates: the ledger sums the rates applied.
            captured = [SMALL, LARGE].map(|s| self.gamma[s][..m].iter().fold(0.0, |c, g| c - g));
        }
        let Fields {
            r: [r1, r2],
            h,
            phi1,
        } = &mut self.fields;
        let [g1, g2] = &mut self.gamma;
        let [f1, f2] = &self.flux;
        if active == n {
            let i = n - 1;
            let out = [f1[n], f2[n]];
            let mut gamma = [g1[i], g2[i]];
            let outflow = if self.params.boundary == Boundary::Wall {
                // Every grain that reaches the wall is captured there.
                gamma = [SMALL, LARGE].map(|s| gamma[s] - out[s] * inv_dx);
                [0.0; 2]
            } else {
                self.volumes.outflow[SMALL] += dt * out[SMALL];
                self.volumes.outflow[LARGE] += dt * out[LARGE];
                out
            };
            let cell = sweep::Cell {
                r: [r1[i], r2[i]],
                inflow: [f1[i], f2[i]],
                outflow,
                gamma,
                h: h[i],
                phi1: phi1[i],
                surface: self.surface[i],
            };
            let c = cell.update(dt, inv_dx);
            (r1[i], r2[i], g1[i], g2[i]) = (c.r[SMALL], c.r[LARGE], c.gamma[SMALL], c.gamma[LARGE]);
            (h[i], phi1[i]) = (c.h, c.phi1);
            captured = [SMALL, LARGE].map(|s| captured[s] - c.gamma[s]);
        }
        self.deposit.record_step(
            dt,
            [&g1[..active], &g2[..active]],
            &phi1[..active],
            &mut self.rest,
        );
        let front = (0..active)
            .rev()
            .find(|&i| r1[i] > 0.0 || r2[i] > 0.0)
            .map_or(0, |i| i + 1);
        let captured = captured.map(|c| c * dt * self.dx);
        for s in [SMALL, LARGE] {
            self.volumes.poured[s] += dt * [self.params.r1_0, self.params.r2_0][s] * self.params.v;
            self.volumes.static_[s] += captured[s];
        }
        self.front = front.max(usize::from(
            self.params.r1_0 > 0.0 || self.params.r2_0 > 0.0,
        ));
        self.time = if landing { target } else { self.time + dt };
        self.steps += 1;
        self.cell_updates += active as u64;
        self.dt_range = (self.dt_range.0.min(dt), self.dt_range.1.max(dt));
    }

    /// The step of the fields in the cells `0..m` (those with a downhill neighbour): into
    /// `next`, then swapped in, where no cell meets a limit; in place, limits included,
    /// where one does (then `false`).
    fn update(&mut self, dt: f64, m: usize) -> bool {
        let inv_dx = 1.0 / self.dx;
        let [f1, f2] = &self.flux;
        let [g1, g2] = &mut self.gamma;
        let Fields {
            r: [r1, r2],
            h,
            phi1,
        } = &mut self.fields;
        let next = &mut self.next;
        let [next_r1, next_r2] = &mut next.r;
        let now = sweep::State {
            r: [&r1[..m], &r2[..m]],
            h: &h[..m],
            phi1: &phi1[..m],
        };
        let surface = &self.surface[..m];
        let unlimited = sweep::unlimited_sweep(
            dt,
            inv_dx,
            [&f1[..=m], &f2[..=m]],
            [&g1[..m], &g2[..m]],
            surface,
            now,
            &mut next_r1[..m],
            &mut next_r2[..m],
            &mut next.h[..m],
            &mut next.phi1[..m],
        );
        if unlimited {
            // The cells from m on are not swept: the next state keeps them as they are.
            for (next, now) in [
                (next_r1, r1),
                (next_r2, r2),
                (&mut next.h, h),
                (&mut next.phi1, phi1),
            ] {
                next[m..].copy_from_slice(&now[m..]);
            }
            std::mem::swap(&mut self.fields, &mut self.next);
        } else {
            sweep::update_sweep(
                dt,
                inv_dx,
                [&f1[..=m], &f2[..=m]],
                ([&mut g1[..m], &mut g2[..m]], surface),
                [&mut r1[..m], &mut r2[..m]],
                &mut h[..m],
                &mut phi1[..m],
            );
        }
        unlimited
    }
}
