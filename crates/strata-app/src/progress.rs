//! Progress of long runs: a bar when stderr is a terminal, a plain line every few seconds
//! otherwise (logs, batch jobs), and nothing at all for runs that finish within a second.
//! Both show the fraction done, the rate and the time left, all from the fraction of the
//! run's work that the model estimates from its stop (not from its step count: the grains a
//! lattice pile needs to grow grow faster than its height).

use std::collections::VecDeque;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Runs shorter than this show no progress.
const QUIET_FOR: Duration = Duration::from_secs(1);
/// Interval between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(3);

pub struct Progress {
    label: String,
    start: Instant,
    /// False for a progress that shows nothing ([`Progress::hidden`]).
    shown: bool,
    terminal: bool,
    /// The bars of runs shown together, where this is one of them.
    group: Option<MultiProgress>,
    bar: Option<ProgressBar>,
    last_line: Option<Instant>,
    /// Where the run was (seconds, fraction done, amount done) at the updates of the
    /// later half of the time so far, the first when this process took it up (the start,
    /// or where a resumed run was): the rate and the pace are those of that window (a
    /// lattice's steps slow down as its pile widens).
    recent: VecDeque<(f64, f64, f64)>,
    /// What the rate counts ("steps", "time units").
    unit: &'static str,
    /// Where every update goes instead of the terminal ([`Progress::reporting`]).
    sink: Option<Box<dyn FnMut(Report) + Send>>,
}

/// Where a run is, for its progress.
pub struct Position {
    /// Fraction of the run's work done, 0 to 1.
    pub fraction: f64,
    /// Steps (lattice) or simulated time (continuum) done, for the rate.
    pub done: f64,
}

/// Where a run is, as [`Progress::reporting`] tells it.
pub struct Report {
    pub fraction: f64,
    /// As [`Position::done`].
    pub done: f64,
    /// Seconds since the run (or its resumption) started.
    pub seconds: f64,
    /// Of `done`, a second, over the later half of the time so far.
    pub rate: f64,
    /// Seconds to the stop, where the pace says.
    pub left: Option<f64>,
    /// Where the run is in the model's terms (`step 4096, h1 = 37`).
    pub detail: String,
}

impl Progress {
    pub fn new(label: &str) -> Progress {
        Progress {
            label: label.to_string(),
            start: Instant::now(),
            shown: true,
            terminal: std::io::stderr().is_terminal(),
            group: None,
            bar: None,
            last_line: None,
            recent: VecDeque::from([(0.0, 0.0, 0.0)]),
            unit: "steps",
            sink: None,
        }
    }

    /// One of several runs shown together (`strata run A.toml B.toml`, the demo): on a
    /// terminal their bars are drawn one under the other.
    pub fn in_group(label: &str, group: &MultiProgress) -> Progress {
        Progress {
            group: Some(group.clone()),
            ..Progress::new(label)
        }
    }

    /// A progress that shows nothing, for runs whose caller reports progress itself.
    pub fn hidden() -> Progress {
        Progress {
            shown: false,
            ..Progress::new("")
        }
    }

    /// A progress that draws nothing and hands every update to `sink`, from the start, for
    /// callers that show progress themselves (the Python module).
    pub fn reporting(sink: impl FnMut(Report) + Send + 'static) -> Progress {
        Progress {
            sink: Some(Box::new(sink)),
            ..Progress::new("")
        }
    }

    /// Whether it shows anything (not [`Progress::hidden`]).
    pub fn is_shown(&self) -> bool {
        self.shown
    }

    /// Starts the clock at `at` (where a resumed run is), with `unit` what
    /// [`Position::done`] counts, for the rate.
    pub fn begin(&mut self, at: Position, unit: &'static str) {
        self.start = Instant::now();
        self.recent = VecDeque::from([(0.0, at.fraction, at.done)]);
        self.unit = unit;
    }

    /// Reports where the run is; `detail` says it in the model's terms.
    pub fn update(&mut self, at: Position, detail: impl FnOnce() -> String) {
        if !self.shown {
            return;
        }
        let elapsed = self.start.elapsed();
        let fraction = at.fraction.clamp(0.0, 1.0);
        let seconds = elapsed.as_secs_f64();
        let (rate, left) = self.pace(seconds, fraction, at.done);
        if let Some(sink) = &mut self.sink {
            sink(Report {
                fraction,
                done: at.done,
                seconds,
                rate,
                left,
                detail: detail(),
            });
            return;
        }
        if elapsed < QUIET_FOR {
            return;
        }
        let summary = format!(
            "{}, {} {}/s, {}",
            detail(),
            quantity(rate),
            self.unit,
            left.map_or("time to the stop unknown".into(), |s| format!(
                "{} to the stop",
                duration(s)
            ))
        );
        if self.terminal {
            let bar = self.bar.get_or_insert_with(|| {
                let bar = ProgressBar::new(1000).with_elapsed(elapsed);
                let bar = match &self.group {
                    Some(group) => group.add(bar),
                    None => bar,
                };
                let style = ProgressStyle::with_template(
                    "{prefix} {bar:30} {percent:>3}% [{elapsed_precise}] {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar());
                bar.set_style(style);
                bar.set_prefix(self.label.clone());
                bar
            });
            bar.set_position((fraction * 1000.0) as u64);
            bar.set_message(summary);
        } else if self.last_line.is_none_or(|t| t.elapsed() >= LINE_EVERY) {
            self.last_line = Some(Instant::now());
            eprintln!(
                "strata: {}: {:.1}% after {} ({summary})",
                self.label,
                fraction * 100.0,
                duration(seconds)
            );
        }
    }

    /// Records where the run is after `seconds`, and returns the rate of the work done
    /// (of [`Position::done`] a second) and the seconds left to the stop, both from the
    /// later half of the time so far.
    fn pace(&mut self, seconds: f64, fraction: f64, done: f64) -> (f64, Option<f64>) {
        while self.recent.len() > 1 && self.recent[1].0 < seconds / 2.0 {
            self.recent.pop_front();
        }
        let (since, first_fraction, first_done) = self.recent[0];
        // A sample every quarter of a second at most: a long run keeps a few thousand.
        if self
            .recent
            .back()
            .is_none_or(|last| seconds - last.0 >= 0.25)
        {
            self.recent.push_back((seconds, fraction, done));
        }
        let window = (seconds - since).max(1e-9);
        let pace = (fraction - first_fraction) / window;
        let left = (pace > 0.0).then(|| (1.0 - fraction) / pace);
        ((done - first_done) / window, left)
    }

    /// Ends the display when the run stops, at its stop (`reached`) or interrupted (the bar
    /// disappears), saying, if it showed anything, that the outputs are being written (those
    /// of a large pile take seconds).
    pub fn finish(&mut self, reached: bool) {
        let shown = self.bar.is_some() || self.last_line.is_some();
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
            if let Some(group) = &self.group {
                group.remove(&bar);
            }
        }
        if shown {
            let took = duration(self.start.elapsed().as_secs_f64());
            let line = if reached {
                format!(
                    "strata: {}: finished the run in {took}; writing its outputs",
                    self.label
                )
            } else {
                format!(
                    "strata: {}: interrupted after {took}; writing what it reached",
                    self.label
                )
            };
            // Above the bars of the runs still going, where there are some.
            match (&self.group, self.terminal) {
                (Some(group), true) => {
                    if group.println(&line).is_err() {
                        eprintln!("{line}");
                    }
                }
                _ => eprintln!("{line}"),
            }
        }
    }
}

/// A rate with three significant digits or so: `12300`, `45.6`, `0.789`.
fn quantity(x: f64) -> String {
    match x.abs() {
        a if a >= 100.0 => format!("{x:.0}"),
        a if a >= 10.0 => format!("{x:.1}"),
        _ => format!("{x:.3}"),
    }
}

/// Seconds as a person reads them: `42 s`, `3 min 20 s`, `2 h 5 min`.
fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, s % 3600 / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The time left is the work left at the pace of the later half of the run so far:
    /// exact for a steady pace, and following a pace that slows (a lattice's steps as its
    /// pile widens) where the mean since the start would promise the end too soon.
    #[test]
    fn time_left_follows_the_recent_pace() {
        let mut steady = Progress::hidden();
        let mut left = None;
        for k in 1..=40 {
            let t = 0.25 * f64::from(k);
            (_, left) = steady.pace(t, t / 20.0, 1000.0 * t);
        }
        assert!((left.unwrap() - 10.0).abs() < 1e-9, "{left:?}");

        // Half the work in the first 4 s, then a quarter as fast: the rest takes 16 s.
        let mut slowing = Progress::hidden();
        let (mut rate, mut left) = (0.0, None);
        for k in 1..=64 {
            let t = 0.25 * f64::from(k);
            let fraction = if t <= 4.0 {
                t / 8.0
            } else {
                0.5 + (t - 4.0) / 32.0
            };
            (rate, left) = slowing.pace(t, fraction, fraction * 1e6);
        }
        // At t = 16 (0.875 done), the pace since t = 8 is 1/32 a second: 4 s left.
        assert!((left.unwrap() - 4.0).abs() < 0.1, "{left:?}");
        assert!((rate - 1e6 / 32.0).abs() < 1e3, "{rate}");
    }

    #[test]
    fn durations_and_rates_read_as_people_say_them() {
        assert_eq!(duration(4.4), "4 s");
        assert_eq!(duration(200.0), "3 min 20 s");
        assert_eq!(duration(7500.0), "2 h 5 min");
        assert_eq!(quantity(123456.7), "123457");
        assert_eq!(quantity(45.61), "45.6");
        assert_eq!(quantity(0.7891), "0.789");
    }
}
