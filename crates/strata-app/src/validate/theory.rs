//! The cases of the paper's section V: the steady state of a segregating silo and its
//! stability (Fig. 7), the shape and speed of the kink, and the wavelength against the flux
//! in thin and thick flow, each simulation against `strata_core::theory`.

use anyhow::{Context, Result};
use rayon::prelude::*;
use strata_core::analysis::{self, Verdict};
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop, InitialState};
use strata_core::theory::{self, KinkParams, SiloParams};

use super::continuum::{params, THIN};
use super::{fit, num, off, Case, Check, Figure, Workspace};
use crate::plots::{chart, Points, Series};

const SEGREGATION: &str = include_str!("../../../../examples/continuum-thin-segregated.toml");
const SEGREGATION_FILE: &str = "examples/continuum-thin-segregated.toml";
const THIN_FILE: &str = "examples/continuum-thin-stratified.toml";

/// The segregating silo of the steady-state cases: examples/continuum-thin-segregated.toml with
/// angles of equal slopes (`theta11 + theta22 = theta12 + theta21`, so that the paper's two
/// definitions of `psi` and of `m` agree), `delta = -0.3`.
fn segregating() -> Result<(ContinuumParams, f64)> {
    params(
        SEGREGATION_FILE,
        SEGREGATION,
        &[
            "continuum.theta11=0.7".into(),
            "continuum.theta22=0.4".into(),
        ],
    )
}

/// The same silo with the large grains the rougher, `delta = +0.1` (Fig. 6a's angles).
fn stratifying() -> Result<(ContinuumParams, f64)> {
    params(
        SEGREGATION_FILE,
        SEGREGATION,
        &[
            "continuum.theta11=0.5".into(),
            "continuum.theta22=0.6".into(),
        ],
    )
}

/// Cell centres of a run.
fn centres(p: &ContinuumParams) -> Vec<f64> {
    let dx = p.length / p.cells as f64;
    (0..p.cells).map(|i| (i as f64 + 0.5) * dx).collect()
}

/// The steady state of eqs. (36, steady-up) and (37, steady-down) as a state of the model: `R1`, `R2`,
/// `phi1` at the cell centres, and `h` from the angle, `h_i = h_{i+1} + theta dx` with
/// `theta` at the boundary between the cells, on a base `base` at the wall.
fn steady_initial_state(p: &ContinuumParams, base: f64) -> Result<InitialState> {
    let silo = SiloParams::from_continuum(p);
    let dx = p.length / p.cells as f64;
    let mut state = InitialState {
        h: vec![base; p.cells],
        phi1: Vec::with_capacity(p.cells),
        r1: Vec::with_capacity(p.cells),
        r2: Vec::with_capacity(p.cells),
    };
    for x in centres(p) {
        let s = theory::steady_state(&silo, x)?;
        state.r1.push(s.r1.max(0.0));
        state.r2.push(s.r2.max(0.0));
        state.phi1.push(s.phi1);
    }
    for i in (0..p.cells - 1).rev() {
        let theta = theory::steady_state(&silo, (i + 1) as f64 * dx)?.theta;
        state.h[i] = state.h[i + 1] + theta * dx;
    }
    Ok(state)
}

/// A simulated field beside its prediction: `(x, simulated, predicted)`.
type Compared = Vec<(f64, f64, f64)>;

/// The simulated and the predicted curves of a comparison.
fn split(c: &Compared) -> (Points, Points) {
    c.iter().map(|t| ((t.0, t.1), (t.0, t.2))).unzip()
}

/// The steady state of the segregating silo against eqs. (36, steady-up) and (37, steady-down).
pub fn steady_state(work: &Workspace) -> Result<Vec<Case>> {
    let (p, time) = segregating()?;
    let silo = SiloParams::from_continuum(&p);
    let (model, a, _) = analysis::run_continuum(p.clone(), &ContinuumStop::new(time)?);
    let x_m = theory::x_m(&silo);
    let width = silo.mixing_length();
    let dx = model.dx();
    let xs = centres(&p);
    let theta = model.theta();
    let predicted: Vec<theory::SteadyPoint> = xs
        .iter()
        .map(|&x| theory::steady_state(&silo, x))
        .collect::<Result<_, _>>()?;
    let n = p.cells;
    let field = |sim: &[f64], pick: fn(&theory::SteadyPoint) -> f64| -> Compared {
        (0..n)
            .map(|i| (xs[i], sim[i], pick(&predicted[i])))
            .collect()
    };
    let r1 = field(model.r1(), |s| s.r1);
    let r2 = field(model.r2(), |s| s.r2);
    let phi1 = field(model.phi1(), |s| s.phi1);
    // theta_i is the slope between the centres of cells i and i + 1.
    let angle: Compared = (0..n - 1)
        .map(|i| {
            let x = (i + 1) as f64 * dx;
            theory::steady_state(&silo, x).map(|s| (x, theta[i], s.theta))
        })
        .collect::<Result<_, _>>()?;
    let valid = where_it_holds(&p);
    let r0 = p.r1_0 + p.r2_0;
    let worst = |c: &Compared, only_valid: bool| {
        c.iter()
            .filter(|t| !only_valid || valid(t.0))
            .map(|t| ((t.1 - t.2).abs(), t.0))
            .fold((0.0, f64::NAN), |m, d| if d.0 > m.0 { d } else { m })
    };
    let mut checks = Vec::new();
    let mut notes = Vec::new();
    for (name, c, scale, tolerance) in [
        ("R1 / R^0", &r1, r0, 0.1),
        ("R2 / R^0", &r2, r0, 0.1),
        ("theta", &angle, 1.0, 0.05),
        ("phi1", &phi1, 1.0, 0.1),
    ] {
        let (d, at) = worst(c, true);
        let (d_all, at_all) = worst(c, false);
        checks.push(Check::new(
            &format!("{name}, largest difference where the solution holds"),
            format!("{} at x = {}", num(d / scale, 3), num(at, 2)),
            format!("<= {tolerance}"),
            d / scale <= tolerance,
        ));
        notes.push(format!(
            "{name}: largest difference over the whole silo {} at x = {}.",
            num(d_all / scale, 3),
            num(at_all, 2)
        ));
    }
    checks.push(Check::new(
        "the pile is segregated",
        format!("{:?}", a.verdict).to_lowercase(),
        "segregated".into(),
        a.verdict == Verdict::Segregated,
    ));
    let (r1_sim, r1_th) = split(&r1);
    let (r2_sim, r2_th) = split(&r2);
    chart(
        &work.figure("steady-rolling.svg"),
        "Steady state: rolling thicknesses",
        ("x", "R1, R2"),
        &[
            Series::line("R1, simulated", r1_sim),
            Series::line("R2, simulated", r2_sim),
            Series::dashed("R1, eqs. (36, 37, steady-up/down)", r1_th),
            Series::dashed("R2, eqs. (36, 37, steady-up/down)", r2_th),
        ],
    )?;
    // The angle falls to -infinity at the wall: the last cells are left out of the picture.
    let shown: Compared = angle
        .iter()
        .copied()
        .filter(|t| t.0 < p.length - 2.0 * dx)
        .collect();
    let (theta_sim, theta_th) = split(&shown);
    chart(
        &work.figure("steady-angle.svg"),
        "Steady state: angle of the surface",
        ("x", "theta"),
        &[
            Series::line("simulated", theta_sim),
            Series::dashed("eqs. (36, 37, steady-up/down)", theta_th),
        ],
    )?;
    let (phi_sim, phi_th) = split(&phi1);
    chart(
        &work.figure("steady-phi1.svg"),
        "Steady state: composition of the surface",
        ("x", "phi1"),
        &[
            Series::line("simulated", phi_sim),
            Series::dashed("eq. (37, steady-down)", phi_th),
        ],
    )?;
    let [above, below] = theory::r1_at_x_m(&silo);
    notes.push(format!(
        "x_m = {}, v/(gamma psi) = {}; the paper's two parts give R1(x_m) = {} from above \
         and {} from below (they do not meet; docs/theory.md).",
        num(x_m, 2),
        num(width, 3),
        num(above, 4),
        num(below, 4)
    ));
    Ok(vec![Case {
        title: "Steady state of a segregating silo".into(),
        claim: "Section V.A, eqs. (36, steady-up) and (37, steady-down): for delta < 0 the silo reaches \
                a steady state, small grains above x_m = L/2 - v/(gamma psi) with R1 falling \
                linearly and theta just below theta11, large grains below with phi1 = \
                exp(-gamma psi (x - x_m)/v) and theta near theta22; valid for v/gamma << L."
            .into(),
        setup: format!(
            "{SEGREGATION_FILE} (thin flow, L = 50, 400 cells, R1_0 = R2_0 = 0.5, v = 1, \
             g11 = g22 = 1, g12 = g21 = 0.02, theta12 = 0.9, theta21 = 0.2) with \
             theta11 = 0.7, theta22 = 0.4 (equal slopes: psi = 0.5, m = 0.2), t = {time}. \
             The fields at the end of the run against the formulas; the solution is taken to \
             hold farther than 2 v/(gamma psi) from x_m and 2 v/gamma from the wall."
        ),
        figures: vec![
            Figure {
                file: "steady-rolling.svg".into(),
                caption: "R1 and R2: simulated (lines) and predicted (dashed)".into(),
            },
            Figure {
                file: "steady-angle.svg".into(),
                caption: "The angle theta(x): simulated and predicted".into(),
            },
            Figure {
                file: "steady-phi1.svg".into(),
                caption: "The surface composition phi1(x): simulated and predicted".into(),
            },
        ],
        checks,
        notes,
    }])
}

/// Where the paper's simplified steady state claims to hold: farther than two widths
/// `v/(gamma psi)` of the mixed region from `x_m`, and than two `v/gamma` from the wall.
fn where_it_holds(p: &ContinuumParams) -> impl Fn(f64) -> bool {
    let silo = SiloParams::from_continuum(p);
    let (x_m, width) = (theory::x_m(&silo), silo.mixing_length());
    let wall = p.length - 2.0 * p.v / p.g11;
    move |x| (x - x_m).abs() > 2.0 * width && x < wall
}

/// The largest difference between the shapes of two runs' surfaces at the cell centres
/// `xs` that `keep` keeps: of `h`, less the mean difference (the grains of a bump stay in
/// the silo; the steady state they return to is the same profile raised by their volume
/// spread over it).
fn distance(a: &Continuum, b: &Continuum, xs: &[f64], keep: &dyn Fn(f64) -> bool) -> f64 {
    let n = a.h().len() as f64;
    let mean = a.h().iter().zip(b.h()).map(|(x, y)| x - y).sum::<f64>() / n;
    a.h()
        .iter()
        .zip(b.h())
        .zip(xs)
        .filter(|(_, &x)| keep(x))
        .map(|((x, y), _)| (x - y - mean).abs())
        .fold(0.0, f64::max)
}

/// What a perturbed run of the stability case gives: the perturbation against time (as a
/// fraction of the bump), the verdict and the climbs of the kink at the end, and the
/// perturbation in the mixed region at the end.
struct Perturbed {
    growth: Vec<(f64, f64)>,
    verdict: Verdict,
    climbs: usize,
    mixed: f64,
}

/// Fig. 7: the steady state perturbed, for delta < 0 and delta > 0.
pub fn stability(work: &Workspace) -> Result<Vec<Case>> {
    const BASE: f64 = 5.0;
    const AMPLITUDE: f64 = 0.1;
    const SAMPLES: usize = 60;
    let time = 600.0;
    let cases: Vec<(&str, ContinuumParams)> = vec![
        ("delta = -0.3", segregating()?.0),
        ("delta = +0.1", stratifying()?.0),
    ];
    let results: Vec<Perturbed> = cases
        .par_iter()
        .map(|(_, p)| {
            let start = steady_initial_state(p, BASE)?;
            let mut bumped = start.clone();
            let centre = p.length / 4.0;
            for (h, x) in bumped.h.iter_mut().zip(centres(p)) {
                *h += AMPLITUDE * (-((x - centre) / 2.0).powi(2)).exp();
            }
            let mut plain = Continuum::with_state(p.clone(), start);
            let mut perturbed = Continuum::with_state(p.clone(), bumped);
            let mut fronts = analysis::KinkRecord::default();
            let xs = centres(p);
            let holds = where_it_holds(p);
            let outside = |x: f64| !holds(x);
            let mut growth = vec![(0.0, distance(&plain, &perturbed, &xs, &holds) / AMPLITUDE)];
            let mut mixed = 0.0;
            for k in 1..=SAMPLES {
                let t = time * k as f64 / SAMPLES as f64;
                plain.run(&ContinuumStop::new(t)?, &mut ());
                perturbed.run(&ContinuumStop::new(t)?, &mut fronts);
                growth.push((t, distance(&plain, &perturbed, &xs, &holds) / AMPLITUDE));
                mixed = distance(&plain, &perturbed, &xs, &outside) / AMPLITUDE;
            }
            let found = analysis::continuum_findings(
                perturbed.deposit(),
                perturbed.h(),
                perturbed.dx(),
                p.r1_0 + p.r2_0,
                p.v,
                Some(&fronts),
            );
            Ok(Perturbed {
                growth,
                verdict: found.pile.verdict,
                climbs: found.kink.map_or(0, |k| k.climbs.len()),
                mixed,
            })
        })
        .collect::<Result<_>>()?;
    chart(
        &work.figure("stability.svg"),
        "Fig. 7: a bump on the steady state, against the unperturbed run",
        ("t", "log10(difference / initial bump)"),
        &cases
            .iter()
            .zip(&results)
            .map(|((name, _), r)| {
                Series::line(
                    name,
                    r.growth
                        .iter()
                        .map(|&(t, d)| (t, d.max(1e-12).log10()))
                        .collect(),
                )
            })
            .collect::<Vec<_>>(),
    )?;
    let end = |r: &Perturbed| r.growth.last().map_or(f64::NAN, |p| p.1);
    let (stable, unstable) = (&results[0], &results[1]);
    Ok(vec![Case {
        title: "Fig. 7: stability of the steady state".into(),
        claim: "Section V.A, Fig. 7: started from the steady state and perturbed, the silo \
                returns to it for delta < 0 (theta11 > theta22), so segregation is the \
                physical solution there; for delta > 0 the steady state is unstable and the \
                perturbation grows into layers."
            .into(),
        setup: format!(
            "The silo of the steady-state case (delta = -0.3) and the same with \
             theta11 = 0.5, theta22 = 0.6 (delta = +0.1), each started from eqs. (36, steady-up) \
             and (37, steady-down) on a base of height {BASE} (h from the predicted angle), once \
             as it is and once with a bump of {AMPLITUDE} x exp(-((x - L/4)/2)^2) on h, to \
             t = {time}. The figure shows the largest difference of h between the two runs, \
             less its mean (the bump's grains stay in the silo and raise it evenly), where \
             the steady state is taken to hold (as in the steady-state case: away from the \
             mixed region about x_m and from the wall)."
        ),
        figures: vec![Figure {
            file: "stability.svg".into(),
            caption: "The perturbation against time: it dies for delta < 0 and grows for \
                      delta > 0"
                .into(),
        }],
        checks: vec![
            Check::new(
                "delta < 0: the bump dies",
                format!("{} of its height at t = {time}", num(end(stable), 4)),
                "below 0.1".into(),
                end(stable) < 0.1,
            ),
            Check::new(
                "delta < 0: the perturbed silo stays segregated",
                format!("{:?}, {} climbs", stable.verdict, stable.climbs).to_lowercase(),
                "segregated".into(),
                stable.verdict == Verdict::Segregated,
            ),
            Check::new(
                "delta > 0: the bump grows",
                format!("{} times its height at t = {time}", num(end(unstable), 2)),
                "above 1".into(),
                end(unstable) > 1.0,
            ),
            Check::new(
                "delta > 0: it grows into layers",
                format!("{:?}, {} climbs", unstable.verdict, unstable.climbs).to_lowercase(),
                "layered (stratified or banded)".into(),
                unstable.verdict.is_layered(),
            ),
        ],
        notes: vec![format!(
            "delta < 0: in the mixed region about x_m the difference is {} of the bump at \
             t = {time}: the front of the segregated silo wobbles on its own (its phi1 swings \
             by about 0.1 over a few cells, docs/analysis.md) and the two runs wobble out of \
             phase; that region is left out of the figure and the checks.",
            num(stable.mixed, 3)
        )],
    }])
}

/// Records `h` and the front of the rolling stream at the first step at or after `at`.
struct Snapshot {
    at: f64,
    h: Vec<f64>,
    front: f64,
}

impl strata_core::Observer<Continuum> for Snapshot {
    fn after_step(&mut self, model: &Continuum) -> std::ops::ControlFlow<()> {
        if model.time() >= self.at {
            self.h = model.h().to_vec();
            self.front = model.front_position();
            return std::ops::ControlFlow::Break(());
        }
        std::ops::ControlFlow::Continue(())
    }
}

/// The kink: its speed, constant in time, and its shape against eq. (42, kinkComplete).
pub fn kink(work: &Workspace) -> Result<Vec<Case>> {
    let (p, time) = params(THIN_FILE, THIN, &[])?;
    let (_, _, kink) = analysis::run_continuum(p.clone(), &ContinuumStop::new(time)?);
    let later = &kink.climbs[kink.climbs.len() / 2..];
    let worst = later
        .iter()
        .map(|c| off(c.speed, kink.kink_speed))
        .fold(0.0, f64::max);
    // A snapshot half-way up the last climb.
    let climb = later.last().context("the kink never climbed")?;
    let at = 0.5 * (climb.start + climb.end);
    let mut snapshot = Snapshot {
        at,
        h: Vec::new(),
        front: f64::NAN,
    };
    Continuum::new(p.clone()).run(&ContinuumStop::new(time)?, &mut snapshot);
    let dx = p.length / p.cells as f64;
    let xs = centres(&p);
    // theta0: the slope of the surface uphill of the kink, which the kink covers, fitted
    // over 8 units; first uphill of the rolling stream's end, then uphill of the kink's
    // foot, the lowest point of f = h + theta0 x near that end.
    let slope_uphill = |end: f64| {
        let points: Vec<(f64, f64)> = xs
            .iter()
            .zip(&snapshot.h)
            .filter(|(&x, _)| x > end - 8.0 && x < end)
            .map(|(&x, &h)| (x, h))
            .collect();
        fit(&points)
    };
    let rough = -slope_uphill(snapshot.front - 4.0).0;
    let foot = xs
        .iter()
        .zip(&snapshot.h)
        .filter(|(&x, _)| (snapshot.front - 5.0..=snapshot.front + 1.0).contains(&x))
        .min_by(|a, b| (a.1 + rough * a.0).total_cmp(&(b.1 + rough * b.0)))
        .map_or(snapshot.front, |(&x, _)| x);
    let x_k = foot;
    let (slope, intercept, _) = slope_uphill(x_k - 0.5);
    let theta0 = -slope;
    let base = intercept + slope * x_k + theta0 * x_k;
    let f: Vec<(f64, f64)> = xs
        .iter()
        .zip(&snapshot.h)
        .map(|(&x, &h)| (x - x_k, h + theta0 * x - base))
        .filter(|&(u, _)| (-8.0..=20.0).contains(&u))
        .collect();
    let r0 = p.r1_0 + p.r2_0;
    let k = KinkParams {
        theta11: p.theta11,
        theta21: p.theta21,
        theta22: p.theta22,
        theta0,
        v: p.v,
        v_up: kink.kink_speed,
        gamma: p.g11,
        r0,
    };
    let lambda = theory::lambda_from_v_up(r0, p.v, kink.kink_speed, 1.0);
    let exists = theory::stationary_kink_exists(p.theta11, p.theta21, p.theta22);
    let (low, high) = k.theta0_range();
    // The simulated height of the step and its initial slope.
    let median = |lo: f64, hi: f64| {
        let mut v: Vec<f64> = f
            .iter()
            .filter(|(u, _)| (lo..=hi).contains(u))
            .map(|p| p.1)
            .collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let height = median(6.0, 12.0);
    let start: Vec<(f64, f64)> = f
        .iter()
        .copied()
        .filter(|&(u, _)| (0.0..=1.0 + dx).contains(&u))
        .collect();
    let start_slope = if start.len() >= 2 {
        fit(&start).0
    } else {
        f64::NAN
    };
    let mut series = vec![Series::line("simulated", f.clone())];
    let mut checks = vec![
        Check::new(
            "v_up constant in time: the later climbs",
            format!(
                "v_up = {}, {} climbs within {:.0}%",
                num(kink.kink_speed, 3),
                later.len(),
                100.0 * worst
            ),
            "within 10%".into(),
            later.len() >= 2 && worst < 0.1,
        ),
        Check::new(
            "eq. (47, condStrat): a stationary kink can exist",
            format!(
                "(theta11 + theta21)/2 = {} < theta22 = {}",
                num(exists.lhs, 3),
                num(exists.rhs, 3)
            ),
            "holds (the pile stratifies)".into(),
            exists.holds,
        ),
        Check::new(
            "the pile is built on an intermediate angle theta0",
            num(theta0, 3),
            format!("between {} and {}", num(low, 3), num(high, 3)),
            low < theta0 && theta0 < high,
        ),
        Check::new(
            "height of the kink, lambda = R^0/w (eq. 48, conser)",
            format!("{} (median of f at u = 6 to 12)", num(height, 3)),
            format!(
                "{} +- 25% (v_up = {})",
                num(lambda, 3),
                num(kink.kink_speed, 3)
            ),
            off(height, lambda) <= 0.25,
        ),
    ];
    let mut notes = Vec::new();
    match theory::kink_profile(&k, 0.01) {
        Ok(profile) => {
            let end = profile.points.last().map_or((0.0, 0.0), |p| (p.u, p.f));
            let length = theory::upper_kink_length(&k);
            let upper: Vec<(f64, f64)> = (0..=200)
                .map(|j| end.0 + (20.0 - end.0) * f64::from(j) / 200.0)
                .map(|u| (u, lambda - (lambda - end.1) * (-(u - end.0) / length).exp()))
                .collect();
            let s0 = theory::start_kink_slope(&k);
            series.push(Series::dashed(
                "eq. (42, kinkComplete) (lower part)",
                profile.points.iter().map(|p| (p.u, p.f)).collect(),
            ));
            series.push(Series::dashed(
                "upper part, exponential (eq. 45, upper_kink)",
                upper,
            ));
            series.push(Series::dashed(
                "eq. (43, startKink)",
                vec![(0.0, 0.0), (end.0.max(1.0), s0 * end.0.max(1.0))],
            ));
            checks.push(Check::new(
                "initial slope df/du (eq. 43, startKink)",
                format!("{} (fit over u = 0 to 1)", num(start_slope, 3)),
                format!("{} +- 30%", num(s0, 3)),
                off(start_slope, s0) <= 0.3,
            ));
            notes.push(if profile.points.len() > 1 {
                format!(
                    "The lower part of eq. (42, kinkComplete) ends at u = {}, f = {} (large grains \
                     start to be captured); the upper part then approaches lambda = {} over a \
                     length {}.",
                    num(end.0, 2),
                    num(end.1, 3),
                    num(lambda, 3),
                    num(length, 2)
                )
            } else {
                format!(
                    "With the measured theta0 and v_up the lower part of eq. (42, kinkComplete) is \
                     empty: its slope at u = 0 (eq. (43, startKink), {}) is already above -delta21 = \
                     {}, so large grains are captured from the foot on (docs/theory.md); the \
                     upper part approaches lambda = {} from there over a length {}, longer than \
                     the distance to the wall allows to see whole.",
                    num(s0, 3),
                    num(-k.delta21(), 3),
                    num(lambda, 3),
                    num(length, 2)
                )
            });
        }
        Err(e) => {
            checks.push(Check::new(
                "eq. (42, kinkComplete) with the measured theta0 and v_up",
                format!("not defined: {e}"),
                "defined".into(),
                false,
            ));
        }
    }
    series.push(Series::dashed(
        "lambda = R^0/w",
        vec![(-8.0, lambda), (20.0, lambda)],
    ));
    chart(
        &work.figure("kink-shape.svg"),
        "The kink half-way up a climb: f = h + theta0 x - f(kink), against u = x - x_kink",
        ("u", "f"),
        &series,
    )?;
    Ok(vec![Case {
        title: "The kink".into(),
        claim: "Section V.B: the kink climbs at a constant speed v_up with a shape preserved \
                in time: f = h + theta0 x is a function of u = x + v_up t, linear at its \
                start (eq. 43, startKink), exponential in its upper part (eq. 45, upper_kink), the \
                whole given by eq. (42, kinkComplete); a stationary kink exists only if \
                (theta11 + theta21)/2 < theta22 (eq. 47, condStrat), the pile being built on an \
                angle theta0 between the two; its height is lambda = R^0/w, w = v_up/(v + v_up)."
            .into(),
        setup: format!(
            "{THIN_FILE} (thin flow, L = 50, 400 cells, R1_0 = R2_0 = 0.5, v = 1, theta11 = 0.5, \
             theta12 = 0.9, theta21 = 0.2, theta22 = 0.6, g11 = g22 = 1, g12 = g21 = 0.1), \
             t = {time}; the surface half-way up the last climb (t = {}), where the kink's \
             foot stands at x = {}. theta0 is the slope of the surface over the 8 units uphill \
             of the foot, which the kink covers; u = 0 at the foot; the wall, at u = {}, \
             raises f over the last few units.",
            num(at, 1),
            num(x_k, 2),
            num(p.length - x_k, 1)
        ),
        figures: vec![Figure {
            file: "kink-shape.svg".into(),
            caption:
                "The simulated kink against eq. (42, kinkComplete) with the measured theta0 and \
                      v_up, its linear start and its exponential upper part"
                    .into(),
        }],
        checks,
        notes,
    }])
}

/// The wavelength against the flux in thin and thick flow, against eqs. (50, lambda1), (52, lambda2).
pub fn wavelength_against_flux(work: &Workspace) -> Result<Vec<Case>> {
    let thin_r0 = [0.5, 0.75, 1.0, 1.5, 2.0];
    let thick_r0 = [1.0, 1.5, 2.0, 3.0, 4.0];
    // Thick flow: the rolling speed grows with the flux, v = C gamma R^0 (section V.C).
    let c = 0.5;
    let runs: Vec<(bool, f64)> = thin_r0
        .iter()
        .map(|&r| (true, r))
        .chain(thick_r0.iter().map(|&r| (false, r)))
        .collect();
    let measured: Vec<(f64, f64, usize, usize)> = runs
        .par_iter()
        .map(|&(thin, r0)| {
            let mut overrides = vec![
                format!("continuum.R1_0={}", r0 / 2.0),
                format!("continuum.R2_0={}", r0 / 2.0),
            ];
            let (file, text) = if thin {
                (THIN_FILE, THIN)
            } else {
                // The pile rises at v R^0 / L = C R^0^2 / L: a run of 1600 / R^0 lays as
                // many layers as Fig. 6a's (R^0 = 2, t = 800) if lambda grows like R^0.
                overrides.push(format!("continuum.v={}", c * r0));
                overrides.push(format!("stop.time={}", 1600.0 / r0));
                ("examples/fig6a.toml", super::continuum::FIG6A)
            };
            let (p, time) = params(file, text, &overrides)?;
            let (_, a, kink) = analysis::run_continuum(p, &ContinuumStop::new(time)?);
            Ok((
                a.layering.wavelength,
                kink.kink_speed,
                kink.climbs.len(),
                time as usize,
            ))
        })
        .collect::<Result<_>>()?;
    let (thin, thick) = measured.split_at(thin_r0.len());
    let points = |r0: &[f64], m: &[(f64, f64, usize, usize)]| -> Vec<(f64, f64)> {
        r0.iter().zip(m).map(|(&r, m)| (r, m.0)).collect()
    };
    let (thin_points, thick_points) = (points(&thin_r0, thin), points(&thick_r0, thick));
    let (a_thin, b_thin, r2_thin) = fit(&thin_points);
    let (a_thick, b_thick, r2_thick) = fit(&thick_points);
    // C_up from the runs whose kink climbed.
    let mean = |v: &[f64]| {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        finite.iter().sum::<f64>() / finite.len() as f64
    };
    let c_up_thin = mean(
        &thin_r0
            .iter()
            .zip(thin)
            .map(|(&r, m)| theory::c_up(m.1, 1.0, r))
            .collect::<Vec<_>>(),
    );
    let c_up_thick = mean(
        &thick_r0
            .iter()
            .zip(thick)
            .map(|(&r, m)| theory::c_up(m.1, 1.0, r))
            .collect::<Vec<_>>(),
    );
    let lambda_thin = |r: f64| theory::lambda_thin(r, 1.0, 1.0, c_up_thin, 1.0);
    let lambda_thick = |r: f64| theory::lambda_thick(r, c, c_up_thick, 1.0);
    let line = |r0: &[f64], f: &dyn Fn(f64) -> f64| r0.iter().map(|&r| (r, f(r))).collect();
    chart(
        &work.figure("wavelength-flux.svg"),
        "Wavelength against the flux R^0",
        ("R^0", "wavelength"),
        &[
            Series::dots("thin flow, measured", thin_points.clone()),
            Series::dashed(
                "eq. (50, lambda1) with the measured C_up",
                line(&thin_r0, &lambda_thin),
            ),
            Series::dots("thick flow (v = 0.5 R^0), measured", thick_points.clone()),
            Series::dashed(
                "eq. (52, lambda2) with the measured C_up",
                line(&thick_r0, &lambda_thick),
            ),
        ],
    )?;
    let r_c = theory::crossover_r0(1.0, c, 1.0);
    Ok(vec![Case {
        title: "Wavelength against the flux, thin and thick flow".into(),
        claim: "Section V.C: lambda is linear in the flux R^0 in both regimes, with \
                lambda_thin = v/(C_up gamma) + R^0 (eq. (50, lambda1), v_up = C_up gamma R^0) and \
                lambda_thick = (1 + C/C_up) R^0 (eq. (52, lambda2), v = C gamma R^0), crossing \
                over at R_c^0 = v_thin/(C gamma)."
            .into(),
        setup: format!(
            "C_up = v_up/(gamma R^0) is the mean over the runs of a regime whose kink climbed. \
             Thin flow: {THIN_FILE} with R1_0 = R2_0 = R^0/2, R^0 in {thin_r0:?}. Thick flow: \
             examples/fig6a.toml with R1_0 = R2_0 = R^0/2 and v = C gamma R^0, C = {c}, R^0 in \
             {thick_r0:?}, to t = 1600/R^0. mu_fluid = mu_bulk."
        ),
        figures: vec![Figure {
            file: "wavelength-flux.svg".into(),
            caption: "Measured wavelengths and the two laws".into(),
        }],
        checks: vec![
            Check::new(
                "thin flow: linear in R^0",
                format!("lambda = {a_thin:.2} R^0 + {b_thin:.2}, R^2 = {r2_thin:.3}"),
                "R^2 >= 0.9".into(),
                r2_thin >= 0.9,
            ),
            Check::new(
                "thin flow: slope 1 (eq. 50, lambda1)",
                num(a_thin, 2),
                "1 +- 20%".into(),
                off(a_thin, 1.0) <= 0.2,
            ),
            Check::new(
                "thin flow: intercept v/(C_up gamma)",
                num(b_thin, 2),
                format!(
                    "{} +- 20% (C_up = {})",
                    num(1.0 / c_up_thin, 2),
                    num(c_up_thin, 3)
                ),
                off(b_thin, 1.0 / c_up_thin) <= 0.2,
            ),
            Check::new(
                "thick flow: linear in R^0",
                format!("lambda = {a_thick:.2} R^0 + {b_thick:.2}, R^2 = {r2_thick:.3}"),
                "R^2 >= 0.9".into(),
                r2_thick >= 0.9,
            ),
            Check::new(
                "thick flow: slope 1 + C/C_up (eq. 52, lambda2)",
                num(a_thick, 2),
                format!(
                    "{} +- 20% (C_up = {})",
                    num(1.0 + c / c_up_thick, 2),
                    num(c_up_thick, 3)
                ),
                off(a_thick, 1.0 + c / c_up_thick) <= 0.2,
            ),
        ],
        notes: runs
            .iter()
            .zip(&measured)
            .map(|(&(thin, r0), m)| {
                format!(
                    "{} flow, R^0 = {r0}: wavelength {}, v_up {} ({} climbs), t = {}.",
                    if thin { "thin" } else { "thick" },
                    num(m.0, 3),
                    num(m.1, 3),
                    m.2,
                    m.3
                )
            })
            .chain([format!(
                "R_c^0 = v_thin/(C gamma) = {}; the fitted lines cross at R^0 = {}.",
                num(r_c, 2),
                num((b_thick - b_thin) / (a_thin - a_thick), 2)
            )])
            .collect(),
    }])
}
