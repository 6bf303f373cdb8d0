//! SVG plots: of a run's measurements (the segregation profile `phi1(x)`, the position of
//! the kink against time) and of the validation report's comparisons.

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

/// Longest series drawn point by point; longer ones are thinned evenly.
const MAX_POINTS: usize = 4000;

/// A line plot of `points` (NaN points are left out) into an SVG file.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> Result<()> {
    chart(
        path,
        title,
        (x_label, y_label),
        &[Series::line("", points.to_vec())],
    )
}

/// The points of a curve, `(x, y)`.
pub type Points = Vec<(f64, f64)>;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    Line,
    Dashed,
    Dots,
}

/// One series of a chart: a name for the legend (none if empty), its points, its mark.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Points,
    pub mark: Mark,
}

impl Series {
    pub fn line(name: &str, points: Points) -> Series {
        Series {
            name: name.into(),
            points,
            mark: Mark::Line,
        }
    }

    pub fn dashed(name: &str, points: Points) -> Series {
        Series {
            mark: Mark::Dashed,
            ..Series::line(name, points)
        }
    }

    pub fn dots(name: &str, points: Points) -> Series {
        Series {
            mark: Mark::Dots,
            ..Series::line(name, points)
        }
    }
}

/// Colours of the series, in order.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

/// A chart of several series into an SVG file, with a legend where they are named.
/// Long series are thinned evenly to [`MAX_POINTS`]; non-finite points are left out.
pub fn chart(
    path: &Path,
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
) -> Result<()> {
    let shown: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            let stride = s.points.len().div_ceil(MAX_POINTS).max(1);
            s.points
                .iter()
                .step_by(stride)
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect()
        })
        .collect();
    let all = || shown.iter().flatten();
    let range = |pick: fn(&(f64, f64)) -> f64| {
        let lo = all().map(pick).fold(f64::INFINITY, f64::min);
        let hi = all().map(pick).fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi > lo {
            let pad = 0.03 * (hi - lo);
            lo - pad..hi + pad
        } else if lo.is_finite() {
            lo - 0.5..lo + 0.5
        } else {
            0.0..1.0
        }
    };
    let (xs, ys) = (range(|p| p.0), range(|p| p.1));
    // An axis whose every value is a whole number (columns, steps) is ticked at whole
    // numbers, labelled without decimals.
    let whole = |pick: fn(&(f64, f64)) -> f64| all().all(|p| pick(p).fract() == 0.0);
    let ticks = |range: &std::ops::Range<f64>| {
        ((range.end - range.start).floor() as usize + 1).clamp(2, 10)
    };
    let (x_whole, y_whole) = (whole(|p| p.0), whole(|p| p.1));
    let (x_ticks, y_ticks) = (ticks(&xs), ticks(&ys));
    let whole_label = |v: &f64| crate::render::annotate::tick_label(*v, true);
    let failed = |e: &dyn std::fmt::Display| anyhow!("cannot draw {}: {e}", path.display());
    let root = SVGBackend::new(path, (800, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(xs, ys)
        .map_err(|e| failed(&e))?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_label).y_desc(y_label);
    if x_whole {
        mesh.x_labels(x_ticks).x_label_formatter(&whole_label);
    }
    if y_whole {
        mesh.y_labels(y_ticks).y_label_formatter(&whole_label);
    }
    mesh.draw().map_err(|e| failed(&e))?;
    for (k, (s, points)) in series.iter().zip(shown).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let drawn = match s.mark {
            Mark::Line => chart.draw_series(LineSeries::new(points, colour.stroke_width(2))),
            Mark::Dashed => {
                chart.draw_series(DashedLineSeries::new(points, 8, 5, colour.stroke_width(2)))
            }
            Mark::Dots => chart.draw_series(
                points
                    .into_iter()
                    .map(|p| Circle::new(p, 4, colour.filled())),
            ),
        }
        .map_err(|e| failed(&e))?;
        if !s.name.is_empty() {
            drawn.label(s.name.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 4), (x + 16, y + 4)], colour.filled())
            });
        }
    }
    if series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| failed(&e))?;
    }
    root.present().map_err(|e| failed(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_plot_is_an_svg_with_its_labels() {
        let path = std::env::temp_dir().join(format!("strata-plot-{}.svg", std::process::id()));
        let points: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, (i % 600) as f64)).collect();
        super::line_plot(&path, "kink", "step", "front", &points).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..50.min(svg.len())]);
        assert!(svg.contains("kink") && svg.contains("front"));
        assert!(svg.len() < 400_000, "{} bytes", svg.len());
        std::fs::remove_file(&path).unwrap();
    }
}
