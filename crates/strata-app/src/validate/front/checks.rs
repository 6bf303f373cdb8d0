//! The case's checks: the front settles without cross rates; where the swing begins, its
//! range and its period agree between grids; the period converges in the time step.

use super::scan::{Outcome, Scan};
use super::{
    describe, onset_text, periods_text, COURANTS, GRIDS, PERIOD_TOLERANCE, RATES, SWINGING,
    THETA11, THETA22,
};
use crate::validate::{num, off, Check};

/// Every check of the case, in the order of the report.
pub(super) fn checks(scan: &Scan) -> Vec<Check> {
    let periods = scan.periods();
    vec![
        settled_without_cross_rates(scan),
        onset_on_both_grids(scan),
        range_between_grids(scan),
        period_between_grids(scan),
        period_between_steps(&periods),
        period_converges(&periods),
    ]
}

/// Section V.A, Fig. 7: with `g12 = g21 = 0` the front settles at every `delta` of the scan.
fn settled_without_cross_rates(scan: &Scan) -> Check {
    let unsettled: Vec<&Outcome> = GRIDS
        .iter()
        .flat_map(|&cells| THETA11.iter().map(move |&t| (cells, t)))
        .map(|(cells, t)| scan.scan(cells, t, 0.0))
        .filter(|o| !o.front.settled)
        .collect();
    Check::new(
        "section V.A, Fig. 7: without cross rates the front settles at every delta < 0 of the \
         scan, on both grids",
        if unsettled.is_empty() {
            "settled at every delta".into()
        } else {
            unsettled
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
        unsettled.is_empty(),
    )
}

/// The onset of the swing (the lowest rate from which every higher one swings) is a
/// property of the silo, not of the grid: the same on both grids, per `delta`.
fn onset_on_both_grids(scan: &Scan) -> Check {
    let onsets = scan.onsets();
    Check::new(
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
    )
}

/// The range of the swings that swing with a period on both grids: the largest difference of
/// its min or max between the grids is within the tolerance of a settled front.
fn range_between_grids(scan: &Scan) -> Check {
    let mut worst = (0.0, String::new());
    for &t in &THETA11 {
        for &g in &RATES {
            let [a, b] = GRIDS.map(|cells| scan.scan(cells, t, g));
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
    Check::new(
        "the swing's range agrees between grids (every run that swings with a period on \
         both): the largest difference of its min or max",
        format!("{} at {}", num(worst.0, 2), worst.1),
        format!("<= {} (5% of L)", num(scan.tolerance, 1)),
        worst.0 <= scan.tolerance,
    )
}

/// The followed silo's period of the swing on 200 against 400 cells, at the scan's Courant
/// number.
fn period_between_grids(scan: &Scan) -> Check {
    let by_grid: Vec<(f64, f64, f64)> = SWINGING
        .iter()
        .map(|&g| {
            let (a, b) = (
                scan.period(GRIDS[0], g, COURANTS[0]),
                scan.period(GRIDS[1], g, COURANTS[0]),
            );
            (g, a, b)
        })
        .collect();
    Check::new(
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
    )
}

/// The period at Courant number 0.9 against 0.45, per swinging rate and grid (`periods`, from
/// [`Scan::periods`]).
fn period_between_steps(periods: &[(f64, usize, [f64; 3])]) -> Check {
    Check::new(
        "the period, courant 0.9 against 0.45 (and 0.225)",
        periods_text(periods),
        format!("0.9 and 0.45 within {:.0}%", 100.0 * PERIOD_TOLERANCE),
        periods
            .iter()
            .all(|(_, _, p)| off(p[0], p[1]) <= PERIOD_TOLERANCE),
    )
}

/// The period converges in the time step: halving it a second time moves the period less than
/// the first halving did.
fn period_converges(periods: &[(f64, usize, [f64; 3])]) -> Check {
    let changes: Vec<String> = periods
        .iter()
        .map(|(g, cells, p)| {
            format!(
                "g = {g}, {cells}: {} then {}",
                num((p[1] - p[0]).abs(), 2),
                num((p[2] - p[1]).abs(), 2)
            )
        })
        .collect();
    Check::new(
        "the period converges in the time step: halving it again (0.45 to 0.225) moves it \
         less than the first halving (0.9 to 0.45)",
        changes.join("; "),
        "second change smaller, every rate and grid".into(),
        periods
            .iter()
            .all(|(_, _, p)| (p[2] - p[1]).abs() < (p[1] - p[0]).abs()),
    )
}
