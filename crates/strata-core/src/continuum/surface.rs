//! The surface of a cell during a step (eq. phi): the rates depend on the surface
//! composition, and the surface is what the rates lay down, so within a step the surface
//! follows that map to its limit (docs/numerics.md, "Composition" and "The time step").

use super::{laid_composition, ContinuumParams, Exchange, LARGE, SMALL};

/// Tolerance of [`ContinuumParams::surface_exchange`] on `phi1`.
const SURFACE_TOLERANCE: f64 = 1e-12;
/// Iterations of [`ContinuumParams::surface_exchange`] at most (it needs a few; this bounds
/// a map that converges slowly).
const SURFACE_ITERATIONS: usize = 100;

impl ContinuumParams {
    /// The exchange of a cell whose surface is what it lays down (eq. phi), with the extra
    /// captures `wall` (the wall's, in the last cell of a silo; else zero). The rates of
    /// eq. (canonical1) depend on the surface composition `phi1` through the repose angles,
    /// and a layer laid down makes the surface its own composition at once, which changes
    /// the rates: so within a step the surface follows the map `phi1 <- laid(Gamma(phi1))`
    /// (nothing laid down: `phi1` stays) to its limit, and the step takes the rates there.
    /// `phi_old` is the surface before the step. The percolating form does not depend on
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
    /// at `phi_old`: the map iterated until it moves `phi1` by at most
    /// [`SURFACE_TOLERANCE`]. `None` where `phi_old` already is its limit, so that the
    /// rates at `phi_old`, which a sweep has computed, stand.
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
        // The surface map `phi <- laid(Gamma(phi))`, where nothing laid down leaves the
        // surface as it is: its limit is the surface of the step. On the branch where both
        // species are captured the map is smooth, and three iterates there are extrapolated
        // (Aitken's delta-squared: Steffensen's method, which also finds a root the plain
        // map would circle).
        let laid = |gamma: [f64; 2], phi: f64| {
            let capture = [wall[SMALL] - gamma[SMALL], wall[LARGE] - gamma[LARGE]];
            let both = (capture[SMALL] > 0.0) & (capture[LARGE] > 0.0);
            (laid_composition(capture, phi), both)
        };
        let (mut next, mut both) = laid(gamma, phi_old);
        if (next - phi_old).abs() <= SURFACE_TOLERANCE {
            return None;
        }
        // The last two iterates on the smooth branch, oldest first.
        let mut branch: [f64; 2] = [f64::NAN; 2];
        for iterations in 1..=SURFACE_ITERATIONS {
            let mut x = next;
            if both {
                let [p0, p1] = branch;
                let (d0, d1) = (p1 - p0, x - p1);
                let extrapolated = x - d1 * d1 / (d1 - d0);
                branch = [p1, x];
                if (0.0..=1.0).contains(&extrapolated) {
                    x = extrapolated;
                    branch = [f64::NAN; 2];
                }
            } else {
                branch = [f64::NAN; 2];
            }
            let phi = x;
            let e = self.matrix_exchange(theta, phi, r1, r2);
            (next, both) = laid(e.gamma, phi);
            if (next - phi).abs() <= SURFACE_TOLERANCE || iterations == SURFACE_ITERATIONS {
                return Some((e, (phi != phi_old).then_some(phi)));
            }
        }
        unreachable!("the last iteration returns")
    }
}
