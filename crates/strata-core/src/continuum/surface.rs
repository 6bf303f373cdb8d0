//! The surface of a cell during a step (eq. 16, phi): the rates depend on the surface
//! composition, and the surface is what the rates lay down, so within a step the cell takes
//! a surface that lays down itself (docs/numerics.md, "Composition" and "The time step").
//! Where both species are captured that surface is the root of a quadratic, taken in closed
//! form ([`ContinuumParams::captured_surface`]); elsewhere the map is iterated.

use super::{laid_composition, ContinuumParams, Exchange, LARGE, SMALL};

/// Tolerance on `phi1` of the surface's limit: a surface that lays down itself within it is
/// the limit ([`lays_itself`]).
pub(super) const SURFACE_TOLERANCE: f64 = 1e-12;
/// Iterations of the surface map at most, where its limit is not the closed form (a pure
/// layer takes one or two; this bounds a map that circles).
const SURFACE_ITERATIONS: usize = 100;

/// The captures `wall - gamma` and whether both are positive.
#[inline(always)]
pub(super) fn captures(gamma: [f64; 2], wall: [f64; 2]) -> ([f64; 2], bool) {
    let capture = [wall[SMALL] - gamma[SMALL], wall[LARGE] - gamma[LARGE]];
    (capture, (capture[SMALL] > 0.0) & (capture[LARGE] > 0.0))
}

/// Whether the captures `capture` lay down the surface `phi1` to within
/// [`SURFACE_TOLERANCE`]: `laid_composition(capture, phi1) = N / D` within it, tested as
/// `|N - phi1 D| <= tolerance D`, without the division.
#[inline(always)]
pub(super) fn lays_itself(capture: [f64; 2], phi1: f64) -> bool {
    let [c1, c2] = capture;
    let (small, large) = (c1 > 0.0, c2 > 0.0);
    // Each choice a select of values, as in `laid_composition`.
    let small_only = if large { c1 } else { 1.0 };
    let no_small = if large { 0.0 } else { phi1 };
    let n = if small { small_only } else { no_small };
    let d = if small & large { c1 + c2 } else { 1.0 };
    (n - phi1 * d).abs() <= SURFACE_TOLERANCE * d
}

impl ContinuumParams {
    /// The exchange of a cell whose surface is what it lays down (eq. 16, phi), with the extra
    /// captures `wall` (the wall's, in the last cell of a silo; else zero). The rates of
    /// eq. (22, canonical1) depend on the surface composition `phi1` through the repose angles,
    /// and a layer laid down makes the surface its own composition at once, which changes
    /// the rates: so within a step the surface is a fixed point of the map `phi1 <-
    /// laid(Gamma(phi1))` (nothing laid down: `phi1` stays), and the step takes the rates
    /// there ([`ContinuumParams::surface_limit`] says which fixed point). `phi_old` is the
    /// surface before the step. The percolating form does not depend on
    /// `phi1` and needs no iteration, nor does a cell whose surface already is what it
    /// lays down (or lays down nothing): then the second value is `None`, and the surface
    /// after the step is what the rates lay down; else it is the limit, which the cell takes.
    ///
    /// An explicit step takes one iterate of the map per step instead, which makes the
    /// statistics depend on the time step (docs/numerics.md, "The time step").
    #[inline]
    pub fn surface_exchange(
        &self,
        theta: f64,
        phi_old: f64,
        r1: f64,
        r2: f64,
        wall: [f64; 2],
    ) -> (Exchange, Option<f64>) {
        let e = self.exchange(theta, phi_old, r1, r2);
        if r1 > self.percolation() {
            return (e, None);
        }
        self.surface_limit(theta, phi_old, r1, r2, wall, e.gamma)
            .unwrap_or((e, None))
    }

    /// [`ContinuumParams::surface_exchange`] in the thin-flow form, from the rates `gamma`
    /// at `phi_old`. `None` where `phi_old` already is its limit, so that the rates at
    /// `phi_old`, which a sweep has computed, stand.
    ///
    /// The map is iterated; an iterate on the branch where both species are captured goes
    /// to that branch's fixed point, [`ContinuumParams::captured_surface`], where it has
    /// one. Most cells are on that branch from the start, and take it at once.
    #[inline]
    pub(super) fn surface_limit(
        &self,
        theta: f64,
        phi_old: f64,
        r1: f64,
        r2: f64,
        wall: [f64; 2],
        gamma: [f64; 2],
    ) -> Option<(Exchange, Option<f64>)> {
        let (capture, mut both) = captures(gamma, wall);
        if lays_itself(capture, phi_old) {
            return None;
        }
        let mut next = laid_composition(capture, phi_old);
        let (root, at_root, solved) = self.captured_surface(theta, r1, r2, wall);
        for iterations in 1..=SURFACE_ITERATIONS {
            if both & solved {
                return Some((at_root, (root != phi_old).then_some(root)));
            }
            let phi = next;
            let e = self.matrix_exchange(theta, phi, r1, r2);
            let capture;
            (capture, both) = captures(e.gamma, wall);
            next = laid_composition(capture, phi);
            if lays_itself(capture, phi) || iterations == SURFACE_ITERATIONS {
                return Some((e, (phi != phi_old).then_some(phi)));
            }
        }
        unreachable!("the last iteration returns")
    }

    /// The fixed point of the surface map on the branch where both species are captured,
    /// the rates there, and whether it is one (the third value). There `d_1 < 0`,
    /// `d_2 < 0`, so the captures `C_a = wall_a - gamma_aa R_a d_a(phi1)` are linear in
    /// `phi1`, and the surface that lays down itself, `phi1 = C_1 / (C_1 + C_2)`, is a root
    /// of `(q_1 + q_2) phi1^2 + (p_1 + p_2 - q_1) phi1 - p_1 = 0` with `C_a = p_a + q_a
    /// phi1`: of two roots in `[0, 1]` on the branch, the stable one, at which the map's
    /// slope is below 1 (a surface a little richer in small grains lays down a poorer one,
    /// and the reverse), the one that the map, iterated, goes to from its side of the other
    /// root. It is a fixed point where the branch holds there (`d_a < 0`, both species
    /// captured) and it lays down itself ([`lays_itself`]). Free of branches, so that a
    /// sweep computes it for every cell of a block in vectors.
    #[inline(always)]
    pub(super) fn captured_surface(
        &self,
        theta: f64,
        r1: f64,
        r2: f64,
        wall: [f64; 2],
    ) -> (f64, Exchange, bool) {
        // d_a(phi1) = a_a - b_a phi1.
        let (a1, b1) = (theta - self.theta12, self.theta11 - self.theta12);
        let (a2, b2) = (theta - self.theta22, self.theta21 - self.theta22);
        let (k1, k2) = (self.g11 * r1, self.g22 * r2);
        let (p1, q1) = (wall[SMALL] - k1 * a1, k1 * b1);
        let (p2, q2) = (wall[LARGE] - k2 * a2, k2 * b2);
        let (a, b, c) = (q1 + q2, p1 + p2 - q1, -p1);
        // The two roots without cancellation; NaN where there is none (a negative
        // discriminant), infinite where the equation is linear.
        let t = -0.5 * (b + (b * b - 4.0 * a * c).sqrt().copysign(b));
        let roots = [t / a, c / t];
        let on_branch =
            |x: f64| (0.0..=1.0).contains(&x) & (a1 - b1 * x < 0.0) & (a2 - b2 * x < 0.0);
        let (first, second) = (on_branch(roots[0]), on_branch(roots[1]));
        // Of two, the stable one, where the quadratic rises (`laid - phi1` falls).
        let stable = 2.0 * a * roots[0] + b > 0.0;
        let root = if first & (!second | stable) {
            roots[0]
        } else {
            roots[1]
        };
        // The rates there, those of eq. (22, canonical1) where d_1 < 0 and d_2 < 0 (capture
        // alone), as `matrix_exchange` has them.
        let phi2 = 1.0 - root;
        let d1 = theta - (self.theta11 * root + self.theta12 * phi2);
        let d2 = theta - (self.theta21 * root + self.theta22 * phi2);
        let (m11, m22) = (self.g11 * d1, self.g22 * d2);
        let e = Exchange {
            gamma: [m11 * r1, m22 * r2],
            collision_rate: m11.abs() + m22.abs(),
            slope_coupling: self.g11 * r1 + self.g22 * r2,
        };
        let (capture, both) = captures(e.gamma, wall);
        let fixed = (first | second) & (d1 < 0.0) & (d2 < 0.0) & both;
        (root, e, fixed & lays_itself(capture, root))
    }
}
