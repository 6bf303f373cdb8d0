//! The continuum model of paper sections III and IV: surface flows of two species in the
//! form of Boutreux and de Gennes, with the collision matrix of eq. (canonical1) (capture,
//! amplification, cross-amplification), thin flow, and thick flow with percolation, exactly
//! as docs/model.md writes them.
//!
//! Equations (eq. R_et_h): `dR_a/dt = -v dR_a/dx + Gamma_a`, `dh/dt = -Gamma_1 - Gamma_2`.
//!
//! Discretization: finite volumes of width `dx = L / cells`, first-order upwind advection of
//! the rolling thicknesses, the local angle `theta_i = (h_i - h_{i+1}) / dx` (the downstream
//! difference, upwind for the uphill-moving kink), and explicit Euler steps whose length is
//! chosen every step from the advection and collision rates (see [`Continuum::stable_dt`]).
//! Every volume that leaves one field enters another in the same step, so grains are
//! conserved to rounding: docs/numerics.md.

pub mod deposit;

use serde::{Deserialize, Serialize};

use crate::flow::{Boundary, InvalidParams, Regime};
pub use crate::flow::{LARGE, SMALL};
use crate::Observer;
pub use deposit::Deposit;

/// The parameters of a continuum run as given (the `[continuum]` table of a run file), not
/// yet checked: [`ContinuumParams::new`] turns them into a run description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ContinuumParams(ContinuumSpec);

impl ContinuumParams {
    /// Checks `spec`: a positive length on at least two cells, a positive speed, finite
    /// angles, finite non-negative inflows, rates and `epsilon`, a Courant number in
    /// `(0, 1]`, a positive `deposit_dz` and a tolerance in `[0, 1]`. (No inflow at all is a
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
        if spec.cells < 2 {
            return bad("cells", "must be at least 2");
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
        if !(spec.courant > 0.0 && spec.courant <= 1.0) {
            return bad("courant", "must be above 0, at most 1");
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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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
    /// thicknesses `r1`, `r2`.
    #[inline(always)]
    pub fn exchange(&self, theta: f64, phi1: f64, r1: f64, r2: f64) -> Exchange {
        // Both forms are computed and one is selected, without branches, so that a sweep
        // over the cells vectorizes.
        // Thick flow (section IV.B, eq. percoUpperPart): only the small grains at the bottom
        // of the flow meet the surface, pressed by the whole flow above them.
        let m = self.g11 * (theta - self.theta11);
        let thick = Exchange {
            gamma: [m * (r1 + r2), 0.0],
            collision_rate: 2.0 * m.abs(),
            slope_coupling: self.g11 * (r1 + r2),
        };
        // Thin flow, eq. (canonical1): d_a = theta - theta_a(phi), repose angles linear in
        // the surface composition (Fig. 5). Capture (d < 0) takes the rolling grains;
        // amplification (d > 0) takes static grains in proportion to their share.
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
        let thin = Exchange {
            gamma: [m11 * r1 + m12 * r2, m21 * r1 + m22 * r2],
            collision_rate: m11.abs() + m12.abs() + m21.abs() + m22.abs(),
            slope_coupling: (c11 + c21) * r1 + (c12 + c22) * r2,
        };
        if r1 > self.percolation() {
            thick
        } else {
            thin
        }
    }
}

/// The composition laid down by captures `capture = [-Gamma_1, -Gamma_2]` (eq. phi): the
/// captured fractions where both species are captured, pure where one is, `phi1` unchanged
/// where neither is.
#[inline(always)]
pub fn laid_composition(capture: [f64; 2], phi1: f64) -> f64 {
    match (capture[SMALL] > 0.0, capture[LARGE] > 0.0) {
        (true, true) => capture[SMALL] / (capture[SMALL] + capture[LARGE]),
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) => phi1,
    }
}

/// The state of a continuum run.
#[derive(Clone, Debug)]
pub struct Continuum {
    params: ContinuumParams,
    dx: f64,
    /// Rolling thicknesses `R1`, `R2`, pile height `h`, surface composition `phi1`.
    r: [Vec<f64>; 2],
    h: Vec<f64>,
    phi1: Vec<f64>,
    /// Per cell, this step: the exchange rates.
    gamma: [Vec<f64>; 2],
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
        Continuum {
            dx,
            r: [state.r1, state.r2],
            h: state.h,
            phi1: state.phi1,
            gamma: [vec![0.0; n], vec![0.0; n]],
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
        &self.h
    }

    pub fn r1(&self) -> &[f64] {
        &self.r[SMALL]
    }

    pub fn r2(&self) -> &[f64] {
        &self.r[LARGE]
    }

    pub fn phi1(&self) -> &[f64] {
        &self.phi1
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
        (self.h[j] - self.h[j + 1]) / self.dx
    }

    /// The downstream end of the rolling stream, where the kink is: the right edge of the
    /// last cell whose rolling thickness `R1 + R2` is above half the inflow (the rolling
    /// layer never vanishes exactly); 0 when nothing rolls there.
    pub fn front_position(&self) -> f64 {
        let threshold = 0.5 * (self.params.r1_0 + self.params.r2_0);
        (0..self.params.cells)
            .rev()
            .find(|&i| self.r[SMALL][i] + self.r[LARGE][i] > threshold)
            .map_or(0.0, |i| (i + 1) as f64 * self.dx)
    }

    /// Volumes per species.
    pub fn volumes(&self) -> Volumes {
        let mut v = self.volumes;
        for s in [SMALL, LARGE] {
            v.rolling[s] = self.r[s].iter().sum::<f64>() * self.dx;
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

    /// The longest stable step of the current state, times the Courant number. Each field's
    /// explicit update stays monotone (no overshoot) if, in every cell,
    /// `dt (v / dx + sum |M_ab|) <= 1` for the rolling thicknesses (advected downhill,
    /// exchanged by the collisions), and `dt c / dx <= 1` for the height, where
    /// `c = d(Gamma_1 + Gamma_2)/d theta` (about `gamma R`) is the speed at which the
    /// collisions carry `h` uphill (`dh/dt = c dh/dx +` sources). The step is `courant`
    /// times the smallest of these bounds.
    fn stable_dt(&mut self) -> f64 {
        let n = self.params.cells;
        let active = (self.front + 1).min(n);
        let inv_dx = 1.0 / self.dx;
        let advection = self.params.v * inv_dx;
        let (h, phi1) = (&self.h[..n], &self.phi1[..active]);
        let (r1, r2) = (&self.r[SMALL][..active], &self.r[LARGE][..active]);
        let [g1, g2] = &mut self.gamma;
        let (g1, g2) = (&mut g1[..active], &mut g2[..active]);
        let mut rate = advection;
        let params = &self.params;
        let mut cell = |i: usize, theta: f64| {
            let e = params.exchange(theta, phi1[i], r1[i], r2[i]);
            g1[i] = e.gamma[SMALL];
            g2[i] = e.gamma[LARGE];
            let bound = (advection + e.collision_rate).max(e.slope_coupling * inv_dx);
            rate = rate.max(bound);
        };
        // theta_i = (h_i - h_{i+1}) / dx; the last cell takes its neighbour's slope.
        let interior = active.min(n - 1);
        for i in 0..interior {
            cell(i, (h[i] - h[i + 1]) * inv_dx);
        }
        if active == n {
            cell(n - 1, (h[n - 2] - h[n - 1]) * inv_dx);
        }
        self.params.courant / rate
    }

    /// One explicit step, of the stable length or to time `target`, whichever is sooner.
    pub fn step_towards(&mut self, target: f64) {
        let stable = self.stable_dt();
        let (dt, landing) = if self.time + stable >= target {
            (target - self.time, true)
        } else {
            (stable, false)
        };
        let n = self.params.cells;
        let active = (self.front + 1).min(n);
        let (dx, v) = (self.dx, self.params.v);
        let inv_dx = 1.0 / dx;
        let wall = self.params.boundary == Boundary::Wall;
        let mut inflow = [v * self.params.r1_0, v * self.params.r2_0];
        let mut captured = [0.0; 2];
        let mut front = 0;
        let [r1, r2] = &mut self.r;
        let (r1, r2) = (&mut r1[..active], &mut r2[..active]);
        let (g1, g2) = (&self.gamma[SMALL][..active], &self.gamma[LARGE][..active]);
        let (h, phi1) = (&mut self.h[..active], &mut self.phi1[..active]);
        for i in 0..active {
            let r = [r1[i], r2[i]];
            let out = [v * r[SMALL], v * r[LARGE]];
            let mut gamma = [g1[i], g2[i]];
            let mut flux_out = out;
            if i + 1 == n {
                if wall {
                    // Every grain that reaches the wall is captured there.
                    gamma = [
                        gamma[SMALL] - out[SMALL] * inv_dx,
                        gamma[LARGE] - out[LARGE] * inv_dx,
                    ];
                    flux_out = [0.0; 2];
                } else {
                    self.volumes.outflow[SMALL] += dt * out[SMALL];
                    self.volumes.outflow[LARGE] += dt * out[LARGE];
                }
            }
            // Thick flow captures small grains in proportion to the whole flow (R1 + R2), which
            // can take more than R1 holds in one step: the capture stops when R1 runs out.
            for (s, g) in gamma.iter_mut().enumerate() {
                let left = r[s] + dt * ((inflow[s] - flux_out[s]) * inv_dx + *g);
                if left < 0.0 {
                    *g -= left / dt;
                }
            }
            // The floor cannot be amplified: erosion is limited to the pile there is.
            let erosion = gamma[SMALL].max(0.0) + gamma[LARGE].max(0.0);
            let growth = (-gamma[SMALL]).max(0.0) + (-gamma[LARGE]).max(0.0);
            let height = h[i];
            if erosion > 0.0 && height + dt * (growth - erosion) < 0.0 {
                let k = (height / dt + growth) / erosion;
                for g in &mut gamma {
                    if *g > 0.0 {
                        *g *= k;
                    }
                }
            }
            r1[i] = (r[SMALL] + dt * ((inflow[SMALL] - flux_out[SMALL]) * inv_dx + gamma[SMALL]))
                .max(0.0);
            r2[i] = (r[LARGE] + dt * ((inflow[LARGE] - flux_out[LARGE]) * inv_dx + gamma[LARGE]))
                .max(0.0);
            captured[SMALL] -= gamma[SMALL];
            captured[LARGE] -= gamma[LARGE];
            inflow = out;
            let dh = -dt * (gamma[SMALL] + gamma[LARGE]);
            let phi = laid_composition([-gamma[SMALL], -gamma[LARGE]], phi1[i]);
            phi1[i] = phi;
            h[i] = (height + dh).max(0.0);
            if dh > 0.0 {
                self.deposit.lay(i, dh, phi);
            } else if dh < 0.0 {
                self.deposit.erode(i, -dh);
            }
            if r1[i] > 0.0 || r2[i] > 0.0 {
                front = i + 1;
            }
        }
        let captured = captured.map(|c| c * dt * dx);
        for s in [SMALL, LARGE] {
            self.volumes.poured[s] += dt * [self.params.r1_0, self.params.r2_0][s] * v;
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
}
