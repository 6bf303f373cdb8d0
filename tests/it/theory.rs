//! The analytical results of paper section V (`strata_core::theory`) against numbers worked
//! out by hand, against the spec's equations they claim to solve, against a simulated
//! silo, and through `strata theory`.

use super::common::{expected_error, fig3a, fig3b, fig6a, fig6b, strata, text};
use strata_core::continuum::{laid_composition, Continuum, ContinuumParams, ContinuumSpec};
use strata_core::flow::{Boundary, Regime};
use strata_core::theory::{self, Experiment, KinkParams, KinkStop, SiloParams, SteadyPart};

fn close(actual: f64, expected: f64, tolerance: f64) -> bool {
    (actual - expected).abs() <= tolerance
}

macro_rules! assert_close {
    ($actual:expr, $expected:expr, $tolerance:expr) => {{
        let (a, e) = ($actual, $expected);
        assert!(
            close(a, e, $tolerance),
            "{} = {a}, expected {e}",
            stringify!($actual)
        );
    }};
}

/// Fig. 6a's silo: L = 50, v = g11 = 1, g12 = 0.1, R^0 = 2, psi = 0.5 - 0.2 = 0.3,
/// m = 0.6 - 0.2 = 0.4 (equal slopes: theta12 - theta22 = 0.3, theta12 - theta11 = 0.4).
fn fig6a_silo() -> SiloParams {
    SiloParams::from_continuum(&fig6a())
}

/// Fig. 6a's kink at theta0 = 0.475 (the middle of 0.35 .. 0.6) and v_up = v = 1.
fn fig6a_kink() -> KinkParams {
    KinkParams {
        theta11: 0.5,
        theta21: 0.2,
        theta22: 0.6,
        theta0: 0.475,
        v: 1.0,
        v_up: 1.0,
        gamma: 1.0,
        r0: 2.0,
    }
}

#[test]
fn steady_state_matches_hand_computed_values() {
    let p = fig6a_silo();
    assert_close!(p.psi, 0.3, 1e-15);
    assert_close!(p.m, 0.4, 1e-15);
    assert_close!(p.gamma21, 0.1, 0.0);
    // v/(gamma psi) = 1/0.3; x_m = 25 - 3.3333 = 21.6667; divergence 50 (1.1)/2 = 27.5.
    assert_close!(p.mixing_length(), 10.0 / 3.0, 1e-12);
    assert_close!(theory::x_m(&p), 25.0 - 10.0 / 3.0, 1e-12);
    assert_close!(p.divergence(), 27.5, 1e-12);
    // x = 0: R1 = R2 = 1; theta = 0.5 - (1 + 0.3 0.1 50/2)/(27.5 - 0) = 0.5 - 1.75/27.5
    // = 0.436364.
    let q = theory::steady_state(&p, 0.0).unwrap();
    assert_eq!(q.part, SteadyPart::Upper);
    assert_close!(q.r1, 1.0, 1e-15);
    assert_close!(q.r2, 1.0, 1e-15);
    assert_close!(q.theta, 0.5 - 1.75 / 27.5, 1e-12);
    assert_close!(q.phi1, 1.0, 0.0);
    // x = 10: R1 = 2 (0.5 - 0.2) = 0.6; theta = 0.5 - 1.75/17.5 = 0.4.
    let q = theory::steady_state(&p, 10.0).unwrap();
    assert_close!(q.r1, 0.6, 1e-12);
    assert_close!(q.theta, 0.4, 1e-12);
    // At x_m the upper angle is exactly theta21: numerator psi (v/(gamma psi) + gamma21
    // L/(2 gamma)), denominator the same bracket.
    let q = theory::steady_state(&p, theory::x_m(&p)).unwrap();
    assert_eq!(q.part, SteadyPart::Upper);
    assert_close!(q.theta, 0.2, 1e-12);
    // x = 30: phi1 = exp(-0.3 (30 - 21.6667)) = exp(-2.5) = 0.0820850;
    // R = 2 (1 - 0.6) = 0.8; R1 = (2/(0.3 50)) 0.0820850 0.8 = 0.00875573;
    // R2 = 0.8 - R1 = 0.791244; theta = 0.6 - 0.4 0.0820850 - 1/20 = 0.517166.
    let q = theory::steady_state(&p, 30.0).unwrap();
    assert_eq!(q.part, SteadyPart::Lower);
    assert_close!(q.phi1, (-2.5f64).exp(), 1e-12);
    assert_close!(q.r1, 0.00875573, 1e-8);
    assert_close!(q.r2, 0.791244, 1e-6);
    assert_close!(q.theta, 0.517166, 1e-6);
    // At the wall the angle diverges and nothing rolls.
    let q = theory::steady_state(&p, 50.0).unwrap();
    assert_eq!(q.theta, f64::NEG_INFINITY);
    assert_close!(q.r1 + q.r2, 0.0, 1e-15);
    // The profile: cell centres of 50 intervals.
    let profile = theory::steady_profile(&p, 50).unwrap();
    assert_eq!(profile.len(), 50);
    assert_close!(profile[0].x, 0.5, 1e-12);
    assert_close!(profile[49].x, 49.5, 1e-12);
}

#[test]
fn steady_state_r1_jumps_at_x_m_as_the_paper_prints_it() {
    // Eq. (36, steady-up): R1(x_m) = R^0 (1/2 - x_m/L) = R^0 v/(gamma psi L) = 2/15 = 0.133333.
    // Eq. (37, steady-down): R1(x_m) = (2v/(gamma psi L)) R^0 (1 - x_m/L) = (2/15) 2 (0.566667)
    // = 0.151111, which is 1 + 2v/(gamma psi L) = 1.133333 times the first.
    let p = fig6a_silo();
    let [upper, lower] = theory::r1_at_x_m(&p);
    assert_close!(upper, 2.0 / 15.0, 1e-12);
    assert_close!(lower, 0.151111, 1e-6);
    assert_close!(lower / upper, 1.0 + 2.0 / 15.0, 1e-12);
    let x_m = theory::x_m(&p);
    let below = theory::steady_state(&p, x_m).unwrap();
    let above = theory::steady_state(&p, x_m + 1e-9).unwrap();
    assert_close!(below.r1, upper, 1e-12);
    assert_close!(above.r1, lower, 1e-9);
    // The slopes do meet: -R^0/L above; below, -(gamma psi/v) R1 is -R^0/L times the same
    // factor.
    assert_close!(-0.3 * above.r1 / (-2.0 / 50.0), 1.0 + 2.0 / 15.0, 1e-6);
}

/// The thin-flow silo of `params` (equal slopes) and the residuals at `x` of the steady
/// equations with the spec's collision matrix, relative to the deposition rate v R^0/L:
/// `-v dR1/dx + Gamma_1`, `-v dR2/dx + Gamma_2`, and `phi1` less the composition eq. (16, phi)
/// lays down.
fn residuals(params: &ContinuumParams, silo: &SiloParams, x: f64) -> [f64; 3] {
    let at = |x: f64| theory::steady_state(silo, x).unwrap();
    let h = 1e-5;
    let (q, a, b) = (at(x), at(x - h), at(x + h));
    let (dr1, dr2) = ((b.r1 - a.r1) / (2.0 * h), (b.r2 - a.r2) / (2.0 * h));
    let gamma = params.exchange(q.theta, q.phi1, q.r1, q.r2).gamma;
    let rate = params.v * (params.r1_0 + params.r2_0) / params.length;
    [
        (-params.v * dr1 + gamma[0]) / rate,
        (-params.v * dr2 + gamma[1]) / rate,
        q.phi1 - laid_composition([-gamma[0], -gamma[1]], q.phi1),
    ]
}

#[test]
fn steady_state_solves_the_spec_equations_where_the_paper_claims_it() {
    // Thin flow, Fig. 6a's angles (equal slopes), L = 100 (v/(gamma psi) = 3.33 << L), and
    // distinct cross rates to tell them apart: g12 = 0.05, g21 = 0.3.
    let params = ContinuumParams::new(ContinuumSpec {
        regime: Regime::Thin,
        length: 100.0,
        g12: 0.05,
        g21: 0.3,
        ..fig6a().to_spec()
    })
    .unwrap();
    let silo = SiloParams::from_continuum(&params);
    let (x_m, ell) = (theory::x_m(&silo), silo.mixing_length());
    // Upper part: exact.
    let mut x = 0.5;
    while x < x_m - 1e-3 {
        let r = residuals(&params, &silo, x);
        assert!(r.iter().all(|e| e.abs() < 1e-8), "x = {x}: {r:?}");
        x += 1.0;
    }
    // ... and only with the cross rate g12 (M12: rolling large grains setting static small
    // ones rolling); with g21 in its place the small grains' balance fails.
    let wrong = SiloParams {
        gamma21: params.g21,
        ..silo
    };
    assert!(residuals(&params, &wrong, 10.0)[0].abs() > 0.05);
    // Lower part, beyond 7 v/(gamma psi) from x_m (phi1 < exp(-7)): the small grains'
    // balance is exact, the large grains' one misses by 2 phi1 (1 - x/L) (the small grains
    // left out of the deposit), below 2e-3, and phi1 is what eq. (16, phi) lays down to 1e-3.
    let mut x = x_m + 7.0 * ell;
    while x < 99.0 {
        let q = theory::steady_state(&silo, x).unwrap();
        let r = residuals(&params, &silo, x);
        assert!(r[0].abs() < 1e-6, "x = {x}: {r:?}");
        assert_close!(r[1], -2.0 * q.phi1 * (1.0 - x / 100.0), 1e-6);
        assert!(r[1].abs() < 2e-3 && r[2].abs() < 1e-3, "x = {x}: {r:?}");
        x += 1.0;
    }
    // Right after x_m the simplified eq. (37, steady-down) is off by order one in the large
    // grains' balance: -2 phi1 (1 - x/L), about -1 at x_m + v/(10 gamma psi).
    let x = x_m + 0.1 * ell;
    let r = residuals(&params, &silo, x);
    assert!(r[0].abs() < 1e-6 && r[1] < -0.9, "x = {x}: {r:?}");
}

#[test]
fn simulated_silo_reaches_the_predicted_steady_state() {
    // examples/continuum-thin-segregated.toml (400 cells) at t = 2400 (it is still settling at
    // its own t = 1200: differences twice these): delta = -0.4, psi = 0.6,
    // v/(gamma psi) = 1.667, x_m = 25 - 1.667 = 23.33. Its slopes are unequal
    // (theta12 - theta22 = 0.5), which only matters where phi1 is already small. The
    // differences are the first-order scheme's (docs/numerics.md), largest where theta
    // turns towards x_m.
    let params = ContinuumParams::new(ContinuumSpec {
        regime: Regime::Thin,
        r1_0: 0.5,
        r2_0: 0.5,
        theta11: 0.8,
        theta22: 0.4,
        g12: 0.02,
        g21: 0.02,
        ..fig6a().to_spec()
    })
    .unwrap();
    let silo = SiloParams::from_continuum(&params);
    let (x_m, ell, dx) = (theory::x_m(&silo), silo.mixing_length(), params.dx());
    let mut model = Continuum::new(params.clone());
    assert!(model.run_until(2400.0, &mut ()));
    let (mut upper, mut lower) = ([0.0f64; 2], [0.0f64; 2]);
    let theta = model.theta();
    for i in 0..params.cells {
        let x = (i as f64 + 0.5) * dx;
        let q = theory::steady_state(&silo, x).unwrap();
        let theta = theta[i];
        if x < x_m - 2.0 * ell {
            upper[0] = upper[0].max((model.r1()[i] - q.r1).abs());
            upper[1] = upper[1].max((theta - q.theta).abs());
        } else if x > x_m + 5.0 * ell && x < params.length - 5.0 {
            lower[0] = lower[0].max((model.r2()[i] - q.r2).abs());
            lower[1] = lower[1].max((theta - q.theta).abs());
        }
    }
    println!(
        "largest differences: upper part R1 {:.4}, theta {:.4}; lower part R2 {:.4}, theta \
         {:.4}",
        upper[0], upper[1], lower[0], lower[1]
    );
    assert!(
        upper[0] < 0.003 && upper[1] < 0.006 && lower[0] < 0.004 && lower[1] < 0.004,
        "{upper:?} {lower:?}"
    );
}

#[test]
fn steady_state_refuses_what_it_does_not_describe() {
    let p = fig6a_silo();
    for x in [-0.1, 50.1, f64::NAN] {
        let e = theory::steady_state(&p, x).unwrap_err();
        assert_eq!(e.name, "x");
        assert!(e.to_string().contains("0 <= x <= L = 50"), "{e}");
    }
    let bad = [
        SiloParams { psi: 0.0, ..p },
        SiloParams { psi: -0.3, ..p },
        SiloParams { gamma: 0.0, ..p },
        SiloParams { v: f64::NAN, ..p },
        SiloParams {
            length: f64::INFINITY,
            ..p
        },
        SiloParams { r0: -1.0, ..p },
    ];
    for q in bad {
        assert!(theory::steady_state(&q, 1.0).is_err(), "{q:?}");
    }
}

#[test]
fn kink_formulas_match_hand_computed_values() {
    let k = fig6a_kink();
    // w = 1/2; delta11 = 0.5 - 0.475 = 0.025, delta21 = 0.2 - 0.475 = -0.275,
    // delta22 = 0.475 - 0.6 = -0.125.
    assert_close!(k.w(), 0.5, 1e-15);
    assert_close!(k.delta11(), 0.025, 1e-15);
    assert_close!(k.delta21(), -0.275, 1e-15);
    assert_close!(k.delta22(), -0.125, 1e-15);
    // Eq. (43, startKink): (-0.25/2) / (1/2 - 1) = 0.25; it is eq. (42, kinkComplete) at f = 0:
    // (-0.25 2/2 - 0) / (1 + 0 - 2) = 0.25.
    assert_close!(theory::start_kink_slope(&k), 0.25, 1e-15);
    assert_close!(theory::kink_slope(&k, 0.0), 0.25, 1e-15);
    // At f = 0.1: (-0.25 - 0.5 0.025 0.1) / (1 + 0.05 - 2) = -0.25125 / -0.95 = 0.264474.
    assert_close!(theory::kink_slope(&k, 0.1), 0.25125 / 0.95, 1e-15);
    // The end of the lower part: (1 - 0.275 1/(1 0.3)) / 0.5 = (1 - 0.916667)/0.5 = 1/6.
    assert_close!(theory::lower_kink_end(&k), 1.0 / 6.0, 1e-12);
    // Eq. (45, upper_kink): (2/0.5) exp(0.5 1 (-0.125) u / 1) = 4 exp(-u/16).
    assert_close!(theory::upper_kink(&k, 0.0), 4.0, 1e-15);
    assert_close!(
        theory::upper_kink(&k, 16.0),
        4.0 / std::f64::consts::E,
        1e-12
    );
    assert_close!(theory::upper_kink_length(&k), 16.0, 1e-12);
    // Eq. (48, conser): lambda = R^0 / w = 4 = upper_kink(0).
    assert_close!(theory::lambda_from_v_up(2.0, 1.0, 1.0, 1.0), 4.0, 1e-15);
    // Eq. (47, condStrat): (0.5 + 0.2)/2 = 0.35 < 0.6.
    let c = theory::stationary_kink_exists(0.5, 0.2, 0.6);
    assert!(
        c.holds && close(c.lhs, 0.35, 1e-15) && c.rhs == 0.6,
        "{c:?}"
    );
    assert!(!theory::stationary_kink_exists(0.9, 0.5, 0.6).holds); // 0.7 > 0.6
    let s = theory::kink_speed_condition(1.0, 1.0, 2.0);
    assert!(s.holds && s.lhs == 1.0 && s.rhs == 2.0);
    assert!(!theory::kink_speed_condition(2.5, 1.0, 2.0).holds);
}

/// The lower part's exact solution, inverted: `du/df = (c + w f)/(a + b f)` with
/// `a = (delta11 + delta21) R^0/2`, `b = -w delta11`, `c = v_up/gamma - R^0` integrates to
/// `u(f) = (w/b) f + ((c b - a w)/b^2) ln((a + b f)/a)`.
fn exact_u(k: &KinkParams, f: f64) -> f64 {
    let w = k.w();
    let a = (k.delta11() + k.delta21()) * k.r0 / 2.0;
    let b = -w * k.delta11();
    let c = k.v_up / k.gamma - k.r0;
    w / b * f + (c * b - a * w) / (b * b) * ((a + b * f) / a).ln()
}

#[test]
fn kink_integration_matches_the_exact_solution_and_converges() {
    let k = fig6a_kink();
    // The lower part ends at f = 1/6, u = -40/6 + 880 ln(1 + 0.05/6) = 0.636280.
    assert_close!(exact_u(&k, 1.0 / 6.0), 0.636280, 1e-6);
    let mut errors = Vec::new();
    for du in [0.16, 0.08, 0.04] {
        let profile = theory::kink_profile(&k, du).unwrap();
        assert_eq!(profile.stop, KinkStop::LargeCaptured);
        let end = *profile.points.last().unwrap();
        assert_close!(end.f, 1.0 / 6.0, 1e-12);
        assert_close!(end.u, 0.636280, 1e-6);
        // f rises, R1 = R^0/2 - w f stays positive, each point on the exact curve.
        let mut error = 0.0f64;
        for pair in profile.points.windows(2) {
            assert!(pair[1].f > pair[0].f && pair[1].r1 > 0.0);
            assert_close!(pair[1].r1, 1.0 - 0.5 * pair[1].f, 1e-15);
            error = error.max((exact_u(&k, pair[1].f) - pair[1].u).abs());
        }
        errors.push(error);
    }
    // Fourth order: halving the step divides the error by about 16.
    println!("largest |u - u_exact| for du = 0.16, 0.08, 0.04: {errors:?}");
    assert!(errors[0] < 1e-7, "{errors:?}");
    assert!(
        errors[0] / errors[1] > 10.0 && errors[1] / errors[2] > 10.0,
        "{errors:?}"
    );
}

#[test]
fn kink_starts_with_the_start_kink_slope() {
    // Eq. (43, startKink) is the slope of eq. (42, kinkComplete)'s solution at u = 0: the first step's
    // difference quotient tends to it as du -> 0, the error falling with du.
    let k = fig6a_kink();
    let slope = theory::start_kink_slope(&k);
    let mut previous = f64::INFINITY;
    for du in [1e-2, 1e-3, 1e-4] {
        let p = theory::kink_profile(&k, du).unwrap();
        let quotient = (p.points[1].f - p.points[0].f) / (p.points[1].u - p.points[0].u);
        let error = (quotient - slope).abs();
        assert!(
            error < 0.1 * du && error < previous,
            "du = {du}: {quotient}"
        );
        previous = error;
    }
}

#[test]
fn kink_ends_where_large_grains_start_to_be_captured() {
    // At the end df/du = -delta21 = 0.275 and R1 = (theta0 - theta21) v_up/(gamma psi)
    // = 0.275/0.3 = 0.916667.
    let k = fig6a_kink();
    let end = *theory::kink_profile(&k, 0.01)
        .unwrap()
        .points
        .last()
        .unwrap();
    assert_close!(theory::kink_slope(&k, end.f), 0.275, 1e-9);
    assert_close!(end.r1, 0.275 / 0.3, 1e-12);
    // With v_up = 1.15 (Fig. 6a's measured climb) eq. (43, startKink) already gives
    // -0.125 / (0.575 - 1) = 0.294118 > 0.275: large grains are captured from the start,
    // there is no lower part.
    let fast = KinkParams { v_up: 1.15, ..k };
    assert_close!(theory::start_kink_slope(&fast), 0.125 / 0.425, 1e-12);
    assert!(theory::lower_kink_end(&fast) < 0.0);
    let p = theory::kink_profile(&fast, 0.01).unwrap();
    assert_eq!(p.points.len(), 1);
    assert_eq!(p.stop, KinkStop::LargeCaptured);
}

#[test]
fn upper_kink_is_the_decay_of_the_deficit_of_the_upper_layer() {
    // The upper layer (only large grains, R2 = w (lambda - f)): v_up f' = gamma (f' -
    // delta22) w (lambda - f), so the deficit g = lambda - f obeys g' = gamma w delta22 g /
    // (v_up - gamma w g). Integrated (RK4) from g = 1 its logarithmic decay rate tends to
    // eq. (45, upper_kink)'s, w gamma delta22 / v_up = -1/16.
    let k = fig6a_kink();
    let (w, gamma, d22, v_up) = (k.w(), k.gamma, k.delta22(), k.v_up);
    let rate = |g: f64| gamma * w * d22 * g / (v_up - gamma * w * g);
    let (mut g, du) = (1.0f64, 0.01);
    let mut log_slope = 0.0;
    for _ in 0..20_000 {
        let k1 = rate(g);
        let k2 = rate(g + du / 2.0 * k1);
        let k3 = rate(g + du / 2.0 * k2);
        let k4 = rate(g + du * k3);
        let next = g + du / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        log_slope = (next.ln() - g.ln()) / du;
        g = next;
    }
    let printed = (theory::upper_kink(&k, 1.0) / theory::upper_kink(&k, 0.0)).ln();
    assert_close!(printed, -1.0 / 16.0, 1e-12);
    assert_close!(log_slope, printed, 1e-6);
    // As printed it falls from lambda to 0: it is the deficit, not f (whose limit is lambda).
    assert!(theory::upper_kink(&k, 200.0) < 1e-4 * theory::upper_kink(&k, 0.0));
}

#[test]
fn kink_refuses_what_has_no_stationary_kink() {
    let k = fig6a_kink();
    let refused = [
        (KinkParams { theta0: 0.35, ..k }, "theta0"),
        (KinkParams { theta0: 0.6, ..k }, "theta0"),
        (
            KinkParams {
                theta0: f64::NAN,
                ..k
            },
            "theta0",
        ),
        (KinkParams { v_up: 2.0, ..k }, "v_up"),
        (KinkParams { v_up: 0.0, ..k }, "v_up"),
        (KinkParams { gamma: 0.0, ..k }, "gamma"),
        (KinkParams { theta21: 0.5, ..k }, "theta21"),
    ];
    for (params, name) in refused {
        let e = theory::kink_profile(&params, 0.01).unwrap_err();
        assert_eq!(e.name, name, "{params:?}: {e}");
    }
    let e = theory::kink_profile(&KinkParams { theta0: 0.3, ..k }, 0.01).unwrap_err();
    assert_eq!(
        e.to_string(),
        "theta0 = 0.3: a stationary kink needs (theta11 + theta21)/2 = 0.35 < theta0 < \
         theta22 = 0.6 (eq. 47, condStrat)"
    );
    for du in [0.0, -1.0, f64::NAN] {
        assert_eq!(theory::kink_profile(&k, du).unwrap_err().name, "du");
    }
    // A step far too small for the kink: the integration stops at the step limit.
    let p = theory::kink_profile(&k, 1e-9).unwrap();
    assert_eq!(p.stop, KinkStop::StepLimit);
    assert_eq!(p.points.len(), theory::MAX_KINK_STEPS + 1);
}

#[test]
fn wavelength_laws_match_hand_computed_values() {
    // The lattice's Fig. 3a: R^0 = N1 + N2 = 20, v = 1, measured v_up = 0.260:
    // 20 (1.260 / 0.260) = 96.923 (docs/analysis.md: 97.0 from the unrounded v_up).
    let lambda = theory::lambda_from_v_up(20.0, 1.0, 0.260, 1.0);
    assert_close!(lambda, 96.923, 1e-3);
    assert_close!(lambda, 97.0, 0.1);
    // mu_ratio scales it: 0.85 (1 + 1)/1 3 = 5.1.
    assert_close!(theory::lambda_from_v_up(3.0, 1.0, 1.0, 0.85), 5.1, 1e-12);
    // Eq. (50, lambda1): 0.85 (10/(1 20) + 0.3) = 0.85 0.8 = 0.68; the same as eq. (48, conser) with
    // v_up = C_up gamma R^0 = 6: 0.85 (16/6) 0.3 = 0.68.
    assert_close!(theory::lambda_thin(0.3, 10.0, 20.0, 1.0, 0.85), 0.68, 1e-12);
    assert_close!(theory::lambda_from_v_up(0.3, 10.0, 6.0, 0.85), 0.68, 1e-12);
    // Eq. (52, lambda2): 0.85 (1 + 2/0.5) 0.25 = 1.0625.
    assert_close!(theory::lambda_thick(0.25, 2.0, 0.5, 0.85), 1.0625, 1e-12);
    // The crossover, v_thin/(C gamma) = 10/(2 20) = 0.25, where both laws agree:
    // 0.85 (10/(0.5 20) + 0.25) = 0.85 1.25 = 1.0625.
    let r_c = theory::crossover_r0(10.0, 2.0, 20.0);
    assert_close!(r_c, 0.25, 1e-15);
    assert_close!(
        theory::lambda_thin(r_c, 10.0, 20.0, 0.5, 0.85),
        1.0625,
        1e-12
    );
    // C_up = v_up/(gamma R^0) = 1/(1 2) = 0.5.
    assert_close!(theory::c_up(1.0, 1.0, 2.0), 0.5, 1e-15);
}

#[test]
fn the_experiment_gives_the_papers_scales() {
    // Section V.C: v/(gamma tan psi) = 10/(20 0.2) = 2.5 cm; R_c^0 = v/(C gamma) = 10/20
    // = 0.5 cm with C = 1 (C/C_up = 1, so C_up = 1); x_m = 15 - 2.5 = 12.5 cm;
    // lambda_thin = 0.85 (0.5 + R^0), lambda_thick = 0.85 2 R^0 = 1.7 R^0, both 0.85 cm at
    // R_c^0, where v_up = C_up gamma R_c^0 = 10 cm/s = v.
    let e = Experiment::default();
    assert_eq!((e.length, e.v, e.gamma, e.tan_psi), (30.0, 10.0, 20.0, 0.2));
    assert_eq!(
        (e.mu_ratio, e.c / e.c_up, e.d1, e.d2),
        (0.85, 1.0, 0.027, 0.08)
    );
    let t = e.theory();
    assert_close!(t.mixing_length, 2.5, 1e-12);
    assert_close!(t.r_c0, 0.5, 1e-12);
    assert_close!(t.v_over_gamma, 0.5, 1e-12);
    assert_close!(t.x_m, 12.5, 1e-12);
    assert_close!(t.lambda_thin.slope, 0.85, 1e-12);
    assert_close!(t.lambda_thin.intercept, 0.425, 1e-12);
    assert_close!(t.lambda_thick.slope, 1.7, 1e-12);
    assert_close!(t.lambda_at_r_c0, 0.85, 1e-12);
    assert_close!(
        theory::lambda_thick(t.r_c0, e.c, e.c_up, e.mu_ratio),
        0.85,
        1e-12
    );
    assert_close!(t.v_up_at_r_c0, 10.0, 1e-12);
}

#[test]
fn continuum_theory_of_the_papers_figures() {
    let options = theory::TheoryOptions::default();
    let a = theory::continuum_theory(&fig6a(), &options).unwrap();
    assert!(!a.steady.stable && a.kink_exists.holds);
    let kink = a.kink.as_ref().unwrap();
    assert!(kink.theta0_default && kink.v_up_default);
    assert_close!(kink.params.theta0, 0.475, 1e-15);
    assert_close!(kink.start_slope, 0.25, 1e-12);
    assert_close!(a.wavelength.lambda, 4.0, 1e-12);
    // Fig. 6a: equal slopes, but the kink's cross rate and thick flow depart from section V.
    let has = |t: &theory::ContinuumTheory, s: &str| t.caveats.iter().any(|c| c.contains(s));
    assert!(!has(&a, "unequal slopes"), "{:?}", a.caveats);
    assert!(has(&a, "g12 = 0.1, g11 = 1") && has(&a, "thick flow"));
    assert!(
        has(&a, "delta = theta22 - theta11 = 0.1 > 0"),
        "{:?}",
        a.caveats
    );
    // Fig. 6b: stable, and unequal slopes: 0.7 - 0.2 = 0.5 against 0.9 - 0.5 = 0.4,
    // 0.5 - 0.2 = 0.3 against 0.9 - 0.7 = 0.2.
    let b = theory::continuum_theory(&fig6b(), &options).unwrap();
    assert!(b.steady.stable);
    assert!(has(
        &b,
        "theta11 - theta21 = 0.5 but theta12 - theta22 = 0.4"
    ));
    assert!(has(
        &b,
        "theta22 - theta21 = 0.3 but theta12 - theta11 = 0.2"
    ));
    // Without a stationary kink (0.7 + 0.2)/2 = 0.45 > theta22 = 0.4: a note, no kink; a
    // theta0 given anyway is refused.
    let none = ContinuumParams::new(ContinuumSpec {
        theta22: 0.4,
        ..fig6b().to_spec()
    })
    .unwrap();
    let c = theory::continuum_theory(&none, &options).unwrap();
    assert!(c.kink.is_none() && c.note.as_ref().unwrap().contains("condStrat"));
    let given = theory::TheoryOptions {
        theta0: Some(0.42),
        v_up: None,
    };
    assert_eq!(
        theory::continuum_theory(&none, &given).unwrap_err().name,
        "theta0"
    );
    // A default v_up = v that is too fast: a note; given, an error.
    let slow = ContinuumParams::new(ContinuumSpec {
        v: 3.0,
        ..fig6a().to_spec()
    })
    .unwrap();
    let d = theory::continuum_theory(&slow, &options).unwrap();
    assert!(d.kink.is_none() && d.note.as_ref().unwrap().contains("gamma R^0 = 2"));
    let fast = theory::TheoryOptions {
        theta0: None,
        v_up: Some(2.5),
    };
    let e = theory::continuum_theory(&fig6a(), &fast).unwrap_err();
    assert_eq!(e.name, "v_up");
    // Open edge, unequal inflows and rates, thin flow: each has its caveat.
    let odd = ContinuumParams::new(ContinuumSpec {
        boundary: Boundary::Open,
        regime: Regime::Thin,
        r1_0: 1.0,
        r2_0: 0.5,
        g22: 2.0,
        g21: 0.3,
        ..fig6b().to_spec()
    })
    .unwrap();
    let o = theory::continuum_theory(&odd, &options).unwrap();
    for s in [
        "open edge",
        "R^0 = 1.5",
        "g22 = 2",
        "g21 = 0.3",
        "delta_c < 0",
    ] {
        assert!(has(&o, s), "{s}: {:?}", o.caveats);
    }
}

#[test]
fn lattice_theory_of_fig3a_and_fig3b() {
    let a = theory::lattice_theory(&fig3a(), Some(0.260)).unwrap();
    assert_eq!(a.r0, 20.0);
    assert!(a.stratifies.holds && a.kink_exists.holds); // 4 < 5; (4 + 2)/2 = 3 < 5
    assert_close!(a.wavelength.as_ref().unwrap().lambda, 96.923, 1e-3);
    // Fig. 3b: s11 = 5 > s22 = 4 segregates, though (5 + 2)/2 = 3.5 < 4 still allows a kink.
    let b = theory::lattice_theory(&fig3b(), None).unwrap();
    assert!(!b.stratifies.holds && b.kink_exists.holds && b.wavelength.is_none());
    assert_close!(b.kink_exists.lhs, 3.5, 0.0);
    assert!(theory::lattice_theory(&fig3a(), Some(-1.0)).is_err());
}

#[test]
fn theory_command_prints_the_predictions() {
    let result = strata(&["theory", "examples/fig6a.toml"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    for key in [
        "x_m = L/2 - v/(gamma psi)              21.67",
        "v/(gamma psi)                          3.333",
        "0.1333 / 0.1511",
        "0.35 < 0.6: holds (eq. 47, condStrat)",
        "df/du at u = 0 (eq. 43, startKink)     0.25",
        "u = 0.6363, f = 0.1667",
        "lambda - f = 4 exp(-u/16)",
        "4 (eq. (48, conser), v_up = 1)",
        "caveats",
    ] {
        assert!(stdout.contains(key), "{key}\n{stdout}");
    }
    let json = strata(&["theory", "examples/fig6a.toml", "--json", "--v-up", "0.5"]);
    assert!(json.status.success(), "{}", text(&json.stderr));
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["model"], "continuum");
    assert_close!(v["steady"]["x_m"].as_f64().unwrap(), 21.6667, 1e-4);
    // v_up = 0.5: w = 1/3, lambda = 2 (1.5/0.5) = 6, startKink -0.125/(0.25 - 1) = 1/6.
    assert_close!(v["wavelength"]["lambda"].as_f64().unwrap(), 6.0, 1e-12);
    assert_close!(v["kink"]["start_slope"].as_f64().unwrap(), 1.0 / 6.0, 1e-12);
    assert_eq!(v["kink"]["profile"]["stop"], "large_captured");
    assert_eq!(v["steady"]["profile"].as_array().unwrap().len(), 50);

    let experiment = strata(&["theory", "--experiment"]);
    assert!(experiment.status.success(), "{}", text(&experiment.stderr));
    let stdout = text(&experiment.stdout);
    assert!(
        stdout.contains("v/(gamma tan psi)                      2.5 cm"),
        "{stdout}"
    );
    assert!(
        stdout.contains("R_c^0 = v/(C gamma)                    0.5 cm"),
        "{stdout}"
    );
    let json = strata(&["theory", "--experiment", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_close!(v["R_c0"].as_f64().unwrap(), 0.5, 1e-12);
    assert_close!(v["mixing_length"].as_f64().unwrap(), 2.5, 1e-12);

    let lattice = strata(&["theory", "examples/fig3a.toml", "--v-up", "0.260"]);
    assert!(lattice.status.success(), "{}", text(&lattice.stderr));
    let stdout = text(&lattice.stdout);
    assert!(
        stdout.contains("96.92 (eq. (48, conser), v_up = 0.26)"),
        "{stdout}"
    );
    assert!(stdout.contains("3 < 5: holds"), "{stdout}");
    // --set goes through the run file's validation.
    let set = strata(&[
        "theory",
        "examples/fig6a.toml",
        "--set",
        "continuum.theta22=0.3",
    ]);
    assert!(set.status.success(), "{}", text(&set.stderr));
    assert!(text(&set.stdout).contains("no stationary kink: eq. (47, condStrat) fails"));
}

#[test]
fn theory_command_refuses_bad_input_clearly() {
    for path in super::config::bad_inputs() {
        let expected = expected_error(&path);
        let result = strata(&["theory", path.to_str().unwrap()]);
        let stderr = text(&result.stderr);
        assert_eq!(
            result.status.code(),
            Some(1),
            "{}: {stderr}",
            path.display()
        );
        assert!(stderr.contains(&expected), "{}: {stderr}", path.display());
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let cases: [(&[&str], &str); 6] = [
        (
            &["theory", "examples/fig6a.toml", "--theta0", "0.9"],
            "examples/fig6a.toml: section V: theta0 = 0.9: a stationary kink needs \
             (theta11 + theta21)/2 = 0.35 < theta0 < theta22 = 0.6 (eq. 47, condStrat)",
        ),
        (
            &["theory", "examples/fig6a.toml", "--v-up", "5"],
            "v_up = 5: a stationary kink needs v_up < gamma R^0 = 2",
        ),
        (
            &["theory", "examples/fig6a.toml", "--v-up=-1"],
            "v_up = -1: must be a finite number above 0",
        ),
        (
            &["theory", "examples/fig6a.toml", "--v-up", "nan"],
            "v_up = NaN: must be a finite number above 0",
        ),
        (
            &["theory", "examples/fig6a.toml", "--set", "continuum.g11=0"],
            "g11 = 0: must be a finite number above 0",
        ),
        (
            &["theory", "examples/fig3a.toml", "--theta0", "0.4"],
            "--theta0: applies to continuum run files only",
        ),
    ];
    for (args, expected) in cases {
        let result = strata(args);
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.starts_with("strata: error: "), "{stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    // Neither a file nor --experiment, or both: a usage error.
    for args in [
        &["theory"][..],
        &["theory", "examples/fig6a.toml", "--experiment"][..],
    ] {
        let result = strata(args);
        assert!(!result.status.success(), "{args:?}");
        assert!(!text(&result.stderr).contains("panicked"));
    }
}
