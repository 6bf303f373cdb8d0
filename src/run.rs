//! `strata run`: one configuration, from validated settings to a finished output folder.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde_json::json;
use strata_core::config::{Model, OutputOptions, RunConfig};
use strata_core::lattice::{Lattice, LatticeParams, LatticeStop, Observer, LARGE, SMALL};

use crate::cli::RunSettings;
use crate::output::{OutputDir, SUMMARY};
use crate::progress::Progress;
use crate::render::{self, GifWriter, PictureOptions};

/// What a finished run reports to the person who started it.
pub struct Finished {
    pub folder: PathBuf,
    pub files: Vec<String>,
    pub headline: String,
}

/// Runs one configuration and writes its output folder.
pub fn run(settings: &RunSettings, label: &str, command: &[String]) -> Result<Finished> {
    let config = &settings.config;
    for warning in &config.warnings {
        eprintln!(
            "strata: warning: {}: {warning}",
            settings.config_file.display()
        );
    }
    let dir = OutputDir::prepare(&settings.out, settings.force)?;
    let start = Instant::now();
    let (mut summary, files, headline) = match &config.model {
        Model::Lattice { params, stop } => run_lattice(&dir, params, stop, &config.output, label)?,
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

fn picture_options(output: &OutputOptions, pixels: u32) -> PictureOptions {
    PictureOptions {
        stretch: output.stretch,
        max_pixels: pixels,
        min_pixels: pixels.min(800),
    }
}

fn run_lattice(
    dir: &OutputDir,
    params: &LatticeParams,
    stop: &LatticeStop,
    output: &OutputOptions,
    label: &str,
) -> Result<(serde_json::Value, Vec<String>, String)> {
    let mut files = vec!["pile.npy".to_string(), "pile.png".to_string()];
    let frames = match output.frames_every {
        Some(every) => {
            files.push("dynamics.gif".into());
            let pngs = if output.frame_pngs {
                files.push("frames/".into());
                Some(dir.subfolder("frames")?)
            } else {
                None
            };
            Some(FrameRecorder::new(
                &dir.file("dynamics.gif"),
                pngs,
                every,
                output,
                frame_rows(params, stop),
                params.columns,
            )?)
        }
        None => None,
    };
    let mut observer = RunObserver {
        progress: Progress::new(label),
        frames,
        stop: *stop,
        error: None,
    };
    let mut lattice = Lattice::new(params.clone());
    let start = Instant::now();
    let reason = lattice.run(stop, &mut observer);
    let simulated = start.elapsed();
    observer.progress.finish();
    if let Some(error) = observer.error {
        return Err(error);
    }
    let frame_count = match observer.frames {
        Some(frames) => Some(frames.finish()?),
        None => None,
    };

    let pile = lattice.pile();
    let path = dir.file("pile.npy");
    let mut npy = BufWriter::new(
        File::create(&path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    pile.write_npy(&mut npy)
        .and_then(|()| npy.flush())
        .with_context(|| format!("cannot write {}", path.display()))?;
    let picture = render::render_pile(
        pile,
        None,
        None,
        &picture_options(output, output.picture_pixels),
    );
    render::write_png(&dir.file("pile.png"), &picture)?;

    let census = lattice.census();
    let species = |n: [u64; 2]| json!({"small": n[SMALL], "large": n[LARGE]});
    let mut summary = json!({
        "model": "lattice",
        "steps": lattice.steps(),
        "stop_reason": reason,
        "grains": {
            "poured": species(census.poured),
            "static": species(census.static_),
            "rolling": species(census.rolling),
            "outflow": species(census.outflow),
        },
        "substrate_grains": params.columns as u64 * u64::from(params.substrate),
        "pile": {
            "columns": params.columns,
            "height": pile.max_height(),
            "height_at_column_1": pile.heights()[0],
            "runs": pile.run_count(),
        },
        "picture": {"width": picture.width, "height": picture.height},
        "simulation_time": simulated.as_secs_f64(),
    });
    if let Some(count) = frame_count {
        summary["frames"] = json!({"every": output.frames_every, "count": count});
    }
    let headline = format!(
        "{} steps, {} static grains, stopped by {}",
        lattice.steps(),
        census.static_[SMALL] + census.static_[LARGE],
        match reason {
            strata_core::lattice::StopReason::MaxHeight => "max_height",
            strata_core::lattice::StopReason::Steps => "steps",
            strata_core::lattice::StopReason::Stopped => "an error",
        }
    );
    Ok((summary, files, headline))
}

/// Rows every animation frame shows: the tallest the pile can get, plus a packet.
fn frame_rows(params: &LatticeParams, stop: &LatticeStop) -> u32 {
    let pour = u64::from(params.n1) + u64::from(params.n2);
    let l = params.columns as u64;
    let by_height = stop.max_height.map(|h| u64::from(h) + 2);
    let by_steps = stop.steps.map(|s| {
        // A pile of A grains at slope at most s + 1 is no taller than its triangle (before
        // it reaches the wall) or its trapezoid (after).
        let grains = s.saturating_mul(pour) as f64;
        let slope = f64::from(params.max_slope()) + 1.0;
        let triangle = (2.0 * grains * slope).sqrt();
        let trapezoid = grains / l as f64 + slope * l as f64 / 2.0;
        u64::from(params.substrate) + triangle.min(trapezoid).min(grains).ceil() as u64
    });
    let rows = match (by_height, by_steps) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => u64::from(params.substrate),
    };
    (rows + pour).min(u64::from(u32::MAX)) as u32
}

/// Progress and frames, seen after every step.
struct RunObserver {
    progress: Progress,
    frames: Option<FrameRecorder>,
    stop: LatticeStop,
    error: Option<anyhow::Error>,
}

impl Observer for RunObserver {
    fn after_step(&mut self, lattice: &Lattice) -> ControlFlow<()> {
        let steps = lattice.steps();
        if let Some(frames) = &mut self.frames {
            if let Err(e) = frames.after_step(lattice) {
                self.error = Some(e);
                return ControlFlow::Break(());
            }
        }
        if steps % 4096 == 0 {
            let h1 = lattice.pile().heights()[0];
            let by_height = self
                .stop
                .max_height
                .map_or(0.0, |m| f64::from(h1) / f64::from(m));
            let by_steps = self.stop.steps.map_or(0.0, |s| steps as f64 / s as f64);
            self.progress.update(by_height.max(by_steps), || {
                format!("step {steps}, h1 = {h1}")
            });
        }
        ControlFlow::Continue(())
    }
}

/// Records the pile, rolling grains included, every `every` steps into an animated GIF
/// (and numbered PNGs, if asked).
struct FrameRecorder {
    gif: GifWriter,
    pngs: Option<PathBuf>,
    every: u64,
    max_frames: u32,
    count: u32,
    rows: u32,
    options: PictureOptions,
}

impl FrameRecorder {
    fn new(
        gif_path: &Path,
        pngs: Option<PathBuf>,
        every: u64,
        output: &OutputOptions,
        rows: u32,
        columns: usize,
    ) -> Result<FrameRecorder> {
        let options = picture_options(output, output.frame_pixels);
        let (width, height) = render::canvas_size(columns, rows, &options);
        let delay = u16::try_from(output.frame_delay).unwrap_or(u16::MAX);
        let gif = GifWriter::create(gif_path, width, height, delay)?;
        Ok(FrameRecorder {
            gif,
            pngs,
            every,
            max_frames: output.max_frames,
            count: 0,
            rows,
            options,
        })
    }

    fn after_step(&mut self, lattice: &Lattice) -> Result<()> {
        if lattice.steps() % self.every != 0 || self.count >= self.max_frames {
            return Ok(());
        }
        let frame = render::render_pile(
            lattice.pile(),
            Some(lattice.rolling_packets()),
            Some(self.rows),
            &self.options,
        );
        self.gif.add_frame(&frame)?;
        self.count += 1;
        if let Some(folder) = &self.pngs {
            render::write_png(&folder.join(format!("{:05}.png", self.count)), &frame)?;
        }
        if self.count == self.max_frames {
            eprintln!(
                "strata: warning: recorded the maximum of {} frames (output.max_frames) at step \
                 {}; later steps are not in the animation",
                self.max_frames,
                lattice.steps()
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
