//! Progress of long runs: a bar when stderr is a terminal, a plain line every few seconds
//! otherwise (logs, batch jobs), and nothing at all for runs that finish within a second.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Runs shorter than this show no progress.
const QUIET_FOR: Duration = Duration::from_secs(1);
/// Interval between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(10);

pub struct Progress {
    label: String,
    start: Instant,
    /// False for a progress that shows nothing ([`Progress::hidden`]).
    shown: bool,
    terminal: bool,
    bar: Option<ProgressBar>,
    last_line: Option<Instant>,
}

impl Progress {
    pub fn new(label: &str) -> Progress {
        Progress {
            label: label.to_string(),
            start: Instant::now(),
            shown: true,
            terminal: std::io::stderr().is_terminal(),
            bar: None,
            last_line: None,
        }
    }

    /// A progress that shows nothing, for runs whose caller reports progress itself.
    pub fn hidden() -> Progress {
        Progress {
            shown: false,
            ..Progress::new("")
        }
    }

    /// Reports that `fraction` (0 to 1) of the run is done; `detail` says where it is.
    pub fn update(&mut self, fraction: f64, detail: impl FnOnce() -> String) {
        let elapsed = self.start.elapsed();
        if !self.shown || elapsed < QUIET_FOR {
            return;
        }
        let permille = (fraction.clamp(0.0, 1.0) * 1000.0) as u64;
        if self.terminal {
            let bar = self.bar.get_or_insert_with(|| {
                let bar = ProgressBar::new(1000).with_elapsed(elapsed);
                let style = ProgressStyle::with_template(
                    "{prefix} {bar:30} {percent:>3}% [{elapsed_precise}, eta {eta}] {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar());
                bar.set_style(style);
                bar.set_prefix(self.label.clone());
                bar
            });
            bar.set_position(permille);
            bar.set_message(detail());
        } else if self.last_line.is_none_or(|t| t.elapsed() >= LINE_EVERY) {
            self.last_line = Some(Instant::now());
            eprintln!(
                "strata: {}: {:.1}% ({}), {:.1} s",
                self.label,
                permille as f64 / 10.0,
                detail(),
                elapsed.as_secs_f64()
            );
        }
    }

    /// Ends the display (the bar disappears; plain output needs no closing line).
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
