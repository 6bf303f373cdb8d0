//! Progress over the points of a sweep, with an estimate of the time left: a bar when stderr
//! is a terminal, a plain line every few seconds otherwise (logs, batch jobs).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Interval between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(10);

pub struct PointProgress {
    label: String,
    total: usize,
    done: usize,
    failed: usize,
    start: Instant,
    bar: Option<ProgressBar>,
    last_line: Instant,
}

impl PointProgress {
    /// Progress over `total` points to run.
    pub fn new(label: &str, total: usize) -> PointProgress {
        let bar = (std::io::stderr().is_terminal() && total > 0).then(|| {
            let bar = ProgressBar::new(total as u64);
            let style = ProgressStyle::with_template(
                "{prefix} {bar:30} {pos}/{len} points [{elapsed_precise}, eta {eta}] {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(label.to_string());
            // The clock and the estimate move on while long points run.
            bar.enable_steady_tick(Duration::from_secs(1));
            bar
        });
        PointProgress {
            label: label.to_string(),
            total,
            done: 0,
            failed: 0,
            start: Instant::now(),
            bar,
            last_line: Instant::now(),
        }
    }

    /// One more point finished (`failed`: with an error).
    pub fn point_done(&mut self, failed: bool) {
        self.done += 1;
        self.failed += usize::from(failed);
        let failures = if self.failed > 0 {
            format!("{} failed", self.failed)
        } else {
            String::new()
        };
        if let Some(bar) = &self.bar {
            bar.set_message(failures);
            bar.inc(1);
        } else if self.last_line.elapsed() >= LINE_EVERY || self.done == self.total {
            self.last_line = Instant::now();
            let elapsed = self.start.elapsed().as_secs_f64();
            let left = elapsed / self.done as f64 * (self.total - self.done) as f64;
            let failures = if failures.is_empty() {
                failures
            } else {
                format!(", {failures}")
            };
            eprintln!(
                "strata: {}: {}/{} points{failures}, {elapsed:.0} s, about {left:.0} s left",
                self.label, self.done, self.total
            );
        }
    }

    /// Ends the display (the bar disappears).
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
