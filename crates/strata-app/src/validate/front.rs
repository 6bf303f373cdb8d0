//! Where the steady state holds: the segregation front of a segregating thin-flow silo
//! (`strata_core::segregation`), settled or swinging, over the cross rate and `delta`, on two
//! grids, and the period of the swing under refinement of the grid and of the time step.

use std::ops::ControlFlow;

use anyhow::Result;
use rayon::prelude::*;
use strata_core::analysis::{self, KinkRecord, Verdict};
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::segregation::{FrontSummary, SegregationRecord, SETTLED_FRACTION};
use strata_core::theory::{self, SiloParams};
use strata_core::Observer;

use super::continuum::params;
use super::{num, off, Case, Check, Figure, Workspace};
use crate::plots::{chart, Series};

const SILO: &str = include_str!("../../../../examples/continuum-thin-segregated.toml");
const SILO_FILE: &str = "examples/continuum-thin-segregated.toml";
/// Simulated time of every run: the front's record is judged over its second half.
const TIME: f64 = 3000.0;
const GRIDS: [usize; 2] = [200, 400];
/// Cross rates `g12 = g21` of the scan.
const RATES: [f64; 8] = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.07, 0.1];
/// `theta11` of the scan, with `theta22 = 0.5`: `delta = -0.1, -0.2, -0.3`.
const THETA11: [f64; 3] = [0.6, 0.7, 0.8];
const THETA22: f64 = 0.5;
/// `theta11` of the silo that the figures and the refinement follow: `delta = -0.2`.
const FOLLOWED: f64 = 0.7;
/// Courant numbers of the period's convergence (the scan runs at the first, the default).
const COURANTS: [f64; 3] = [0.9, 0.45, 0.225];
/// Cross rates whose swing's period is followed under refinement.
const SWINGING: [f64; 2] = [0.05, 0.1];
/// Tolerance of the period between grids and between Courant numbers.
const PERIOD_TOLERANCE: f64 = 0.05;

/// One run of the case.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point {
    cells: usize,
    g: f64,
    theta11: f64,
    courant: f64,
}

impl Point {
    fn delta(&self) -> f64 {
        THETA22 - self.theta11
    }

    /// The runs whose record the figures draw: the followed silo on the finer grid.
    fn drawn(&self) -> bool {
        self.cells == GRIDS[1]
            && self.theta11 == FOLLOWED
            && self.courant == COURANTS[0]
            && [0.02, 0.05, 0.1].contains(&self.g)
    }
}

/// What a run gives.
struct Outcome {
    point: Point,
    front: FrontSummary,
    /// The front's mean over the second half.
    mean: f64,
    verdict: Verdict,
    /// The mean time between the kink's climbs (NaN without two).
    kink_period: f64,
    /// The record, for the runs the figures draw.
    series: Option<SegregationRecord>,
}

/// The kink's front and the segregation front, every step.
#[derive(Default)]
struct Watch {
    kink: KinkRecord,
    front: SegregationRecord,
}

impl Observer<Continuum> for Watch {
    fn after_step(&mut self, model: &Continuum) -> ControlFlow<()> {
        let _ = self.kink.after_step(model);
        self.front.after_step(model)
    }
}

/// The silo of the case with the point's grid, rates, `theta11` and Courant number.
fn silo(p: &Point) -> Result<ContinuumParams> {
    let overrides = [
        format!("continuum.cells={}", p.cells),
        format!("continuum.theta11={}", p.theta11),
        "continuum.theta21=0.3".to_string(),
        format!("continuum.theta22={THETA22}"),
        format!("continuum.g12={}", p.g),
        format!("continuum.g21={}", p.g),
        format!("continuum.courant={}", p.courant),
        format!("stop.time={TIME}"),
    ];
    Ok(params(SILO_FILE, SILO, &overrides)?.0)
}

fn run(point: Point) -> Result<Outcome> {
    let params = silo(&point)?;
    let length = params.length;
    let (flux, v) = (params.r1_0 + params.r2_0, params.v);
    let mut model = Continuum::new(params);
    let mut watch = Watch::default();
    model.run(&ContinuumStop::new(TIME)?, &mut watch);
    let found = analysis::continuum_run(
        model.deposit(),
        model.h(),
        model.dx(),
        flux,
        v,
        Some(&watch.kink),
    );
    Ok(Outcome {
        point,
        front: watch.front.summary(length),
        mean: watch.front.mean(),
        verdict: found.pile.verdict,
        kink_period: found.kink.map_or(f64::NAN, |k| k.period),
        series: point.drawn().then_some(watch.front),
    })
}

/// "settled at 26.1 to 26.8" or "swings 21.3 to 37.1, period 51.6".
fn describe(f: &FrontSummary) -> String {
    let range = format!("{} to {}", num(f.min, 1), num(f.max, 1));
    if f.settled {
        format!("settled at {range}")
    } else {
        let period = f.period.map_or("none".into(), |p| num(p, 1));
        format!("swings {range}, period {period}")
    }
}

/// The segregation front of the thin-flow silo: where the steady state holds.
pub fn front(work: &Workspace) -> Result<Vec<Case>> {
    let mut points = Vec::new();
    for &cells in &GRIDS {
        for &theta11 in &THETA11 {
            for &g in &RATES {
                points.push(Point {
                    cells,
                    g,
                    theta11,
                    courant: COURANTS[0],
                });
            }
        }
        for &g in &SWINGING {
            for &courant in &COURANTS[1..] {
                points.push(Point {
                    cells,
                    g,
                    theta11: FOLLOWED,
                    courant,
                });
            }
        }
    }
    let outcomes: Vec<Outcome> = points.par_iter().map(|&p| run(p)).collect::<Result<_>>()?;
    let at = |cells: usize, theta11: f64, g: f64, courant: f64| -> &Outcome {
        outcomes
            .iter()
            .find(|o| {
                o.point
                    == Point {
                        cells,
                        g,
                        theta11,
                        courant,
                    }
            })
            .expect("a run of the case")
    };
    let scan = |cells: usize, theta11: f64, g: f64| at(cells, theta11, g, COURANTS[0]);
    let length = silo(&points[0])?.length;
    let tolerance = SETTLED_FRACTION * length;

    // Figures: the followed silo on 400 cells, settled and swinging.
    let drawn: Vec<&Outcome> = outcomes.iter().filter(|o| o.series.is_some()).collect();
    let curve = |o: &Outcome, from: f64| -> Vec<(f64, f64)> {
        let s = o.series.as_ref().expect("drawn");
        s.times
            .iter()
            .zip(&s.positions)
            .filter(|(&t, _)| t >= from)
            .map(|(&t, &x)| (t, x))
            .collect()
    };
    let named = |o: &Outcome| format!("g12 = g21 = {}", o.point.g);
    chart(
        &work.figure("front-time.svg"),
        "Segregation front, delta = -0.2, 400 cells",
        ("t", "x where the surface turns large-rich"),
        &drawn
            .iter()
            .map(|o| Series::line(&named(o), curve(o, 0.0)))
            .collect::<Vec<_>>(),
    )?;
    chart(
        &work.figure("front-cycles.svg"),
        "Segregation front, the last 200 time units",
        ("t", "x where the surface turns large-rich"),
        &drawn
            .iter()
            .map(|o| Series::line(&named(o), curve(o, TIME - 200.0)))
            .collect::<Vec<_>>(),
    )?;
    let mut ranges: Vec<Series> = Vec::new();
    for &theta11 in &THETA11 {
        for &cells in &GRIDS {
            let points = RATES
                .iter()
                .map(|&g| {
                    let f = scan(cells, theta11, g).front;
                    (g, f.max - f.min)
                })
                .collect();
            let name = format!("delta = {}, {cells} cells", num(THETA22 - theta11, 1));
            ranges.push(if cells == GRIDS[0] {
                Series::dashed(&name, points)
            } else {
                Series::line(&name, points)
            });
        }
    }
    ranges.push(Series::dots(
        "settled below this (5% of L)",
        RATES.iter().map(|&g| (g, tolerance)).collect(),
    ));
    chart(
        &work.figure("front-range.svg"),
        "Range of the front over the second half of the run",
        ("g12 = g21", "max - min of the front"),
        &ranges,
    )?;

    // Where the swing begins: per delta and grid, the lowest rate of the scan from which
    // every higher rate swings.
    let onset = |cells: usize, theta11: f64| -> Option<f64> {
        let settled: Vec<bool> = RATES
            .iter()
            .map(|&g| scan(cells, theta11, g).front.settled)
            .collect();
        (0..RATES.len())
            .find(|&k| settled[k..].iter().all(|s| !s))
            .map(|k| RATES[k])
    };
    let onset_text = |g: Option<f64>| g.map_or("none".into(), |g| format!("{g}"));

    let mut checks = Vec::new();
    // What the followed silo's front does with weak and strong cross rates: measured, not a
    // claim of the paper, so reported as a note.
    let followed = |g: f64| GRIDS.map(|cells| scan(cells, FOLLOWED, g));
    let listed = |runs: &[&Outcome]| {
        runs.iter()
            .map(|o| {
                format!(
                    "g = {}, {} cells: {}",
                    o.point.g,
                    o.point.cells,
                    describe(&o.front)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let followed_runs: Vec<&Outcome> = [0.02]
        .into_iter()
        .chain(SWINGING)
        .flat_map(followed)
        .collect();
    let swinging = &followed_runs[GRIDS.len()..];
    let mut notes = vec![format!(
        "The front of the silo with delta = -0.2 (theta11 = 0.7), with weak and strong cross \
         rates (a measurement, not a claim of the paper): {}.",
        listed(&followed_runs)
    )];
    let unsettled_without: Vec<&Outcome> = GRIDS
        .iter()
        .flat_map(|&cells| THETA11.iter().map(move |&t| (cells, t)))
        .map(|(cells, t)| scan(cells, t, 0.0))
        .filter(|o| !o.front.settled)
        .collect();
    checks.push(Check::new(
        "section V.A, Fig. 7: without cross rates the front settles at every delta < 0 of the \
         scan, on both grids",
        if unsettled_without.is_empty() {
            "settled at every delta".into()
        } else {
            unsettled_without
                .iter()
                .map(|o| {
                    format!(
                        "delta = {}, {} cells: {}",
                        num(o.point.delta(), 1),
                        o.point.cells,
                        describe(&o.front)
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        },
        "settled everywhere".into(),
        unsettled_without.is_empty(),
    ));
    let onsets: Vec<(f64, [Option<f64>; 2])> = THETA11
        .iter()
        .map(|&t| (THETA22 - t, GRIDS.map(|cells| onset(cells, t))))
        .collect();
    checks.push(Check::new(
        "where the swing begins does not depend on the grid: the same lowest swinging rate \
         of the scan on 200 and 400 cells, per delta",
        onsets
            .iter()
            .map(|(d, o)| {
                format!(
                    "delta = {}: {} / {}",
                    num(*d, 1),
                    onset_text(o[0]),
                    onset_text(o[1])
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        "equal on both grids".into(),
        onsets.iter().all(|(_, o)| o[0] == o[1]),
    ));
    // The range of the swings that swing on both grids.
    let mut worst = (0.0, String::new());
    for &t in &THETA11 {
        for &g in &RATES {
            let [a, b] = GRIDS.map(|cells| scan(cells, t, g));
            if a.front.period.is_some() && b.front.period.is_some() {
                let d = (a.front.min - b.front.min)
                    .abs()
                    .max((a.front.max - b.front.max).abs());
                if d >= worst.0 {
                    worst = (d, format!("delta = {}, g = {g}", num(THETA22 - t, 1)));
                }
            }
        }
    }
    checks.push(Check::new(
        "the swing's range agrees between grids (every run that swings with a period on \
         both): the largest difference of its min or max",
        format!("{} at {}", num(worst.0, 2), worst.1),
        format!("<= {} (5% of L)", num(tolerance, 1)),
        worst.0 <= tolerance,
    ));
    let period = |cells: usize, g: f64, courant: f64| {
        at(cells, FOLLOWED, g, courant)
            .front
            .period
            .unwrap_or(f64::NAN)
    };
    let by_grid: Vec<(f64, f64, f64)> = SWINGING
        .iter()
        .map(|&g| {
            let (a, b) = (period(GRIDS[0], g, 0.9), period(GRIDS[1], g, 0.9));
            (g, a, b)
        })
        .collect();
    checks.push(Check::new(
        "the period of the swing (delta = -0.2), 200 against 400 cells, courant 0.9",
        by_grid
            .iter()
            .map(|(g, a, b)| format!("g = {g}: {} / {}", num(*a, 2), num(*b, 2)))
            .collect::<Vec<_>>()
            .join("; "),
        format!("within {:.0}%", 100.0 * PERIOD_TOLERANCE),
        by_grid
            .iter()
            .all(|(_, a, b)| off(*a, *b) <= PERIOD_TOLERANCE),
    ));
    let by_step: Vec<(f64, usize, [f64; 3])> = SWINGING
        .iter()
        .flat_map(|&g| GRIDS.map(|cells| (g, cells, COURANTS.map(|c| period(cells, g, c)))))
        .collect();
    let step_text = by_step
        .iter()
        .map(|(g, cells, p)| {
            format!(
                "g = {g}, {cells}: {} / {} / {}",
                num(p[0], 2),
                num(p[1], 2),
                num(p[2], 2)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    checks.push(Check::new(
        "the period, courant 0.9 against 0.45 (and 0.225)",
        step_text.clone(),
        format!("0.9 and 0.45 within {:.0}%", 100.0 * PERIOD_TOLERANCE),
        by_step
            .iter()
            .all(|(_, _, p)| off(p[0], p[1]) <= PERIOD_TOLERANCE),
    ));
    let changes: Vec<String> = by_step
        .iter()
        .map(|(g, cells, p)| {
            format!(
                "g = {g}, {cells}: {} then {}",
                num((p[1] - p[0]).abs(), 2),
                num((p[2] - p[1]).abs(), 2)
            )
        })
        .collect();
    checks.push(Check::new(
        "the period converges in the time step: halving it again (0.45 to 0.225) moves it \
         less than the first halving (0.9 to 0.45)",
        changes.join("; "),
        "second change smaller, every rate and grid".into(),
        by_step
            .iter()
            .all(|(_, _, p)| (p[2] - p[1]).abs() < (p[1] - p[0]).abs()),
    ));

    // Notes: every run of the scan, where the front settles, and the verdict beside it.
    for &t in &THETA11 {
        for &cells in &GRIDS {
            let runs = RATES
                .iter()
                .map(|&g| {
                    let o = scan(cells, t, g);
                    format!("g = {g}: {}", describe(&o.front))
                })
                .collect::<Vec<_>>()
                .join("; ");
            notes.push(format!(
                "delta = {}, {cells} cells: {runs}.",
                num(THETA22 - t, 1)
            ));
        }
    }
    for (d, o) in &onsets {
        notes.push(format!(
            "delta = {}: the front swings from g = {} on 200 cells and from g = {} on 400 \
             (the lowest rate of the scan from which every higher one swings).",
            num(*d, 1),
            onset_text(o[0]),
            onset_text(o[1])
        ));
    }
    let scanned = || outcomes.iter().filter(|o| o.point.courant == COURANTS[0]);
    let count = |settled: bool, verdict: fn(Verdict) -> bool| {
        scanned()
            .filter(|o| o.front.settled == settled && verdict(o.verdict))
            .count()
    };
    let (swinging_runs, settled_runs) = (
        scanned().filter(|o| !o.front.settled).count(),
        scanned().filter(|o| o.front.settled).count(),
    );
    let layered = Verdict::is_layered;
    let segregated = |v: Verdict| v == Verdict::Segregated;
    let mixed = |v: Verdict| v == Verdict::Mixed;
    notes.push(format!(
        "The swing goes with the kink's layers: of the {swinging_runs} runs of the scan whose \
         front does not settle, {} read layered (stratified or banded: layers laid by a \
         climbing kink, docs/analysis.md), {} segregated and {} mixed; of the {settled_runs} \
         that settle, {} read segregated, {} layered and {} mixed.",
        count(false, layered),
        count(false, segregated),
        count(false, mixed),
        count(true, segregated),
        count(true, layered),
        count(true, mixed),
    ));
    let kinks: Vec<String> = swinging
        .iter()
        .map(|o| {
            format!(
                "g = {}, {}: {} against {}",
                o.point.g,
                o.point.cells,
                num(o.front.period.unwrap_or(f64::NAN), 2),
                num(o.kink_period, 2)
            )
        })
        .collect();
    notes.push(format!(
        "The front's period against the mean time between the kink's climbs \
         (analysis.kink.period), delta = -0.2: {}.",
        kinks.join("; ")
    ));
    let mut positions = Vec::new();
    for &t in &THETA11 {
        let p = silo(&Point {
            cells: GRIDS[0],
            g: 0.0,
            theta11: t,
            courant: COURANTS[0],
        })?;
        let s = SiloParams::from_continuum(&p);
        let half = theory::x_m(&s) + std::f64::consts::LN_2 * s.mixing_length();
        let means = GRIDS.map(|cells| num(scan(cells, t, 0.0).mean, 2));
        positions.push(format!(
            "delta = {}: {} / {} against x_m = {} and {}",
            num(THETA22 - t, 1),
            means[0],
            means[1],
            num(theory::x_m(&s), 2),
            num(half, 2)
        ));
    }
    notes.push(format!(
        "Where the settled front stands without cross rates (its mean over the second half, \
         200 / 400 cells) against the paper's steady state, whose phi1 = \
         exp(-gamma psi (x - x_m)/v) is 1/2 at x_m + ln 2 v/(gamma psi): {}. The front \
         stands farther downhill than the formula's 1/2 (the simulated phi1 falls more \
         slowly beyond x_m, docs/theory.md); the formula is not claimed to hold within \
         2 v/(gamma psi) of x_m, where the front is.",
        positions.join("; ")
    ));
    let grid_gaps: Vec<String> = SWINGING
        .iter()
        .map(|&g| {
            let gaps = COURANTS.map(|c| {
                let (a, b) = (period(GRIDS[0], g, c), period(GRIDS[1], g, c));
                format!("{:.1}%", 100.0 * off(a, b))
            });
            let moved = GRIDS.map(|cells| {
                let (a, b) = (period(cells, g, COURANTS[0]), period(cells, g, COURANTS[2]));
                format!("{:+.1}%", 100.0 * (b - a) / a)
            });
            format!(
                "g = {g}: the grids differ by {} at courant 0.9 / 0.45 / 0.225, and going from \
                 courant 0.9 to 0.225 moves the period by {} on 200 cells and {} on 400",
                gaps.join(" / "),
                moved[0],
                moved[1]
            )
        })
        .collect();
    notes.push(format!(
        "The period against the Courant number (0.9 / 0.45 / 0.225), delta = -0.2: \
         {step_text}. {}.",
        grid_gaps.join("; ")
    ));

    Ok(vec![Case {
        title: "Where the steady state holds: the segregation front".into(),
        claim: "Section V.A and Fig. 7: for delta = theta22 - theta11 < 0 the steady state \
                (small grains above x_m, large below) is stable: perturbed, the silo returns \
                to it. Section IV.C: cross-amplification moves the transition to \
                stratification to some delta_c < 0."
            .into(),
        setup: format!(
            "{SILO_FILE} (thin flow, L = 50, R1_0 = R2_0 = 0.5, v = 1, g11 = g22 = 1, wall, \
             theta12 = 0.9) with theta21 = 0.3, theta22 = {THETA22}, theta11 = {:?} \
             (delta = -0.1, -0.2, -0.3), g12 = g21 = {:?}, on {} and {} cells at courant \
             0.9, to t = {TIME}; for delta = -0.2 and g = {:?} also at courant 0.45 and \
             0.225. The segregation front (docs/analysis.md): every 0.1 time units, the last \
             place going downhill where the surface composition phi1 falls through 1/2. \
             Over the second half of each run it has settled when its range is at most \
             5% of L ({}); the period is the mean time between its upward crossings of its \
             mean.",
            THETA11,
            RATES,
            GRIDS[0],
            GRIDS[1],
            SWINGING,
            num(tolerance, 1)
        ),
        figures: vec![
            Figure {
                file: "front-time.svg".into(),
                caption: "The front against time, delta = -0.2, 400 cells: settled with \
                          g12 = g21 = 0.02, swinging with 0.05 and 0.1"
                    .into(),
            },
            Figure {
                file: "front-cycles.svg".into(),
                caption: "The same, the last 200 time units".into(),
            },
            Figure {
                file: "front-range.svg".into(),
                caption: "The front's range over the second half against the cross rate, \
                          per delta, on 200 cells (dashed) and 400 (lines)"
                    .into(),
            },
        ],
        checks,
        notes,
    }])
}
