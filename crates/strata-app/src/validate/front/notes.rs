//! The case's notes: what the numbers say beyond the checks, measured and reported, not
//! claimed of the paper.

use anyhow::Result;
use strata_core::analysis::Verdict;
use strata_core::theory::{self, SiloParams};

use super::scan::{silo, Point, Scan};
use super::{
    describe, onset_text, periods_text, COURANTS, GRIDS, RATES, SWINGING, THETA11, THETA22,
};
use crate::validate::{num, off};

/// Every note of the case, in the order of the report.
pub(super) fn notes(scan: &Scan) -> Result<Vec<String>> {
    let mut notes = vec![followed(scan)];
    notes.extend(scanned(scan));
    notes.extend(onsets(scan));
    notes.push(layers(scan));
    notes.push(kinks(scan));
    notes.push(settled_position(scan)?);
    notes.push(courant(scan));
    Ok(notes)
}

/// What the followed silo's front does with weak (0.02) and strong cross rates.
fn followed(scan: &Scan) -> String {
    let runs = [0.02]
        .into_iter()
        .chain(SWINGING)
        .flat_map(|g| scan.followed(g))
        .map(|o| {
            format!(
                "g = {}, {} cells: {}",
                o.point.g,
                o.point.cells,
                describe(&o.front)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    format!(
        "The front of the silo with delta = -0.2 (theta11 = 0.7), with weak and strong cross \
         rates (a measurement, not a claim of the paper): {runs}."
    )
}

/// Every run of the scan, one note per `delta` and grid: where the front settles or swings.
fn scanned(scan: &Scan) -> Vec<String> {
    let mut notes = Vec::new();
    for &t in &THETA11 {
        for &cells in &GRIDS {
            let runs = RATES
                .iter()
                .map(|&g| {
                    let o = scan.scan(cells, t, g);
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
    notes
}

/// Per `delta`, the onset of the swing on each grid.
fn onsets(scan: &Scan) -> Vec<String> {
    scan.onsets()
        .iter()
        .map(|(d, o)| {
            format!(
                "delta = {}: the front swings from g = {} on 200 cells and from g = {} on 400 \
                 (the lowest rate of the scan from which every higher one swings).",
                num(*d, 1),
                onset_text(o[0]),
                onset_text(o[1])
            )
        })
        .collect()
}

/// The deposit's verdict beside the front: the runs that swing read layered, those that
/// settle segregated.
fn layers(scan: &Scan) -> String {
    let count = |settled: bool, verdict: fn(Verdict) -> bool| {
        scan.scanned()
            .filter(|o| o.front.settled == settled && verdict(o.verdict))
            .count()
    };
    let swinging_runs = scan.scanned().filter(|o| !o.front.settled).count();
    let settled_runs = scan.scanned().filter(|o| o.front.settled).count();
    let layered = Verdict::is_layered;
    let segregated = |v: Verdict| v == Verdict::Segregated;
    let mixed = |v: Verdict| v == Verdict::Mixed;
    format!(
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
    )
}

/// The followed silo's swinging runs: the front's period against the kink's.
fn kinks(scan: &Scan) -> String {
    let kinks: Vec<String> = SWINGING
        .iter()
        .flat_map(|&g| scan.followed(g))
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
    format!(
        "The front's period against the mean time between the kink's climbs \
         (analysis.kink.period), delta = -0.2: {}.",
        kinks.join("; ")
    )
}

/// Where the settled front stands without cross rates, against the paper's steady state.
fn settled_position(scan: &Scan) -> Result<String> {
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
        let means = GRIDS.map(|cells| num(scan.scan(cells, t, 0.0).mean, 2));
        positions.push(format!(
            "delta = {}: {} / {} against x_m = {} and {}",
            num(THETA22 - t, 1),
            means[0],
            means[1],
            num(theory::x_m(&s), 2),
            num(half, 2)
        ));
    }
    Ok(format!(
        "Where the settled front stands without cross rates (its mean over the second half, \
         200 / 400 cells) against the paper's steady state, whose phi1 = \
         exp(-gamma psi (x - x_m)/v) is 1/2 at x_m + ln 2 v/(gamma psi): {}. The front \
         stands farther downhill than the formula's 1/2 (the simulated phi1 falls more \
         slowly beyond x_m, docs/theory.md); the formula is not claimed to hold within \
         2 v/(gamma psi) of x_m, where the front is.",
        positions.join("; ")
    ))
}

/// The period against the Courant number, and how far apart the grids are at each.
fn courant(scan: &Scan) -> String {
    let grid_gaps: Vec<String> = SWINGING
        .iter()
        .map(|&g| {
            let gaps = COURANTS.map(|c| {
                let (a, b) = (scan.period(GRIDS[0], g, c), scan.period(GRIDS[1], g, c));
                format!("{:.1}%", 100.0 * off(a, b))
            });
            let moved = GRIDS.map(|cells| {
                let (a, b) = (
                    scan.period(cells, g, COURANTS[0]),
                    scan.period(cells, g, COURANTS[2]),
                );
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
    format!(
        "The period against the Courant number (0.9 / 0.45 / 0.225), delta = -0.2: {}. {}.",
        periods_text(&scan.periods()),
        grid_gaps.join("; ")
    )
}
