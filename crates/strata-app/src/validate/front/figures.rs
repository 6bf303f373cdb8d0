//! The case's figures: the followed silo's front against time, and the front's range over
//! the whole scan.

use anyhow::Result;

use super::scan::{Outcome, Scan};
use super::{GRIDS, RATES, THETA11, THETA22, TIME};
use crate::plots::{chart, Series};
use crate::validate::{num, Figure, Workspace};

/// Draws the case's figures into the figures folder and returns them with their captions.
pub(super) fn draw(work: &Workspace, scan: &Scan) -> Result<Vec<Figure>> {
    front_time(work, scan)?;
    front_range(work, scan)?;
    Ok(vec![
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
    ])
}

/// The followed silo's front on 400 cells, settled and swinging: the whole run
/// (`front-time.svg`) and its last 200 time units, where the cycles show (`front-cycles.svg`).
fn front_time(work: &Workspace, scan: &Scan) -> Result<()> {
    let drawn = scan.drawn();
    let lines = |from: f64| -> Vec<Series> {
        drawn
            .iter()
            .map(|o| Series::line(&format!("g12 = g21 = {}", o.point.g), curve(o, from)))
            .collect()
    };
    chart(
        &work.figure("front-time.svg"),
        "Segregation front, delta = -0.2, 400 cells",
        ("t", "x where the surface turns large-rich"),
        &lines(0.0),
    )?;
    chart(
        &work.figure("front-cycles.svg"),
        "Segregation front, the last 200 time units",
        ("t", "x where the surface turns large-rich"),
        &lines(TIME - 200.0),
    )
}

/// A drawn run's front `(t, x)` from the time `from` on.
fn curve(o: &Outcome, from: f64) -> Vec<(f64, f64)> {
    let s = o.series.as_ref().expect("drawn");
    s.times
        .iter()
        .zip(&s.positions)
        .filter(|(&t, _)| t >= from)
        .map(|(&t, &x)| (t, x))
        .collect()
}

/// The front's range (max - min) against the cross rate, per `delta` and grid, beside the
/// tolerance below which it counts as settled (`front-range.svg`).
fn front_range(work: &Workspace, scan: &Scan) -> Result<()> {
    let mut ranges: Vec<Series> = Vec::new();
    for &theta11 in &THETA11 {
        for &cells in &GRIDS {
            let points = RATES
                .iter()
                .map(|&g| {
                    let f = scan.scan(cells, theta11, g).front;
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
        RATES.iter().map(|&g| (g, scan.tolerance)).collect(),
    ));
    chart(
        &work.figure("front-range.svg"),
        "Range of the front over the second half of the run",
        ("g12 = g21", "max - min of the front"),
        &ranges,
    )
}
