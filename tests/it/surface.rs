//! The surface composition of eq. (16, phi): the rule that lays down a composition, and the
//! surface that lays down itself within a step, at any time step and where two do.

use super::common::fig6a;
use strata_core::continuum::{
    laid_composition, Continuum, ContinuumParams, ContinuumSpec, InitialState, LARGE, SMALL,
};
use strata_core::flow::{Boundary, Regime};

#[test]
fn composition_rule_of_eq_phi() {
    assert_eq!(laid_composition([1.0, 3.0], 0.2), 0.25);
    assert_eq!(laid_composition([1.0, 0.0], 0.2), 1.0);
    assert_eq!(laid_composition([1.0, -2.0], 0.2), 1.0);
    assert_eq!(laid_composition([-1.0, 2.0], 0.2), 0.0);
    assert_eq!(laid_composition([-1.0, -2.0], 0.2), 0.2);
    assert_eq!(laid_composition([0.0, 0.0], 0.7), 0.7);
}

/// Eq. (16, phi) with rates that depend on the surface: a uniform rolling layer of both species
/// on a uniform slope `theta0` below every repose angle, over a surface of large grains. Both
/// species are captured, so the surface is the captured mixture, `phi1 = c1 / (c1 + c2)`, and
/// the captures `c_a = -g_aa d_a(phi1) R_a` depend on that surface through the repose angles:
/// `phi1` is the root in `[0, 1]` of `(b1 + b2) phi^2 + (a1 + a2 - b1) phi - a1 = 0`, with
/// `c_a = a_a + b_a phi`. The first step lays that surface down whatever its length (a step
/// that took the rates of the old surface would lay down `a1 / (a1 + a2)`, 0.615 here).
#[test]
fn the_surface_is_what_it_lays_down_at_any_time_step() {
    let (theta0, r) = (0.1, 0.5);
    let spec = ContinuumSpec {
        regime: Regime::Thin,
        r1_0: r,
        r2_0: r,
        g12: 0.0,
        g21: 0.0,
        boundary: Boundary::Open,
        ..fig6a().to_spec()
    };
    let a1 = spec.g11 * r * (spec.theta12 - theta0);
    let b1 = spec.g11 * r * (spec.theta11 - spec.theta12);
    let a2 = spec.g22 * r * (spec.theta22 - theta0);
    let b2 = spec.g22 * r * (spec.theta21 - spec.theta22);
    let (qa, qb, qc) = (b1 + b2, a1 + a2 - b1, -a1);
    let root = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let exact = if (0.0..=1.0).contains(&root) {
        root
    } else {
        (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)
    };
    assert!((exact - 0.7035).abs() < 1e-3, "{exact}");
    for courant in [0.9, 0.45, 0.05] {
        let params = ContinuumParams::new(ContinuumSpec {
            courant,
            ..spec.clone()
        })
        .unwrap();
        let n = params.cells;
        let dx = params.dx();
        let state = InitialState {
            h: (0..n).map(|i| 50.0 - theta0 * i as f64 * dx).collect(),
            phi1: vec![0.0; n],
            r1: vec![r; n],
            r2: vec![r; n],
        };
        let mut model = Continuum::with_state(params, state);
        model.step_towards(f64::INFINITY);
        for (i, phi1) in model.phi1()[..n - 1].iter().enumerate() {
            assert!(
                (phi1 - exact).abs() < 1e-9,
                "courant {courant}, cell {i}: phi1 = {phi1}, exact {exact}"
            );
        }
    }
}

#[test]
fn a_surface_with_two_fixed_points_takes_the_stable_one() {
    // Fig. 6a's angles, a slope and rolling layer where both species are captured over the
    // surfaces below 0.55, and two surfaces there lay down themselves: the roots of
    // phi1 (C1 + C2) = C1 with C_a = -g_aa R_a d_a(phi1), found here by bisection. At the
    // lower one a surface a little off lays down one nearer to it (the map goes there); at
    // the upper one, one farther away.
    let params = ContinuumParams::new(ContinuumSpec {
        regime: Regime::Thin,
        ..fig6a().to_spec()
    })
    .unwrap();
    let spec = fig6a().to_spec();
    let (theta, r1, r2) = (0.382, 0.0104, 0.29);
    let laid = |phi: f64| {
        let d = |t1: f64, t2: f64| theta - (t1 * phi + t2 * (1.0 - phi));
        let c1 = -spec.g11 * r1 * d(spec.theta11, spec.theta12);
        let c2 = -spec.g22 * r2 * d(spec.theta21, spec.theta22);
        c1 / (c1 + c2)
    };
    let bisect = |mut lo: f64, mut hi: f64| {
        let gap = |phi: f64| laid(phi) - phi;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (gap(mid) > 0.0) == (gap(hi) > 0.0) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let (stable, unstable) = (bisect(0.0, 0.3), bisect(0.3, 0.545));
    assert!((stable - 0.087).abs() < 2e-3 && (unstable - 0.518).abs() < 2e-3);
    let off = 1e-3;
    assert!(laid(stable + off) < stable + off && laid(stable - off) > stable - off);
    assert!(laid(unstable + off) > unstable + off && laid(unstable - off) < unstable - off);
    for phi_old in [0.05, 0.15, 0.45, 0.5] {
        let (e, surface) = params.surface_exchange(theta, phi_old, r1, r2, [0.0; 2]);
        let surface = surface.expect("the surface moves");
        assert!(
            (surface - stable).abs() < 1e-9,
            "from {phi_old}: {surface}, not {stable}"
        );
        let lays = laid_composition([-e.gamma[SMALL], -e.gamma[LARGE]], surface);
        assert!((lays - surface).abs() < 1e-12, "{lays} {surface}");
    }
}
