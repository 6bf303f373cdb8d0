//! Where the steady state holds: the segregation front of a segregating thin-flow silo
//! (`strata_core::segregation`), settled or swinging, over the cross rate and `delta`, on two
//! grids, and the period of the swing under refinement of the grid and of the time step.
//!
//! [`scan`] runs the silos and keeps what each gives; [`figures`], [`checks`] and [`notes`]
//! read that into the case of the report.

mod checks;
mod figures;
mod notes;
mod scan;

use anyhow::Result;
use strata_core::segregation::FrontSummary;

use super::{num, Case, Workspace};
use scan::Scan;

const SILO: &str = include_str!("../../../../../examples/continuum-thin-segregated.toml");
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

/// The segregation front of the thin-flow silo: where the steady state holds.
pub fn front(work: &Workspace) -> Result<Vec<Case>> {
    let scan = Scan::run()?;
    let figures = figures::draw(work, &scan)?;
    let checks = checks::checks(&scan);
    let notes = notes::notes(&scan)?;
    Ok(vec![Case {
        title: "Where the steady state holds: the segregation front".into(),
        claim: "Section V.A and Fig. 7: for delta = theta22 - theta11 < 0 the steady state \
                (small grains above x_m, large below) is stable: perturbed, the silo returns \
                to it. Section IV.C: cross-amplification moves the transition to \
                stratification to some delta_c < 0."
            .into(),
        setup: setup(scan.tolerance),
        figures,
        checks,
        notes,
    }])
}

/// The parameters of the runs and how the front is read, with the tolerance of a settled
/// front (5% of L).
fn setup(tolerance: f64) -> String {
    format!(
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
    )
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

/// An onset of the swing, "0.05", or "none" where no rate of the scan starts one.
fn onset_text(g: Option<f64>) -> String {
    g.map_or("none".into(), |g| format!("{g}"))
}

/// The periods per swinging rate and grid at each Courant number (from [`Scan::periods`]):
/// "g = 0.05, 200: 51.60 / 51.20 / 51.10; ...".
fn periods_text(periods: &[(f64, usize, [f64; 3])]) -> String {
    periods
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
        .join("; ")
}
