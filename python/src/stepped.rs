//! `strata.Lattice` and `strata.Continuum`: a model stepped from Python, a few steps at a
//! time, its state read as NumPy arrays.

use super::*;

/// The `n` of `step(n)`, refused below 0.
pub(super) fn step_count(n: i64) -> PyResult<u64> {
    u64::try_from(n).map_err(|_| PyValueError::new_err(format!("steps must be >= 0, not {n}")))
}

/// The lattice model, stepped from Python: `step(n)`, then `heights`, `pile`, `rolling`.
/// For watching a pile grow in a notebook; `strata.run` is the way to a run folder.
#[pyclass(module = "strata")]
pub(super) struct Lattice {
    model: LatticeModel,
    stop: LatticeStop,
}

#[pymethods]
impl Lattice {
    #[new]
    #[pyo3(signature = (config, set = None))]
    fn new(config: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        match config_of(config, set)?.0.into_model() {
            ModelConfig::Lattice { params, stop } => Ok(Lattice {
                model: LatticeModel::new(params),
                stop,
            }),
            ModelConfig::Continuum { .. } => Err(ConfigError::new_err(
                "a continuum configuration: use strata.Continuum",
            )),
        }
    }

    /// Pours and rolls up to `n` steps (`n >= 0`), none past the configuration's stop:
    /// as `strata.run` does, the stop is checked before each step, so stepping to `done`
    /// gives `strata.run`'s pile, and `step` once `done` does nothing. The GIL is released;
    /// Ctrl-C stops between steps. Returns the steps taken since the start.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        let mut left = step_count(n)?;
        let stop = self.stop;
        while left > 0 && !self.done() {
            let chunk = left.min(10_000);
            let model = &mut self.model;
            py.allow_threads(|| {
                for _ in 0..chunk {
                    if model.stop_reason(&stop).is_some() {
                        break;
                    }
                    model.step();
                }
            });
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
pub(super) struct Continuum {
    model: ContinuumModel,
    stop: ContinuumStop,
}

#[pymethods]
impl Continuum {
    #[new]
    #[pyo3(signature = (config, set = None))]
    fn new(config: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        match config_of(config, set)?.0.into_model() {
            ModelConfig::Continuum { params, stop } => Ok(Continuum {
                model: ContinuumModel::new(params),
                stop,
            }),
            ModelConfig::Lattice { .. } => Err(ConfigError::new_err(
                "a lattice configuration: use strata.Lattice",
            )),
        }
    }

    /// Takes up to `n` time steps (`n >= 0`), none past the configuration's `stop.time`
    /// (the GIL released; Ctrl-C stops between steps). Returns the time reached.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<f64> {
        let end = self.stop.time();
        let mut left = step_count(n)?;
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

    /// The simulated time reached, in the model's units (`stop.time` at the stop).
    #[getter]
    fn time(&self) -> f64 {
        self.model.time()
    }

    /// Time steps taken (their length adapts to the flow, so the time reached is `time`).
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
