//! The segregation front of a continuum silo: where its surface turns large-rich, after
//! every step, and whether it settles (docs/analysis.md, "Segregation front").
//!
//! - [`position`]: the downhill end of the small-rich surface, the last place going
//!   downhill where the surface composition `phi1` falls through 1/2;
//! - [`SegregationRecord`]: its record, spaced in time ([`Continuum::sample_due`]; an
//!   [`Observer`] of the model);
//! - [`SegregationRecord::summary`]: over the second half of the run, whether it settled, the
//!   range it moved over and the period of its swing ([`FrontSummary`], `front` in
//!   `summary.json`).
//!
//! In the paper's steady state (section V.A) the surface is pure small grains down to
//! `x_m = L/2 - v/(gamma psi)` and `phi1 = exp(-gamma psi (x - x_m)/v)` below, so the front
//! stands at `x_m + ln 2 v/(gamma psi)` and does not move.

use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::continuum::Continuum;
use crate::Observer;

/// A surface is small-rich where `phi1` is at least this.
pub const SMALL_RICH: f64 = 0.5;

/// A front has settled when, over the second half of the run, it stays within this
/// fraction of the silo's length `L` (2.5 for `L = 50`).
pub const SETTLED_FRACTION: f64 = 0.05;

/// A swing is periodic when the intervals between its successive upward crossings of its
/// mean differ from their mean by at most this (their standard deviation, relative).
pub const PERIODIC_SPREAD: f64 = 0.2;

/// The segregation front of a surface whose composition is `phi1` on cells of width `dx`
/// (centres at `(i + 1/2) dx`): the last place, going downhill, where `phi1` falls from
/// small-rich (`>= 1/2`) to large-rich (`< 1/2`), interpolated linearly between the two
/// cell centres; `None` when it never does (no small-rich cell with a large-rich one
/// below it).
pub fn position(phi1: &[f64], dx: f64) -> Option<f64> {
    (1..phi1.len()).rev().find_map(|i| {
        let (above, below) = (phi1[i - 1], phi1[i]);
        (above >= SMALL_RICH && below < SMALL_RICH).then(|| {
            let fraction = (above - SMALL_RICH) / (above - below);
            (i as f64 - 0.5 + fraction) * dx
        })
    })
}

/// The segregation front of the model's current surface ([`position`]).
pub fn of(model: &Continuum) -> Option<f64> {
    position(model.phi1(), model.dx())
}

/// The front at the times of [`Continuum::sample_due`]: its time and position, NaN where
/// the surface has none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SegregationRecord {
    pub times: Vec<f64>,
    pub positions: Vec<f64>,
}

impl SegregationRecord {
    /// Takes the model's front if a sample is due ([`Continuum::sample_due`]).
    pub fn sample(&mut self, model: &Continuum) {
        if model.sample_due(self.times.last().copied()) {
            self.push(model.time(), of(model));
        }
    }
}

impl Observer<Continuum> for SegregationRecord {
    fn after_step(&mut self, model: &Continuum) -> ControlFlow<()> {
        self.sample(model);
        ControlFlow::Continue(())
    }
}

/// What the front did over the second half of a run (`front` in `summary.json`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontSummary {
    /// It had a position in every sample and stayed within [`SETTLED_FRACTION`] of `L`.
    pub settled: bool,
    /// The range it moved over (`null` when it had no position at all).
    #[serde(deserialize_with = "crate::nan_as_null::deserialize")]
    pub min: f64,
    #[serde(deserialize_with = "crate::nan_as_null::deserialize")]
    pub max: f64,
    /// The period of its swing: the mean time between its upward crossings of its mean;
    /// `None` when it settled, crossed fewer than three times, or crossed at intervals
    /// that differ by more than [`PERIODIC_SPREAD`].
    pub period: Option<f64>,
}

impl SegregationRecord {
    /// Adds a sample: the front at time `t`, if the surface has one.
    pub fn push(&mut self, t: f64, position: Option<f64>) {
        self.times.push(t);
        self.positions.push(position.unwrap_or(f64::NAN));
    }

    /// The samples of the second half of the run, from half the last time on.
    pub fn second_half(&self) -> (&[f64], &[f64]) {
        let end = self.times.last().copied().unwrap_or(0.0);
        let from = self.times.partition_point(|&t| t < end / 2.0);
        (&self.times[from..], &self.positions[from..])
    }

    /// The time-weighted mean position over the second half (NaN without a position): the
    /// steps are not of equal length.
    pub fn mean(&self) -> f64 {
        let (t, x) = self.second_half();
        time_mean(t, x)
    }

    /// What the front did over the second half of a run in a silo of length `length`.
    pub fn summary(&self, length: f64) -> FrontSummary {
        let (times, positions) = self.second_half();
        let (min, max) = positions
            .iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        let (min, max) = if min <= max {
            (min, max)
        } else {
            (f64::NAN, f64::NAN)
        };
        let everywhere = !positions.is_empty() && positions.iter().all(|x| x.is_finite());
        let settled = everywhere && max - min <= SETTLED_FRACTION * length;
        let period = if settled {
            None
        } else {
            period(times, positions)
        };
        FrontSummary {
            settled,
            min,
            max,
            period,
        }
    }
}

/// The mean of `x` over time, each sample standing for the time since the one before (the
/// first for nothing); NaN samples are left out. NaN without two finite samples.
fn time_mean(t: &[f64], x: &[f64]) -> f64 {
    let (mut sum, mut weight) = (0.0, 0.0);
    for k in 1..t.len() {
        if x[k].is_finite() {
            let dt = t[k] - t[k - 1];
            sum += x[k] * dt;
            weight += dt;
        }
    }
    if weight > 0.0 {
        sum / weight
    } else {
        f64::NAN
    }
}

/// The standard deviation of `x` about `mean` over time, weighted as in [`time_mean`].
fn time_spread(t: &[f64], x: &[f64], mean: f64) -> f64 {
    let squares: Vec<f64> = x.iter().map(|x| (x - mean).powi(2)).collect();
    time_mean(t, &squares).sqrt()
}

/// The times at which `x` crosses its mean going up, with hysteresis: a crossing counts
/// once `x` has been below the mean by half its standard deviation and then rises above it
/// by as much, so that noise about the mean is not a swing. Its time is where the last
/// crossing of the mean before that rise is, interpolated between the two samples.
pub fn upward_crossings(times: &[f64], positions: &[f64]) -> Vec<f64> {
    let mean = time_mean(times, positions);
    let band = 0.5 * time_spread(times, positions, mean);
    let mut crossings = Vec::new();
    if band.is_nan() || band <= 0.0 {
        return crossings;
    }
    let mut low = false;
    let mut last_up = f64::NAN;
    let mut previous: Option<(f64, f64)> = None;
    for (&t, &x) in times.iter().zip(positions) {
        if !x.is_finite() {
            continue;
        }
        if let Some((t0, x0)) = previous {
            if x0 < mean && x >= mean {
                last_up = t0 + (mean - x0) / (x - x0) * (t - t0);
            }
        }
        if x < mean - band {
            low = true;
        } else if low && x > mean + band {
            crossings.push(last_up);
            low = false;
        }
        previous = Some((t, x));
    }
    crossings
}

/// The period of a swing from its upward crossings of its mean ([`upward_crossings`]): the
/// mean interval, when there are at least two and they differ by at most
/// [`PERIODIC_SPREAD`] of it; else `None`.
fn period(times: &[f64], positions: &[f64]) -> Option<f64> {
    let up = upward_crossings(times, positions);
    if up.len() < 3 {
        return None;
    }
    let intervals: Vec<f64> = up.windows(2).map(|w| w[1] - w[0]).collect();
    let n = intervals.len() as f64;
    let mean = intervals.iter().sum::<f64>() / n;
    let spread = (intervals.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt();
    (spread <= PERIODIC_SPREAD * mean).then_some(mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: f64 = 50.0;

    /// A record sampled at uneven steps (as the solver's are) from 0 to `end`.
    fn record(end: f64, mut x: impl FnMut(f64) -> Option<f64>) -> SegregationRecord {
        let mut series = SegregationRecord::default();
        let (mut t, mut k) = (0.0, 0u64);
        while t < end {
            t = (t + 0.05 + 0.03 * ((k % 7) as f64 / 7.0)).min(end);
            series.push(t, x(t));
            k += 1;
        }
        series
    }

    /// Deterministic noise in [-1, 1] (a linear congruential generator).
    fn noise() -> impl FnMut() -> f64 {
        let mut state = 12345u64;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn position_is_the_last_fall_through_one_half_interpolated() {
        let dx = 0.5;
        // Centres 0.25, 0.75, ...: phi1 falls from 0.9 at 1.25 to 0.1 at 1.75.
        assert_eq!(position(&[1.0, 1.0, 0.9, 0.1, 0.0], dx), Some(1.5));
        // A large-rich flicker in the small-rich part does not count; the last fall does.
        let flicker = [1.0, 0.2, 1.0, 1.0, 0.75, 0.25, 0.0];
        assert_eq!(position(&flicker, dx), Some(2.5));
        // Exactly 1/2 is small-rich.
        assert_eq!(position(&[0.5, 0.0], 1.0), Some(0.5));
        // No front: all small-rich, all large-rich, or rising downhill only.
        assert_eq!(position(&[1.0, 0.9, 0.6], dx), None);
        assert_eq!(position(&[0.0, 0.1, 0.4], dx), None);
        assert_eq!(position(&[0.0, 0.0, 1.0], dx), None);
        assert_eq!(position(&[], dx), None);
    }

    #[test]
    fn a_front_that_stays_put_is_settled() {
        let mut wobble = noise();
        // A transient from 10 to 27, then a wobble of 0.3 about 27.
        let series = record(2000.0, |t| {
            Some(27.0 - 17.0 * (-t / 100.0).exp() + 0.3 * wobble())
        });
        let s = series.summary(L);
        assert!(s.settled, "{s:?}");
        assert!(s.min > 26.6 && s.max < 27.4, "{s:?}");
        assert!(s.max - s.min > 0.4, "{s:?}");
        assert_eq!(s.period, None);
        assert!((series.mean() - 27.0).abs() < 0.05);
    }

    #[test]
    fn a_sine_swings_with_its_period_and_range() {
        let series = record(3000.0, |t| {
            Some(29.0 + 8.0 * (2.0 * std::f64::consts::PI * t / 51.3).sin())
        });
        let s = series.summary(L);
        assert!(!s.settled);
        assert!(
            (s.min - 21.0).abs() < 0.01 && (s.max - 37.0).abs() < 0.01,
            "{s:?}"
        );
        let period = s.period.expect("periodic");
        assert!((period - 51.3).abs() < 0.01, "{period}");
        // The crossings are those of the second half only: 1500 / 51.3 of them.
        let (t, x) = series.second_half();
        assert_eq!(upward_crossings(t, x).len(), 29);
    }

    #[test]
    fn noise_on_a_swing_neither_hides_it_nor_adds_crossings() {
        let mut jitter = noise();
        let series = record(3000.0, |t| {
            let swing = 8.0 * (2.0 * std::f64::consts::PI * t / 34.0).sin();
            Some(27.0 + swing + 1.5 * jitter())
        });
        let s = series.summary(L);
        assert!(!s.settled);
        assert!(s.min > 17.4 && s.min < 19.0, "{s:?}");
        assert!(s.max > 35.0 && s.max < 36.6, "{s:?}");
        let period = s.period.expect("periodic");
        assert!((period - 34.0).abs() < 0.2, "{period}");
    }

    #[test]
    fn an_irregular_swing_has_no_period() {
        // Swings of 8 about 27 whose half-periods alternate between 5 and 40 at random.
        let mut pick = noise();
        let mut edges = vec![0.0];
        while *edges.last().unwrap() < 4000.0 {
            let last = *edges.last().unwrap();
            edges.push(last + if pick() > 0.0 { 40.0 } else { 5.0 });
        }
        let series = record(3000.0, |t| {
            let k = edges.partition_point(|&e| e <= t);
            let phase = (t - edges[k - 1]) / (edges[k] - edges[k - 1]);
            let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
            Some(27.0 + sign * 8.0 * (std::f64::consts::PI * phase).sin())
        });
        let s = series.summary(L);
        assert!(!s.settled);
        let (t, x) = series.second_half();
        assert!(upward_crossings(t, x).len() > 10);
        assert_eq!(s.period, None, "{s:?}");
    }

    #[test]
    fn a_front_that_comes_and_goes_is_not_settled() {
        let series = record(1000.0, |t| (t.sin() > 0.0).then_some(27.0));
        let s = series.summary(L);
        assert!(!s.settled);
        assert_eq!((s.min, s.max), (27.0, 27.0));
        let none = record(1000.0, |_| None).summary(L);
        assert!(!none.settled && none.min.is_nan() && none.max.is_nan());
        assert_eq!(none.period, None);
        let empty = SegregationRecord::default().summary(L);
        assert!(!empty.settled && empty.min.is_nan());
    }
}
