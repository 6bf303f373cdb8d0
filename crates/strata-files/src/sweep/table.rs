//! `sweep.csv`: one row per point, in point order, built from what the sweep's folders
//! hold (never from memory), so that a resumed, a sharded and an uninterrupted sweep write
//! the same bytes but for the `wall_time` column, which comes last.

use serde_json::Value;

use super::{Quantity, Sweep};
use crate::summary::Summary;

/// What a point gave.
pub struct PointResult {
    /// `None` when the run succeeded; else its error.
    pub error: Option<String>,
    pub verdict: Option<String>,
    /// The measured quantities, in the order of [`Quantity::ALL`] (NaN where there is none).
    values: [f64; Quantity::ALL.len()],
}

impl PointResult {
    /// A point that failed with `error` after `wall_time` seconds.
    pub fn failed(error: String, wall_time: f64) -> PointResult {
        let mut values = [f64::NAN; Quantity::ALL.len()];
        values[index(Quantity::WallTime)] = wall_time;
        PointResult {
            error: Some(error),
            verdict: None,
            values,
        }
    }

    /// A point that ran, as its `summary.json` says.
    pub fn done(summary: &Summary) -> PointResult {
        let values = Quantity::ALL.map(|q| match q {
            Quantity::Wavelength => summary.wavelength,
            Quantity::LayerPairs => summary.layer_pairs,
            Quantity::KinkSpeed => summary.kink_speed,
            Quantity::SegregationIndex => summary.analysis.pile.segregation.index,
            Quantity::Steps => summary.steps() as f64,
            Quantity::WallTime => summary.wall_time,
        });
        let verdict = serde_json::to_value(summary.verdict)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string));
        PointResult {
            error: None,
            verdict,
            values,
        }
    }

    /// A measured quantity (NaN where there is none).
    pub fn get(&self, quantity: Quantity) -> f64 {
        self.values[index(quantity)]
    }
}

fn index(quantity: Quantity) -> usize {
    Quantity::ALL
        .iter()
        .position(|&q| q == quantity)
        .unwrap_or_default()
}

/// The text of `sweep.csv`: `point`, the sweep's columns, `status` (`ok` or `failed`),
/// `verdict`, the measured quantities, `error` and `wall_time` (seconds).
pub fn csv(sweep: &Sweep, outcomes: &[PointResult]) -> String {
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(sweep.columns.iter().map(|c| c.name().to_string()));
    header.extend(["status".into(), "verdict".into()]);
    let measured: Vec<Quantity> = Quantity::ALL
        .into_iter()
        .filter(|&q| q != Quantity::WallTime)
        .collect();
    header.extend(measured.iter().map(|q| q.name().to_string()));
    header.extend(["error".into(), Quantity::WallTime.name().into()]);
    let mut text = header.join(",");
    text.push('\n');
    for (i, (point, outcome)) in sweep.points.iter().zip(outcomes).enumerate() {
        let mut row: Vec<String> = vec![i.to_string()];
        row.extend(sweep.columns.iter().map(|c| value(&point.value(c))));
        row.push(
            if outcome.error.is_some() {
                "failed"
            } else {
                "ok"
            }
            .into(),
        );
        row.push(outcome.verdict.clone().unwrap_or_default());
        row.extend(measured.iter().map(|&q| number(outcome.get(q))));
        row.push(outcome.error.clone().unwrap_or_default());
        row.push(number(outcome.get(Quantity::WallTime)));
        let row: Vec<String> = row.iter().map(|f| field(f)).collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

/// A number as Rust writes it, shortest round trip; empty for NaN.
fn number(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        x.to_string()
    }
}

/// A parameter's value: integers as integers, floats as [`number`] writes them.
fn value(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Number(n) => match n.as_i64() {
            Some(i) => i.to_string(),
            None => number(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A CSV field: on one line, quoted when it holds a comma or a quote.
fn field(text: &str) -> String {
    let line = text.replace(['\n', '\r'], " ");
    if line.contains([',', '"']) {
        format!("\"{}\"", line.replace('"', "\"\""))
    } else {
        line
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(super::field("plain"), "plain");
        assert_eq!(super::field("a, \"b\"\nc"), "\"a, \"\"b\"\" c\"");
        assert_eq!(super::number(f64::NAN), "");
        assert_eq!(super::number(3.0), "3");
        assert_eq!(super::number(0.1), "0.1");
    }
}
