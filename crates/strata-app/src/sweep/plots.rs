//! The plots beside `sweep.csv`: phase diagrams (a cell per point over two columns, coloured
//! by the verdict or by a measured quantity) and line plots (a measured quantity against a
//! column, with its least-squares line where asked), as SVG or as PNG (the same charts,
//! painted by [`Raster`]).

use std::fmt::Display;
use std::fs;
use std::ops::Range;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use strata_core::analysis::{fit_line, Line};
use strata_files::sweep::{Colour, Format, LinePlot, PhasePlot, Sweep};

use super::folder;
use crate::render::{self, Image, Raster};
use strata_files::sweep::table::PointResult;

/// Colours of the verdicts, and of failed points and points without a value.
const STRATIFIED: RGBColor = RGBColor(31, 119, 180);
/// Layered over a band only: a paler blue than stratified.
const BANDED: RGBColor = RGBColor(158, 202, 225);
const SEGREGATED: RGBColor = RGBColor(255, 127, 14);
const MIXED: RGBColor = RGBColor(44, 160, 44);
const FAILED: RGBColor = RGBColor(214, 39, 40);
const NONE: RGBColor = RGBColor(205, 205, 205);
/// The colour scale of a quantity, low to high (dark violet, blue, teal, green, yellow).
const SCALE: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// A plot written, and what it says in words (a fitted line) if anything.
pub struct Drawn {
    pub file: String,
    pub note: Option<String>,
}

/// Draws every plot of `sweep` into `dir`.
pub fn draw_all(sweep: &Sweep, outcomes: &[PointResult], dir: &Path) -> Result<Vec<Drawn>> {
    let format = sweep.plots.format;
    let mut drawn = Vec::new();
    for plot in &sweep.plots.phases {
        let file = format!("{}.{}", plot.stem(), format.extension());
        let chart = phase_chart(sweep, outcomes, plot);
        save(&chart, &dir.join(&file), format, (860, 600))?;
        drawn.push(Drawn { file, note: None });
    }
    for plot in &sweep.plots.lines {
        let file = format!("{}.{}", plot.stem(), format.extension());
        let chart = line_chart(sweep, outcomes, plot);
        let note = chart.fit.as_ref().map(|f| {
            format!(
                "{} = {} {}{} (R^2 = {})",
                plot.y.name(),
                sig(f.slope),
                plot.x,
                plus(f.intercept),
                sig(f.r2)
            )
        });
        save(&chart, &dir.join(&file), format, (800, 500))?;
        drawn.push(Drawn { file, note });
    }
    Ok(drawn)
}

/// A chart that any plotters backend can paint.
trait Chart {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Paints `chart` into `path` as SVG or PNG, through a temporary file.
fn save(chart: &impl Chart, path: &Path, format: Format, (w, h): (u32, u32)) -> Result<()> {
    let temporary = folder::temporary(path);
    let failed = |e: &dyn Display| anyhow!("cannot draw {}: {e}", path.display());
    match format {
        Format::Svg => {
            let root = SVGBackend::new(&temporary, (w, h)).into_drawing_area();
            chart.paint(&root).map_err(|e| failed(&e))?;
            root.present().map_err(|e| failed(&e))?;
        }
        Format::Png => {
            let mut image = Image::filled(w, h, [255; 3]);
            {
                let root = Raster::new(&mut image).into_drawing_area();
                chart.paint(&root).map_err(|e| failed(&e))?;
            }
            render::write_png(&temporary, &image)?;
        }
    }
    fs::rename(&temporary, path).with_context(|| format!("cannot write {}", path.display()))
}

/// A point's value of a column, as a number (NaN if it is none).
fn coordinate(sweep: &Sweep, i: usize, name: &str) -> f64 {
    sweep
        .column(name)
        .and_then(|c| sweep.points[i].value(c).as_f64())
        .unwrap_or(f64::NAN)
}

/// The distinct values of one axis of a phase diagram, in increasing order: cell `k` is
/// centred on `k`, whatever the spacing of the values, and labelled with its value.
fn distinct(values: &[f64]) -> Vec<f64> {
    let mut distinct: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    distinct
}

/// The label of a tick at `position` on an axis of cells of `values`: the value of the cell
/// centred there, none between cells.
fn cell_label(values: &[f64], position: f64) -> String {
    let k = position.round();
    if (position - k).abs() > 1e-6 || k < 0.0 {
        return String::new();
    }
    values
        .get(k as usize)
        .map_or(String::new(), |v| v.to_string())
}

/// A cell of a phase diagram, by position along each axis.
struct Cell {
    x: usize,
    y: usize,
    colour: RGBColor,
}

struct PhaseChart {
    title: String,
    x_label: String,
    y_label: String,
    /// The values of the cells along each axis.
    x_values: Vec<f64>,
    y_values: Vec<f64>,
    cells: Vec<Cell>,
    legend: Legend,
}

/// What the side of a phase diagram explains.
enum Legend {
    /// Colours and their names.
    Swatches(Vec<(String, RGBColor)>),
    /// A colour scale from `low` to `high` of a quantity, and the swatches below it.
    Scale {
        name: String,
        low: f64,
        high: f64,
        swatches: Vec<(String, RGBColor)>,
    },
}

fn verdict_colour(outcome: &PointResult) -> (RGBColor, &'static str) {
    if outcome.error.is_some() {
        return (FAILED, "failed");
    }
    VERDICTS
        .iter()
        .find(|v| Some(**v) == outcome.verdict.as_deref())
        .map_or((NONE, "no verdict"), |v| (named_colour(v), *v))
}

/// The verdicts, in the order of the legend.
const VERDICTS: [&str; 4] = ["stratified", "banded", "segregated", "mixed"];

/// The colour of a legend entry: a verdict, "failed", or grey.
fn named_colour(name: &str) -> RGBColor {
    match name {
        "stratified" => STRATIFIED,
        "banded" => BANDED,
        "segregated" => SEGREGATED,
        "mixed" => MIXED,
        "failed" => FAILED,
        _ => NONE,
    }
}

/// A colour of the scale at `t` in 0..=1.
fn scale_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (SCALE.len() - 1) as f64;
    let k = (t.floor() as usize).min(SCALE.len() - 2);
    let f = t - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (SCALE[k], SCALE[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn phase_chart(sweep: &Sweep, outcomes: &[PointResult], plot: &PhasePlot) -> PhaseChart {
    let n = sweep.points.len();
    let xs: Vec<f64> = (0..n).map(|i| coordinate(sweep, i, &plot.x)).collect();
    let ys: Vec<f64> = (0..n).map(|i| coordinate(sweep, i, &plot.y)).collect();
    let (x_values, y_values) = (distinct(&xs), distinct(&ys));
    let position = |values: &[f64], v: f64| values.iter().position(|&u| u == v);
    let quantity = match plot.colour {
        Colour::Verdict => None,
        Colour::Quantity(q) => Some(q),
    };
    let finite: Vec<f64> = match quantity {
        Some(q) => outcomes
            .iter()
            .filter(|o| o.error.is_none())
            .map(|o| o.get(q))
            .filter(|v| v.is_finite())
            .collect(),
        None => Vec::new(),
    };
    let low = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let high = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut seen: Vec<&'static str> = Vec::new();
    let mut cells = Vec::new();
    for (i, outcome) in outcomes.iter().enumerate() {
        let (Some(x), Some(y)) = (position(&x_values, xs[i]), position(&y_values, ys[i])) else {
            continue;
        };
        let (colour, name) = match quantity {
            None => verdict_colour(outcome),
            Some(_) if outcome.error.is_some() => (FAILED, "failed"),
            Some(q) => {
                let v = outcome.get(q);
                if v.is_finite() {
                    let t = if high > low {
                        (v - low) / (high - low)
                    } else {
                        0.5
                    };
                    (scale_colour(t), "")
                } else {
                    (NONE, "no value")
                }
            }
        };
        if !name.is_empty() && !seen.contains(&name) {
            seen.push(name);
        }
        cells.push(Cell { x, y, colour });
    }
    let order = VERDICTS.iter().chain(&["no verdict", "no value", "failed"]);
    let swatches: Vec<(String, RGBColor)> = order
        .filter(|name| seen.contains(name))
        .map(|&name| (name.to_string(), named_colour(name)))
        .collect();
    let what = plot.colour.name().replace('_', " ");
    let legend = match quantity {
        Some(q) if !finite.is_empty() => Legend::Scale {
            name: q.name().to_string(),
            low,
            high,
            swatches,
        },
        _ => Legend::Swatches(swatches),
    };
    PhaseChart {
        title: plot
            .title
            .clone()
            .unwrap_or_else(|| format!("{} over {} and {}", capitalised(&what), plot.x, plot.y)),
        x_label: plot.x.clone(),
        y_label: plot.y.clone(),
        x_values,
        y_values,
        cells,
        legend,
    }
}

fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// `x` with four significant digits.
fn sig(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let decimals = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.decimals$}")
}

/// ` + x` or ` - |x|`, for the constant term of a formula.
fn plus(x: f64) -> String {
    if x < 0.0 {
        format!(" - {}", sig(-x))
    } else {
        format!(" + {}", sig(x))
    }
}

impl Chart for PhaseChart {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let width = root.dim_in_pixel().0;
        let (main, side) = root.split_horizontally(width.saturating_sub(180));
        let (nx, ny) = (self.x_values.len().max(1), self.y_values.len().max(1));
        let span = |n: usize| -0.5..n as f64 - 0.5;
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(span(nx), span(ny))?;
        let x_label = |v: &f64| cell_label(&self.x_values, *v);
        let y_label = |v: &f64| cell_label(&self.y_values, *v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx.min(16))
            .y_labels(ny.min(16))
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let corners = |c: &Cell| {
            let (x, y) = (c.x as f64, c.y as f64);
            [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)]
        };
        chart.draw_series(
            self.cells
                .iter()
                .map(|c| Rectangle::new(corners(c), c.colour.filled())),
        )?;
        chart.draw_series(
            self.cells
                .iter()
                .map(|c| Rectangle::new(corners(c), WHITE.stroke_width(1))),
        )?;
        let font = ("sans-serif", 14).into_font();
        let swatch = |area: &DrawingArea<DB, Shift>, y: i32, label: &str, colour: &RGBColor| {
            area.draw(&Rectangle::new([(12, y), (30, y + 18)], colour.filled()))?;
            area.draw(&Text::new(label.to_string(), (38, y + 3), font.clone()))
        };
        let mut y = 60;
        let swatches = match &self.legend {
            Legend::Swatches(swatches) => swatches,
            Legend::Scale {
                name,
                low,
                high,
                swatches,
            } => {
                side.draw(&Text::new(name.clone(), (12, y), font.clone()))?;
                y += 24;
                let (top, height) = (y, 200);
                for k in 0..height {
                    let t = 1.0 - f64::from(k) / f64::from(height - 1);
                    side.draw(&Rectangle::new(
                        [(12, top + k), (34, top + k + 1)],
                        scale_colour(t).filled(),
                    ))?;
                }
                for (t, v) in [(0.0, *high), (0.5, 0.5 * (low + high)), (1.0, *low)] {
                    let at = top + (t * f64::from(height - 1)) as i32 - 6;
                    side.draw(&Text::new(sig(v), (42, at), font.clone()))?;
                }
                y = top + height + 24;
                swatches
            }
        };
        for (label, colour) in swatches {
            swatch(&side, y, label, colour)?;
            y += 26;
        }
        Ok(())
    }
}

struct LineChart {
    title: String,
    x_label: String,
    y_label: String,
    /// Points with a value, by increasing `x`.
    points: Vec<(f64, f64)>,
    /// Join the points by a line (one point per `x`).
    join: bool,
    fit: Option<Line>,
}

fn line_chart(sweep: &Sweep, outcomes: &[PointResult], plot: &LinePlot) -> LineChart {
    let mut points: Vec<(f64, f64)> = outcomes
        .iter()
        .enumerate()
        .filter(|(_, o)| o.error.is_none())
        .map(|(i, o)| (coordinate(sweep, i, &plot.x), o.get(plot.y)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let join = points.windows(2).all(|w| w[0].0 < w[1].0);
    let what = plot.y.name().replace('_', " ");
    LineChart {
        title: plot
            .title
            .clone()
            .unwrap_or_else(|| format!("{} against {}", capitalised(&what), plot.x)),
        x_label: plot.x.clone(),
        y_label: plot.y.name().to_string(),
        fit: if plot.fit { fit_line(&points) } else { None },
        points,
        join,
    }
}

/// `lo..hi` of `values`, widened by 5% on each side (and to a unit around a single value).
fn padded(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5_f64.max(0.05 * lo.abs())
    };
    lo - pad..hi + pad
}

impl Chart for LineChart {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let xs = padded(self.points.iter().map(|p| p.0));
        let ys = padded(self.points.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(xs.clone(), ys)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        if self.join {
            chart.draw_series(LineSeries::new(
                self.points.iter().copied(),
                STRATIFIED.mix(0.5),
            ))?;
        }
        chart
            .draw_series(
                self.points
                    .iter()
                    .map(|&p| Circle::new(p, 4, STRATIFIED.filled())),
            )?
            .label(self.y_label.clone())
            .legend(|(x, y)| Circle::new((x + 10, y), 4, STRATIFIED.filled()));
        if let Some(fit) = &self.fit {
            let line = [xs.start, xs.end].map(|x| (x, fit.intercept + fit.slope * x));
            chart
                .draw_series(LineSeries::new(line, FAILED.stroke_width(2)))?
                .label(format!(
                    "fit: {} x{}, R^2 = {}",
                    sig(fit.slope),
                    plus(fit.intercept),
                    sig(fit.r2)
                ))
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FAILED.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_through_a_line_is_exact() {
        let points: Vec<(f64, f64)> = (1..=5).map(|n| (n as f64, 9.45 * n as f64 + 4.2)).collect();
        let f = fit_line(&points).unwrap();
        assert!((f.slope - 9.45).abs() < 1e-12 && (f.intercept - 4.2).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        assert!(fit_line(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
    }

    #[test]
    fn cells_are_labelled_with_their_values() {
        let values = distinct(&[0.2, 0.0, 0.05, 0.05, f64::NAN]);
        assert_eq!(values, [0.0, 0.05, 0.2]);
        assert_eq!(cell_label(&values, 1.0), "0.05");
        assert_eq!(cell_label(&values, 1.5), "");
        assert_eq!(cell_label(&values, 3.0), "");
        assert_eq!(cell_label(&values, -1.0), "");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(9.4512), "9.451");
        assert_eq!(sig(4.2), "4.200");
        assert_eq!(sig(0.012346), "0.01235");
        assert_eq!(sig(12345.0), "12345");
    }
}
