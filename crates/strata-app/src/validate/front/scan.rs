//! The runs of the case: one silo per point, all run in parallel, and what each gives, kept
//! in a [`Scan`] that the figures, checks and notes look runs up in.

use std::ops::ControlFlow;

use anyhow::Result;
use rayon::prelude::*;
use strata_core::analysis::{self, KinkRecord, Verdict};
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::segregation::{FrontSummary, SegregationRecord, SETTLED_FRACTION};
use strata_core::Observer;

use super::{COURANTS, FOLLOWED, GRIDS, RATES, SILO, SILO_FILE, SWINGING, THETA11, THETA22, TIME};
use crate::validate::continuum::params;

/// One run of the case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Point {
    pub cells: usize,
    pub g: f64,
    pub theta11: f64,
    pub courant: f64,
}

impl Point {
    pub fn delta(&self) -> f64 {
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

/// Every point of the case: per grid, the scan over `theta11` and the cross rate at the first
/// Courant number, then the followed silo's swinging rates at the smaller Courant numbers.
fn points() -> Vec<Point> {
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
    points
}

/// What a run gives.
pub(super) struct Outcome {
    pub point: Point,
    pub front: FrontSummary,
    /// The front's mean over the second half.
    pub mean: f64,
    pub verdict: Verdict,
    /// The mean time between the kink's climbs (NaN without two).
    pub kink_period: f64,
    /// The record, for the runs the figures draw.
    pub series: Option<SegregationRecord>,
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
pub(super) fn silo(p: &Point) -> Result<ContinuumParams> {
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

/// Runs the point's silo to [`TIME`], watching both fronts, and reads the deposit.
fn run(point: Point) -> Result<Outcome> {
    let params = silo(&point)?;
    let length = params.length;
    let (flux, v) = (params.r1_0 + params.r2_0, params.v);
    let mut model = Continuum::new(params);
    let mut watch = Watch::default();
    model.run(&ContinuumStop::new(TIME)?, &mut watch);
    let found = analysis::continuum_findings(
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

/// Every run of the case and what it gave, with the tolerance of a settled front.
pub(super) struct Scan {
    outcomes: Vec<Outcome>,
    /// The widest range of a settled front: `SETTLED_FRACTION` (5%) of the silo's length.
    pub tolerance: f64,
}

impl Scan {
    /// Runs every point of the case in parallel.
    pub fn run() -> Result<Scan> {
        let points = points();
        let outcomes: Vec<Outcome> = points.par_iter().map(|&p| run(p)).collect::<Result<_>>()?;
        let length = silo(&points[0])?.length;
        Ok(Scan {
            outcomes,
            tolerance: SETTLED_FRACTION * length,
        })
    }

    /// The run on `cells` cells with this `theta11`, cross rate and Courant number.
    pub fn at(&self, cells: usize, theta11: f64, g: f64, courant: f64) -> &Outcome {
        let point = Point {
            cells,
            g,
            theta11,
            courant,
        };
        self.outcomes
            .iter()
            .find(|o| o.point == point)
            .expect("a run of the case")
    }

    /// The run of the scan (the first Courant number) on `cells` cells.
    pub fn scan(&self, cells: usize, theta11: f64, g: f64) -> &Outcome {
        self.at(cells, theta11, g, COURANTS[0])
    }

    /// Every run of the scan, leaving out the refinement of the time step.
    pub fn scanned(&self) -> impl Iterator<Item = &Outcome> {
        self.outcomes
            .iter()
            .filter(|o| o.point.courant == COURANTS[0])
    }

    /// The runs whose record the figures draw, in the order they ran.
    pub fn drawn(&self) -> Vec<&Outcome> {
        self.outcomes
            .iter()
            .filter(|o| o.series.is_some())
            .collect()
    }

    /// The followed silo's runs of the scan at the cross rate `g`, on each grid.
    pub fn followed(&self, g: f64) -> [&Outcome; 2] {
        GRIDS.map(|cells| self.scan(cells, FOLLOWED, g))
    }

    /// Where the swing begins on `cells` cells at this `theta11`: the lowest rate of the scan
    /// from which every higher rate swings.
    pub fn onset(&self, cells: usize, theta11: f64) -> Option<f64> {
        let settled: Vec<bool> = RATES
            .iter()
            .map(|&g| self.scan(cells, theta11, g).front.settled)
            .collect();
        (0..RATES.len())
            .find(|&k| settled[k..].iter().all(|s| !s))
            .map(|k| RATES[k])
    }

    /// Per `delta` of the scan, the onset of the swing on each grid.
    pub fn onsets(&self) -> Vec<(f64, [Option<f64>; 2])> {
        THETA11
            .iter()
            .map(|&t| (THETA22 - t, GRIDS.map(|cells| self.onset(cells, t))))
            .collect()
    }

    /// The period of the followed silo's front (NaN where it has none).
    pub fn period(&self, cells: usize, g: f64, courant: f64) -> f64 {
        self.at(cells, FOLLOWED, g, courant)
            .front
            .period
            .unwrap_or(f64::NAN)
    }

    /// Per swinging rate and grid, the period at each Courant number.
    pub fn periods(&self) -> Vec<(f64, usize, [f64; 3])> {
        SWINGING
            .iter()
            .flat_map(|&g| {
                GRIDS.map(|cells| (g, cells, COURANTS.map(|c| self.period(cells, g, c))))
            })
            .collect()
    }
}
