//! `strata._strata`: the Python module's native part (docs/python.md). It calls the same
//! library as the command line (the `strata` crate's `run`, `analyze` and `theory`, the
//! models of `strata-core`, the files of `strata-files`); nothing shells out. Runs release
//! the GIL and watch for Ctrl-C, which stops them after their step.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use strata_core::continuum::{Continuum as ContinuumModel, ContinuumStop};
use strata_core::lattice::{Lattice as LatticeModel, LatticeStop};
use strata_files::config::{Model, RunConfig};
use strata_files::npy::{self, Dtype};

pyo3::create_exception!(
    strata,
    ConfigError,
    PyValueError,
    "A run configuration that is not valid. The message is the command line's: it names \
     the file (or `<dict>`, `<string>`), the key and what is accepted."
);

/// A Python value as a TOML value: bool, int, float, str, list or tuple, dict.
fn to_toml(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = value.downcast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if let Ok(s) = value.downcast::<PyString>() {
        return Ok(toml::Value::String(s.extract()?));
    }
    if let Ok(d) = value.downcast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            table.insert(k.extract::<String>()?, to_toml(&v)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> = value.try_iter()?.map(|v| to_toml(&v?)).collect();
        return Ok(toml::Value::Array(items?));
    }
    // NumPy scalars and the like: as an integer, else as a float.
    if let Ok(i) = value.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "{}: not a value of a run file (bool, int, float, str, list or dict)",
        value.repr()?
    )))
}

/// The `--set` overrides of a `set=` dict: `{"lattice.N1": 5}` gives `lattice.N1=5`.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    set.iter()
        .map(|(k, v)| Ok(format!("{}={}", k.extract::<String>()?, to_toml(&v)?)))
        .collect()
}

/// A run configuration from a path (str or os.PathLike), the text of a run file (a str with
/// a newline or an `=`), or a dict shaped like the file; with `set=` overrides. Returns it
/// with the name messages give it.
fn config_of(
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<(RunConfig, String)> {
    let overrides = overrides(set)?;
    let error = |e: strata_files::config::ConfigError| ConfigError::new_err(e.to_string());
    if let Ok(d) = config.downcast::<PyDict>() {
        let toml::Value::Table(table) = to_toml(d.as_any())? else {
            unreachable!("a dict is a table")
        };
        let name = "<dict>";
        return Ok((
            RunConfig::from_table(name, table, &overrides).map_err(error)?,
            name.into(),
        ));
    }
    if let Ok(text) = config.downcast::<PyString>() {
        let text: String = text.extract()?;
        let text = text.as_str();
        if text.contains('\n') || text.contains('=') {
            let name = "<string>";
            return Ok((
                RunConfig::parse(name, text, &overrides).map_err(error)?,
                name.into(),
            ));
        }
    }
    let path: PathBuf = config.extract().map_err(|_| {
        PyTypeError::new_err("config: a path, the text of a run file, or a dict shaped like one")
    })?;
    let name = path.display().to_string();
    Ok((RunConfig::load(&path, &overrides).map_err(error)?, name))
}

/// Runs `work` on a thread of its own while this one waits without the GIL, looking for
/// Ctrl-C every 50 ms: on `KeyboardInterrupt` the work is asked to stop after its step
/// (what a first Ctrl-C does on the command line) and the error raised. The interrupted
/// work is waited for up to `patience` (it writes what it reached); past that it is left to
/// finish on its own, and `abandoned` runs on its result (removing what nobody will read).
fn released<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
    patience: Duration,
    abandoned: impl FnOnce(T) + Send + 'static,
) -> PyResult<T> {
    use std::sync::atomic::AtomicBool;
    use std::sync::{Arc, Mutex};
    let token = Arc::new(AtomicBool::new(false));
    let stop = Arc::clone(&token);
    // The result, and whether this thread has stopped waiting for it.
    let slot: Arc<Mutex<(Option<T>, bool)>> = Arc::new(Mutex::new((None, false)));
    let (sender, receiver) = mpsc::channel::<()>();
    let receiver = Mutex::new(receiver);
    let worker_slot = Arc::clone(&slot);
    let worker = std::thread::spawn(move || {
        let value = strata::interrupt::with_token(token, work);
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
                let Err(interrupt) = py.check_signals() else {
                    continue;
                };
                stop.store(true, Ordering::SeqCst);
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

/// A private folder for a run that writes nothing where the caller can see it.
fn scratch_folder() -> PathBuf {
    static COUNT: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "strata-python-{}-{}",
        std::process::id(),
        COUNT.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Python's `json.loads` of a JSON value.
fn json_to_py(py: Python<'_>, value: &serde_json::Value) -> PyResult<PyObject> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn runtime(e: anyhow::Error) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}"))
}

/// The columns of a CSV file of numbers (`profile.csv`, `series.csv`) as a dict of NumPy
/// arrays, by header.
fn csv_columns(py: Python<'_>, path: &Path) -> PyResult<PyObject> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot read {}: {e}", path.display())))?;
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for line in lines {
        for (column, field) in columns.iter_mut().zip(line.split(',')) {
            column.push(field.parse().unwrap_or(f64::NAN));
        }
    }
    let dict = PyDict::new(py);
    for (name, column) in names.into_iter().zip(columns) {
        dict.set_item(name, column.into_pyarray(py))?;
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
    /// The kink's front against time, as series.csv: a dict of arrays (`step`, `front` for
    /// the lattice; `t`, `front`, `segregation_front` for the continuum).
    #[pyo3(get)]
    series: PyObject,
    /// The run folder, or None for a run that wrote none.
    #[pyo3(get)]
    folder: Option<PathBuf>,
}

impl Run {
    fn read(py: Python<'_>, folder: &Path, keep: bool) -> PyResult<Run> {
        let summary_path = folder.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).map_err(|e| {
            PyRuntimeError::new_err(format!("cannot read {}: {e}", summary_path.display()))
        })?;
        let summary = py.import("json")?.call_method1("loads", (text,))?.unbind();
        let profile = folder.join("profile.csv");
        Ok(Run {
            summary,
            pile: npy_array(py, &folder.join("pile.npy"))?,
            deposit: npy_array(py, &folder.join("deposit.npy"))?,
            profile: if profile.is_file() {
                Some(csv_columns(py, &profile)?)
            } else {
                None
            },
            series: csv_columns(py, &folder.join("series.csv"))?,
            folder: keep.then(|| folder.to_path_buf()),
        })
    }
}

#[pymethods]
impl Run {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let summary = self.summary.bind(py);
        let verdict = summary.get_item("verdict")?;
        Ok(match &self.folder {
            Some(folder) => format!("<strata.Run {verdict} in {}>", folder.display()),
            None => format!("<strata.Run {verdict}>"),
        })
    }
}

/// Runs a configuration: a path to a run file, the text of one, or a dict shaped like it
/// (`{"lattice": {...}, "stop": {...}}`); `set` overrides keys (`{"lattice.N1": 5}`).
/// With `out`, writes the run folder `strata run` writes there (refusing a non-empty
/// folder unless `force`); without, leaves nothing behind (the run is written to a private
/// temporary folder, read back and removed). Returns a `Run`. Raises
/// `ConfigError` for a bad configuration and `KeyboardInterrupt` on Ctrl-C (the run stops
/// after its step; with `out`, its folder holds what it reached and a checkpoint).
#[pyfunction]
#[pyo3(signature = (config, set = None, out = None, force = false))]
fn run(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
    out: Option<PathBuf>,
    force: bool,
) -> PyResult<Run> {
    let (config, name) = config_of(config, set)?;
    let keep = out.is_some();
    let folder = out.unwrap_or_else(scratch_folder);
    let settings = strata::run::Settings {
        config,
        config_file: PathBuf::from(name),
        out: folder.clone(),
        force,
    };
    let command = vec!["python".to_string(), "strata.run".to_string()];
    // A run with a folder of its own writes what it reached on Ctrl-C (up to a second on
    // the largest runs); a private one is left to finish and removes its folder itself.
    let patience = Duration::from_secs(if keep { 30 } else { 0 });
    let scratch = (!keep).then(|| folder.clone());
    let result = released(
        py,
        move || {
            strata::run::run_quietly(&settings, strata::run::memory_budget(), &command)
                .map(|finished| finished.interrupted)
        },
        patience,
        move |_| {
            if let Some(folder) = scratch {
                let _ = std::fs::remove_dir_all(folder);
            }
        },
    );
    let outcome = match result {
        Ok(Ok(false)) => Run::read(py, &folder, keep),
        Ok(Ok(true)) => Err(PyKeyboardInterrupt::new_err("the run was interrupted")),
        Ok(Err(e)) => Err(runtime(e)),
        Err(interrupt) => Err(interrupt),
    };
    if !keep {
        let _ = std::fs::remove_dir_all(&folder);
    }
    outcome
}

/// The `Run` of a run folder that `strata run` (or `strata.run(..., out=...)`) wrote.
#[pyfunction]
fn load(py: Python<'_>, folder: PathBuf) -> PyResult<Run> {
    Run::read(py, &folder, true)
}

/// The analysis `strata analyze` prints, as a dict: of a run folder or a .npy file (a
/// path), or of an array (`numpy.uint8 [height, L]` as pile.npy, `numpy.float32 [rows,
/// cells]` as deposit.npy).
#[pyfunction]
fn analyze(py: Python<'_>, pile: &Bound<'_, PyAny>) -> PyResult<PyObject> {
    let value = if let Ok(array) = pile.downcast::<numpy::PyArray2<u8>>() {
        let shape = array.shape().to_vec();
        let data = array
            .to_vec()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let array = npy::Array {
            dtype: Dtype::U8,
            shape,
            data,
        };
        strata::analyze::analyze_array(&array).map_err(runtime)?
    } else if let Ok(array) = pile.downcast::<numpy::PyArray2<f32>>() {
        let shape = array.shape().to_vec();
        let values = array
            .to_vec()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let array = npy::Array {
            dtype: Dtype::F32,
            shape,
            data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        };
        strata::analyze::analyze_array(&array).map_err(runtime)?
    } else if let Ok(path) = pile.extract::<PathBuf>() {
        strata::analyze::analyze(&path).map_err(runtime)?
    } else {
        return Err(PyTypeError::new_err(
            "analyze: a run folder or .npy path, or a 2-D numpy.uint8 or numpy.float32 array",
        ));
    };
    json_to_py(py, &value)
}

/// The resolved configuration, every default filled in, as a dict (what config.toml
/// holds); raises `ConfigError` for a bad one.
#[pyfunction]
#[pyo3(signature = (config, set = None))]
fn check(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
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
    set: Option<&Bound<'_, PyDict>>,
    v_up: Option<f64>,
    theta0: Option<f64>,
) -> PyResult<PyObject> {
    let loaded = config.map(|c| config_of(c, set)).transpose()?;
    let config = loaded.as_ref().map(|(c, name)| (c, name.as_str()));
    let (value, _) = strata::theory::predictions(config, v_up, theta0)
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    json_to_py(py, &value)
}

/// The lattice model, stepped from Python: `step(n)`, then `heights`, `pile`, `rolling`.
/// For watching a pile grow in a notebook; `strata.run` is the way to a run folder.
#[pyclass(module = "strata")]
struct Lattice {
    model: LatticeModel,
    stop: LatticeStop,
}

#[pymethods]
impl Lattice {
    #[new]
    #[pyo3(signature = (config, set = None))]
    fn new(config: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        match config_of(config, set)?.0.into_model() {
            Model::Lattice { params, stop } => Ok(Lattice {
                model: LatticeModel::new(params),
                stop,
            }),
            Model::Continuum { .. } => Err(ConfigError::new_err(
                "a continuum configuration: use strata.Continuum",
            )),
        }
    }

    /// Pours and rolls `n` steps (the GIL released; Ctrl-C stops between steps). Returns
    /// the steps taken so far.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        let mut left = n;
        while left > 0 {
            let chunk = left.min(10_000);
            let model = &mut self.model;
            py.allow_threads(|| (0..chunk).for_each(|_| model.step()));
            left -= chunk;
            py.check_signals()?;
        }
        Ok(self.model.steps())
    }

    /// Whether the configuration's stop is reached.
    #[getter]
    fn done(&self) -> bool {
        self.model.stop_reason(&self.stop).is_some()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.model.steps()
    }

    /// The height of every column, `numpy.uint32 [L]`.
    #[getter]
    fn heights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let l = self.model.params().columns;
        PyArray1::from_slice(py, &self.model.pile().heights()[..l])
    }

    /// The static pile, `numpy.uint8 [height, L]` as pile.npy.
    #[getter]
    fn pile<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pile = self.model.pile();
        let shape = [pile.max_height() as usize, pile.columns()];
        Ok(PyArray1::from_vec(py, pile.to_raster())
            .reshape(shape)?
            .into_any())
    }

    /// The rolling grains of every column, `numpy.uint32 [L, K]` (for two species: small,
    /// large).
    #[getter]
    fn rolling<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let params = self.model.params();
        let shape = [params.columns, params.species()];
        Ok(PyArray1::from_slice(py, self.model.rolling())
            .reshape(shape)?
            .into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "<strata.Lattice L={}, step {}, height at column 1 {}>",
            self.model.params().columns,
            self.model.steps(),
            self.model.pile().heights()[0]
        )
    }
}

/// The continuum model, stepped from Python: `step(n)`, then `h`, `R1`, `R2`, `phi1`,
/// `time`, `deposit`.
#[pyclass(module = "strata")]
struct Continuum {
    model: ContinuumModel,
    stop: ContinuumStop,
}

#[pymethods]
impl Continuum {
    #[new]
    #[pyo3(signature = (config, set = None))]
    fn new(config: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        match config_of(config, set)?.0.into_model() {
            Model::Continuum { params, stop } => Ok(Continuum {
                model: ContinuumModel::new(params),
                stop,
            }),
            Model::Lattice { .. } => Err(ConfigError::new_err(
                "a lattice configuration: use strata.Lattice",
            )),
        }
    }

    /// Takes `n` time steps, none past the configuration's `stop.time` (the GIL released;
    /// Ctrl-C stops between steps). Returns the time reached.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<f64> {
        let end = self.stop.time();
        let mut left = n;
        while left > 0 && self.model.time() < end {
            let chunk = left.min(1000);
            let model = &mut self.model;
            py.allow_threads(|| {
                for _ in 0..chunk {
                    if model.time() >= end {
                        break;
                    }
                    model.step_towards(end);
                }
            });
            left -= chunk;
            py.check_signals()?;
        }
        Ok(self.model.time())
    }

    /// Whether `stop.time` is reached.
    #[getter]
    fn done(&self) -> bool {
        self.model.time() >= self.stop.time()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.model.time()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.model.steps()
    }

    /// The cell centres, `numpy.float64 [cells]`.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.model.params().cells;
        PyArray1::from_vec(py, (0..n).map(|i| self.model.x(i)).collect())
    }

    /// The height of the pile, `numpy.float64 [cells]`.
    #[getter]
    fn h<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.h())
    }

    /// The thickness of the rolling small grains.
    #[getter(R1)]
    fn r1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.r1())
    }

    /// The thickness of the rolling large grains.
    #[getter(R2)]
    fn r2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.r2())
    }

    /// The composition of the surface, the fraction of small grains.
    #[getter]
    fn phi1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.phi1())
    }

    /// The deposit so far, `numpy.float32 [rows, cells]` as deposit.npy.
    #[getter]
    fn deposit<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let dz = self.model.params().deposit_dz;
        let deposit = self.model.deposit();
        let rows = deposit.rows(dz);
        let shape = [rows, self.model.params().cells];
        Ok(PyArray1::from_vec(py, deposit.raster(dz, rows))
            .reshape(shape)?
            .into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "<strata.Continuum {} cells, t = {}, {} steps>",
            self.model.params().cells,
            self.model.time(),
            self.model.steps()
        )
    }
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
    Ok(())
}
