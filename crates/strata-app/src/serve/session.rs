//! One run of the page: the run itself on a thread of its own, watched live ([`Live`]),
//! paused, stepped, slowed or stopped by the page's commands, and what the page is sent of
//! it: the latest frame (a PNG, replaced, never queued), the kink's front since the last
//! event, and the summary at the end.

use std::io::{self, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use strata_files::config::RunConfig;

use crate::interrupt::Cancel;
use crate::progress::Progress;
use crate::render::{self, Image};
use crate::run::live::{Live, View};
use crate::run::{memory_budget, run_in_memory, Watch};

/// Shortest time between two frames drawn for the page: 25 a second at most.
const FRAME_EVERY: Duration = Duration::from_millis(40);
/// A frame waits at least this many times the drawing of the one before, so that drawing
/// takes at most a tenth of the run (a deposit of many cells takes tens of milliseconds).
const DRAWING_SHARE: u32 = 9;
/// How often an idle event stream says it is alive (and learns the page has gone).
const HEARTBEAT: Duration = Duration::from_secs(1);

/// What the page has asked of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    Pause,
    Resume,
    /// One step, then paused.
    Step,
    /// Steps a second at most; `None` as fast as it goes.
    Speed(Option<f64>),
}

/// Where the run stands, as the page shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Running,
    Paused,
    Ended,
    Stopped,
}

impl State {
    pub fn word(self) -> &'static str {
        match self {
            State::Running => "running",
            State::Paused => "paused",
            State::Ended => "ended",
            State::Stopped => "stopped",
        }
    }
}

/// The commands in force.
struct Control {
    paused: bool,
    /// Steps asked for while paused.
    steps: u32,
    speed: Option<f64>,
    /// When the run was last let go at its speed, and its position then.
    paced_from: (Instant, f64),
}

/// What the page is sent.
#[derive(Default)]
struct Shown {
    /// Counts every change, so that a stream knows what it has sent.
    seq: u64,
    /// The latest frame, as a PNG, and where the run was then.
    frame: Option<Arc<Vec<u8>>>,
    at: String,
    frames: u64,
    /// The kink's front `(position, front)` since the start, and the summary at the end.
    fronts: Vec<(f64, f64)>,
    summary: Option<String>,
    error: Option<String>,
    state: Option<State>,
}

/// One run of the page.
pub struct Session {
    pub config: RunConfig,
    /// The run file it came from, as the page names it (`config_file` of a save).
    pub file: String,
    pub cancel: Cancel,
    control: Mutex<Control>,
    control_changed: Condvar,
    shown: Mutex<Shown>,
    shown_changed: Condvar,
    /// When the next frame may be drawn.
    next_frame: Mutex<Instant>,
    /// Event streams open on it, and when the last one closed.
    watchers: AtomicUsize,
    left: Mutex<Option<Instant>>,
}

/// A lock, whatever a panicking holder left (the state is plain data).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Session {
    /// Starts `config` (read from `file`) on a thread of its own, at `speed` (its position
    /// a second at most; `None` as fast as it goes).
    pub fn start(config: RunConfig, file: String, speed: Option<f64>) -> Arc<Session> {
        let session = Arc::new(Session {
            config,
            file,
            cancel: Cancel::new(),
            control: Mutex::new(Control {
                paused: false,
                steps: 0,
                speed,
                paced_from: (Instant::now(), f64::NAN),
            }),
            control_changed: Condvar::new(),
            shown: Mutex::new(Shown {
                state: Some(State::Running),
                ..Shown::default()
            }),
            shown_changed: Condvar::new(),
            next_frame: Mutex::new(Instant::now()),
            watchers: AtomicUsize::new(0),
            left: Mutex::new(Some(Instant::now())),
        });
        let run = Arc::clone(&session);
        std::thread::spawn(move || run.run());
        session
    }

    fn run(&self) {
        let watch = Watch {
            progress: Progress::hidden(),
            memory: memory_budget(),
            cancel: &self.cancel,
            command: &[],
            live: Some(self),
        };
        let result = run_in_memory(&self.config, "the page's run", watch);
        let mut shown = lock(&self.shown);
        match result {
            Ok(outcome) => {
                shown.summary = outcome.summary.to_json_string().ok();
                shown.state = Some(if outcome.interrupted {
                    State::Stopped
                } else {
                    State::Ended
                });
            }
            Err(e) => {
                shown.error = Some(format!("{e:#}"));
                shown.state = Some(State::Stopped);
            }
        }
        shown.seq += 1;
        self.shown_changed.notify_all();
    }

    /// Carries out `command`.
    pub fn command(&self, command: Command) {
        let mut control = lock(&self.control);
        match command {
            Command::Pause => control.paused = true,
            Command::Resume => control.paused = false,
            Command::Step => {
                control.paused = true;
                control.steps += 1;
            }
            Command::Speed(speed) => control.speed = speed,
        }
        control.paced_from = (Instant::now(), f64::NAN);
        self.control_changed.notify_all();
        let paused = control.paused;
        drop(control);
        let mut shown = lock(&self.shown);
        if let Some(state @ (State::Running | State::Paused)) = shown.state {
            let now = if paused {
                State::Paused
            } else {
                State::Running
            };
            if now != state {
                shown.state = Some(now);
                shown.seq += 1;
                self.shown_changed.notify_all();
            }
        }
    }

    /// Stops the run after its step.
    pub fn stop(&self) {
        self.cancel.cancel();
        self.control_changed.notify_all();
    }

    /// Whether the run has ended or stopped.
    pub fn is_over(&self) -> bool {
        matches!(lock(&self.shown).state, Some(State::Ended | State::Stopped))
    }

    /// Whether no page has watched it for `grace`.
    pub fn abandoned(&self, grace: Duration) -> bool {
        self.watchers.load(Ordering::SeqCst) == 0
            && lock(&self.left).is_some_and(|left| left.elapsed() >= grace)
    }

    /// The latest frame, as a PNG.
    pub fn frame(&self) -> Option<Arc<Vec<u8>>> {
        lock(&self.shown).frame.clone()
    }

    /// Where the run stands, as a word.
    pub fn state(&self) -> State {
        lock(&self.shown).state.unwrap_or(State::Running)
    }

    /// The stream of events of the run, from its start.
    pub fn events(self: &Arc<Self>) -> Events {
        self.watchers.fetch_add(1, Ordering::SeqCst);
        Events {
            session: Arc::clone(self),
            seq: u64::MAX,
            fronts: 0,
            done: false,
        }
    }

    /// Holds the run while it is paused (letting through the steps asked for), or slows it
    /// to its speed; returns when it may go on. `paused` is called when a pause holds it,
    /// so that the page sees the step it is held at.
    fn hold(&self, position: f64, paused: &mut dyn FnMut()) {
        let mut control = lock(&self.control);
        let mut seen = false;
        loop {
            if self.cancel.is_cancelled() {
                return;
            }
            if control.paused {
                if control.steps > 0 {
                    control.steps -= 1;
                    return;
                }
                if !seen {
                    seen = true;
                    drop(control);
                    paused();
                    control = lock(&self.control);
                    continue;
                }
                control = self
                    .control_changed
                    .wait_timeout(control, HEARTBEAT)
                    .map_or_else(|e| e.into_inner().0, |(c, _)| c);
                continue;
            }
            let Some(speed) = control.speed else {
                return;
            };
            let (since, from) = control.paced_from;
            if from.is_nan() {
                control.paced_from = (Instant::now(), position);
                return;
            }
            let due = since + Duration::from_secs_f64(((position - from) / speed).max(0.0));
            let now = Instant::now();
            if due <= now {
                return;
            }
            control = self
                .control_changed
                .wait_timeout(control, due - now)
                .map_or_else(|e| e.into_inner().0, |(c, _)| c);
        }
    }

    /// Sends the page `frame`, taken at `at` (`position`, the kink's front at `front`),
    /// drawn since `begun`; the next may come after nine times the drawing.
    fn publish(&self, at: &str, position: f64, front: f64, frame: &Image, begun: Instant) {
        let mut png = Vec::new();
        if render::encode_png(&mut png, frame).is_ok() {
            let mut shown = lock(&self.shown);
            shown.frame = Some(Arc::new(png));
            shown.at = at.to_string();
            shown.frames += 1;
            shown.fronts.push((position, front));
            shown.seq += 1;
            self.shown_changed.notify_all();
        }
        let drawing = begun.elapsed();
        *lock(&self.next_frame) = Instant::now() + FRAME_EVERY.max(drawing * DRAWING_SHARE);
    }
}

impl Live for Session {
    fn due(&self) -> bool {
        let control = lock(&self.control);
        control.paused || control.speed.is_some() || Instant::now() >= *lock(&self.next_frame)
    }

    fn show(&self, view: View<'_>) {
        let View {
            at,
            position,
            front,
            last,
            frame,
        } = view;
        let mut drawn = false;
        let mut publish = || {
            if !drawn {
                drawn = true;
                let begun = Instant::now();
                self.publish(&at, position, front, &frame(), begun);
            }
        };
        let paused = lock(&self.control).paused;
        if paused || last || Instant::now() >= *lock(&self.next_frame) {
            publish();
        }
        self.hold(position, &mut publish);
    }
}

/// A run's events as the page reads them (server-sent events): `frame` (the frame's number
/// and where the run was; the PNG is fetched apart, so a slow page skips frames), `front`
/// (the kink's front since the last one, `position front` pairs), `state` and, at the end,
/// `end` with the summary (or `failed` with the error).
pub struct Events {
    session: Arc<Session>,
    seq: u64,
    fronts: usize,
    done: bool,
}

impl Events {
    /// The events since the last ones sent, waiting up to a heartbeat for some.
    fn next(&mut self) -> Vec<u8> {
        let session = &self.session;
        let mut shown = lock(&session.shown);
        if shown.seq == self.seq {
            shown = session
                .shown_changed
                .wait_timeout(shown, HEARTBEAT)
                .map_or_else(|e| e.into_inner().0, |(s, _)| s);
            if shown.seq == self.seq {
                return b": alive\n\n".to_vec();
            }
        }
        self.seq = shown.seq;
        let mut out = String::new();
        let state = shown.state.unwrap_or(State::Running);
        out.push_str(&format!("event: state\ndata: {}\n\n", state.word()));
        if shown.frame.is_some() {
            out.push_str(&format!(
                "event: frame\ndata: {{\"n\": {}, \"at\": \"{}\"}}\n\n",
                shown.frames, shown.at
            ));
        }
        if shown.fronts.len() > self.fronts {
            let points: Vec<String> = shown.fronts[self.fronts..]
                .iter()
                .map(|(p, f)| format!("{p} {f}"))
                .collect();
            out.push_str(&format!("event: front\ndata: {}\n\n", points.join(";")));
            self.fronts = shown.fronts.len();
        }
        if let Some(error) = &shown.error {
            let one_line = error.replace('\n', " ");
            out.push_str(&format!("event: failed\ndata: {one_line}\n\n"));
            self.done = true;
        } else if let Some(summary) = &shown.summary {
            let one_line: String = summary.lines().map(str::trim).collect();
            out.push_str(&format!("event: end\ndata: {one_line}\n\n"));
            self.done = true;
        }
        out.into_bytes()
    }
}

impl Events {
    /// Writes the events to `out` as they come, each flushed, until the run is over or
    /// the page has gone (a write fails).
    pub fn send_to(&mut self, out: &mut impl Write) -> io::Result<()> {
        while !self.done {
            let events = self.next();
            out.write_all(&events)?;
            out.flush()?;
        }
        Ok(())
    }
}

impl Drop for Events {
    fn drop(&mut self) {
        if self.session.watchers.fetch_sub(1, Ordering::SeqCst) == 1 {
            *lock(&self.session.left) = Some(Instant::now());
        }
    }
}
