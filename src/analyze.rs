//! `strata analyze PATH`: the analysis of a saved pile, a run folder or a `pile.npy` /
//! `deposit.npy` file, printed as JSON. Nothing is written.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use strata_core::analysis::{self, Kink};
use strata_core::continuum::Deposit;
use strata_core::lattice::Pile;
use strata_core::npy::{self, Dtype};

/// What a run folder says about the pile in it (from its `summary.json`).
struct Run {
    summary: Option<Value>,
    series: Option<PathBuf>,
}

impl Run {
    fn of(folder: &Path) -> Result<Run> {
        let path = folder.join(crate::output::SUMMARY);
        let summary = if path.is_file() {
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Some(
                serde_json::from_str(&text)
                    .with_context(|| format!("{}: not valid JSON", path.display()))?,
            )
        } else {
            None
        };
        let series = Some(folder.join("series.csv")).filter(|p| p.is_file());
        Ok(Run { summary, series })
    }

    /// A number of the run's configuration, `table.key`.
    fn config(&self, table: &str, key: &str) -> Option<f64> {
        self.summary.as_ref()?["config"][table][key].as_f64()
    }
}

/// Analyses `path` and returns the result as JSON.
pub fn analyze(path: &Path) -> Result<Value> {
    let (file, run) = if path.is_dir() {
        let run = Run::of(path)?;
        let file = ["pile.npy", "deposit.npy"]
            .iter()
            .map(|name| path.join(name))
            .find(|p| p.is_file())
            .with_context(|| {
                format!(
                    "{}: holds neither pile.npy nor deposit.npy: not a strata run folder",
                    path.display()
                )
            })?;
        (file, run)
    } else if path.is_file() {
        let folder = path.parent().unwrap_or(Path::new("."));
        (path.to_path_buf(), Run::of(folder)?)
    } else {
        bail!("{}: no such file or folder", path.display());
    };
    let array = npy::read(&mut BufReader::new(
        File::open(&file).with_context(|| format!("cannot open {}", file.display()))?,
    ))
    .with_context(|| format!("{}: not a pile or deposit array", file.display()))?;
    let [rows, columns] = array.shape[..] else {
        bail!(
            "{}: an array of shape {:?}, not [rows, columns]",
            file.display(),
            array.shape
        );
    };
    let (model, result, kink) = match array.dtype {
        Dtype::U8 => {
            let pile = Pile::from_raster(rows, columns, &array.data);
            let flux = run.config("lattice", "N1").unwrap_or(0.0)
                + run.config("lattice", "N2").unwrap_or(0.0);
            let extent = analysis::extent(pile.heights().iter().map(|&h| f64::from(h))) as f64;
            let kink = kink_of(&run, extent, flux, 1.0)?;
            ("lattice", analysis::lattice(&pile), kink)
        }
        Dtype::F32 => {
            let summary = run.summary.as_ref();
            let dz = summary
                .and_then(|s| s["deposit_dz"].as_f64())
                .unwrap_or(1.0);
            let dx = match (
                run.config("continuum", "length"),
                run.config("continuum", "cells"),
            ) {
                (Some(length), Some(cells)) => length / cells,
                _ => 1.0,
            };
            let deposit = Deposit::from_raster(rows, columns, &array.to_f32(), dz, 0.01);
            let flux = run.config("continuum", "R1_0").unwrap_or(0.0)
                + run.config("continuum", "R2_0").unwrap_or(0.0);
            // The inflow is the streak rule's length scale; without the run's summary, the
            // raster's row is.
            let scale = if flux > 0.0 { flux } else { dz };
            let v = run.config("continuum", "v").unwrap_or(1.0);
            let extent = analysis::extent((0..columns).map(|i| deposit.thickness(i))) as f64;
            let kink = kink_of(&run, extent * dx, flux, v)?;
            (
                "continuum",
                analysis::continuum(&deposit, columns, dx, scale),
                kink,
            )
        }
    };
    let mut result = result;
    if let Some(kink) = &kink {
        result.confirm_with(kink);
    }
    let mut out = json!({
        "model": model,
        "source": file.display().to_string(),
        "verdict": result.verdict,
        "wavelength": result.layering.wavelength,
        "layer_pairs": result.layering.layer_pairs,
        "analysis": result,
    });
    if let Some(kink) = kink {
        out["kink_speed"] = json!(kink.kink_speed);
        out["analysis"]["kink"] = json!(kink);
    }
    Ok(out)
}

/// The kink from the run's `series.csv` (`step,front` or `t,front`), if it has one.
fn kink_of(run: &Run, extent: f64, flux: f64, v: f64) -> Result<Option<Kink>> {
    let Some(path) = &run.series else {
        return Ok(None);
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (mut times, mut fronts) = (Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate().skip(1) {
        let parsed = line
            .split_once(',')
            .and_then(|(t, f)| Some((t.parse::<f64>().ok()?, f.parse::<f64>().ok()?)));
        let (t, f) = parsed
            .with_context(|| format!("{}: line {}: not two numbers", path.display(), k + 1))?;
        times.push(t);
        fronts.push(f);
    }
    Ok(Some(analysis::kink(&times, &fronts, extent, flux, v)))
}
