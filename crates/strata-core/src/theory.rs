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

// ---------------------------------------------------------------------------------------
// Everything for one run
// ---------------------------------------------------------------------------------------

/// The choices the kink needs that a run file does not hold.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TheoryOptions {
    /// Default: the middle of the interval of [`KinkParams::theta0_range`].
    pub theta0: Option<f64>,
    /// Default: `v`, as the experiments find (the kink climbs at about the rolling speed).
    pub v_up: Option<f64>,
}

/// Steps of the kink's integration in [`continuum_theory`] (at most).
const KINK_STEPS: f64 = 200.0;

/// The steady state of section V.A for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SteadyTheory {
    pub params: SiloParams,
    /// `delta = theta22 - theta11`: below 0 the steady state is stable (segregation), above
    /// 0 unstable (stratification).
    pub delta: f64,
    pub stable: bool,
    pub x_m: f64,
    /// `v / (gamma psi)`.
    pub mixing_length: f64,
    /// `L (1 + gamma21/gamma) / 2`, where eq. (36, steady-up)'s angle diverges.
    pub divergence: f64,
    /// `R1(x_m)` by eq. (36, steady-up) and by eq. (37, steady-down).
    pub r1_at_x_m: [f64; 2],
    /// At the centres of 50 equal intervals of `[0, L]`.
    pub profile: Vec<SteadyPoint>,
}

/// The kink of section V.B for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KinkTheory {
    pub params: KinkParams,
    pub theta0_default: bool,
    pub v_up_default: bool,
    pub w: f64,
    pub delta11: f64,
    pub delta21: f64,
    pub delta22: f64,
    pub speed_condition: Inequality,
    pub start_slope: f64,
    /// [`lower_kink_end`].
    pub lower_end: f64,
    pub profile: KinkProfile,
    /// `R^0 / w`, eq. (45, upper_kink) at `u = 0`.
    pub upper_height: f64,
    pub upper_length: f64,
}

/// The wavelength of section V.C for a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WavelengthTheory {
    pub v_up: f64,
    pub v_up_default: bool,
    pub mu_ratio: f64,
    /// Eq. (48, conser).
    pub lambda: f64,
    /// `C_up = v_up / (gamma R^0)` (continuum only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_up: Option<f64>,
    /// Eq. (50, lambda1) with this `v` and `C_up`, as a function of `R^0` (continuum only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda_thin: Option<Line>,
}

/// Section V for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContinuumTheory {
    pub regime: Regime,
    pub boundary: Boundary,
    pub steady: SteadyTheory,
    /// Eq. (47, condStrat).
    pub kink_exists: Inequality,
    /// None where no stationary kink exists with the default `theta0` or `v_up`; `note`
    /// says why.
    pub kink: Option<KinkTheory>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    pub wavelength: WavelengthTheory,
    /// Where this run departs from the assumptions of section V.
    pub caveats: Vec<String>,
}

/// Section V for a continuum run. A `theta0` or `v_up` given in `options` must satisfy
/// [`KinkParams::validate`]; defaults that do not leave the kink out, with a note.
pub fn continuum_theory(
    p: &ContinuumParams,
    options: &TheoryOptions,
) -> Result<ContinuumTheory, TheoryError> {
    positive("g11", p.g11)?;
    require(
        "theta21",
        p.theta21,
        p.theta21 < p.theta11,
        format!(
            "section V needs theta21 < theta11 = {} (psi > 0: small grains are captured first)",
            p.theta11
        ),
    )?;
    let silo = SiloParams::from_continuum(p);
    let profile = steady_profile(&silo, 50)?;
    let x_m = x_m(&silo);
    let delta = p.theta22 - p.theta11;
    let steady = SteadyTheory {
        params: silo,
        delta,
        stable: delta < 0.0,
        x_m,
        mixing_length: silo.mixing_length(),
        divergence: silo.divergence(),
        r1_at_x_m: r1_at_x_m(&silo),
        profile,
    };

    let v_up = options.v_up.unwrap_or(p.v);
    positive("v_up", v_up)?;
    let kink_exists = stationary_kink_exists(p.theta11, p.theta21, p.theta22);
    let mut k = KinkParams {
        theta11: p.theta11,
        theta21: p.theta21,
        theta22: p.theta22,
        theta0: 0.0,
        v: p.v,
        v_up,
        gamma: p.g11,
        r0: silo.r0,
    };
    let (low, high) = k.theta0_range();
    k.theta0 = options.theta0.unwrap_or((low + high) / 2.0);
    let (kink, note) = match k.validate() {
        Ok(()) => (Some(kink_theory(&k, options)?), None),
        Err(e) if e.name == "theta0" && options.theta0.is_none() => (
            None,
            Some(format!(
                "no stationary kink: eq. (47, condStrat) fails, (theta11 + theta21)/2 = {} is not \
                 below theta22 = {}",
                show(low),
                show(high)
            )),
        ),
        Err(e) if e.name == "v_up" && options.v_up.is_none() => (
            None,
            Some(format!(
                "no stationary kink at the default v_up = v = {}: it needs v_up < gamma R^0 = \
                 {}; give v_up",
                show(v_up),
                show(k.gamma * k.r0)
            )),
        ),
        Err(e) => return Err(e),
    };
    let c_up = c_up(v_up, p.g11, silo.r0);
    let wavelength = WavelengthTheory {
        v_up,
        v_up_default: options.v_up.is_none(),
        mu_ratio: 1.0,
        lambda: lambda_from_v_up(silo.r0, p.v, v_up, 1.0),
        c_up: Some(c_up),
        lambda_thin: Some(Line {
            slope: 1.0,
            intercept: lambda_thin(0.0, p.v, p.g11, c_up, 1.0),
        }),
    };
    Ok(ContinuumTheory {
        regime: p.regime,
        boundary: p.boundary,
        steady,
        kink_exists,
        kink,
        note,
        wavelength,
        caveats: continuum_caveats(p),
    })
}

fn kink_theory(k: &KinkParams, options: &TheoryOptions) -> Result<KinkTheory, TheoryError> {
    let start_slope = start_kink_slope(k);
    let lower_end = lower_kink_end(k);
    // The slope only rises from start_slope, so the lower part ends before
    // lower_end / start_slope: at most KINK_STEPS steps.
    let du = if lower_end > 0.0 {
        lower_end / start_slope / KINK_STEPS
    } else {
        k.v_up / k.gamma
    };
    Ok(KinkTheory {
        params: *k,
        theta0_default: options.theta0.is_none(),
        v_up_default: options.v_up.is_none(),
        w: k.w(),
        delta11: k.delta11(),
        delta21: k.delta21(),
        delta22: k.delta22(),
        speed_condition: kink_speed_condition(k.v_up, k.gamma, k.r0),
        start_slope,
        lower_end,
        profile: kink_profile(k, du)?,
        upper_height: upper_kink(k, 0.0),
        upper_length: upper_kink_length(k),
    })
}

/// Where a continuum run departs from the assumptions of section V, each with its numbers.
pub fn continuum_caveats(p: &ContinuumParams) -> Vec<String> {
    let mut caveats = Vec::new();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
    if !close(p.theta11 - p.theta21, p.theta12 - p.theta22) {
        caveats.push(format!(
            "unequal slopes: theta11 - theta21 = {} but theta12 - theta22 = {}; the paper's psi \
             is constant, psi = theta11 - theta21 is used (the surface of small grains at x_m)",
            show(p.theta11 - p.theta21),
            show(p.theta12 - p.theta22)
        ));
    }
    if !close(p.theta22 - p.theta21, p.theta12 - p.theta11) {
        caveats.push(format!(
            "unequal slopes: theta22 - theta21 = {} but theta12 - theta11 = {}; m = theta22 - \
             theta21 is used (theta_2(phi) = theta22 - m phi1 exactly)",
            show(p.theta22 - p.theta21),
            show(p.theta12 - p.theta11)
        ));
    }
    if !close(p.g11, p.g22) {
        caveats.push(format!(
            "g11 = {} but g22 = {}; the paper assumes them equal, gamma = g11 is used",
            p.g11, p.g22
        ));
    }
    if !close(p.g12, p.g21) {
        caveats.push(format!(
            "g12 = {} but g21 = {}; eq. (36, steady-up)'s cross rate (the paper's gamma21: rolling \
             large grains setting static small ones rolling) is g12; g21 does not enter",
            p.g12, p.g21
        ));
    }
    if !close(p.g12, p.g11) {
        caveats.push(format!(
            "eq. (42, kinkComplete) assumes the cross rate equal to gamma (\"gamma21 = gamma\"); this \
             run has g12 = {}, g11 = {}",
            p.g12, p.g11
        ));
    }
    if !close(p.r1_0, p.r2_0) {
        caveats.push(format!(
            "R1_0 = {} but R2_0 = {}; the paper assumes R1_0 = R2_0 = R^0/2, R^0 = {} is used",
            p.r1_0,
            p.r2_0,
            show(total_inflow(p))
        ));
    }
    if p.boundary == Boundary::Open {
        caveats.push(
            "the steady state is that of a silo (a wall at x = L); this run has an open edge"
                .to_string(),
        );
    }
    if p.regime == Regime::Thick {
        caveats.push(format!(
            "thick flow: eq. (36, steady-up)'s angle and eq. (42, kinkComplete) are the thin-flow forms \
             (eq. 22, canonical1); where R1 > epsilon = {} the percolation form (eq. \
             29, percoUpperPart) gives theta - theta11 = -v/(gamma (L - x)) in the upper part",
            p.epsilon
        ));
    }
    if p.theta22 > p.theta11 {
        caveats.push(format!(
            "delta = theta22 - theta11 = {} > 0: the steady state is unstable and the run \
             stratifies (section V.A); its profiles are for reference",
            show(p.theta22 - p.theta11)
        ));
    } else if p.regime == Regime::Thin {
        caveats.push(
            "thin flow: cross-amplification moves the onset of stratification to some \
             delta_c < 0 (section IV.C), so delta < 0 alone does not make the steady state \
             stable"
                .to_string(),
        );
    }
    let mixing = p.v / (p.g11 * (p.theta11 - p.theta21));
    if mixing > 0.1 * p.length {
        caveats.push(format!(
            "v/(gamma psi) = {mixing:.4} is not small against L = {}: eqs. (36, steady-up) and \
             (37, steady-down) assume v/gamma << L",
            p.length
        ));
    }
    caveats
}

/// Section V for a lattice run: the lattice has no `gamma`, so only the conservation law
/// (with `R^0 = N1 + N2` and `v = 1` column per step) and the conditions in terms of the
/// slopes `s_ab = tan theta_ab` (section II) apply.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LatticeTheory {
    #[serde(rename = "R0")]
    pub r0: f64,
    pub v: f64,
    /// `s11 < s22`: the segregated state is unstable and the pile stratifies (section II.B).
    pub stratifies: Inequality,
    /// Eq. (47, condStrat), `(s11 + s21)/2 < s22`.
    pub kink_exists: Inequality,
    /// Eq. (48, conser) for a given `v_up` (columns per step).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavelength: Option<WavelengthTheory>,
    pub caveats: Vec<String>,
}

/// Section V for a lattice run, with the kink speed `v_up` (columns per step) if known.
pub fn lattice_theory(p: &LatticeParams, v_up: Option<f64>) -> Result<LatticeTheory, TheoryError> {
    let k = p.species();
    require(
        "species",
        k as f64,
        k == 2,
        "section V is written for two species; a run of more has no analytical results",
    )?;
    let r0 = p.flux() as f64;
    let (n1, n2) = (p.pour[0], p.pour[1]);
    let slope = |s: u32| f64::from(s);
    let wavelength = match v_up {
        Some(v_up) => {
            positive("v_up", v_up)?;
            Some(WavelengthTheory {
                v_up,
                v_up_default: false,
                mu_ratio: 1.0,
                lambda: lambda_from_v_up(r0, 1.0, v_up, 1.0),
                c_up: None,
                lambda_thin: None,
            })
        }
        None => None,
    };
    let mut caveats = vec![
        "the lattice has no collision rate gamma: the steady state, the kink's shape and \
         C_up need the continuum model"
            .to_string(),
    ];
    if n1 != n2 {
        caveats.push(format!(
            "N1 = {n1} but N2 = {n2}; the paper assumes equal volumes, R^0 = N1 + N2 = {r0} is used"
        ));
    }
    Ok(LatticeTheory {
        r0,
        v: 1.0,
        stratifies: Inequality::less(slope(p.s(0, 0)), slope(p.s(1, 1))),
        kink_exists: stationary_kink_exists(slope(p.s(0, 0)), slope(p.s(1, 0)), slope(p.s(1, 1))),
        wavelength,
        caveats,
    })
}

// ---------------------------------------------------------------------------------------
// The experiment of section V.C
// ---------------------------------------------------------------------------------------

/// The experimental values of section V.C, in cm and s. `C` and `C_up` are not given
/// separately: `C/C_up = 1` and `R_c^0 = v/(C gamma) = 0.5 cm` need `C = 1`, so `C_up = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Experiment {
    /// `L`, cm.
    pub length: f64,
    /// Grain sizes, cm.
    pub d1: f64,
    pub d2: f64,
    /// Rolling speed, cm/s.
    pub v: f64,
    /// `gamma`, 1/s.
    pub gamma: f64,
    /// `tan psi = tan theta11 - tan theta21`.
    pub tan_psi: f64,
    /// `mu_fluid / mu_bulk`.
    pub mu_ratio: f64,
    /// `C` of `v = C gamma R^0`.
    pub c: f64,
    /// `C_up` of `v_up = C_up gamma R^0`.
    pub c_up: f64,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            length: 30.0,
            d1: 0.027,
            d2: 0.08,
            v: 10.0,
            gamma: 20.0,
            tan_psi: 0.2,
            mu_ratio: 0.85,
            c: 1.0,
            c_up: 1.0,
        }
    }
}

/// What section V predicts for the experiment, in cm and s.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExperimentTheory {
    pub experiment: Experiment,
    /// `v / gamma`.
    pub v_over_gamma: f64,
    /// `v / (gamma tan psi)`: the paper's 2.5 cm.
    pub mixing_length: f64,
    /// `L/2 - v/(gamma tan psi)`.
    pub x_m: f64,
    /// `R_c^0 = v/(C gamma)`: the paper's 0.5 cm.
    #[serde(rename = "R_c0")]
    pub r_c0: f64,
    /// Eq. (50, lambda1) against `R^0`.
    pub lambda_thin: Line,
    /// Eq. (52, lambda2) against `R^0`.
    pub lambda_thick: Line,
    /// Both at `R_c^0`.
    pub lambda_at_r_c0: f64,
    /// `C_up gamma R_c^0`.
    pub v_up_at_r_c0: f64,
}

impl Experiment {
    /// Section V's predictions.
    pub fn theory(&self) -> ExperimentTheory {
        let r_c0 = crossover_r0(self.v, self.c, self.gamma);
        let thin = |r0| lambda_thin(r0, self.v, self.gamma, self.c_up, self.mu_ratio);
        let thick = |r0| lambda_thick(r0, self.c, self.c_up, self.mu_ratio);
        ExperimentTheory {
            experiment: *self,
            v_over_gamma: self.v / self.gamma,
            mixing_length: self.v / (self.gamma * self.tan_psi),
            x_m: self.length / 2.0 - self.v / (self.gamma * self.tan_psi),
            r_c0,
            lambda_thin: Line {
                slope: self.mu_ratio,
                intercept: thin(0.0),
            },
            lambda_thick: Line {
                slope: thick(1.0),
                intercept: 0.0,
            },
            lambda_at_r_c0: thin(r_c0),
            v_up_at_r_c0: self.c_up * self.gamma * r_c0,
        }
    }
}
