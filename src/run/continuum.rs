//! A continuum run: the solver with progress, frames and profiles at fixed times, then
//! `deposit.npy`, `deposit.png` and `profile.csv`.

use std::io::{self, Write};
use std::ops::ControlFlow;
use std::time::Instant;

use anyhow::{bail, Result};
use strata_core::analysis::FrontRecord;
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::front::FrontSeries;
use strata_core::Observer;
use strata_files::config::{Every, OutputOptions};
use strata_files::npy;
use strata_files::summary::{
    self, Conservation, ContinuumRecord, DepositRecord, Grains, ModelRecord, Range, Size,
};

use super::{picture_options, write_file, Frames, ModelRun};
use crate::output::OutputDir;
use crate::progress::Progress;
use crate::render::deposit::{deposit_size, render_deposit};

/// Columns of `profile.csv` (and, after `t`, of `profiles.csv`).
const PROFILE_HEADER: &str = "x,h,R1,R2,phi1,theta";

pub fn run(
    dir: &OutputDir,
    params: &ContinuumParams,
    stop: &ContinuumStop,
    output: &OutputOptions,
    progress: Progress,
) -> Result<ModelRun> {
    let mut files = vec!["deposit.npy".to_string(), "profile.csv".to_string()];
    let dz = params.deposit_dz;
    let mut model = Continuum::new(params.clone());

    let frame_every = match output.frames_every {
        Some(Every::Time(t)) if output.pictures => Some(t),
        _ => None,
    };
    let frame_options = picture_options(output, output.frame_pixels);
    let frame_rows = canvas_rows(params, stop);
    let mut frames = match frame_every {
        Some(_) => {
            let size = deposit_size(params, dz, frame_rows, &frame_options);
            Some(Frames::create(dir, output, size, &mut files)?)
        }
        None => None,
    };
    let mut profiles = match output.profile_every {
        Some(_) => {
            files.push("profiles.csv".into());
            let path = dir.file("profiles.csv");
            let file = std::fs::File::create(&path)?;
            let mut out = io::BufWriter::new(file);
            writeln!(out, "t,{PROFILE_HEADER}")?;
            Some((out, path))
        }
        None => None,
    };

    let mut observer = ProgressObserver {
        progress,
        end: stop.time(),
        record: FrontRecord::default(),
        segregation: FrontSeries::default(),
    };
    let start = Instant::now();
    // Frames and profiles are taken after the first step at or past each of their times
    // (k * interval, so they do not drift), without shortening any step: what a run
    // computes does not depend on what it records. Only the last step lands on the stop.
    let (mut frame_k, mut profile_k) = (1u64, 1u64);
    let at = |k: u64, every: Option<f64>| every.map_or(f64::INFINITY, |e| k as f64 * e);
    while model.time() < stop.time() {
        model.step_towards(stop.time());
        if observer.after_step(&model).is_break() {
            bail!("the run was stopped at t = {}", model.time());
        }
        let t = model.time();
        if t >= at(frame_k, frame_every) {
            if let Some(frames) = frames.as_mut().filter(|f| f.open()) {
                let frame = render_deposit(&model, dz, true, Some(frame_rows), &frame_options);
                frames.add(&frame, || format!("t = {t}"))?;
            }
            while t >= at(frame_k, frame_every) {
                frame_k += 1;
            }
        }
        if t >= at(profile_k, output.profile_every) {
            if let Some((out, _)) = profiles.as_mut() {
                write_profile(out, &model, Some(t))?;
            }
            while t >= at(profile_k, output.profile_every) {
                profile_k += 1;
            }
        }
    }
    let simulated = start.elapsed();
    observer.progress.finish();
    let frame_count = match frames {
        Some(frames) => Some(frames.finish()?),
        None => None,
    };
    if let Some((mut out, path)) = profiles {
        out.flush()
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }

    let deposit = model.deposit();
    write_file(&dir.file("deposit.npy"), |out| {
        npy::write_deposit(out, deposit, dz)
    })?;
    write_file(&dir.file("profile.csv"), |out| {
        write_profile(out, &model, None)
    })?;
    let picture = if output.pictures {
        let options = picture_options(output, output.picture_pixels);
        let picture = render_deposit(&model, dz, false, None, &options);
        crate::render::write_png(&dir.file("deposit.png"), &picture)?;
        files.insert(1, "deposit.png".to_string());
        Some(Size {
            width: picture.width,
            height: picture.height,
        })
    } else {
        None
    };

    let volumes = model.volumes();
    let (dt_min, dt_max) = model.dt_range();
    let record = ContinuumRecord {
        steps: model.steps(),
        time: model.time(),
        grains: Grains::of(
            volumes.poured,
            volumes.static_,
            volumes.rolling,
            volumes.outflow,
        ),
        conservation: Conservation {
            relative_imbalance: volumes.imbalance(),
        },
        deposit_dz: dz,
        deposit: DepositRecord {
            rows: deposit.rows(dz),
            cells: params.cells,
            layers: deposit.layer_count(),
        },
        dt: Range {
            min: dt_min,
            max: dt_max,
        },
        cell_updates: model.cell_updates(),
        front: Some(observer.segregation.summary(params.length)),
    };
    let frames = frame_count.map(|count| summary::Frames {
        every: frame_every.map(Every::Time),
        count,
    });
    write_file(&dir.file("series.csv"), |out| {
        writeln!(out, "t,front,segregation_front")?;
        let fronts = observer.record.fronts.iter();
        let segregation = &observer.segregation.positions;
        for ((t, f), s) in observer.record.times.iter().zip(fronts).zip(segregation) {
            writeln!(out, "{t},{f},{s}")?;
        }
        Ok(())
    })?;
    files.push("series.csv".into());
    let findings = strata_core::analysis::continuum_run(
        deposit,
        model.h(),
        model.dx(),
        params.r1_0 + params.r2_0,
        params.v,
        Some(&observer.record),
    );
    if output.pictures {
        super::plot_findings(
            dir,
            &mut files,
            &findings,
            &observer.record,
            model.dx(),
            ("x", "t"),
        )?;
    }
    let headline = format!(
        "{}, t = {}, {} steps, grains conserved to {:.1e}",
        super::describe(&findings),
        model.time(),
        model.steps(),
        volumes.imbalance()
    );
    Ok(ModelRun {
        record: ModelRecord::Continuum(record),
        findings,
        picture,
        frames,
        files,
        headline,
        simulation_time: simulated.as_secs_f64(),
    })
}

/// Rows of `dz` every animation frame shows: the mean height poured by the end, plus the
/// rise of the steepest repose slope over half the length (a pile of that slope about its
/// mean height), plus the inflow thickness.
fn canvas_rows(params: &ContinuumParams, stop: &ContinuumStop) -> usize {
    let poured = params.v * (params.r1_0 + params.r2_0) * stop.time();
    let top = poured / params.length
        + params.steepest_angle() * params.length / 2.0
        + params.r1_0
        + params.r2_0;
    (top / params.deposit_dz).ceil().max(1.0) as usize
}

/// One row per cell: `x,h,R1,R2,phi1,theta`, after `t,` when `t` is given.
fn write_profile(out: &mut impl Write, model: &Continuum, t: Option<f64>) -> io::Result<()> {
    if t.is_none() {
        writeln!(out, "{PROFILE_HEADER}")?;
    }
    for (i, theta) in model.theta().into_iter().enumerate() {
        if let Some(t) = t {
            write!(out, "{t},")?;
        }
        writeln!(
            out,
            "{},{},{},{},{},{theta}",
            model.x(i),
            model.h()[i],
            model.r1()[i],
            model.r2()[i],
            model.phi1()[i],
        )?;
    }
    Ok(())
}

/// Progress by simulated time, the position of the kink and the segregation front.
struct ProgressObserver {
    progress: Progress,
    end: f64,
    /// Spaced in time (`Continuum::sample_due`), the time and the downstream end of the rolling stream.
    record: FrontRecord,
    /// Likewise, where the surface turns large-rich (`strata_core::front`).
    segregation: FrontSeries,
}

impl Observer<Continuum> for ProgressObserver {
    fn after_step(&mut self, model: &Continuum) -> ControlFlow<()> {
        let _ = self.record.after_step(model);
        let _ = self.segregation.after_step(model);
        if model.steps() % 256 == 0 {
            let t = model.time();
            self.progress
                .update(t / self.end, || format!("t = {t:.1} of {}", self.end));
        }
        ControlFlow::Continue(())
    }
}
