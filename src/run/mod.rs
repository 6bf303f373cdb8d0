//! `strata run`: one configuration, from validated settings to a finished output folder.

mod continuum;
mod lattice;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use strata_core::analysis::{Findings, Verdict};
use strata_files::config::{Model, OutputOptions, RunConfig};
use strata_files::summary::{self, ModelRecord, Size, Summary};

use crate::output::OutputDir;
use crate::progress::Progress;
use crate::render::{self, GifWriter, Image, PictureOptions};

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
}

/// Runs one configuration and writes its output folder.
pub fn run(settings: &Settings, label: &str, command: &[String]) -> Result<Finished> {
    for warning in settings.config.warnings() {
        eprintln!(
            "strata: warning: {}: {warning}",
            settings.config_file.display()
        );
    }
    run_with(settings, Progress::new(label), memory_budget(), command)
}

/// As [`run`], silent on the terminal: no warnings, no progress, and within `memory`
/// bytes. For the runs of a sweep, which shows its own progress over the points and its
/// warnings once, and shares the memory among the points running together.
pub fn run_quietly(settings: &Settings, memory: u64, command: &[String]) -> Result<Finished> {
    run_with(settings, Progress::hidden(), memory, command)
}

fn run_with(
    settings: &Settings,
    progress: Progress,
    memory: u64,
    command: &[String],
) -> Result<Finished> {
    let config = &settings.config;
    if let Some(refusal) = config.memory_need().refusal(memory) {
        bail!("{}: {refusal}", settings.config_file.display());
    }
    let dir = OutputDir::prepare(&settings.out, settings.force)?;
    let start = Instant::now();
    let output = config.output();
    let model = match config.model() {
        Model::Lattice { params, stop } => lattice::run(&dir, params, stop, output, progress)?,
        Model::Continuum { params, stop } => continuum::run(&dir, params, stop, output, progress)?,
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
    })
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
}

pub(crate) fn picture_options(output: &OutputOptions, pixels: u32) -> PictureOptions {
    PictureOptions {
        stretch: output.stretch,
        max_pixels: pixels,
        min_pixels: pixels.min(800),
    }
}

/// The plots every run draws of its analysis, given the units of `x` and of time:
/// `phi1.svg` (the segregation profile against `x`, cells of width `dx`) and `kink.svg`
/// (the front against time); their names are added to `files`.
fn plot_findings(
    dir: &OutputDir,
    files: &mut Vec<String>,
    findings: &Findings,
    front: &strata_core::analysis::FrontRecord,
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
    let series: Vec<(f64, f64)> = front
        .times
        .iter()
        .copied()
        .zip(front.fronts.iter().copied())
        .collect();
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
    count: u32,
}

impl Frames {
    /// Opens `dynamics.gif` (and `frames/`) in `dir`, for frames of `width x height`; adds
    /// their names to `files`.
    fn create(
        dir: &OutputDir,
        output: &OutputOptions,
        (width, height): (u32, u32),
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
        Ok(Frames {
            gif: GifWriter::create(&dir.file("dynamics.gif"), width, height, delay)?,
            pngs,
            max_frames: output.max_frames,
            count: 0,
        })
    }

    /// Whether another frame may be recorded.
    fn open(&self) -> bool {
        self.count < self.max_frames
    }

    /// Adds a frame; `when` says where the run is, for the warning at the last one.
    fn add(&mut self, frame: &Image, when: impl FnOnce() -> String) -> Result<()> {
        self.gif.add_frame(frame)?;
        self.count += 1;
        if let Some(folder) = &self.pngs {
            render::write_png(&folder.join(format!("{:05}.png", self.count)), frame)?;
        }
        if self.count == self.max_frames {
            eprintln!(
                "strata: warning: recorded the maximum of {} frames (output.max_frames) at {}; \
                 the rest of the run is not in the animation",
                self.max_frames,
                when()
            );
        }
        Ok(())
    }

    /// Closes the animation; returns the number of frames.
    fn finish(self) -> Result<u32> {
        self.gif.finish()?;
        Ok(self.count)
    }
}
