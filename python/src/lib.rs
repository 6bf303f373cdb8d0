//! `strata._strata`: the Python module's native part (docs/python.md). It calls the same
//! library as the command line (the `strata-app` crate's `run`, `analyze` and `theory`,
//! the models of `strata-core`, the files of `strata-files`); nothing shells out. Runs
//! release the GIL and watch for Ctrl-C, which sets the run's cancel token: it stops after
//! its step. A run without `out` is kept in memory (`run_in_memory`).

mod config;
mod stepped;

use config::*;
use stepped::*;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyKeyboardInterrupt, PyRuntimeError, PyTypeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use strata_app::interrupt::Cancel;
use strata_app::progress::{Progress, Report};
use strata_app::run::{memory_budget, run_in_memory, run_watched, Ended, Outcome, Settings, Watch};
use strata_core::continuum::{Continuum as ContinuumModel, ContinuumStop};
use strata_core::lattice::{Lattice as LatticeModel, LatticeStop};
use strata_files::config::{ModelConfig, RunConfig};
use strata_files::npy::{self, Dtype};
use strata_files::table::{self, Profile, Table};

pyo3::create_exception!(
    strata,
    ConfigError,
    PyValueError,
    "A run configuration that is not valid. The message is the command line's: it names \
     the file (or `<dict>`, `<string>`), the key and what is accepted."
);

/// Runs `work` on a thread of its own while this one waits without the GIL, looking for
/// Ctrl-C every 50 ms and calling `tick` (the progress display): on `KeyboardInterrupt`, or
/// an error from `tick`, the work is asked to stop after its step (what a first Ctrl-C
/// does on the command line) and the error raised. The interrupted work is waited for up
/// to `patience` (it writes what it reached); past that it is left to finish on its own,
/// and `abandoned` runs on its result (removing what nobody will read).
fn released<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> T + Send + 'static,
    patience: Duration,
    abandoned: impl FnOnce(T) + Send + 'static,
    tick: &mut dyn FnMut(Python<'_>) -> PyResult<()>,
) -> PyResult<T> {
    use std::sync::{Arc, Mutex};
    let cancel = Cancel::new();
    let stop = cancel.clone();
    // The result, and whether this thread has stopped waiting for it.
    let slot: Arc<Mutex<(Option<T>, bool)>> = Arc::new(Mutex::new((None, false)));
    let (sender, receiver) = mpsc::channel::<()>();
    let receiver = Mutex::new(receiver);
    let worker_slot = Arc::clone(&slot);
    let worker = std::thread::spawn(move || {
        let value = work(&cancel);
        let mut slot = worker_slot.lock().unwrap_or_else(|e| e.into_inner());
        if slot.1 {
            drop(slot);
            abandoned(value);
        } else {
            slot.0 = Some(value);
            let _ = sender.send(());
        }
    });
    let wait = |timeout: Duration| {
        let receiver = receiver.lock().unwrap_or_else(|e| e.into_inner());
        receiver.recv_timeout(timeout)
    };
    let take = |slot: &Arc<Mutex<(Option<T>, bool)>>| {
        slot.lock().unwrap_or_else(|e| e.into_inner()).0.take()
    };
    loop {
        match py.allow_threads(|| wait(Duration::from_millis(50))) {
            Ok(()) => {
                let _ = worker.join();
                return take(&slot)
                    .ok_or_else(|| PyRuntimeError::new_err("the run stopped without a result"));
            }
            Err(RecvTimeoutError::Timeout) => {
                let Err(interrupt) = py.check_signals().and_then(|()| tick(py)) else {
                    continue;
                };
                stop.cancel();
                if py.allow_threads(|| wait(patience)).is_ok() {
                    let _ = worker.join();
                    return Err(interrupt);
                }
                let mut guard = slot.lock().unwrap_or_else(|e| e.into_inner());
                guard.1 = true;
                if guard.0.is_some() {
                    // It finished just now, before it could see that it was abandoned.
                    drop(guard);
                    let _ = worker.join();
                }
                return Err(interrupt);
            }
            Err(RecvTimeoutError::Disconnected) => {
                let _ = worker.join();
                return Err(PyRuntimeError::new_err("the run stopped without a result"));
            }
        }
    }
}

/// Python's `json.loads` of a JSON value.
fn json_to_py(py: Python<'_>, value: &serde_json::Value) -> PyResult<PyObject> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn runtime(e: anyhow::Error) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}"))
}

/// The columns of a table of the run (`profile.csv`, `series.csv`) as a dict of NumPy
/// arrays, by header: `numpy.int64` for the columns named in `integers` (counts such as
/// `step`), `numpy.float64` for the others.
fn table_columns(py: Python<'_>, path: &Path, integers: &[&str]) -> PyResult<PyObject> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot read {}: {e}", path.display())))?;
    let table = Table::read(&text)
        .map_err(|e| PyRuntimeError::new_err(format!("{}: {e}", path.display())))?;
    let columns = table.names.iter().map(String::as_str).zip(table.columns);
    columns_dict(py, columns, integers)
}

/// Named columns of numbers as a dict of NumPy arrays, those named in `integers` as
/// `numpy.int64` (exact: they are counts, far below 2^53).
fn columns_dict<'a>(
    py: Python<'_>,
    columns: impl IntoIterator<Item = (&'a str, Vec<f64>)>,
    integers: &[&str],
) -> PyResult<PyObject> {
    let dict = PyDict::new(py);
    for (name, column) in columns {
        if integers.contains(&name) {
            let values: Vec<i64> = column.iter().map(|&x| x as i64).collect();
            dict.set_item(name, values.into_pyarray(py))?;
        } else {
            dict.set_item(name, column.into_pyarray(py))?;
        }
    }
    Ok(dict.into_any().unbind())
}

/// A `.npy` file of the run as a NumPy array (its data moved, not copied, where it is bytes).
fn npy_array(py: Python<'_>, path: &Path) -> PyResult<Option<PyObject>> {
    if !path.is_file() {
        return Ok(None);
    }
    let file = std::fs::File::open(path)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot open {}: {e}", path.display())))?;
    let array = npy::read(&mut std::io::BufReader::new(file))
        .map_err(|e| PyRuntimeError::new_err(format!("{}: {e}", path.display())))?;
    let shape = array.shape.clone();
    let object = match array.dtype {
        Dtype::U8 => PyArray1::from_vec(py, array.data)
            .reshape(shape)?
            .into_any()
            .unbind(),
        Dtype::F32 => PyArray1::from_vec(py, array.to_f32())
            .reshape(shape)?
            .into_any()
            .unbind(),
    };
    Ok(Some(object))
}

/// A run: what `strata run` writes, as Python objects.
#[pyclass(module = "strata", frozen)]
struct Run {
    /// What summary.json holds, as a dict.
    #[pyo3(get)]
    summary: PyObject,
    /// The lattice pile, `numpy.uint8 [height, L]` as pile.npy (0 empty, 1 small, 2 large,
    /// 3 substrate, row 0 the bottom); None for a continuum run.
    #[pyo3(get)]
    pile: Option<PyObject>,
    /// The continuum deposit, `numpy.float32 [rows, cells]` as deposit.npy (phi1 per row,
    /// NaN above the pile); None for a lattice run.
    #[pyo3(get)]
    deposit: Option<PyObject>,
    /// The continuum profile at the end: a dict of arrays x, h, R1, R2, phi1, theta; None
    /// for a lattice run.
    #[pyo3(get)]
    profile: Option<PyObject>,
    /// The kink's front against time, as series.csv: a dict of arrays (for the lattice
    /// `step` and `front`, the column from 1 or 0, as `numpy.int64`; for the continuum `t`,
    /// `front`, `segregation_front` as `numpy.float64`).
    #[pyo3(get)]
    series: PyObject,
    /// The run folder, a `pathlib.Path`, or None for a run that wrote none.
    #[pyo3(get)]
    folder: Option<PyObject>,
}

impl Run {
    fn read(py: Python<'_>, folder: &Path, keep: bool) -> PyResult<Run> {
        let summary_path = folder.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).map_err(|e| {
            PyRuntimeError::new_err(format!("cannot read {}: {e}", summary_path.display()))
        })?;
        let summary = py.import("json")?.call_method1("loads", (text,))?.unbind();
        let profile = folder.join("profile.csv");
        let kept = if keep {
            Some(py.import("pathlib")?.call_method1("Path", (folder,))?)
        } else {
            None
        };
        let pile = npy_array(py, &folder.join("pile.npy"))?;
        // A lattice's series counts steps and columns; a continuum's are times and lengths.
        let integers: &[&str] = match pile {
            Some(_) => &["step", "front"],
            None => &[],
        };
        Ok(Run {
            summary,
            pile,
            deposit: npy_array(py, &folder.join("deposit.npy"))?,
            profile: if profile.is_file() {
                Some(table_columns(py, &profile, &[])?)
            } else {
                None
            },
            series: table_columns(py, &folder.join("series.csv"), integers)?,
            folder: kept.map(Bound::unbind),
        })
    }

    /// The `Run` of a run's result in memory, `folder` where it wrote one: the arrays
    /// its files would hold, element for element.
    fn of(py: Python<'_>, outcome: Outcome, folder: Option<&Path>) -> PyResult<Run> {
        let text = outcome
            .summary
            .to_json_string()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let summary = py.import("json")?.call_method1("loads", (text,))?.unbind();
        let folder = match folder {
            Some(folder) => Some(
                py.import("pathlib")?
                    .call_method1("Path", (folder,))?
                    .unbind(),
            ),
            None => None,
        };
        Ok(match outcome.ended {
            Ended::Lattice { lattice, fronts } => {
                let pile = lattice.pile();
                let shape = [pile.max_height() as usize, pile.columns()];
                let array = PyArray1::from_vec(py, pile.to_raster()).reshape(shape)?;
                let steps = (1..=fronts.0.len()).map(|k| k as f64).collect();
                let front = fronts.0.iter().map(|&f| f64::from(f)).collect();
                let columns = table::LATTICE_SERIES.into_iter().zip([steps, front]);
                Run {
                    summary,
                    pile: Some(array.into_any().unbind()),
                    deposit: None,
                    profile: None,
                    series: columns_dict(py, columns, &table::LATTICE_SERIES)?,
                    folder,
                }
            }
            Ended::Continuum { continuum, fronts } => {
                let dz = continuum.params().deposit_dz;
                let deposit = continuum.deposit();
                let rows = deposit.rows(dz);
                let array = PyArray1::from_vec(py, deposit.raster(dz, rows))
                    .reshape([rows, deposit.cells()])?;
                let profile = Profile::of(&continuum);
                let profile = table::PROFILE
                    .into_iter()
                    .zip(profile.columns().map(<[f64]>::to_vec));
                let series = [
                    fronts.kink.times,
                    fronts.kink.fronts,
                    fronts.segregation.positions,
                ];
                Run {
                    summary,
                    pile: None,
                    deposit: Some(array.into_any().unbind()),
                    profile: Some(columns_dict(py, profile, &[])?),
                    series: columns_dict(py, table::CONTINUUM_SERIES.into_iter().zip(series), &[])?,
                    folder,
                }
            }
        })
    }
}

#[pymethods]
impl Run {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let summary = self.summary.bind(py);
        let verdict = summary.get_item("verdict")?;
        Ok(match &self.folder {
            Some(folder) => format!("<strata.Run {verdict} in {}>", folder.bind(py).str()?),
            None => format!("<strata.Run {verdict}>"),
        })
    }
}

/// Runs a configuration: a path to a run file, the text of one, or a dict shaped like it
/// (`{"lattice": {...}, "stop": {...}}`); `set` overrides keys, as a dict
/// (`{"lattice.N1": 5}`) or as `--set` takes them (`["lattice.N1=5"]`).
/// With `out`, writes the run folder `strata run` writes there (a non-empty folder raises
/// `FileExistsError` unless `force=True`); without, writes nothing and draws no picture:
/// the run is kept in memory, and its summary lists no files, picture or frames.
/// `progress`: by default a progress display for runs that last over a second (a bar in a
/// notebook, a line on stderr), from the calling thread if it is the main one; `True`
/// from any thread; `False` none; or a callable, given a `strata.Progress` (`fraction`,
/// `step` or `time`, `elapsed`, `rate`, `left`, `detail`) every 50 ms or so while the run
/// goes on and once at its stop (an exception from it stops the run as Ctrl-C does).
/// Returns a `Run`. Raises `ConfigError` for a bad configuration and `KeyboardInterrupt` on
/// Ctrl-C (the run stops after its step; with `out`, its folder holds what it reached and
/// a checkpoint).
#[pyfunction]
#[pyo3(signature = (config, set = None, out = None, force = false, progress = None))]
fn run(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Run> {
    let (config, name) = config_of(config, set)?;
    if let Some(out) = &out {
        strata_app::output::check_writable(out, force)
            .map_err(|e| PyFileExistsError::new_err(in_python_terms(&format!("{e:#}"))))?;
    }
    let model = match config.model() {
        ModelConfig::Lattice { .. } => "lattice",
        ModelConfig::Continuum { .. } => "continuum",
    };
    // The display or callback (None for none), fed from the run's progress reports.
    let reporter = py
        .import("strata._progress")?
        .call_method1("reporter", (progress, model))?;
    let reporter = (!reporter.is_none()).then_some(reporter);
    let (sender, reports) = mpsc::channel::<Report>();
    let shown = match reporter {
        Some(_) => Progress::reporting(move |report| {
            let _ = sender.send(report);
        }),
        None => Progress::hidden(),
    };
    let command = vec!["python".to_string(), "strata.run".to_string()];
    // A run with a folder of its own writes what it reached on Ctrl-C (up to a second on
    // the largest runs); one kept in memory is dropped.
    let patience = Duration::from_secs(if out.is_some() { 30 } else { 0 });
    // The latest report, to the display, at every look for Ctrl-C.
    let mut tick = |_: Python<'_>| -> PyResult<()> {
        match (&reporter, reports.try_iter().last()) {
            (Some(reporter), Some(r)) => reporter
                .call_method1(
                    "update",
                    (r.fraction, r.done, r.seconds, r.rate, r.left, r.detail),
                )
                .map(drop),
            _ => Ok(()),
        }
    };
    let result = released(
        py,
        move |cancel| {
            let watch = Watch {
                progress: shown,
                memory: memory_budget(),
                cancel,
                command: &command,
                live: None,
            };
            match out {
                Some(out) => {
                    let settings = Settings {
                        config,
                        config_file: PathBuf::from(name),
                        out,
                        force,
                    };
                    run_watched(&settings, watch).map(|f| (f.outcome, Some(f.folder)))
                }
                None => run_in_memory(&config, &name, watch).map(|outcome| (outcome, None)),
            }
        },
        patience,
        drop,
        &mut tick,
    );
    let outcome = match result {
        Ok(Ok((outcome, _))) if outcome.interrupted => {
            Err(PyKeyboardInterrupt::new_err("the run was interrupted"))
        }
        Ok(Ok((outcome, folder))) => {
            tick(py).and_then(|()| Run::of(py, outcome, folder.as_deref()))
        }
        Ok(Err(e)) => Err(runtime(e)),
        Err(interrupt) => Err(interrupt),
    };
    // The display closed: at the stop, with the run's summary; else cleared.
    if let Some(reporter) = &reporter {
        let summary = outcome.as_ref().ok().map(|run| run.summary.bind(py));
        let closed = reporter.call_method1("close", (summary,));
        if outcome.is_ok() {
            closed?;
        }
    }
    outcome
}

/// The command line's advice in Python's terms: `force=True` for `--force`, `out=` for
/// `--out`.
fn in_python_terms(message: &str) -> String {
    message
        .replace("pass --force", "pass force=True")
        .replace("with --out", "with out=")
}

/// The `Run` of a run folder that `strata run` (or `strata.run(..., out=...)`) wrote.
#[pyfunction]
fn load(py: Python<'_>, folder: PathBuf) -> PyResult<Run> {
    Run::read(py, &folder, true)
}

/// The analysis `strata analyze` prints, as a dict: of a run folder or a .npy file (a
/// path), or of an array (`numpy.uint8 [height, L]` as pile.npy, `numpy.float32 [rows,
/// cells]` as deposit.npy, in any layout: Fortran order, a strided view, big-endian).
/// Raises `ValueError` for an array or file that holds no pile or deposit to analyse,
/// `FileNotFoundError` for a path that does not exist.
#[pyfunction]
fn analyze(py: Python<'_>, pile: &Bound<'_, PyAny>) -> PyResult<PyObject> {
    let analysis_error = |e: anyhow::Error| PyValueError::new_err(format!("{e:#}"));
    let value = if let Ok(array) = pile.downcast::<PyUntypedArray>() {
        strata_app::analyze::analyze_array(&c_ordered(py, array)?).map_err(analysis_error)?
    } else if let Ok(path) = pile.extract::<PathBuf>() {
        strata_app::analyze::analyze(&path).map_err(|e| {
            if path.exists() {
                analysis_error(e)
            } else {
                PyFileNotFoundError::new_err(format!("{e:#}"))
            }
        })?
    } else {
        return Err(PyTypeError::new_err(
            "analyze: a run folder or .npy path, or a 2-D numpy.uint8 or numpy.float32 array",
        ));
    };
    json_to_py(py, &value)
}

/// A NumPy array of `uint8` or `float32` as an `npy::Array`: its elements in C order,
/// native byte order, whatever its layout (NumPy copies where it must).
fn c_ordered(py: Python<'_>, array: &Bound<'_, PyUntypedArray>) -> PyResult<npy::Array> {
    let dtype = array.dtype();
    let wanted = match (dtype.kind(), dtype.itemsize()) {
        (b'u', 1) => "uint8",
        (b'f', 4) => "float32",
        _ => {
            return Err(PyTypeError::new_err(format!(
                "analyze: an array of {}; a pile is numpy.uint8 (as pile.npy), a deposit \
                 numpy.float32 (as deposit.npy)",
                dtype.str()?
            )))
        }
    };
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", wanted)?;
    kwargs.set_item("requirements", ["C", "A"])?;
    let array = py
        .import("numpy")?
        .call_method("require", (array,), Some(&kwargs))?;
    let shape = array.downcast::<PyUntypedArray>()?.shape().to_vec();
    if let Ok(pile) = array.downcast::<PyArrayDyn<u8>>() {
        let data = pile.readonly().as_slice()?.to_vec();
        return Ok(npy::Array {
            dtype: Dtype::U8,
            shape,
            data,
        });
    }
    let deposit = array.downcast::<PyArrayDyn<f32>>()?.readonly();
    let data = deposit.as_slice()?.iter().flat_map(|v| v.to_le_bytes());
    Ok(npy::Array {
        dtype: Dtype::F32,
        shape,
        data: data.collect(),
    })
}

/// The resolved configuration, every default filled in, as a dict (what config.toml
/// holds); raises `ConfigError` for a bad one.
#[pyfunction]
#[pyo3(signature = (config, set = None))]
fn check(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyObject> {
    let (config, _) = config_of(config, set)?;
    let value = serde_json::to_value(config.resolved()).map_err(|e| runtime(e.into()))?;
    json_to_py(py, &value)
}

/// The analytical predictions of paper section V for a configuration, as `strata theory
/// --json` prints them (a dict); without a configuration, the experiment of section V.C.
/// `v_up` (the kink's speed) and `theta0` (the pile's angle) stand in for measured values.
#[pyfunction]
#[pyo3(signature = (config = None, set = None, v_up = None, theta0 = None))]
fn theory(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyAny>>,
    v_up: Option<f64>,
    theta0: Option<f64>,
) -> PyResult<PyObject> {
    let loaded = config.map(|c| config_of(c, set)).transpose()?;
    let config = loaded.as_ref().map(|(c, name)| (c, name.as_str()));
    let (value, _) = strata_app::theory::predictions(config, v_up, theta0)
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    json_to_py(py, &value)
}

/// The colours of the command line's pictures of a lattice pile of `species` species,
/// `numpy.uint8 [2 species + 2, 3]` indexed by cell code: empty, each species (the
/// smallest first), substrate, then the rolling grains of each species. `colours()[pile]`
/// draws a pile as `pile.png` does.
#[pyfunction]
#[pyo3(signature = (species=2))]
fn colours(py: Python<'_>, species: i64) -> PyResult<PyObject> {
    use strata_core::lattice::{MAX_SPECIES, MIN_SPECIES};
    let species = usize::try_from(species)
        .ok()
        .filter(|k| (MIN_SPECIES..=MAX_SPECIES).contains(k))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "species: {species} is not from {MIN_SPECIES} to {MAX_SPECIES}"
            ))
        })?;
    let colours = strata_app::render::lattice_colours(species);
    let rows = colours.len();
    Ok(PyArray1::from_vec(py, colours.concat())
        .reshape([rows, 3])?
        .into_any()
        .unbind())
}

#[pymodule]
fn _strata(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Run>()?;
    m.add_class::<Lattice>()?;
    m.add_class::<Continuum>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(theory, m)?)?;
    m.add_function(wrap_pyfunction!(colours, m)?)?;
    Ok(())
}
