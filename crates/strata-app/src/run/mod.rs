//! `strata run`: one configuration, from validated settings to a finished output folder
//! or to a result in memory.
//!
//! - `driver.rs`: the one run driver, for either model, and its recorders' trait;
//! - `lattice.rs`, `continuum.rs`: each model's run, from its start to its outputs;
//! - `frames.rs`: the animation; `checkpoint.rs`: checkpoints, and resuming from one.

mod checkpoint;
pub(crate) mod continuum;
mod driver;
pub mod exports;
mod frames;
mod lattice;
pub mod live;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use strata_core::analysis::{Findings, KinkSeries, StepFronts, Verdict};
use strata_core::continuum::Continuum;
use strata_core::lattice::Lattice;
use strata_core::model::ContinuumFronts;
use strata_files::checkpoint::{self as saved, Header, CHECKPOINT};
use strata_files::config::{ModelConfig, OutputOptions, RunConfig};
use strata_files::summary::{self, ModelRecord, Size, Summary};

use self::checkpoint::{Session, Start};
use crate::interrupt::Cancel;
use crate::output::OutputDir;
use crate::plots::{Points, Series};
use crate::progress::Progress;
use crate::render::{PictureOptions, Reduction};
use live::Live;

/// A validated request to run one configuration.
#[derive(Debug)]
pub struct Settings {
    pub config: RunConfig,
    /// The file it came from, as given.
    pub config_file: PathBuf,
    pub out: PathBuf,
    pub force: bool,
}

impl Settings {
    /// Reads and validates the file with its overrides; the output folder defaults to
    /// `runs/<stem>`.
    pub fn new(
        config_file: &Path,
        out: Option<PathBuf>,
        force: bool,
        overrides: &[String],
    ) -> Result<Settings> {
        let config = RunConfig::load(config_file, overrides)?;
        Ok(Settings {
            config,
            config_file: config_file.to_path_buf(),
            out: crate::output::folder_for(config_file, out)?,
            force,
        })
    }
}

/// Bytes a run may use: what the system reports as available, less a margin.
pub fn memory_budget() -> u64 {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
                .map(|kb| kb * 1024)
        });
    // Where the system does not say, assume a modest machine.
    available.map_or(4 << 30, |bytes| bytes / 10 * 8)
}

/// A run's model at its end with the record of its fronts: the pile or the deposit, the
/// profile and the series, as values.
pub enum Ended {
    Lattice {
        lattice: Box<Lattice>,
        fronts: StepFronts,
    },
    Continuum {
        continuum: Box<Continuum>,
        fronts: ContinuumFronts,
    },
}

/// What a run hands back: its summary (what `summary.json` holds, or would hold: a run
/// kept in memory lists no files, picture or frames) and its model at the end, with a line
/// for the terminal.
pub struct Outcome {
    pub summary: Summary,
    pub ended: Ended,
    pub headline: String,
    /// It was cancelled before its stop; its folder, if it wrote one, holds what it
    /// reached and a checkpoint to resume from.
    pub interrupted: bool,
}

/// A run that wrote its folder.
pub struct Finished {
    pub folder: PathBuf,
    pub outcome: Outcome,
}

/// How a run is watched while it goes: its progress display, the memory it may use, the
/// token that stops it, and the command that started it (for `summary.json`).
pub struct Watch<'a> {
    pub progress: Progress,
    pub memory: u64,
    pub cancel: &'a Cancel,
    pub command: &'a [String],
    /// Who watches it live, if anyone (`strata serve`).
    pub live: Option<&'a dyn Live>,
}

/// Runs one configuration and writes its output folder, showing its progress under
/// `label`.
pub fn run(
    settings: &Settings,
    label: &str,
    command: &[String],
    cancel: &Cancel,
) -> Result<Finished> {
    warn(settings);
    let watch = Watch {
        progress: Progress::new(label),
        memory: memory_budget(),
        cancel,
        command,
        live: None,
    };
    run_with(settings, watch, None)
}

fn warn(settings: &Settings) {
    for warning in settings.config.warnings() {
        eprintln!(
            "strata: warning: {}: {warning}",
            settings.config_file.display()
        );
    }
}

/// Runs several configurations side by side, as many at once as there are cores, each
/// into its own folder with its share of the memory, `label` naming it in the progress
/// (drawn one bar under the other on a terminal). Every output folder is checked before
/// any run starts. After a cancellation, the runs under way stop into resumable folders
/// and those not yet started do not start.
pub fn run_several(
    runs: &[(Settings, String)],
    command: &[String],
    cancel: &Cancel,
) -> Result<Vec<Result<Finished>>> {
    use rayon::prelude::*;
    for (settings, _) in runs {
        crate::output::check_writable(&settings.out, settings.force)?;
    }
    for (settings, _) in runs {
        warn(settings);
    }
    let at_once = rayon::current_num_threads().min(runs.len()).max(1);
    let memory = memory_budget() / at_once as u64;
    let group = indicatif::MultiProgress::new();
    Ok(runs
        .par_iter()
        .map(|(settings, label)| {
            if cancel.is_cancelled() {
                bail!("not started: interrupted before its turn");
            }
            let watch = Watch {
                progress: Progress::in_group(label, &group),
                memory,
                cancel,
                command,
                live: None,
            };
            run_with(settings, watch, None)
        })
        .collect())
}

/// `strata resume DIR`: goes on from the checkpoint in `dir` to the stop, `overrides` (of
/// `stop` keys only) raising it if need be, and writes the run's folder again.
pub fn resume(
    dir: &Path,
    overrides: &[String],
    command: &[String],
    cancel: &Cancel,
) -> Result<Finished> {
    let label = dir
        .file_name()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let watch = Watch {
        progress: Progress::new(&label),
        memory: memory_budget(),
        cancel,
        command,
        live: None,
    };
    resume_with(dir, overrides, watch)
}

/// As [`resume`], watched by `watch`, with the stop of the checkpoint: the interrupted
/// points of a sweep.
pub fn resume_quietly(dir: &Path, watch: Watch) -> Result<Finished> {
    resume_with(dir, &[], watch)
}

fn resume_with(dir: &Path, overrides: &[String], watch: Watch) -> Result<Finished> {
    if let Some(key) = overrides
        .iter()
        .find(|o| !o.trim_start().starts_with("stop."))
    {
        bail!(
            "--set {key}: `strata resume` changes only the stop (`--set stop.KEY=VALUE`); \
             anything else is another run: `strata run` it"
        );
    }
    let path = dir.join(CHECKPOINT);
    if !path.is_file() {
        bail!(
            "{}: no checkpoint to resume from (runs write one when they are interrupted or \
             finish, and every `output.checkpoint_every`)",
            path.display()
        );
    }
    let checkpoint = saved::read(&path)?;
    let version = env!("CARGO_PKG_VERSION");
    if checkpoint.header.version != version {
        bail!(
            "{}: written by strata {}; this is strata {version}, which resumes only its own \
             checkpoints (rerun the configuration instead)",
            path.display(),
            checkpoint.header.version
        );
    }
    let source = format!("{} (its configuration)", path.display());
    let config = RunConfig::parse(&source, &checkpoint.header.config, overrides)?;
    // The folder's config.toml, where there is one, must be the run's but for its stop.
    let written = dir.join("config.toml");
    if let Ok(text) = std::fs::read_to_string(&written) {
        let theirs =
            RunConfig::parse(&written.display().to_string(), &text, &[]).map(|c| c.resolved());
        let same = theirs.is_ok_and(|mut theirs| {
            let mut ours = config.resolved();
            (theirs.stop, ours.stop) = (Default::default(), Default::default());
            theirs == ours
        });
        if !same {
            bail!(
                "{}: belongs to another configuration than {} (beyond its stop); nothing \
                 was changed",
                path.display(),
                written.display()
            );
        }
    }
    let settings = Settings {
        config,
        config_file: PathBuf::from(&checkpoint.header.config_file),
        out: dir.to_path_buf(),
        force: true,
    };
    run_with(&settings, watch, Some(checkpoint))
}

/// As [`run`], watched by `watch` (silent on the terminal where its progress is hidden):
/// the runs of a sweep, which shows its own progress over the points and its warnings
/// once, and shares the memory among the points running together; the Python module's
/// runs with a folder.
pub fn run_watched(settings: &Settings, watch: Watch) -> Result<Finished> {
    run_with(settings, watch, None)
}

/// Runs `config` and keeps the result in memory: nothing is written, nothing drawn. The
/// summary is the one its folder would hold, with no files, picture or frames.
pub fn run_in_memory(config: &RunConfig, config_file: &str, watch: Watch) -> Result<Outcome> {
    refuse_beyond_memory(config, config_file, watch.memory)?;
    let start = Instant::now();
    let model = run_model(
        config,
        None,
        (watch.progress, watch.cancel, watch.live),
        None,
    )?;
    Ok(finished(model, config, config_file, watch.command, start))
}

/// Refuses a run of `config` (read from `config_file`) that needs more than `memory` bytes.
fn refuse_beyond_memory(config: &RunConfig, config_file: &str, memory: u64) -> Result<()> {
    match config.memory_need().refusal(memory) {
        Some(refusal) => bail!("{config_file}: {refusal}"),
        None => Ok(()),
    }
}

/// Runs the model of `config` from `resumed` (afresh without), into `session`'s folder
/// where there is one, else in memory.
fn run_model(
    config: &RunConfig,
    session: Option<&Session>,
    (progress, cancel, live): (Progress, &Cancel, Option<&dyn Live>),
    resumed: Option<saved::Checkpoint>,
) -> Result<ModelRun> {
    let live = live.map(|live| (live, config.output()));
    match config.model() {
        ModelConfig::Lattice { params, stop } => {
            let start = Start::of(resumed, params)?;
            lattice::run(session, params, stop, progress, start, cancel, live)
        }
        ModelConfig::Continuum { params, stop } => {
            let start = Start::of(resumed, params)?;
            continuum::run(session, params, stop, progress, start, cancel, live)
        }
    }
}

fn run_with(
    settings: &Settings,
    watch: Watch,
    resumed: Option<saved::Checkpoint>,
) -> Result<Finished> {
    let config = &settings.config;
    let config_file = settings.config_file.display().to_string();
    refuse_beyond_memory(config, &config_file, watch.memory)?;
    let dir = match resumed {
        Some(_) => OutputDir::resume(&settings.out, watch.cancel)?,
        None => OutputDir::prepare(&settings.out, settings.force, watch.cancel)?,
    };
    let start = Instant::now();
    let session = Session {
        dir: &dir,
        output: config.output(),
        header: Header {
            version: env!("CARGO_PKG_VERSION").to_string(),
            model: String::new(),
            config: config.to_toml_string(),
            config_file: config_file.clone(),
            position: String::new(),
        },
    };
    let watched = (watch.progress, watch.cancel, watch.live);
    let model = run_model(config, Some(&session), watched, resumed)?;
    let outcome = finished(model, config, &config_file, watch.command, start);
    write_config(&dir, config)?;
    write_summary(&dir, &outcome.summary)?;
    Ok(Finished {
        folder: dir.commit()?,
        outcome,
    })
}

/// What a model's run hands back: its part of `summary.json`, what the analysis found,
/// the files it wrote, a line for the terminal, and its model at the end.
struct ModelRun {
    record: ModelRecord,
    findings: Findings,
    picture: Option<Size>,
    frames: Option<summary::Frames>,
    files: Vec<String>,
    headline: String,
    /// Seconds of the simulation alone.
    simulation_time: f64,
    interrupted: bool,
    ended: Ended,
}

/// The summary of a model's run of `config`, begun at `start`.
fn finished(
    model: ModelRun,
    config: &RunConfig,
    config_file: &str,
    command: &[String],
    start: Instant,
) -> Outcome {
    let findings = &model.findings;
    let kink = findings.kink.as_ref();
    let summary = Summary {
        run: model.record,
        verdict: findings.pile.verdict,
        wavelength: findings.pile.layering.wavelength,
        layer_pairs: findings.pile.layering.layer_pairs,
        kink_speed: kink.map_or(f64::NAN, |k| k.kink_speed),
        kink_speed_spread: kink.map_or(f64::NAN, |k| k.kink_speed_spread),
        phi1_by_tenth: findings.pile.profile.phi1_by_tenth,
        layered_band: findings.pile.profile.layered_band,
        analysis: model.findings,
        picture: model.picture,
        frames: model.frames,
        files: model.files,
        config: config.resolved(),
        config_file: config_file.to_string(),
        warnings: config.warnings().to_vec(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: command.to_vec(),
        commit: env!("STRATA_COMMIT").to_string(),
        source_modified: env!("STRATA_MODIFIED").parse().ok(),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        simulation_time: model.simulation_time,
        wall_time: start.elapsed().as_secs_f64(),
    };
    Outcome {
        headline: model.headline,
        interrupted: model.interrupted,
        summary,
        ended: model.ended,
    }
}

/// The resolved configuration, which reruns the run exactly.
fn write_config(dir: &OutputDir, config: &RunConfig) -> Result<()> {
    let path = dir.file("config.toml");
    let text = format!(
        "# Resolved configuration written by strata {}; `strata run` reruns it.\n{}",
        env!("CARGO_PKG_VERSION"),
        config.to_toml_string()
    );
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}

fn write_summary(dir: &OutputDir, summary: &Summary) -> Result<()> {
    let path = dir.file(summary::SUMMARY);
    let text = summary.to_json_string()?;
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Options of the pictures of a run at most `pixels` long, their cells reduced by
/// `reduction`.
pub(crate) fn picture_options(
    output: &OutputOptions,
    pixels: u32,
    reduction: Reduction,
) -> PictureOptions {
    PictureOptions {
        stretch: output.stretch,
        max_pixels: pixels,
        min_pixels: pixels.min(800),
        reduction,
        window: None,
    }
}

/// What `phi1.svg` draws: column `i` at `x_of(i)`, and with `fractions` (of three or
/// more species) the fraction of each species, not only of the smallest.
struct ProfilePlot<'a> {
    x_of: &'a dyn Fn(usize) -> f64,
    fractions: Option<&'a [Vec<f64>]>,
}

/// The plots every run draws of its analysis, given the units of `x` and of time:
/// `phi1.svg` (the segregation profile against `x`, as `profile` says) and `kink.svg` (the
/// front against time); their names are added to `files`.
fn plot_findings(
    dir: &OutputDir,
    files: &mut Vec<String>,
    findings: &Findings,
    front: &dyn KinkSeries,
    plot: ProfilePlot,
    (x_unit, time_unit): (&str, &str),
) -> Result<()> {
    let profile = |fraction: &[f64]| -> Points {
        fraction
            .iter()
            .enumerate()
            .map(|(i, &p)| ((plot.x_of)(i), p))
            .collect()
    };
    match plot.fractions {
        Some(fractions) if fractions.len() > 2 => {
            let k = fractions.len();
            let series: Vec<Series> = fractions
                .iter()
                .enumerate()
                .map(|(a, f)| {
                    let name = match a + 1 {
                        1 => "species 1 (smallest)".to_string(),
                        n if n == k => format!("species {n} (largest)"),
                        n => format!("species {n}"),
                    };
                    Series::line(&name, profile(f))
                })
                .collect();
            crate::plots::chart(
                &dir.file("phi1.svg"),
                "Fraction of each species in the pile along the slope",
                (x_unit, "fraction"),
                &series,
            )?;
        }
        _ => crate::plots::line_plot(
            &dir.file("phi1.svg"),
            "Fraction of small grains in the pile along the slope",
            x_unit,
            "phi1",
            &profile(&findings.pile.segregation.phi1),
        )?,
    }
    let series = plotted(front, PLOTTED_BUCKETS);
    crate::plots::line_plot(
        &dir.file("kink.svg"),
        "Downstream end of the rolling stream (the kink)",
        time_unit,
        x_unit,
        &series,
    )?;
    files.extend(["phi1.svg".to_string(), "kink.svg".to_string()]);
    Ok(())
}

/// Buckets of samples a plot of the front draws at most: a picture is some thousand
/// pixels wide, a lattice's record holds a sample per step.
const PLOTTED_BUCKETS: usize = 2000;

/// The samples of `front` to draw: all of them up to `2 buckets`, else the lowest and the
/// highest of each of `buckets` runs of consecutive samples, in their order (the saw-tooth
/// of the climbs keeps its teeth).
fn plotted(front: &dyn KinkSeries, buckets: usize) -> Vec<(f64, f64)> {
    let n = front.samples();
    if n <= 2 * buckets {
        return (0..n).map(|k| front.sample(k)).collect();
    }
    let mut points = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let (from, to) = (b * n / buckets, (b + 1) * n / buckets);
        let (mut low, mut high) = (front.sample(from), front.sample(from));
        for k in from + 1..to {
            let p = front.sample(k);
            if p.1 < low.1 {
                low = p;
            }
            if p.1 > high.1 {
                high = p;
            }
        }
        let (first, second) = if low.0 <= high.0 {
            (low, high)
        } else {
            (high, low)
        };
        points.push(first);
        if second != first {
            points.push(second);
        }
    }
    points
}

/// The verdict and the wavelength, for the terminal.
fn describe(findings: &Findings) -> String {
    let analysis = &findings.pile;
    match analysis.verdict {
        Verdict::Stratified => format!(
            "stratified (wavelength {:.3})",
            analysis.layering.wavelength
        ),
        Verdict::Banded => match analysis.profile.layered_band {
            Some(band) => format!(
                "banded: layered from {:.1} to {:.1} of L (wavelength {:.3})",
                band.from, band.to, analysis.layering.wavelength
            ),
            None => "banded".to_string(),
        },
        Verdict::Segregated => format!("segregated (index {:.2})", analysis.segregation.index),
        Verdict::Mixed => "mixed".to_string(),
    }
}

/// Creates `path` and lets `write` fill it through a buffer.
fn write_file(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let mut out = BufWriter::new(
        File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    write(&mut out)
        .and_then(|()| out.flush())
        .with_context(|| format!("cannot write {}", path.display()))
}
