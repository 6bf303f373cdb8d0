//! `strata run`: one configuration, from validated settings to a finished output folder.

mod continuum;
mod lattice;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use strata_core::analysis::{Findings, FrontSeries, Verdict};
use strata_files::checkpoint::{self, Header, CHECKPOINT};
use strata_files::config::{Model, OutputOptions, ResolvedStop, RunConfig};
use strata_files::summary::{self, ModelRecord, Size, Summary};

use crate::output::OutputDir;
use crate::progress::Progress;
use crate::render::{self, GifWriter, Image, PictureOptions, Reduction};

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

/// What a finished run reports to the person who started it.
pub struct Finished {
    pub folder: PathBuf,
    pub files: Vec<String>,
    pub headline: String,
    /// A signal stopped it before its stop; its folder holds what it reached and a
    /// checkpoint to resume from.
    pub interrupted: bool,
}

/// Runs one configuration and writes its output folder.
pub fn run(settings: &Settings, label: &str, command: &[String]) -> Result<Finished> {
    for warning in settings.config.warnings() {
        eprintln!(
            "strata: warning: {}: {warning}",
            settings.config_file.display()
        );
    }
    run_with(
        settings,
        Progress::new(label),
        memory_budget(),
        command,
        None,
    )
}

/// Runs several configurations side by side, as many at once as there are cores, each
/// into its own folder with its share of the memory, `label` naming it in the progress
/// (drawn one bar under the other on a terminal). Every output folder is checked before
/// any run starts. After an interruption, the runs under way stop into resumable folders
/// and those not yet started do not start.
pub fn run_several(
    runs: &[(Settings, String)],
    command: &[String],
) -> Result<Vec<Result<Finished>>> {
    use rayon::prelude::*;
    for (settings, _) in runs {
        crate::output::check_writable(&settings.out, settings.force)?;
    }
    for (settings, _) in runs {
        for warning in settings.config.warnings() {
            eprintln!(
                "strata: warning: {}: {warning}",
                settings.config_file.display()
            );
        }
    }
    let at_once = rayon::current_num_threads().min(runs.len()).max(1);
    let memory = memory_budget() / at_once as u64;
    let group = indicatif::MultiProgress::new();
    Ok(runs
        .par_iter()
        .map(|(settings, label)| {
            if crate::interrupt::requested() {
                bail!("not started: interrupted before its turn");
            }
            let progress = Progress::in_group(label, &group);
            run_with(settings, progress, memory, command, None)
        })
        .collect())
}

/// `strata resume DIR`: goes on from the checkpoint in `dir` to the stop, `overrides` (of
/// `stop` keys only) raising it if need be, and writes the run's folder again.
pub fn resume(dir: &Path, overrides: &[String], command: &[String]) -> Result<Finished> {
    let label = dir
        .file_name()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    resume_with(
        dir,
        overrides,
        command,
        Progress::new(&label),
        memory_budget(),
    )
}

/// As [`resume`], silent and within `memory` bytes, with the stop of the checkpoint: the
/// interrupted points of a sweep.
pub fn resume_quietly(dir: &Path, memory: u64, command: &[String]) -> Result<Finished> {
    resume_with(dir, &[], command, Progress::hidden(), memory)
}

fn resume_with(
    dir: &Path,
    overrides: &[String],
    command: &[String],
    progress: Progress,
    memory: u64,
) -> Result<Finished> {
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
    let saved = checkpoint::read(&path)?;
    let version = env!("CARGO_PKG_VERSION");
    if saved.header.version != version {
        bail!(
            "{}: written by strata {}; this is strata {version}, which resumes only its own \
             checkpoints (rerun the configuration instead)",
            path.display(),
            saved.header.version
        );
    }
    let source = format!("{} (its configuration)", path.display());
    let config = RunConfig::parse(&source, &saved.header.config, overrides)?;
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
        config_file: PathBuf::from(&saved.header.config_file),
        out: dir.to_path_buf(),
        force: true,
    };
    run_with(&settings, progress, memory, command, Some(saved))
}

/// As [`run`], silent on the terminal: no warnings, no progress, and within `memory`
/// bytes. For the runs of a sweep, which shows its own progress over the points and its
/// warnings once, and shares the memory among the points running together.
pub fn run_quietly(settings: &Settings, memory: u64, command: &[String]) -> Result<Finished> {
    run_with(settings, Progress::hidden(), memory, command, None)
}

/// As [`run_quietly`], telling `progress` where the run is (a [`Progress::reporting`]:
/// the Python module's progress display and callback).
pub fn run_reporting(
    settings: &Settings,
    progress: Progress,
    memory: u64,
    command: &[String],
) -> Result<Finished> {
    run_with(settings, progress, memory, command, None)
}

fn run_with(
    settings: &Settings,
    progress: Progress,
    memory: u64,
    command: &[String],
    resumed: Option<checkpoint::Checkpoint>,
) -> Result<Finished> {
    let config = &settings.config;
    if let Some(refusal) = config.memory_need().refusal(memory) {
        bail!("{}: {refusal}", settings.config_file.display());
    }
    let dir = match resumed {
        Some(_) => OutputDir::resume(&settings.out)?,
        None => OutputDir::prepare(&settings.out, settings.force)?,
    };
    let start = Instant::now();
    let output = config.output();
    let run = Session {
        dir: &dir,
        output,
        header: Header {
            version: env!("CARGO_PKG_VERSION").to_string(),
            model: String::new(),
            config: config.to_toml_string(),
            config_file: settings.config_file.display().to_string(),
            position: String::new(),
        },
    };
    let model = match config.model() {
        Model::Lattice { params, stop } => {
            let start = Start::of(resumed, params, "lattice")?;
            lattice::run(&run, params, stop, progress, start)?
        }
        Model::Continuum { params, stop } => {
            let start = Start::of(resumed, params, "continuum")?;
            continuum::run(&run, params, stop, progress, start)?
        }
    };
    let summary = Summary {
        run: model.record,
        verdict: model.findings.pile.verdict,
        wavelength: model.findings.pile.layering.wavelength,
        layer_pairs: model.findings.pile.layering.layer_pairs,
        kink_speed: model
            .findings
            .kink
            .as_ref()
            .map_or(f64::NAN, |k| k.kink_speed),
        kink_speed_spread: model
            .findings
            .kink
            .as_ref()
            .map_or(f64::NAN, |k| k.kink_speed_spread),
        phi1_by_tenth: model.findings.pile.profile.phi1_by_tenth,
        layered_band: model.findings.pile.profile.layered_band,
        analysis: model.findings,
        picture: model.picture,
        frames: model.frames,
        files: model.files.clone(),
        config: config.resolved(),
        config_file: settings.config_file.display().to_string(),
        warnings: config.warnings().to_vec(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: command.to_vec(),
        commit: env!("STRATA_COMMIT").to_string(),
        source_modified: env!("STRATA_MODIFIED").parse().ok(),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        simulation_time: model.simulation_time,
        wall_time: start.elapsed().as_secs_f64(),
    };
    write_config(&dir, config)?;
    write_summary(&dir, &summary)?;
    let folder = dir.commit()?;
    Ok(Finished {
        folder,
        files: model.files,
        headline: model.headline,
        interrupted: model.interrupted,
    })
}

/// What a model's run needs besides its parameters: where it writes, what it records, and
/// the header of its checkpoints.
struct Session<'a> {
    dir: &'a OutputDir,
    output: &'a OutputOptions,
    header: Header,
}

/// A run's state as its checkpoint holds it, `state` (the model and its records), with the
/// lengths its output files had then (the animation, `profiles.csv`, frame PNGs), which
/// only grow.
struct Snapshot<S> {
    state: S,
    files: Vec<(String, u64)>,
}

impl Session<'_> {
    /// Writes `snapshot` to the run's checkpoint, atomically, at `position` (`step N`,
    /// `t = T`) of a `model` run; returns its size in bytes.
    fn checkpoint<S: Serialize>(
        &self,
        model: &str,
        position: String,
        snapshot: &Snapshot<S>,
    ) -> Result<u64> {
        let header = Header {
            model: model.to_string(),
            position,
            ..self.header.clone()
        };
        let mut files = Vec::with_capacity(snapshot.files.len());
        for (name, length) in &snapshot.files {
            let path = self.dir.file(name);
            let mut bytes =
                std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
            bytes.truncate(*length as usize);
            files.push((name.as_str(), bytes));
        }
        let path = self.dir.checkpoint()?;
        let files = files.iter().map(|(name, bytes)| (*name, bytes.as_slice()));
        Ok(checkpoint::write(&path, &header, &snapshot.state, files)?)
    }
}

/// How a model's run begins: afresh, or from a checkpoint's state and files, with the stop
/// of the run that wrote it.
enum Start<S> {
    Fresh,
    Resumed {
        state: S,
        files: Vec<(String, Vec<u8>)>,
        was: ResolvedStop,
    },
}

impl<S: serde::de::DeserializeOwned + SavedState> Start<S> {
    /// From the checkpoint being resumed, if any, of a `model` run of `params`.
    fn of(
        resumed: Option<checkpoint::Checkpoint>,
        params: &S::Params,
        model: &str,
    ) -> Result<Self> {
        let Some(saved) = resumed else {
            return Ok(Start::Fresh);
        };
        if saved.header.model != model {
            bail!(
                "the checkpoint is of a {} run, not {model}",
                saved.header.model
            );
        }
        let state: S = saved.state()?;
        state
            .check(params)
            .context("the checkpoint cannot be resumed")?;
        let was = RunConfig::parse("the checkpoint's configuration", &saved.header.config, &[])?
            .resolved()
            .stop;
        Ok(Start::Resumed {
            state,
            files: saved.files,
            was,
        })
    }
}

/// A model's checkpointed state, checked against the configuration it is resumed with.
trait SavedState {
    type Params;
    /// Its model fits `params` (the configuration's) and its own arrays.
    fn check(&self, params: &Self::Params) -> Result<()>;
}

/// The animation's part of a checkpoint: frames so far, and the canvas (kept when a run is
/// extended, so the animation goes on at its size).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct FramesState {
    count: u32,
    width: u32,
    height: u32,
    rows: u64,
}

/// Writes the files a resumed run had written when checkpointed into its new staging
/// folder; returns the animation's bytes so far, if there was one.
fn restore_files(dir: &OutputDir, files: Vec<(String, Vec<u8>)>) -> Result<Option<Vec<u8>>> {
    let mut gif = None;
    for (name, bytes) in files {
        if name == "dynamics.gif" {
            gif = Some(bytes);
            continue;
        }
        // Names are checked: a damaged list cannot write outside the folder.
        let plain =
            |part: &str| !part.is_empty() && part != ".." && part != "." && !part.contains('\\');
        if !name.split('/').all(plain) || name.split('/').count() > 2 {
            bail!("the checkpoint names a file {name:?} that no run writes");
        }
        if let Some((folder, _)) = name.split_once('/') {
            dir.subfolder(folder)?;
        }
        let path = dir.file(&name);
        std::fs::write(&path, bytes).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(gif)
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

/// What a model's run hands back: its part of `summary.json`, what the analysis found,
/// the files it wrote, and a line for the terminal.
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

/// The plots every run draws of its analysis, given the units of `x` and of time:
/// `phi1.svg` (the segregation profile against `x`, cells of width `dx`) and `kink.svg`
/// (the front against time); their names are added to `files`.
fn plot_findings(
    dir: &OutputDir,
    files: &mut Vec<String>,
    findings: &Findings,
    front: &dyn FrontSeries,
    dx: f64,
    (x_unit, time_unit): (&str, &str),
) -> Result<()> {
    let profile: Vec<(f64, f64)> = findings
        .pile
        .segregation
        .phi1
        .iter()
        .enumerate()
        .map(|(i, &p)| ((i as f64 + 0.5) * dx, p))
        .collect();
    crate::plots::line_plot(
        &dir.file("phi1.svg"),
        "Fraction of small grains in the pile along the slope",
        x_unit,
        "phi1",
        &profile,
    )?;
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
fn plotted(front: &dyn FrontSeries, buckets: usize) -> Vec<(f64, f64)> {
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

/// Frames of an animation: an animated GIF written as the run goes, and numbered PNGs if
/// asked; at most `output.max_frames`.
struct Frames {
    gif: GifWriter,
    pngs: Option<PathBuf>,
    max_frames: u32,
    /// The frames so far and the canvas, as a checkpoint holds them.
    state: FramesState,
}

impl Frames {
    /// Opens `dynamics.gif` (and `frames/`) in `dir`, for frames of `width x height` showing
    /// `rows` rows of a pile of `species` species (the continuum's: 2); adds their names
    /// to `files`.
    fn create(
        dir: &OutputDir,
        output: &OutputOptions,
        ((width, height), rows): ((u32, u32), u64),
        species: usize,
        files: &mut Vec<String>,
    ) -> Result<Frames> {
        let state = FramesState {
            count: 0,
            width,
            height,
            rows,
        };
        Self::resume(dir, output, state, species, &[], files)
    }

    /// Reopens the animation of a resumed run at its checkpoint: `state.count` frames,
    /// `written` its bytes then (the frame PNGs are back in the folder already); with
    /// nothing written, a new animation.
    fn resume(
        dir: &OutputDir,
        output: &OutputOptions,
        state: FramesState,
        species: usize,
        written: &[u8],
        files: &mut Vec<String>,
    ) -> Result<Frames> {
        files.push("dynamics.gif".into());
        let pngs = if output.frame_pngs {
            files.push("frames/".into());
            Some(dir.subfolder("frames")?)
        } else {
            None
        };
        let delay = u16::try_from(output.frame_delay).unwrap_or(u16::MAX);
        let (path, size) = (dir.file("dynamics.gif"), (state.width, state.height));
        let colours = render::lattice_colours(species);
        let gif = if written.is_empty() {
            GifWriter::create(&path, size.0, size.1, delay, &colours)?
        } else {
            GifWriter::resume(&path, size, delay, &colours, written)?
        };
        Ok(Frames {
            gif,
            pngs,
            max_frames: output.max_frames,
            state,
        })
    }

    /// The frames so far and the canvas, for a checkpoint.
    fn state(&self) -> FramesState {
        self.state
    }

    /// The animation's files and their lengths so far, for a checkpoint.
    fn files(&mut self) -> Result<Vec<(String, u64)>> {
        let mut files = vec![("dynamics.gif".to_string(), self.gif.written()?)];
        if let Some(folder) = &self.pngs {
            for k in 1..=self.state.count {
                let name = format!("{k:05}.png");
                let path = folder.join(&name);
                let length = std::fs::metadata(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?
                    .len();
                files.push((format!("frames/{name}"), length));
            }
        }
        Ok(files)
    }

    /// Whether another frame may be recorded.
    fn open(&self) -> bool {
        self.state.count < self.max_frames
    }

    /// Adds a frame; `when` says where the run is, for the warning at the last one.
    fn add(&mut self, frame: &Image, when: impl FnOnce() -> String) -> Result<()> {
        self.gif.add_frame(frame)?;
        self.state.count += 1;
        if let Some(folder) = &self.pngs {
            render::write_png(&folder.join(format!("{:05}.png", self.state.count)), frame)?;
        }
        if self.state.count == self.max_frames {
            eprintln!(
                "strata: warning: recorded the maximum of {} frames (output.max_frames) at {}; \
                 the rest of the run is not in the animation (output.frames_every = \"auto\" \
                 spreads the frames over the whole run)",
                self.max_frames,
                when()
            );
        }
        Ok(())
    }

    /// Closes the animation; returns the number of frames.
    fn finish(self) -> Result<u32> {
        self.gif.finish()?;
        Ok(self.state.count)
    }
}
