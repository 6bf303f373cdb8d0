//! The sweeps of one explicit step over the cells (docs/numerics.md): the exchange rates and
//! the stable rate of every cell, then the update of the fields.
//!
//! Each sweep is a free function whose slices are arguments, so that the compiler knows they
//! do not overlap, and cut to the length of the loop, so that no index is checked; each
//! cell's work is free of branches (both sides of a choice computed, then a select of
//! values). So the loops vectorize. Each cell does the operations of the scheme in their
//! order, whatever the sweep, so the results do not depend on how the cells are grouped:
//! `tests/it/plain_continuum.rs` checks them bit for bit against the plain scheme.

use super::surface::{captures, lays_itself};
use super::{laid_composition, ContinuumParams, Exchange, LARGE, SMALL};

/// Cells per block of [`exchange_sweep`]: a block where the flow percolates in every cell, or
/// in none, computes that form of the exchange alone.
const BLOCK: usize = 32;

/// The state a sweep reads, per cell: `R1`, `R2`, `h` and `phi1`.
#[derive(Clone, Copy)]
pub(super) struct State<'a> {
    pub r: [&'a [f64]; 2],
    pub h: &'a [f64],
    pub phi1: &'a [f64],
}

/// The slices of [`exchange_sweep`] over one block of cells.
struct Rates<'a> {
    /// `h_i` and `h_{i+1}`, for the slope.
    h: &'a [f64],
    h_below: &'a [f64],
    phi1: &'a [f64],
    r1: &'a [f64],
    r2: &'a [f64],
    gamma1: &'a mut [f64],
    gamma2: &'a mut [f64],
    rate: &'a mut [f64],
    surface: &'a mut [f64],
    flux1: &'a mut [f64],
    flux2: &'a mut [f64],
}

sweep_kernel! {
    /// The exchange rates of the cells `0..m` with a downhill neighbour (`now.h` holds
    /// `m + 1` cells, for `h_{i+1}`), their largest rates (see [`cell_rate`]) and the fluxes
    /// `v R_a` out of them. The cells go by blocks: in a block where `R1 > epsilon` in every
    /// cell (thick flow), or in none, only that form of the exchange is computed; where both
    /// occur, both are and [`ContinuumParams::exchange`] selects.
    ///
    /// Returns `-sum Gamma_a` over the cells in their order, what the rates capture (the
    /// step's ledger, where no limit changes them): a chain of dependent additions, taken
    /// after each block so that it runs beside the next block's work, not after the sweep.
    #[inline(never)]
    pub(super) fn exchange_sweep(
        params: &ContinuumParams,
        inv_dx: f64,
        now: State<'_>,
        gamma1: &mut [f64],
        gamma2: &mut [f64],
        rate: &mut [f64],
        surface: &mut [f64],
        flux1: &mut [f64],
        flux2: &mut [f64],
    ) -> [f64; 2] {
        let State { r: [r1, r2], h, phi1 } = now;
        let m = phi1.len();
        let percolation = params.percolation();
        let mut captured = [0.0; 2];
        let mut start = 0;
        while start < m {
            let end = (start + BLOCK).min(m);
            let mut block = Rates {
                h: &h[start..end],
                h_below: &h[start + 1..=end],
                phi1: &phi1[start..end],
                r1: &r1[start..end],
                r2: &r2[start..end],
                gamma1: &mut gamma1[start..end],
                gamma2: &mut gamma2[start..end],
                rate: &mut rate[start..end],
                surface: &mut surface[start..end],
                flux1: &mut flux1[start..end],
                flux2: &mut flux2[start..end],
            };
            let thick = block.r1.iter().filter(|&&r1| r1 > percolation).count();
            let unsolved = if thick == end - start {
                block_rates(params, inv_dx, &mut block, false, |theta, _, r1, r2| {
                    params.percolating_exchange(theta, r1, r2)
                })
            } else if thick == 0 {
                block_rates(params, inv_dx, &mut block, true, |theta, phi1, r1, r2| {
                    params.matrix_exchange(theta, phi1, r1, r2)
                })
            } else {
                block_rates(params, inv_dx, &mut block, true, |theta, phi1, r1, r2| {
                    params.exchange(theta, phi1, r1, r2)
                })
            };
            if unsolved > 0 {
                solve_surfaces(params, inv_dx, &mut block);
            }
            for (g1, g2) in gamma1[start..end].iter().zip(&gamma2[start..end]) {
                captured[SMALL] -= g1;
                captured[LARGE] -= g2;
            }
            start = end;
        }
        captured
    }
}

/// [`exchange_sweep`] over one block, with the exchange `form(theta, phi1, r1, r2)`; with
/// `thin`, where some cells may be in thin flow, their surfaces too ([`block_surface`]).
/// Returns how many surfaces are left to [`solve_surfaces`].
#[inline(always)]
fn block_rates(
    params: &ContinuumParams,
    inv_dx: f64,
    b: &mut Rates<'_>,
    thin: bool,
    form: impl Fn(f64, f64, f64, f64) -> Exchange,
) -> usize {
    let n = b.h.len();
    let (h_below, phi1, r1, r2) = (&b.h_below[..n], &b.phi1[..n], &b.r1[..n], &b.r2[..n]);
    let (gamma1, gamma2, rate) = (&mut b.gamma1[..n], &mut b.gamma2[..n], &mut b.rate[..n]);
    let (surface, flux1, flux2) = (&mut b.surface[..n], &mut b.flux1[..n], &mut b.flux2[..n]);
    let percolation = params.percolation();
    let mut unsolved = 0;
    for i in 0..n {
        let theta = (b.h[i] - h_below[i]) * inv_dx;
        let e = form(theta, phi1[i], r1[i], r2[i]);
        let (e, s) = if thin {
            block_surface(params, theta, phi1[i], r1[i], r2[i], percolation, e)
        } else {
            (e, f64::NAN)
        };
        (gamma1[i], gamma2[i]) = (e.gamma[SMALL], e.gamma[LARGE]);
        rate[i] = cell_rate(params, inv_dx, &e);
        surface[i] = s;
        unsolved += usize::from(s == UNSOLVED);
        (flux1[i], flux2[i]) = (params.v * r1[i], params.v * r2[i]);
    }
    unsolved
}

/// Marks, in a block's surfaces, a cell whose surface the vectors leave to
/// [`solve_surfaces`].
const UNSOLVED: f64 = f64::INFINITY;

/// A cell's rates and surface in a block's vectors, from its rates `e` at the old surface
/// `phi1`: a cell whose surface is not what it lays down (thin flow) and that captures both
/// species takes the closed form of [`ContinuumParams::captured_surface`], as the first
/// iterate of [`ContinuumParams::surface_limit`] does; where that is no fixed point the
/// surface is [`UNSOLVED`], else NaN (the cell takes what its rates lay down).
#[inline(always)]
fn block_surface(
    params: &ContinuumParams,
    theta: f64,
    phi1: f64,
    r1: f64,
    r2: f64,
    percolation: f64,
    e: Exchange,
) -> (Exchange, f64) {
    let (capture, both) = captures(e.gamma, [0.0; 2]);
    let moves = (r1 <= percolation) & !lays_itself(capture, phi1);
    let (root, at_root, solved) = params.captured_surface(theta, r1, r2, [0.0; 2]);
    let take = moves & both & solved;
    let pick = |a: f64, b: f64| if take { a } else { b };
    let e = Exchange {
        gamma: [
            pick(at_root.gamma[SMALL], e.gamma[SMALL]),
            pick(at_root.gamma[LARGE], e.gamma[LARGE]),
        ],
        collision_rate: pick(at_root.collision_rate, e.collision_rate),
        slope_coupling: pick(at_root.slope_coupling, e.slope_coupling),
    };
    let unsolved = if moves { UNSOLVED } else { f64::NAN };
    let taken = if root != phi1 { root } else { f64::NAN };
    (e, pick(taken, unsolved))
}

/// The cells of a block whose surface [`block_surface`] left [`UNSOLVED`]: their rates
/// again, at the surface that [`ContinuumParams::surface_limit`] iterates to. They are few:
/// where only one species is captured, or the map leaves the branch on which both are.
fn solve_surfaces(params: &ContinuumParams, inv_dx: f64, b: &mut Rates<'_>) {
    for i in 0..b.h.len() {
        if b.surface[i] != UNSOLVED {
            continue;
        }
        let theta = (b.h[i] - b.h_below[i]) * inv_dx;
        let gamma = [b.gamma1[i], b.gamma2[i]];
        b.surface[i] = f64::NAN;
        // A cell marked moves, so that the map has a limit to give.
        let limit = params.surface_limit(theta, b.phi1[i], b.r1[i], b.r2[i], [0.0; 2], gamma);
        if let Some((e, surface)) = limit {
            (b.gamma1[i], b.gamma2[i]) = (e.gamma[SMALL], e.gamma[LARGE]);
            b.rate[i] = cell_rate(params, inv_dx, &e);
            b.surface[i] = surface.unwrap_or(f64::NAN);
        }
    }
}

/// The largest rate of a cell, the inverse of the longest step that keeps its update
/// monotone: `v / dx + sum |M_ab|` for `R`, `c / dx` for `h` ([`super::Continuum`]'s time
/// step).
#[inline(always)]
pub(super) fn cell_rate(params: &ContinuumParams, inv_dx: f64, e: &Exchange) -> f64 {
    (params.v * inv_dx + e.collision_rate).max(e.slope_coupling * inv_dx)
}

/// The largest of `floor` and `rates`. The maximum is exact in any order, so it is taken in
/// eight lanes, which vectorize (`f64::max` folded in order does not) and need not wait for
/// each other; no rate is NaN or below `floor > 0`, where the two would differ.
pub(super) fn max_rate(floor: f64, rates: &[f64]) -> f64 {
    let larger = |a: f64, b: f64| if b > a { b } else { a };
    let mut lanes = [floor; 8];
    let mut chunks = rates.chunks_exact(8);
    for chunk in &mut chunks {
        for (lane, &x) in lanes.iter_mut().zip(chunk) {
            *lane = larger(*lane, x);
        }
    }
    chunks
        .remainder()
        .iter()
        .chain(&lanes)
        .fold(floor, |a, &b| larger(a, b))
}

/// A cell at the start of a step: its rolling thicknesses `R_a`, the advective fluxes
/// through its faces, its exchange rates `Gamma_a`, its height and surface composition.
#[derive(Clone, Copy)]
pub(super) struct Cell {
    pub r: [f64; 2],
    pub inflow: [f64; 2],
    pub outflow: [f64; 2],
    pub gamma: [f64; 2],
    pub h: f64,
    pub phi1: f64,
    /// The surface solved for ([`ContinuumParams::surface_exchange`]), which the cell
    /// takes; NaN: the cell takes what its rates lay down.
    pub surface: f64,
}

/// What one cell's explicit step gives: the new `R_a`, the exchange rates it applied, the new
/// `h` and `phi1`.
pub(super) struct CellUpdate {
    pub r: [f64; 2],
    pub gamma: [f64; 2],
    pub h: f64,
    pub phi1: f64,
}

impl Cell {
    /// The rolling thicknesses left after a step of length `dt` at the rates `gamma`, before
    /// the cut at 0: below 0 where the capture takes more than the cell holds.
    #[inline(always)]
    fn left(&self, dt: f64, inv_dx: f64, gamma: [f64; 2]) -> [f64; 2] {
        let c = self;
        [SMALL, LARGE].map(|s| c.r[s] + dt * ((c.inflow[s] - c.outflow[s]) * inv_dx + gamma[s]))
    }

    /// What the rates `gamma` erode and lay down (the sums of their positive and of their
    /// negative parts), and whether in a step of length `dt` the erosion would take more
    /// than the pile holds.
    #[inline(always)]
    fn floor(&self, dt: f64, gamma: [f64; 2]) -> (f64, f64, bool) {
        let erosion = gamma[SMALL].max(0.0) + gamma[LARGE].max(0.0);
        let growth = (-gamma[SMALL]).max(0.0) + (-gamma[LARGE]).max(0.0);
        let below = (erosion > 0.0) & (self.h + dt * (growth - erosion) < 0.0);
        (erosion, growth, below)
    }

    /// The explicit Euler step of length `dt` at the rates `gamma` as they are.
    #[inline(always)]
    fn apply(&self, dt: f64, inv_dx: f64, gamma: [f64; 2]) -> CellUpdate {
        let dh = -dt * (gamma[SMALL] + gamma[LARGE]);
        CellUpdate {
            r: self.left(dt, inv_dx, gamma).map(|r| r.max(0.0)),
            gamma,
            h: (self.h + dh).max(0.0),
            phi1: if self.surface.is_nan() {
                laid_composition([-gamma[SMALL], -gamma[LARGE]], self.phi1)
            } else {
                self.surface
            },
        }
    }

    /// The cell's explicit Euler step of length `dt`, its rates cut by the capture limit and
    /// the floor where they apply.
    #[inline(always)]
    pub(super) fn update(&self, dt: f64, inv_dx: f64) -> CellUpdate {
        let mut gamma = self.gamma;
        // Thick flow captures small grains in proportion to the whole flow (R1 + R2), which
        // can take more than R1 holds in one step: the capture stops when R1 runs out.
        let left = self.left(dt, inv_dx, gamma);
        for s in [SMALL, LARGE] {
            gamma[s] = if left[s] < 0.0 {
                gamma[s] - left[s] / dt
            } else {
                gamma[s]
            };
        }
        // The floor cannot be amplified: erosion is limited to the pile there is.
        let (erosion, growth, below) = self.floor(dt, gamma);
        let k = (self.h / dt + growth) / erosion;
        for g in &mut gamma {
            *g = if below & (*g > 0.0) { *g * k } else { *g };
        }
        self.apply(dt, inv_dx, gamma)
    }

    /// [`Cell::update`] where neither limit applies, and whether one does (then this update
    /// is not the scheme's): without the limits, their divisions are not needed.
    #[inline(always)]
    fn update_unlimited(&self, dt: f64, inv_dx: f64) -> (CellUpdate, bool) {
        let left = self.left(dt, inv_dx, self.gamma);
        let (_, _, below) = self.floor(dt, self.gamma);
        let limited = (left[SMALL] < 0.0) | (left[LARGE] < 0.0) | below;
        (self.apply(dt, inv_dx, self.gamma), limited)
    }
}

sweep_kernel! {
    /// The step of the cells `0..m` with a downhill neighbour, from the state `now` to
    /// `next_*`, where no cell meets a limit; `false` if one does (then `next_*` is of no use
    /// and [`update_sweep`] takes the step). `flux` holds the fluxes through their `m + 1`
    /// faces, `gamma` their rates. Most steps meet no limit, and skip the limits' divisions.
    #[inline(never)]
    pub(super) fn unlimited_sweep(
        dt: f64,
        inv_dx: f64,
        flux: [&[f64]; 2],
        gamma: [&[f64]; 2],
        surface: &[f64],
        now: State<'_>,
        next_r1: &mut [f64],
        next_r2: &mut [f64],
        next_h: &mut [f64],
        next_phi1: &mut [f64],
    ) -> bool {
        let ([flux1, flux2], [gamma1, gamma2]) = (flux, gamma);
        let m = now.h.len();
        let (gamma1, gamma2, surface) = (&gamma1[..m], &gamma2[..m], &surface[..m]);
        let (r1, r2, h, phi1) = (&now.r[SMALL][..m], &now.r[LARGE][..m], now.h, &now.phi1[..m]);
        let (next_r1, next_r2) = (&mut next_r1[..m], &mut next_r2[..m]);
        let (next_h, next_phi1) = (&mut next_h[..m], &mut next_phi1[..m]);
        let (in1, in2, out1, out2) = (&flux1[..m], &flux2[..m], &flux1[1..=m], &flux2[1..=m]);
        let mut limited = false;
        for i in 0..m {
            let cell = Cell {
                r: [r1[i], r2[i]],
                inflow: [in1[i], in2[i]],
                outflow: [out1[i], out2[i]],
                gamma: [gamma1[i], gamma2[i]],
                h: h[i],
                phi1: phi1[i],
                surface: surface[i],
            };
            let (c, limit) = cell.update_unlimited(dt, inv_dx);
            (next_r1[i], next_r2[i]) = (c.r[SMALL], c.r[LARGE]);
            (next_h[i], next_phi1[i]) = (c.h, c.phi1);
            limited |= limit;
        }
        !limited
    }
}

/// The step of the cells `0..m` with a downhill neighbour, in place, limits included (the
/// rare step that meets one): `flux` holds the fluxes through their `m + 1` faces, `gamma`
/// their exchange rates on entry and the rates applied on return, beside the surfaces
/// solved for.
pub(super) fn update_sweep(
    dt: f64,
    inv_dx: f64,
    [flux1, flux2]: [&[f64]; 2],
    ([gamma1, gamma2], surface): ([&mut [f64]; 2], &[f64]),
    [r1, r2]: [&mut [f64]; 2],
    h: &mut [f64],
    phi1: &mut [f64],
) {
    for i in 0..h.len() {
        let cell = Cell {
            r: [r1[i], r2[i]],
            inflow: [flux1[i], flux2[i]],
            outflow: [flux1[i + 1], flux2[i + 1]],
            gamma: [gamma1[i], gamma2[i]],
            h: h[i],
            phi1: phi1[i],
            surface: surface[i],
        };
        let c = cell.update(dt, inv_dx);
        (r1[i], r2[i]) = (c.r[SMALL], c.r[LARGE]);
        (gamma1[i], gamma2[i]) = (c.gamma[SMALL], c.gamma[LARGE]);
        (h[i], phi1[i]) = (c.h, c.phi1);
    }
}
