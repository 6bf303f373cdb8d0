//! The analytical results of paper section V: the steady state of the silo (eqs. (36, steady-up),
//! steady-down), the shape of the kink (eqs. (42, kinkComplete), (43, startKink), (45, upper_kink)) and the
//! condition for it to exist (eq. 47, condStrat), the layer-pair thickness (eqs. (48, conser),
//! lambda1, lambda2) and the crossover flux `R_c^0`, and the experimental scale of section
//! V.C. `docs/theory.md` states the conventions and the paper's inconsistencies.
//!
//! Conventions (angles are tangents, as in the paper and docs/model.md):
//! - `psi = theta11 - theta21 > 0`, as the paper's section V.C uses it
//!   (`tan psi = tan theta11 - tan theta21`); its section V.A prints `theta_2 - theta_1`, the
//!   negative of that, but every formula needs `psi > 0`.
//! - `m = theta22 - theta21`: with it `theta_2(phi) = theta22 - m phi1` holds exactly, which
//!   is what eq. (37, steady-down)'s angle uses. The paper's `m = theta12 - theta11` and
//!   `psi = theta12 - theta22` hold only for equal slopes of `theta_1(phi)`, `theta_2(phi)`.
//! - `gamma = g11` (the paper assumes `g11 = g22`); `R^0 = R1_0 + R2_0` (it assumes
//!   `R1_0 = R2_0 = R^0 / 2`).
//! - The paper's `gamma21` of eqs. (36, steady-up) and (42, kinkComplete) is the rate at which rolling
//!   large grains set static small ones rolling, the entry `M12` of the collision matrix:
//!   its eq. (26, canonical2) names it `gamma21` (`x_2 = gamma21 Pi[theta - theta_2]`), its eq.
//!   canonical1 and docs/model.md name it `g12`. `g12` is used: with it eq. (36, steady-up) solves
//!   the spec's equations exactly.

use serde::Serialize;
use thiserror::Error;

use crate::continuum::ContinuumParams;
use crate::flow::{Boundary, Regime};
use crate::lattice::LatticeParams;

mod of_run;
pub use of_run::*;

/// A parameter outside the range where a result of section V is defined.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{name} = {}: {requirement}", show(*.value))]
pub struct TheoryError {
    pub name: &'static str,
    pub value: f64,
    pub requirement: String,
}

fn require(
    name: &'static str,
    value: f64,
    holds: bool,
    requirement: impl Into<String>,
) -> Result<(), TheoryError> {
    if holds && !value.is_nan() {
        Ok(())
    } else {
        Err(TheoryError {
            name,
            value,
            requirement: requirement.into(),
        })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), TheoryError> {
    require(
        name,
        value,
        value.is_finite() && value > 0.0,
        "must be a finite number above 0",
    )
}

/// A number for a message: rounded to 10 significant digits, so that `0.7 - 0.2` reads 0.5.
fn show(x: f64) -> String {
    format!("{x:.9e}").parse::<f64>().unwrap_or(x).to_string()
}

fn finite(name: &'static str, value: f64) -> Result<(), TheoryError> {
    require(name, value, value.is_finite(), "must be a finite number")
}

/// `lhs < rhs`, with both sides.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Inequality {
    pub lhs: f64,
    pub rhs: f64,
    pub holds: bool,
}

impl Inequality {
    /// `lhs < rhs`.
    pub fn less(lhs: f64, rhs: f64) -> Self {
        Inequality {
            lhs,
            rhs,
            holds: lhs < rhs,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Steady state of the silo (section V.A)
// ---------------------------------------------------------------------------------------

/// What the steady state of the silo depends on (section V.A).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SiloParams {
    /// `L`, the position of the wall.
    pub length: f64,
    pub v: f64,
    /// `gamma = g11 (= g22)`.
    pub gamma: f64,
    /// The paper's `gamma21` of eq. (36, steady-up): docs/model.md's `g12` (see the module notes).
    pub gamma21: f64,
    /// `R^0 = R1^0 + R2^0`.
    #[serde(rename = "R0")]
    pub r0: f64,
    /// `psi = theta11 - theta21`.
    pub psi: f64,
    /// `m = theta22 - theta21`.
    pub m: f64,
    pub theta11: f64,
    pub theta22: f64,
}

impl SiloParams {
    /// The steady-state parameters of a continuum run, with the conventions of the module.
    pub fn from_continuum(p: &ContinuumParams) -> Self {
        SiloParams {
            length: p.length,
            v: p.v,
            gamma: p.g11,
            gamma21: p.g12,
            r0: total_inflow(p),
            psi: p.theta11 - p.theta21,
            m: p.theta22 - p.theta21,
            theta11: p.theta11,
            theta22: p.theta22,
        }
    }

    fn validate(&self) -> Result<(), TheoryError> {
        positive("L", self.length)?;
        positive("v", self.v)?;
        positive("gamma", self.gamma)?;
        require(
            "gamma21",
            self.gamma21,
            self.gamma21.is_finite() && self.gamma21 >= 0.0,
            "must be a finite number, 0 or more",
        )?;
        positive("R0", self.r0)?;
        require(
            "psi",
            self.psi,
            self.psi.is_finite() && self.psi > 0.0,
            "psi = theta11 - theta21 must be above 0 (small grains are captured first)",
        )?;
        finite("m", self.m)?;
        finite("theta11", self.theta11)?;
        finite("theta22", self.theta22)
    }

    /// `v / (gamma psi)`: the width of the mixed region at `x_m` (section V.A).
    pub fn mixing_length(&self) -> f64 {
        self.v / (self.gamma * self.psi)
    }

    /// Where eq. (36, steady-up)'s angle diverges: `x = L (1 + gamma21/gamma) / 2`.
    pub fn divergence(&self) -> f64 {
        self.length * (1.0 + self.gamma21 / self.gamma) / 2.0
    }
}

/// `R^0 = R1_0 + R2_0`.
fn total_inflow(p: &ContinuumParams) -> f64 {
    p.r1_0 + p.r2_0
}

/// `x_m = L/2 - v/(gamma psi)`: the end of the upper part of the steady state (section V.A).
pub fn x_m(p: &SiloParams) -> f64 {
    p.length / 2.0 - p.mixing_length()
}

/// `R1(x_m)` by eq. (36, steady-up), `v R^0/(gamma psi L)`, and by eq. (37, steady-down),
/// `(2v/(gamma psi L)) R(x_m)`, which is `1 + 2v/(gamma psi L)` times the first: the
/// paper's two parts do not meet.
pub fn r1_at_x_m(p: &SiloParams) -> [f64; 2] {
    let x_m = x_m(p);
    [
        p.r0 * (0.5 - x_m / p.length),
        2.0 * p.v / (p.gamma * p.psi * p.length) * p.r0 * (1.0 - x_m / p.length),
    ]
}

/// Which of the two formulas of section V.A a point of the steady state comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SteadyPart {
    /// `0 <= x <= x_m`, eq. (36, steady-up): only small grains are captured.
    Upper,
    /// `x_m < x <= L`, eq. (37, steady-down): mainly large grains.
    Lower,
}

/// The steady state at one position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SteadyPoint {
    pub x: f64,
    #[serde(rename = "R1")]
    pub r1: f64,
    #[serde(rename = "R2")]
    pub r2: f64,
    pub theta: f64,
    pub phi1: f64,
    pub part: SteadyPart,
}

/// The steady state of the silo at `0 <= x <= L`, eqs. (36, steady-up) (`x <= x_m`) and
/// (37, steady-down) (`x > x_m`) as printed, with `R2 = R(x) - R1` below `x_m`, where
/// `R(x) = R^0 (1 - x/L)`. At `x = L` the angle is `-inf` (the `-v/(gamma (L - x))` term).
///
/// Eq. (36, steady-up) solves the thin-flow equations with the spec's collision matrix exactly.
/// Eq. (37, steady-down) is the paper's simplified form for `v/gamma << L`: its `R1 = (2v/(gamma
/// psi L)) phi1 R(x)` solves the small grains' balance exactly but misses the large
/// grains' balance by `2 v phi1 R(x) / L` (it neglects the small grains in the deposit), and
/// it is not continuous with eq. (36, steady-up) at `x_m`: `R1(x_m)` is `v R^0/(gamma psi L)` from
/// above and `1 + 2v/(gamma psi L)` times that from below (`R1 = (v/(gamma psi L)) phi1 R^0`
/// would match in value and slope). Both are kept as printed: `tests/it/theory.rs`.
pub fn steady_state(p: &SiloParams, x: f64) -> Result<SteadyPoint, TheoryError> {
    p.validate()?;
    require(
        "x",
        x,
        (0.0..=p.length).contains(&x),
        format!("must lie in the silo, 0 <= x <= L = {}", p.length),
    )?;
    let x_m = x_m(p);
    let (l, g) = (p.length, p.gamma);
    Ok(if x <= x_m {
        let excess = (p.v / g + p.psi * p.gamma21 * l / (2.0 * g)) / (p.divergence() - x);
        SteadyPoint {
            x,
            r1: p.r0 * (0.5 - x / l),
            r2: p.r0 / 2.0,
            theta: p.theta11 - excess,
            phi1: 1.0,
            part: SteadyPart::Upper,
        }
    } else {
        let phi1 = (-g * p.psi / p.v * (x - x_m)).exp();
        let total = p.r0 * (1.0 - x / l);
        let r1 = 2.0 * p.v / (g * p.psi * l) * phi1 * total;
        SteadyPoint {
            x,
            r1,
            r2: total - r1,
            theta: p.theta22 - p.m * phi1 - p.v / (g * (l - x)),
            phi1,
            part: SteadyPart::Lower,
        }
    })
}

/// The steady state at the centres of `points` equal intervals of `[0, L]`.
pub fn steady_profile(p: &SiloParams, points: usize) -> Result<Vec<SteadyPoint>, TheoryError> {
    let dx = p.length / points as f64;
    (0..points)
        .map(|k| steady_state(p, (k as f64 + 0.5) * dx))
        .collect()
}

// ---------------------------------------------------------------------------------------
// The kink (section V.B)
// ---------------------------------------------------------------------------------------

/// What the stationary kink depends on (section V.B). The paper assumes the cross rate of
/// the small grains' equation equal to `gamma` and `R2^0 = R^0/2`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KinkParams {
    pub theta11: f64,
    pub theta21: f64,
    pub theta22: f64,
    /// The mean angle of the pile far from the kink.
    pub theta0: f64,
    pub v: f64,
    /// `v_up`, the uphill speed of the kink.
    pub v_up: f64,
    pub gamma: f64,
    #[serde(rename = "R0")]
    pub r0: f64,
}

impl KinkParams {
    /// `w = v_up / (v + v_up)`.
    pub fn w(&self) -> f64 {
        self.v_up / (self.v + self.v_up)
    }

    /// `delta11 = theta11 - theta0`.
    pub fn delta11(&self) -> f64 {
        self.theta11 - self.theta0
    }

    /// `delta21 = theta21 - theta0`.
    pub fn delta21(&self) -> f64 {
        self.theta21 - self.theta0
    }

    /// `delta22 = theta0 - theta22` (note the order, as in the paper).
    pub fn delta22(&self) -> f64 {
        self.theta0 - self.theta22
    }

    /// The interval of `theta0` where a stationary kink can exist:
    /// `((theta11 + theta21)/2, theta22)` (eq. (47, condStrat) and the inequalities before it).
    pub fn theta0_range(&self) -> (f64, f64) {
        ((self.theta11 + self.theta21) / 2.0, self.theta22)
    }

    /// The paper's conditions on a stationary kink: `theta21 < theta11`,
    /// `(theta11 + theta21)/2 < theta0 < theta22`, `0 < v_up < gamma R^0`.
    pub fn validate(&self) -> Result<(), TheoryError> {
        for (name, value) in [
            ("theta11", self.theta11),
            ("theta21", self.theta21),
            ("theta22", self.theta22),
        ] {
            finite(name, value)?;
        }
        positive("v", self.v)?;
        positive("gamma", self.gamma)?;
        positive("R0", self.r0)?;
        require(
            "theta21",
            self.theta21,
            self.theta21 < self.theta11,
            format!("must be below theta11 = {}", self.theta11),
        )?;
        let (low, high) = self.theta0_range();
        require(
            "theta0",
            self.theta0,
            low < self.theta0 && self.theta0 < high,
            format!(
                "a stationary kink needs (theta11 + theta21)/2 = {} < theta0 < theta22 = {} \
                 (eq. 47, condStrat)",
                show(low),
                show(high)
            ),
        )?;
        positive("v_up", self.v_up)?;
        let limit = self.gamma * self.r0;
        require(
            "v_up",
            self.v_up,
            self.v_up < limit,
            format!(
                "a stationary kink needs v_up < gamma R^0 = {} (section V.B)",
                show(limit)
            ),
        )
    }
}

/// Eq. (47, condStrat), `(theta11 + theta21)/2 < theta22`: a stationary kink can exist. With the
/// lattice's slopes `s_ab = tan theta_ab` in place of the angles it reads
/// `(s11 + s21)/2 < s22`.
pub fn stationary_kink_exists(theta11: f64, theta21: f64, theta22: f64) -> Inequality {
    Inequality::less((theta11 + theta21) / 2.0, theta22)
}

/// `v_up < gamma R^0`, the kink's other condition (section V.B).
pub fn kink_speed_condition(v_up: f64, gamma: f64, r0: f64) -> Inequality {
    Inequality::less(v_up, gamma * r0)
}

/// `df/du` of eq. (42, kinkComplete) at height `f` of the lower part of the kink:
/// `((delta11 + delta21) R^0/2 - w delta11 f) / (v_up/gamma + w f - R^0)`.
pub fn kink_slope(k: &KinkParams, f: f64) -> f64 {
    let w = k.w();
    ((k.delta11() + k.delta21()) * k.r0 / 2.0 - w * k.delta11() * f)
        / (k.v_up / k.gamma + w * f - k.r0)
}

/// The slope of the linear start of the kink, eq. (43, startKink):
/// `((delta11 + delta21)/2) / (v_up/(gamma R^0) - 1)`. It is [`kink_slope`] at `f = 0`.
pub fn start_kink_slope(k: &KinkParams) -> f64 {
    (k.delta11() + k.delta21()) / 2.0 / (k.v_up / (k.gamma * k.r0) - 1.0)
}

/// The height `f` at which the lower part of the kink ends, where eq. (42, kinkComplete)'s slope
/// reaches `-delta21` and large grains start to be captured:
/// `f = (R^0/2 - (theta0 - theta21) v_up/(gamma psi)) / w`, `psi = theta11 - theta21`
/// (solving `kink_slope(f) = -delta21`). There `R1 = (theta0 - theta21) v_up/(gamma psi)`.
/// Zero or less: large grains are captured from the start.
pub fn lower_kink_end(k: &KinkParams) -> f64 {
    let psi = k.theta11 - k.theta21;
    (k.r0 / 2.0 + k.delta21() * k.v_up / (k.gamma * psi)) / k.w()
}

/// Eq. (45, upper_kink) as printed: `(R^0/w) exp(w gamma delta22 u / v_up)`. For `delta22 < 0`
/// it falls from `R^0/w = lambda` at `u = 0` to 0, so it is the deficit `lambda - f(u)` of
/// the upper part, measured from where that part starts, not `f` itself (whose limit is
/// `lambda`): linearized near `f = lambda`, the upper layer's equation
/// `v_up f' = gamma (f' - delta22) w (lambda - f)` gives exactly this decay.
pub fn upper_kink(k: &KinkParams, u: f64) -> f64 {
    k.r0 / k.w() * (k.w() * k.gamma * k.delta22() * u / k.v_up).exp()
}

/// The decay length of eq. (45, upper_kink), `v_up / (w gamma |delta22|) = (v + v_up) / (gamma
/// (theta22 - theta0))`.
pub fn upper_kink_length(k: &KinkParams) -> f64 {
    (k.v + k.v_up) / (k.gamma * (k.theta22 - k.theta0))
}

/// One point of the lower part of the kink.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KinkPoint {
    pub u: f64,
    pub f: f64,
    /// `R1 = -w f + R^0/2` (eq. 42, kinkComplete).
    #[serde(rename = "R1")]
    pub r1: f64,
}

/// Why the integration of eq. (42, kinkComplete) ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KinkStop {
    /// `df/du` reached `-delta21`: large grains start to be captured, the end of the
    /// lower part (section V.B).
    LargeCaptured,
    /// [`MAX_KINK_STEPS`] steps were taken first.
    StepLimit,
}

/// The lower part of the kink, eq. (42, kinkComplete) integrated from `f(0) = 0`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KinkProfile {
    /// Every step, from `u = 0`; the last point is where the integration stopped.
    pub points: Vec<KinkPoint>,
    pub stop: KinkStop,
}

/// The most steps [`kink_profile`] takes.
pub const MAX_KINK_STEPS: usize = 1_000_000;

/// Integrates eq. (42, kinkComplete), `f' = kink_slope(f)`, from `f(0) = 0` by classical RK4 with
/// step `du`, until `f'` reaches `-delta21` (the last step is shortened, by bisection, to
/// end there). Under the conditions of [`KinkParams::validate`] the slope rises from
/// [`start_kink_slope`] and reaches `-delta21` before the denominator of eq. (42, kinkComplete)
/// vanishes (`f'` would diverge there).
pub fn kink_profile(k: &KinkParams, du: f64) -> Result<KinkProfile, TheoryError> {
    k.validate()?;
    positive("du", du)?;
    let limit = -k.delta21();
    let w = k.w();
    let point = |u: f64, f: f64| KinkPoint {
        u,
        f,
        r1: k.r0 / 2.0 - w * f,
    };
    // The slope where eq. (42, kinkComplete) is defined (negative denominator), else None.
    let slope = |f: f64| (k.v_up / k.gamma + w * f - k.r0 < 0.0).then(|| kink_slope(k, f));
    // One RK4 step of length h from f, if every stage is defined and the end lies before
    // the end of the lower part.
    let step = |f: f64, h: f64| -> Option<f64> {
        let k1 = slope(f)?;
        let k2 = slope(f + h / 2.0 * k1)?;
        let k3 = slope(f + h / 2.0 * k2)?;
        let k4 = slope(f + h * k3)?;
        let next = f + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        (slope(next)? < limit).then_some(next)
    };
    let mut points = vec![point(0.0, 0.0)];
    if kink_slope(k, 0.0) >= limit {
        return Ok(KinkProfile {
            points,
            stop: KinkStop::LargeCaptured,
        });
    }
    let (mut u, mut f) = (0.0, 0.0);
    while points.len() <= MAX_KINK_STEPS {
        match step(f, du) {
            Some(next) => {
                u += du;
                f = next;
                points.push(point(u, f));
            }
            None => {
                // The end lies within this step: bisect its length.
                let (mut lo, mut hi) = (0.0, du);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if step(f, mid).is_some() {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                if let Some(end) = step(f, lo) {
                    points.push(point(u + lo, end));
                }
                return Ok(KinkProfile {
                    points,
                    stop: KinkStop::LargeCaptured,
                });
            }
        }
    }
    Ok(KinkProfile {
        points,
        stop: KinkStop::StepLimit,
    })
}

// ---------------------------------------------------------------------------------------
// Wavelength (section V.C)
// ---------------------------------------------------------------------------------------

/// Eq. (48, conser): `lambda = mu_ratio (v + v_up) / v_up R^0`, `mu_ratio = mu_fluid/mu_bulk`
/// (1 in the models).
pub fn lambda_from_v_up(r0: f64, v: f64, v_up: f64, mu_ratio: f64) -> f64 {
    mu_ratio * (v + v_up) / v_up * r0
}

/// Eq. (50, lambda1), thin flow (`v` independent of `R^0`, `v_up = C_up gamma R^0`):
/// `lambda = mu_ratio (v / (C_up gamma) + R^0)`.
pub fn lambda_thin(r0: f64, v: f64, gamma: f64, c_up: f64, mu_ratio: f64) -> f64 {
    mu_ratio * (v / (c_up * gamma) + r0)
}

/// Eq. (52, lambda2), thick flow (`v = C gamma R^0`): `lambda = mu_ratio (1 + C/C_up) R^0`.
pub fn lambda_thick(r0: f64, c: f64, c_up: f64, mu_ratio: f64) -> f64 {
    mu_ratio * (1.0 + c / c_up) * r0
}

/// The crossover flux `R_c^0 = v_thin / (C gamma)`, where eqs. (50, lambda1) and (52, lambda2) agree
/// (section V.C; with `v = v_thin` in eq. (50, lambda1) they agree there exactly).
pub fn crossover_r0(v_thin: f64, c: f64, gamma: f64) -> f64 {
    v_thin / (c * gamma)
}

/// `C_up = v_up / (gamma R^0)` (section V.C).
pub fn c_up(v_up: f64, gamma: f64, r0: f64) -> f64 {
    v_up / (gamma * r0)
}

/// A straight line `slope x + intercept`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
}
