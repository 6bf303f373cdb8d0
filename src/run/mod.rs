//! `strata run`: one configuration, from validated settings to a finished output folder.

mod continuum;
mod lattice;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde_json::json;
use strata_core::analysis::{Analysis, Verdict};
use strata_core::config::{Model, OutputOptions, RunConfig};

use crate::cli::RunSettings;
use crate::output::{OutputDir, SUMMARY};
use crate::progress::Progress;
use crate::render::{self, GifWriter, Image, PictureOptions};

/// What a finished run reports to the person who started it.
pub struct Finished {
    pub folder: PathBuf,
    pub files: Vec<String>,
    pub headline: String,
}

/// Runs one configuration and writes its output folder.
pub fn run(settings: &RunSettings, label: &str, command: &[String]) -> Result<Finished> {
    for warning in &settings.config.warnings {
        eprintln!(
            "strata: warning: {}: {warning}",
            settings.config_file.display()
        );
    }
    run_with(settings, Progress::new(label), command)
}

/// As [`run`], silent on the terminal: no warnings, no progress. For the runs of a sweep,
/// which shows its own progress over the points and its warnings once.
pub fn run_quietly(settings: &RunSettings, command: &[String]) -> Result<Finished> {
    run_with(settings, Progress::hidden(), command)
}

fn run_with(settings: &RunSettings, progress: Progress, command: &[String]) -> Result<Finished> {
    let config = &settings.config;
    let dir = OutputDir::prepare(&settings.out, settings.force)?;
    let start = Instant::now();
    let output = &config.output;
    let (mut summary, files, headline) = match &config.model {
        Model::Lattice { params, stop } => lattice::run(&dir, params, stop, output, progress)?,
        Model::Continuum { params, stop } => continuum::run(&dir, params, stop, output, progress)?,
    };
    summary["version"] = json!(env!("CARGO_PKG_VERSION"));
    summary["command"] = json!(command);
    summary["config_file"] = json!(settings.config_file.display().to_string());
    summary["config"] = config.to_json();
    summary["warnings"] = json!(config.warnings);
    summary["files"] = json!(files);
    summary["wall_time"] = json!(start.elapsed().as_secs_f64());
    write_config(&dir, config)?;
    write_summary(&dir, &summary)?;
    let folder = dir.commit()?;
    Ok(Finished {
        folder,
        files,
        headline,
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

fn write_summary(dir: &OutputDir, summary: &serde_json::Value) -> Result<()> {
    let path = dir.file(SUMMARY);
    let mut text = serde_json::to_string_pretty(summary)?;
    text.push('\n');
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// What a model's run hands back: the model's part of `summary.json`, the files it wrote,
/// and a line for the terminal.
type Outcome = (serde_json::Value, Vec<String>, String);

pub(crate) fn picture_options(output: &OutputOptions, pixels: u32) -> PictureOptions {
    PictureOptions {
        stretch: output.stretch,
        max_pixels: pixels,
        min_pixels: pixels.min(800),
    }
}

/// The downstream end of the rolling stream over a run, and what the kink law needs.
struct FrontSeries<'a> {
    times: &'a [f64],
    fronts: &'a [f64],
    /// Extent of the pile, inflow (`N1 + N2` or `R1^0 + R2^0`), rolling speed.
    extent: f64,
    flux: f64,
    v: f64,
}

/// What every run ends with: the kink read off `front`, folded with the analysis of the pile
/// into `summary.json` (the verdict confirmed by the kink: `verdict`, `wavelength`,
/// `layer_pairs` and `kink_speed` at the top, as INTERFACE.md names them, the details under
/// `analysis`), and, given the units of `x` and of time (`None` when the run draws no
/// pictures), the two plots, `phi1.svg` (the segregation profile against `x`, cells of width
/// `dx`) and `kink.svg` (the front against time), added to `files`.
fn finish_analysis(
    dir: &OutputDir,
    summary: &mut serde_json::Value,
    files: &mut Vec<String>,
    analysis: &mut Analysis,
    front: FrontSeries,
    dx: f64,
    units: Option<(&str, &str)>,
) -> Result<()> {
    let kink =
        strata_core::analysis::kink(front.times, front.fronts, front.extent, front.flux, front.v);
    analysis.confirm_with(&kink);
    summary["verdict"] = json!(analysis.verdict);
    summary["wavelength"] = json!(analysis.layering.wavelength);
    summary["layer_pairs"] = json!(analysis.layering.layer_pairs);
    summary["kink_speed"] = json!(kink.kink_speed);
    summary["analysis"] = json!(analysis);
    summary["analysis"]["kink"] = json!(kink);
    let Some((x_unit, time_unit)) = units else {
        return Ok(());
    };

    let profile: Vec<(f64, f64)> = analysis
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
fn describe(analysis: &Analysis) -> String {
    match analysis.verdict {
        Verdict::Stratified => format!(
            "stratified (wavelength {:.3})",
            analysis.layering.wavelength
        ),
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
