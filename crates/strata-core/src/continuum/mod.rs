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
mod params;
mod simd;
mod surface;
mod sweep;

use serde::{Deserialize, Serialize};

use crate::flow::{require, Boundary, InvalidState, Regime};
pub use crate::flow::{LARGE, SMALL};
use crate::Observer;
pub use deposit::Deposit;
pub use params::{ContinuumParams, ContinuumSpec, ContinuumStop, COURANT_RANGE, MIN_CELLS};
pub use simd::{use_simd, Simd};

/// Samples of the fronts' records in the time a grain rolls the silo's length (0.1 time
/// units for `L = 50`, `v = 1`: ten or more samples across a climb of the kink).
pub const SAMPLES_PER_TRANSIT: f64 = 500.0;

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
        self.run_until(stop.time(), observer)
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
