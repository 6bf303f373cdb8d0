//! SVG plots of a run's measurements: the segregation profile `phi1(x)` and the position of
//! the kink against time.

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
    let stride = points.len().div_ceil(MAX_POINTS).max(1);
    let shown: Vec<(f64, f64)> = points
        .iter()
        .step_by(stride)
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let range = |pick: fn(&(f64, f64)) -> f64| {
        let lo = shown.iter().map(pick).fold(f64::INFINITY, f64::min);
        let hi = shown.iter().map(pick).fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi > lo {
            lo..hi
        } else if lo.is_finite() {
            lo - 0.5..lo + 0.5
        } else {
            0.0..1.0
        }
    };
    let (xs, ys) = (range(|p| p.0), range(|p| p.1));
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
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(|e| failed(&e))?;
    chart
        .draw_series(LineSeries::new(shown, &BLUE))
        .map_err(|e| failed(&e))?;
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
