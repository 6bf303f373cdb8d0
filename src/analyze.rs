//! `strata analyze PATH`: the analysis of a saved pile, a run folder or a `pile.npy` /
//! `deposit.npy` file, printed as JSON. Nothing is written.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Serialize;
use strata_core::analysis::{self, Findings, FrontRecord, FrontSeries, Verdict};
use strata_core::continuum::Deposit;
use strata_core::lattice::Pile;
use strata_files::npy::{self, Dtype};
use strata_files::summary::{ModelRecord, Summary};

/// What `strata analyze` prints.
#[derive(Serialize)]
struct Report {
    model: &'static str,
    /// The array analysed.
    source: String,
    verdict: Verdict,
    wavelength: f64,
    layer_pairs: f64,
    /// Only where the run's front was recorded (its `series.csv`).
    #[serde(skip_serializing_if = "Option::is_none")]
    kink_speed: Option<f64>,
    /// The size of a cell of the array, where the numbers are in its units.
    resolution: Resolution,
    analysis: Findings,
}

/// The size of a cell of an analysed array, and where it comes from.
#[derive(Serialize)]
struct Resolution {
    dx: f64,
    dz: f64,
    source: &'static str,
}

/// What a run folder says about the pile in it: its summary and its front, where it has
/// them.
struct Run {
    summary: Option<Summary>,
    series: Option<PathBuf>,
}

impl Run {
    fn of(folder: &Path) -> Result<Run> {
        let summary = if folder.join(crate::output::SUMMARY).is_file() {
            Some(Summary::read(folder)?)
        } else {
            None
        };
        let series = Some(folder.join("series.csv")).filter(|p| p.is_file());
        Ok(Run { summary, series })
    }

    /// The run's front, from its `series.csv` (`step,front` or `t,front,segregation_front`),
    /// if it has one.
    fn front(&self) -> Result<Option<FrontRecord>> {
        let Some(path) = &self.series else {
            return Ok(None);
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let mut record = FrontRecord::default();
        for (k, line) in text.lines().enumerate().skip(1) {
            // The first two columns; a continuum run's third is the segregation front.
            let mut fields = line.split(',').map(|c| c.parse::<f64>().ok());
            let parsed = fields.next().flatten().zip(fields.next().flatten());
            let (t, f) = parsed
                .with_context(|| format!("{}: line {}: not two numbers", path.display(), k + 1))?;
            record.times.push(t);
            record.fronts.push(f);
        }
        Ok(Some(record))
    }
}

/// Analyses `path` and returns the result as JSON (keys in alphabetical order, as in
/// `summary.json`).
pub fn analyze(path: &Path) -> Result<serde_json::Value> {
    let (file, run) = if path.is_dir() {
        let run = Run::of(path)?;
        if let Some(summary) = &run.summary {
            return own_numbers(path, summary);
        }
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
    analyze_loaded(&array, &file.display().to_string(), &run)
}

/// What a finished run found, as its `summary.json` records it: the analysis of its full
/// state (a continuum deposit at full precision, with the fill of its top cells, which
/// `deposit.npy`'s float32 rows round; re-measuring that array can differ by a few %).
fn own_numbers(folder: &Path, summary: &Summary) -> Result<serde_json::Value> {
    let (model, resolution) = match continuum_cells(summary) {
        Some(cells) => ("continuum", cells),
        None => ("lattice", LATTICE_CELLS),
    };
    let report = Report {
        model,
        source: format!(
            "{} (the run's own analysis)",
            folder.join(crate::output::SUMMARY).display()
        ),
        verdict: summary.verdict,
        wavelength: summary.wavelength,
        layer_pairs: summary.layer_pairs,
        kink_speed: summary.analysis.kink.as_ref().map(|k| k.kink_speed),
        resolution,
        analysis: summary.analysis.clone(),
    };
    Ok(serde_json::to_value(report)?)
}

/// The cells of a continuum run's deposit, as its configuration sets them (`None` for a
/// lattice run).
fn continuum_cells(summary: &Summary) -> Option<Resolution> {
    match (&summary.run, &summary.config.continuum) {
        (ModelRecord::Continuum(record), Some(params)) => Some(Resolution {
            dx: params.length / params.cells as f64,
            dz: record.deposit_dz,
            source: "the run's configuration",
        }),
        _ => None,
    }
}

/// A lattice pile's cells: a grain wide and high.
const LATTICE_CELLS: Resolution = Resolution {
    dx: 1.0,
    dz: 1.0,
    source: "lattice cells",
};

/// Analyses an array as `pile.npy` (`u1`) or `deposit.npy` (`<f4`) hold one, with no run
/// folder around it (the Python module's `strata.analyze` of a NumPy array).
pub fn analyze_array(array: &npy::Array) -> Result<serde_json::Value> {
    let run = Run {
        summary: None,
        series: None,
    };
    analyze_loaded(array, "the array", &run)
}

fn analyze_loaded(array: &npy::Array, source: &str, run: &Run) -> Result<serde_json::Value> {
    let [rows, columns] = array.shape[..] else {
        bail!(
            "{source}: an array of shape {:?}, not [rows, columns]",
            array.shape
        );
    };
    let front = run.front()?;
    let front = front.as_ref().map(|f| f as &dyn FrontSeries);
    let config = run.summary.as_ref().map(|s| &s.config);
    let (model, findings, resolution) = match array.dtype {
        Dtype::U8 => {
            // The run's species, or without its summary those the raster's codes show.
            let lattice = config.and_then(|c| c.lattice.as_ref());
            let species = lattice.map_or_else(|| Pile::species_in(&array.data), |l| l.species);
            let pile = Pile::from_raster(rows, columns, &array.data, species);
            let flux = lattice.map_or(0.0, |l| l.flux() as f64);
            (
                "lattice",
                analysis::lattice_run(&pile, front, flux),
                LATTICE_CELLS,
            )
        }
        Dtype::F32 => {
            let params = config.and_then(|c| c.continuum.as_ref());
            let resolution = run
                .summary
                .as_ref()
                .and_then(continuum_cells)
                .unwrap_or(Resolution {
                    dx: 1.0,
                    dz: 1.0,
                    source: "assumed (no summary.json beside the array): lengths are in \
                             cells and rows",
                });
            let (dx, dz) = (resolution.dx, resolution.dz);
            let deposit = Deposit::from_raster(rows, columns, &array.to_f32(), dz, 0.01);
            // The inflow is the streak rule's length scale; without the run's summary, the
            // raster's row is.
            let flux = params.map_or(0.0, |p| p.r1_0 + p.r2_0);
            let scale = if flux > 0.0 { flux } else { dz };
            let v = params.map_or(1.0, |p| p.v);
            let h: Vec<f64> = (0..columns).map(|i| deposit.thickness(i)).collect();
            (
                "continuum",
                analysis::continuum_run(&deposit, &h, dx, scale, v, front),
                resolution,
            )
        }
    };
    let report = Report {
        model,
        source: source.to_string(),
        verdict: findings.pile.verdict,
        wavelength: findings.pile.layering.wavelength,
        layer_pairs: findings.pile.layering.layer_pairs,
        kink_speed: findings.kink.as_ref().map(|k| k.kink_speed),
        resolution,
        analysis: findings,
    };
    Ok(serde_json::to_value(report)?)
}
