//! The continuum scheme of docs/numerics.md written plainly, one cell at a time, with the
//! collision formula of docs/model.md written out: the oracle that the solver's vectorized
//! passes match bit for bit, on random parameters and random initial states.

use proptest::prelude::*;
use strata_core::continuum::{Continuum, ContinuumParams, InitialState, LARGE, SMALL};
use strata_core::flow::{Boundary, Regime};

use super::continuum::any_params;

/// The collision terms of docs/model.md written out, with branches: on a surface of slope
/// `theta` and composition `phi1` under rolling thicknesses `r1`, `r2`, the exchange rates
/// `Gamma_1`, `Gamma_2`, `sum |M_ab|` (how fast they change `R`) and `d(Gamma_1 +
/// Gamma_2)/d theta` (how fast they move `h`).
fn plain_exchange(
    p: &ContinuumParams,
    theta: f64,
    phi1: f64,
    r1: f64,
    r2: f64,
) -> ([f64; 2], f64, f64) {
    if p.regime == Regime::Thick && r1 > p.epsilon {
        // Percolation (eq. 29, percoUpperPart): only the small grains at the bottom of the flow
        // meet the surface, pressed by the whole flow.
        let m = p.g11 * (theta - p.theta11);
        return ([m * (r1 + r2), 0.0], 2.0 * m.abs(), p.g11 * (r1 + r2));
    }
    // The matrix (eq. 22, canonical1): d_a = theta - theta_a(phi), repose angles linear in phi.
    let phi2 = 1.0 - phi1;
    let d1 = theta - (p.theta11 * phi1 + p.theta12 * phi2);
    let d2 = theta - (p.theta21 * phi1 + p.theta22 * phi2);
    // Capture (d < 0) takes rolling grains; amplification (d > 0) static ones, as their
    // share of the surface; cross-amplification: static small grains set rolling by large
    // rolling ones (d2 > 0), and static large ones by small rolling ones (d1 > 0).
    let (f11, f22) = (
        if d1 < 0.0 { 1.0 } else { phi1 },
        if d2 < 0.0 { 1.0 } else { phi2 },
    );
    let (f12, f21) = (
        if d2 > 0.0 { phi1 } else { 0.0 },
        if d1 > 0.0 { phi2 } else { 0.0 },
    );
    let (m11, m22) = (p.g11 * d1 * f11, p.g22 * d2 * f22);
    let (m12, m21) = (p.g12 * d2 * f12, p.g21 * d1 * f21);
    let gamma = [m11 * r1 + m12 * r2, m21 * r1 + m22 * r2];
    let collision_rate = m11.abs() + m12.abs() + m21.abs() + m22.abs();
    let slope_coupling = (p.g11 * f11 + p.g21 * f21) * r1 + (p.g12 * f12 + p.g22 * f22) * r2;
    (gamma, collision_rate, slope_coupling)
}

/// The composition of what a cell lays down, captures `capture` (per species, those above
/// 0 laid): the mixture of both, one species alone, or the old surface `phi1` where
/// nothing is laid.
fn plain_laid_composition(capture: [f64; 2], phi1: f64) -> f64 {
    match (capture[SMALL] > 0.0, capture[LARGE] > 0.0) {
        (true, true) => capture[SMALL] / (capture[SMALL] + capture[LARGE]),
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) => phi1,
    }
}

/// The scheme of docs/numerics.md written plainly, one cell at a time (the solver as it was
/// before it was split into vectorized passes): the oracle of
/// `the_solver_matches_the_plain_scheme_bit_for_bit`.
struct PlainContinuum {
    params: ContinuumParams,
    r: [Vec<f64>; 2],
    h: Vec<f64>,
    phi1: Vec<f64>,
    deposit: strata_core::continuum::Deposit,
    front: usize,
    time: f64,
    static_: [f64; 2],
    outflow: [f64; 2],
    dt_range: (f64, f64),
}

impl PlainContinuum {
    fn new(params: ContinuumParams, state: &InitialState) -> Self {
        let n = params.cells;
        let dx = params.dx();
        let mut deposit = strata_core::continuum::Deposit::new(n, params.deposit_tolerance);
        for i in 0..n {
            if state.h[i] > 0.0 {
                deposit.lay(i, state.h[i], state.phi1[i]);
            }
        }
        let front = (0..n)
            .rev()
            .find(|&i| state.r1[i] > 0.0 || state.r2[i] > 0.0)
            .map_or(0, |i| i + 1);
        PlainContinuum {
            params,
            r: [state.r1.clone(), state.r2.clone()],
            h: state.h.clone(),
            phi1: state.phi1.clone(),
            deposit,
            front,
            time: 0.0,
            static_: [
                (0..n).map(|i| state.h[i] * state.phi1[i] * dx).sum(),
                (0..n)
                    .map(|i| state.h[i] * (1.0 - state.phi1[i]) * dx)
                    .sum(),
            ],
            outflow: [0.0; 2],
            dt_range: (f64::INFINITY, 0.0),
        }
    }

    fn step_towards(&mut self, target: f64) {
        let p = &self.params;
        let n = p.cells;
        let dx = p.dx();
        let inv_dx = 1.0 / dx;
        let active = (self.front + 1).min(n);
        // The exchange rates and the stable step.
        let mut gammas = vec![[0.0; 2]; active];
        let mut surfaces = vec![None; active];
        let mut rate = p.v * inv_dx;
        for (i, (gamma, surface)) in gammas.iter_mut().zip(&mut surfaces).enumerate() {
            let j = i.min(n - 2);
            let theta = (self.h[j] - self.h[j + 1]) * inv_dx;
            let r = [self.r[SMALL][i], self.r[LARGE][i]];
            // The wall captures all that reaches it: part of what the last cell lays down.
            let wall = if i + 1 == n && p.boundary == Boundary::Wall {
                [p.v * r[SMALL] * inv_dx, p.v * r[LARGE] * inv_dx]
            } else {
                [0.0; 2]
            };
            // The surface the step lays down is the solver's; the rates on it are this
            // oracle's own, from the collision formula written out.
            (_, *surface) = p.surface_exchange(theta, self.phi1[i], r[SMALL], r[LARGE], wall);
            let phi = surface.unwrap_or(self.phi1[i]);
            let (g, collision_rate, slope_coupling) =
                plain_exchange(p, theta, phi, r[SMALL], r[LARGE]);
            *gamma = g;
            rate = rate.max((p.v * inv_dx + collision_rate).max(slope_coupling * inv_dx));
        }
        let stable = p.courant / rate;
        let (dt, landing) = if self.time + stable >= target {
            (target - self.time, true)
        } else {
            (stable, false)
        };
        let v = p.v;
        let mut inflow = [v * p.r1_0, v * p.r2_0];
        let mut captured = [0.0; 2];
        let mut front = 0;
        for (i, (mut gamma, surface)) in gammas.into_iter().zip(surfaces).enumerate() {
            let r = [self.r[SMALL][i], self.r[LARGE][i]];
            let out = [v * r[SMALL], v * r[LARGE]];
            let mut flux_out = out;
            if i + 1 == n {
                if p.boundary == Boundary::Wall {
                    gamma = [
                        gamma[SMALL] - out[SMALL] * inv_dx,
                        gamma[LARGE] - out[LARGE] * inv_dx,
                    ];
                    flux_out = [0.0; 2];
                } else {
                    self.outflow[SMALL] += dt * out[SMALL];
                    self.outflow[LARGE] += dt * out[LARGE];
                }
            }
            for (s, g) in gamma.iter_mut().enumerate() {
                let left = r[s] + dt * ((inflow[s] - flux_out[s]) * inv_dx + *g);
                if left < 0.0 {
                    *g -= left / dt;
                }
            }
            let erosion = gamma[SMALL].max(0.0) + gamma[LARGE].max(0.0);
            let growth = (-gamma[SMALL]).max(0.0) + (-gamma[LARGE]).max(0.0);
            let height = self.h[i];
            if erosion > 0.0 && height + dt * (growth - erosion) < 0.0 {
                let k = (height / dt + growth) / erosion;
                for g in &mut gamma {
                    if *g > 0.0 {
                        *g *= k;
                    }
                }
            }
            for s in [SMALL, LARGE] {
                self.r[s][i] =
                    (r[s] + dt * ((inflow[s] - flux_out[s]) * inv_dx + gamma[s])).max(0.0);
                captured[s] -= gamma[s];
            }
            inflow = out;
            let dh = -dt * (gamma[SMALL] + gamma[LARGE]);
            let phi = surface.unwrap_or_else(|| {
                plain_laid_composition([-gamma[SMALL], -gamma[LARGE]], self.phi1[i])
            });
            self.phi1[i] = phi;
            self.h[i] = (height + dh).max(0.0);
            if dh > 0.0 {
                self.deposit.lay(i, dh, phi);
            } else if dh < 0.0 {
                self.deposit.erode(i, -dh);
            }
            if self.r[SMALL][i] > 0.0 || self.r[LARGE][i] > 0.0 {
                front = i + 1;
            }
        }
        for s in [SMALL, LARGE] {
            self.static_[s] += captured[s] * dt * dx;
        }
        self.front = front.max(usize::from(p.r1_0 > 0.0 || p.r2_0 > 0.0));
        self.time = if landing { target } else { self.time + dt };
        self.dt_range = (self.dt_range.0.min(dt), self.dt_range.1.max(dt));
    }
}

/// Any state to start from: heights from 0 (so that amplification meets the floor), rolling
/// layers that may stop short of the last cell, compositions from 0 to 1.
fn any_state(cells: usize) -> impl Strategy<Value = InitialState> {
    let field = move |max: f64| proptest::collection::vec(0.0f64..max, cells);
    (
        field(3.0),
        field(1.0),
        field(2.0),
        field(2.0),
        0..=cells,
        0..=cells,
    )
        .prop_map(move |(h, phi1, mut r1, mut r2, dry1, dry2)| {
            // Some cells bare and some dry: the floor, and a front inside the grid.
            let h = h
                .iter()
                .map(|&x| if x < 0.5 { 0.0 } else { x - 0.5 })
                .collect();
            r1[dry1..].fill(0.0);
            r2[dry2..].fill(0.0);
            InitialState { h, phi1, r1, r2 }
        })
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The solver does exactly the arithmetic of the plain scheme: after every step the
    /// same fields, bit for bit, the same record layer for layer, the same ledger and time.
    #[test]
    fn the_solver_matches_the_plain_scheme_bit_for_bit(
        (params, state) in any_params().prop_flat_map(|p| {
            let cells = p.cells;
            (Just(p), prop_oneof![
                Just(None),
                any_state(cells).prop_map(Some),
            ])
        }),
        steps in 1usize..300,
        time in 1.0f64..60.0,
    ) {
        let n = params.cells;
        let state = state.unwrap_or(InitialState {
            h: vec![0.0; n],
            phi1: vec![0.0; n],
            r1: vec![0.0; n],
            r2: vec![0.0; n],
        });
        let mut plain = PlainContinuum::new(params.clone(), &state);
        let mut model = Continuum::with_state(params, state);
        for step in 0..steps {
            if model.time() >= time {
                break;
            }
            plain.step_towards(time);
            model.step_towards(time);
            prop_assert_eq!(bits(model.h()), bits(&plain.h), "h, step {}", step);
            prop_assert_eq!(bits(model.r1()), bits(&plain.r[SMALL]), "R1, step {}", step);
            prop_assert_eq!(bits(model.r2()), bits(&plain.r[LARGE]), "R2, step {}", step);
            prop_assert_eq!(bits(model.phi1()), bits(&plain.phi1), "phi1, step {}", step);
            prop_assert_eq!(model.time().to_bits(), plain.time.to_bits());
            // The kink's position, by its definition.
            let threshold = 0.5 * (model.params().r1_0 + model.params().r2_0);
            let front = (0..n)
                .rev()
                .find(|&i| plain.r[SMALL][i] + plain.r[LARGE][i] > threshold)
                .map_or(0.0, |i| (i + 1) as f64 * model.dx());
            prop_assert_eq!(model.front_position().to_bits(), front.to_bits());
        }
        prop_assert_eq!(model.dt_range(), plain.dt_range);
        let v = model.volumes();
        for s in [SMALL, LARGE] {
            prop_assert_eq!(v.static_[s].to_bits(), plain.static_[s].to_bits());
            prop_assert_eq!(v.outflow[s].to_bits(), plain.outflow[s].to_bits());
        }
        let layers = |d: &strata_core::continuum::Deposit, i| {
            d.layers(i).map(|l| (l.thickness.to_bits(), l.phi1.to_bits())).collect::<Vec<_>>()
        };
        for i in 0..n {
            prop_assert_eq!(layers(model.deposit(), i), layers(&plain.deposit, i), "record of cell {}", i);
        }
    }
}
