//! `strata analyze PATH`: the analysis of a saved pile, a run folder or a `pile.npy` /
//! `deposit.npy` file, as JSON or in short for a reader. Nothing is written.

use std::fs::File;
use std::io::{BufReader, IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Serialize;
use strata_core::analysis::{self, Findings, KinkRecord, KinkSeries, Verdict};
use strata_files::npy::{self, Dtype};
use strata_files::summary::{ModelRecord, Summary};
use strata_files::table::Table;

/// What `strata analyze` prints: [`Report::human`] on a terminal, the JSON otherwise.
#[derive(Serialize)]
pub struct Report {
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
    fn front(&self) -> Result<Option<KinkRecord>> {
        let Some(path) = &self.series else {
            return Ok(None);
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let table = Table::read(&text).with_context(|| format!("{}", path.display()))?;
        let record = table.kink().with_context(|| {
            format!("{}: not two columns (time or step, front)", path.display())
        })?;
        Ok(Some(record))
    }
}

/// The size of the cells of a `deposit.npy` that has no `summary.json` beside it to say
/// (`strata analyze --dx --dz`), and the thickness of its run's inflow (`--inflow`,
/// `R1_0 + R2_0`: the streak rule's length scale; `None`: a row).
#[derive(Clone, Copy, Debug)]
pub struct Cells {
    pub dx: f64,
    pub dz: f64,
    pub inflow: Option<f64>,
}

/// Analyses `path` and returns the result as JSON (keys in alphabetical order, as in
/// `summary.json`).
pub fn analyze(path: &Path) -> Result<serde_json::Value> {
    Ok(serde_json::to_value(report(path, None)?)?)
}

/// Analyses `path`, a lone `deposit.npy` at the cell size `cells` where given.
pub fn report(path: &Path, cells: Option<Cells>) -> Result<Report> {
    if let Some(Cells { dx, dz, inflow }) = cells {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(dx) && positive(dz)) {
            bail!("--dx and --dz must be positive lengths, got {dx} and {dz}");
        }
        if let Some(inflow) = inflow.filter(|&r| !positive(r)) {
            bail!("--inflow must be a positive length, got {inflow}");
        }
    }
    let (file, run) = if path.is_dir() {
        let run = Run::of(path)?;
        if let Some(summary) = &run.summary {
            given_cells_unused(cells, path)?;
            return Ok(own_numbers(path, summary));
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
    if run.summary.is_some() {
        given_cells_unused(cells, &file)?;
    }
    analyze_loaded(&array, &file.display().to_string(), &run, cells)
}

/// Refuses `--dx`/`--dz` where the run's `summary.json` sets the cells.
fn given_cells_unused(cells: Option<Cells>, path: &Path) -> Result<()> {
    if cells.is_some() {
        bail!(
            "{}: the run's summary.json gives its cells: --dx and --dz are for a deposit.npy \
             without one",
            path.display()
        );
    }
    Ok(())
}

/// What a finished run found, as its `summary.json` records it: the analysis of its full
/// state (a continuum deposit at full precision, with the fill of its top cells, which
/// `deposit.npy`'s float32 rows round; re-measuring that array can differ by a few %).
fn own_numbers(folder: &Path, summary: &Summary) -> Report {
    let (model, resolution) = match continuum_cells(summary) {
        Some(cells) => ("continuum", cells),
        None => ("lattice", LATTICE_CELLS),
    };
    Report {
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
    }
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

/// The cells of a deposit with no summary beside it and no `--dx`, `--dz`.
const ASSUMED: Resolution = Resolution {
    dx: 1.0,
    dz: 1.0,
    source: "assumed (no summary.json beside the array): lengths are in cells and rows",
};

/// Analyses an array as `pile.npy` (`u1`) or `deposit.npy` (`<f4`) hold one, with no run
/// folder around it (the Python module's `strata.analyze` of a NumPy array).
pub fn analyze_array(array: &npy::Array) -> Result<serde_json::Value> {
    let run = Run {
        summary: None,
        series: None,
    };
    let report = analyze_loaded(array, "the array", &run, None)?;
    Ok(serde_json::to_value(report)?)
}

/// Measures an array, with its run's summary and front where `run` has them, or at the
/// cell size `cells` given for a lone deposit.
fn analyze_loaded(
    array: &npy::Array,
    source: &str,
    run: &Run,
    cells: Option<Cells>,
) -> Result<Report> {
    let [rows, columns] = array.shape[..] else {
        bail!(
            "{source}: an array of shape {:?}, not [rows, columns]",
            array.shape
        );
    };
    let front = run.front()?;
    let front = front.as_ref().map(|f| f as &dyn KinkSeries);
    let config = run.summary.as_ref().map(|s| &s.config);
    let (model, findings, resolution) = match array.dtype {
        Dtype::U8 => {
            if cells.is_some() {
                bail!(
                    "{source}: a lattice pile, whose cells are grains: --dx and --dz are for a \
                     continuum deposit.npy"
                );
            }
            // The run's species, or without its summary those the raster's codes show.
            let lattice = config.and_then(|c| c.lattice.as_ref());
            let species = lattice.map(|l| l.species);
            let pile = analysis::pile_of_raster(rows, columns, &array.data, species)
                .with_context(|| source.to_string())?;
            let flux = lattice.map_or(0.0, |l| l.flux() as f64);
            (
                "lattice",
                analysis::lattice_findings(&pile, front, flux),
                LATTICE_CELLS,
            )
        }
        Dtype::F32 => {
            let params = config.and_then(|c| c.continuum.as_ref());
            let given = cells.map(|Cells { dx, dz, .. }| Resolution {
                dx,
                dz,
                source: "--dx and --dz",
            });
            let resolution = run
                .summary
                .as_ref()
                .and_then(continuum_cells)
                .or(given)
                .unwrap_or(ASSUMED);
            let (dx, dz) = (resolution.dx, resolution.dz);
            let deposit = analysis::deposit_of_raster(rows, columns, &array.to_f32(), dz, 0.01)
                .with_context(|| source.to_string())?;
            // The inflow is the streak rule's length scale; without the run's summary or
            // --inflow, the raster's row is.
            let flux = params
                .map(|p| p.r1_0 + p.r2_0)
                .or(cells.and_then(|c| c.inflow))
                .unwrap_or(0.0);
            let scale = if flux > 0.0 { flux } else { dz };
            let v = params.map_or(1.0, |p| p.v);
            let h: Vec<f64> = (0..columns).map(|i| deposit.thickness(i)).collect();
            (
                "continuum",
                analysis::continuum_findings(&deposit, &h, dx, scale, v, front),
                resolution,
            )
        }
    };
    Ok(Report {
        model,
        source: source.to_string(),
        verdict: findings.pile.verdict,
        wavelength: findings.pile.layering.wavelength,
        layer_pairs: findings.pile.layering.layer_pairs,
        kink_speed: findings.kink.as_ref().map(|k| k.kink_speed),
        resolution,
        analysis: findings,
    })
}

/// Prints `report` to stdout: in short on a terminal, as JSON to a pipe or a file or with
/// `json`. A reader that stops early (`| head`) is no error.
pub fn print(report: &Report, json: bool) -> Result<()> {
    let stdout = std::io::stdout();
    let text = if json || !stdout.is_terminal() {
        serde_json::to_string_pretty(report)? + "\n"
    } else {
        report.human()
    };
    match stdout.lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).context("cannot write to stdout")
        }
        _ => Ok(()),
    }
}

impl Report {
    /// The report in short, for a reader at a terminal: the verdict, the wavelength, the
    /// layers, the kink speed and the layered band, with their units and where they come
    /// from (`--json` prints everything).
    pub fn human(&self) -> String {
        let lattice = self.model == "lattice";
        let assumed = self.resolution.source == ASSUMED.source;
        let layering = &self.analysis.pile.layering;
        // With three species or more, the pairs are repeats of K layers.
        let pairs = match &layering.species_thickness {
            Some(species) => format!("repeats of {} layers", species.len()),
            None => "layer pairs".into(),
        };
        let length = match (lattice, assumed) {
            (true, _) => "grains",
            (false, true) => "rows",
            (false, false) => "units of length",
        };
        let wavelength = if self.wavelength.is_nan() {
            format!("none (no complete {pairs})")
        } else {
            format!("{} {length}, vertically", number(self.wavelength))
        };
        let kink = match (&self.analysis.kink, self.kink_speed) {
            (Some(kink), Some(speed)) if speed.is_nan() => kink
                .note
                .clone()
                .unwrap_or_else(|| "none: the kink never climbed".into()),
            (Some(_), Some(speed)) if lattice => format!("{} columns a step", number(speed)),
            (Some(_), Some(speed)) => format!("{} units of length a unit of time", number(speed)),
            _ => "not measured (no series.csv of the run's front)".into(),
        };
        let band = match self.analysis.pile.profile.layered_band {
            Some(band) => format!("layered from {} to {} of L", band.from, band.to),
            None => "none".into(),
        };
        let mut text = format!(
            "{}: {} ({})\n  wavelength   {wavelength}\n  layers       {} {pairs} per \
             vertical\n  kink speed   {kink}\n  band         {band}\n",
            self.source,
            self.verdict.name(),
            self.model,
            number(self.layer_pairs),
        );
        if assumed {
            text += "  cells        1 by 1, assumed (no summary.json beside the array): give \
                     --dx and --dz\n";
        } else if !lattice {
            text += &format!(
                "  cells        dx = {}, dz = {}, from {}\n",
                self.resolution.dx, self.resolution.dz, self.resolution.source
            );
        }
        text + "  (--json for the whole analysis)\n"
    }
}

/// A number to four significant figures, as a reader wants it (`97.25`, `2.407`, `0.2034`).
fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}
