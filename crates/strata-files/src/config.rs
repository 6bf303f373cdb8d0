//! Run files, in two stages: a TOML file (with `--set` overrides applied to it) is first
//! parsed into a raw table, then validated into a typed [`RunConfig`]. No model code ever
//! sees raw input, and every complaint names the file, the key and what is accepted.

use std::collections::BTreeSet;
use std::path::Path;

use serde::{Deserialize, Serialize};
use strata_core::continuum::{ContinuumParams, ContinuumSpec, ContinuumStop};
use strata_core::flow::{Boundary, InvalidParams, Regime};
use strata_core::lattice::{LatticeParams, LatticeSpec, LatticeStop, Pouring};
use thiserror::Error;

use crate::keys::{self, continuum as ck, lattice as lk, output as ok, Fallback};
use crate::reader::{describe, suggestion, Keys};

/// A bad run file or override.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// (The OS error is part of the message, not a source, so that it is said once.)
    #[error("{file}: cannot read it: {error}")]
    Read { file: String, error: std::io::Error },
    #[error("{file}: not valid TOML {message}")]
    Syntax { file: String, message: String },
    #[error("{file}: key `{key}`: {message}")]
    Key {
        file: String,
        key: String,
        message: String,
    },
    #[error("{file}: {message}")]
    File { file: String, message: String },
    #[error("--set {arg}: {message}")]
    Override { arg: String, message: String },
}

/// A validated run: the model with its parameters and stop limits, and output settings.
/// Only [`RunConfig::load`] and [`RunConfig::parse`] make one.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    model: ModelConfig,
    output: OutputOptions,
    warnings: Vec<String>,
}

/// Which model a run uses, with what it needs.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelConfig {
    Lattice {
        params: LatticeParams,
        stop: LatticeStop,
    },
    Continuum {
        params: ContinuumParams,
        stop: ContinuumStop,
    },
}

/// An interval between recordings: steps of the lattice, time of the continuum model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Every {
    Steps(u64),
    Time(f64),
}

/// When an animation records its frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FrameSchedule {
    /// `max_frames` frames evenly over the run (`"auto"`); the run works out the interval.
    Auto(Auto),
    /// Every so many steps or time units.
    Every(Every),
}

/// The word `"auto"` ([`keys::output::AUTO`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Auto {
    Auto,
}

/// The part of the pile `pile.png` or `deposit.png` draws (`output.window`), in the
/// model's units: the lattice's `columns` (from 1, both ends drawn) and `rows` (heights),
/// the continuum's `x` and `h`; a range left out is the whole pile's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PictureWindow {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<[u64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<[u64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h: Option<[f64; 2]>,
}

/// Settings of the pictures and animations a run writes (the `[output]` table; the keys
/// are described in [`keys::output`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputOptions {
    pub stretch: f64,
    pub picture_pixels: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames_every: Option<FrameSchedule>,
    pub frame_pixels: u32,
    pub max_frames: u32,
    pub frame_delay: u32,
    pub frame_pngs: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_every: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<Every>,
    pub pictures: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<PictureWindow>,
}

/// The resolved configuration as `config.toml` and `summary.json` hold it: every key of the
/// run file, defaults filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice: Option<ResolvedLattice>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuum: Option<ContinuumSpec>,
    pub stop: ResolvedStop,
    pub output: OutputOptions,
}

/// The `[lattice]` table, resolved: its keys as a run file writes them, `N1 .. NK` and
/// `s11 .. sKK` among them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResolvedLattice {
    pub columns: usize,
    pub regime: Regime,
    pub species: usize,
    pub epsilon: u32,
    pub substrate: u32,
    pub boundary: Boundary,
    pub pouring: Pouring,
    pub seed: u64,
    pub slope_noise: u32,
    /// `N1 .. NK` and `s11 .. sKK`, by name.
    #[serde(flatten)]
    pub counts: std::collections::BTreeMap<String, u32>,
}

impl ResolvedLattice {
    fn of(spec: &LatticeSpec) -> Self {
        let k = spec.pour.len();
        let mut counts = std::collections::BTreeMap::new();
        for (a, &n) in spec.pour.iter().enumerate() {
            counts.insert(lk::POUR[a].to_string(), n);
        }
        for (a, row) in spec.slopes.iter().enumerate() {
            for (b, &s) in row.iter().enumerate() {
                counts.insert(lk::SLOPES[a][b].to_string(), s);
            }
        }
        ResolvedLattice {
            columns: spec.columns,
            regime: spec.regime,
            species: k,
            epsilon: spec.epsilon,
            substrate: spec.substrate,
            boundary: spec.boundary,
            pouring: spec.pouring,
            seed: spec.seed,
            slope_noise: spec.slope_noise,
            counts,
        }
    }

    /// Grains poured per step, `N1 + ... + NK` (0 where a count is missing).
    pub fn flux(&self) -> u64 {
        lk::POUR[..self.species.min(lk::POUR.len())]
            .iter()
            .filter_map(|name| self.counts.get(*name))
            .map(|&n| u64::from(n))
            .sum()
    }
}

/// The `[stop]` table, resolved: the lattice's limits or the continuum's time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ResolvedStop {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_height: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
}

impl RunConfig {
    /// Reads, overrides and validates a run file. `overrides` are `key.path=value` strings
    /// (`--set lattice.N1=5`); the value is a TOML value, or a bare word taken as a string.
    pub fn load(path: &Path, overrides: &[String]) -> Result<RunConfig, ConfigError> {
        let file = path.display().to_string();
        if path.is_dir() {
            return Err(ConfigError::File {
                file,
                message: "is a folder, not a run file (a TOML file with a [lattice] or \
                          [continuum] table and a [stop] table)"
                    .into(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Read {
            file: file.clone(),
            error,
        })?;
        Self::parse(&file, &text, overrides)
    }

    /// As [`RunConfig::load`], from the text of a file named `file` in messages.
    pub fn parse(file: &str, text: &str, overrides: &[String]) -> Result<RunConfig, ConfigError> {
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ConfigError::Syntax {
                    file: file.to_string(),
                    message: syntax_message(&e),
                })?;
        Self::from_table(file, table, overrides)
    }

    /// As [`RunConfig::parse`], from the file's table already parsed (a sweep's base, once
    /// for all its points).
    pub fn from_table(
        file: &str,
        mut table: toml::Table,
        overrides: &[String],
    ) -> Result<RunConfig, ConfigError> {
        let mut overridden = BTreeSet::new();
        let models = |t: &toml::Table| MODELS.map(|m| t.contains_key(m));
        for arg in overrides {
            let before = models(&table);
            overridden.insert(apply_override(&mut table, arg)?);
            // A key of the other model's table: the --set is at fault, not the file.
            if before != [true; 2] && models(&table) == [true; 2] {
                let (had, added) = if before[0] {
                    (MODELS[0], MODELS[1])
                } else {
                    (MODELS[1], MODELS[0])
                };
                return Err(ConfigError::Override {
                    arg: arg.clone(),
                    message: format!(
                        "{file} describes a {had} run, which has no [{added}] keys (a run \
                         describes one model)"
                    ),
                });
            }
        }
        let source = Source {
            file,
            overridden: &overridden,
        };
        validate(&source, &table)
    }

    /// The model, with its parameters and stop.
    pub fn model(&self) -> &ModelConfig {
        &self.model
    }

    pub fn into_model(self) -> ModelConfig {
        self.model
    }

    /// The `[output]` table.
    pub fn output(&self) -> &OutputOptions {
        &self.output
    }

    /// Advice about parameters that are valid but break the paper's assumptions.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The resolved configuration: every key, defaults filled in.
    pub fn resolved(&self) -> Resolved {
        let (lattice, continuum, stop) = match &self.model {
            ModelConfig::Lattice { params, stop } => (
                Some(ResolvedLattice::of(params)),
                None,
                ResolvedStop {
                    max_height: stop.max_height(),
                    steps: stop.steps(),
                    time: None,
                },
            ),
            ModelConfig::Continuum { params, stop } => (
                None,
                Some(params.to_spec()),
                ResolvedStop {
                    max_height: None,
                    steps: None,
                    time: Some(stop.time()),
                },
            ),
        };
        Resolved {
            lattice,
            continuum,
            stop,
            output: self.output.clone(),
        }
    }

    /// The resolved configuration as TOML. Written beside a run's outputs, it reruns the
    /// run exactly.
    pub fn to_toml_string(&self) -> String {
        // Plain structs of numbers, strings and booleans always serialize, into a table
        // whose keys are sorted.
        match toml::Value::try_from(self.resolved()) {
            Ok(toml::Value::Table(table)) => table.to_string(),
            _ => String::new(),
        }
    }

    /// The resolved configuration as JSON, for `summary.json` and sweep columns.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self.resolved()).unwrap_or(serde_json::Value::Null)
    }

    /// An estimate of the memory the run needs, to be checked against what the machine
    /// has before it starts (not part of validation: a file valid on one machine is valid
    /// on every machine).
    pub fn memory_need(&self) -> MemoryNeed {
        match &self.model {
            ModelConfig::Lattice { params, stop } => {
                let per_column = 64u64;
                let bytes = (params.columns as u64)
                    .saturating_mul(per_column)
                    .saturating_add(grain_bound(params, stop).saturating_mul(4));
                MemoryNeed {
                    bytes,
                    what: format!(
                        "{} columns, up to {} grains",
                        params.columns,
                        grain_bound(params, stop)
                    ),
                    advice: fewer_grains(params, stop),
                }
            }
            ModelConfig::Continuum { params, stop } => {
                // The fields, and the deposit as exported: rows up to the mean height
                // poured plus the steepest slope over the length. Per cell: the fields and
                // scratch; per deposit row and cell, the raster and its picture (20 bytes).
                let poured = params.v * (params.r1_0 + params.r2_0) * stop.time();
                let top = poured / params.length + params.steepest_angle() * params.length;
                let rows = top / params.deposit_dz + 1.0;
                let bytes = params.cells as f64 * (160.0 + 20.0 * rows);
                MemoryNeed {
                    bytes: bytes.min(u64::MAX as f64) as u64,
                    what: format!(
                        "{} cells, a deposit of about {rows:.0} rows of continuum.deposit_dz = {}",
                        params.cells, params.deposit_dz
                    ),
                    advice: "use fewer cells or a larger deposit_dz".into(),
                }
            }
        }
    }
}

/// What a run needs of memory, in bytes and in words.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryNeed {
    pub bytes: u64,
    /// What makes it that large, for the message.
    pub what: String,
    /// What to do if it does not fit.
    pub advice: String,
}

impl MemoryNeed {
    /// The message when only `available` bytes can be had, or `None` if the run fits.
    pub fn refusal(&self, available: u64) -> Option<String> {
        (self.bytes > available).then(|| {
            format!(
                "this run would need about {:.1} MB ({}) but only {:.1} MB can be had; {}",
                self.bytes as f64 / 1e6,
                self.what,
                available as f64 / 1e6,
                self.advice
            )
        })
    }
}

/// The tables of the two models, of which a run file holds one.
const MODELS: [&str; 2] = ["lattice", "continuum"];

/// Applies one `key.path=value` override to the raw table; returns the dotted key.
pub(crate) fn apply_override(table: &mut toml::Table, arg: &str) -> Result<String, ConfigError> {
    let bad = |message: &str| ConfigError::Override {
        arg: arg.to_string(),
        message: message.to_string(),
    };
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE, for example lattice.N1=5"))?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(bad("the key must be a dotted path such as lattice.N1"));
    }
    let value = value.trim();
    let value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let (last, tables) = parts.split_last().ok_or_else(|| bad("empty key"))?;
    let mut here = table;
    for (depth, part) in tables.iter().enumerate() {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = entry
            .as_table_mut()
            .ok_or_else(|| bad(&format!("`{}` is not a table", parts[..=depth].join("."))))?;
    }
    here.insert(last.to_string(), value);
    Ok(key.to_string())
}

/// Where keys come from, for messages: the file, or the command line for overridden keys.
struct Source<'a> {
    file: &'a str,
    overridden: &'a BTreeSet<String>,
}

impl Source<'_> {
    fn key_error(&self, key: &str, message: String) -> ConfigError {
        // The override of the key, or of the table that holds it (`--set output.window=..`
        // for `output.window.columns`).
        let set = self.overridden.iter().find(|set| {
            key.strip_prefix(set.as_str())
                .is_some_and(|rest| rest.is_empty() || rest.starts_with('.'))
        });
        let file = match set {
            Some(set) => format!("{} (--set {set})", self.file),
            None => self.file.to_string(),
        };
        ConfigError::Key {
            file,
            key: key.to_string(),
            message,
        }
    }

    fn file_error(&self, message: String) -> ConfigError {
        ConfigError::File {
            file: self.file.to_string(),
            message,
        }
    }
}

impl Source<'_> {
    /// A run description the model refuses, said as the key of `table` at fault.
    fn invalid(&self, table: &str, error: InvalidParams) -> ConfigError {
        self.key_error(&format!("{table}.{}", error.key), error.message)
    }
}

/// One table of a run file, read key by key through the entries of [`keys`]; keys never
/// read are errors.
struct Section<'a> {
    source: &'a Source<'a>,
    name: &'static str,
    keys: Keys<'a>,
}

impl<'a> Section<'a> {
    fn new(source: &'a Source<'a>, name: &'static str, table: &'a toml::Table) -> Self {
        Section {
            source,
            name,
            keys: Keys::new(table),
        }
    }

    fn error(&self, key: &str, message: String) -> ConfigError {
        self.source
            .key_error(&format!("{}.{key}", self.name), message)
    }

    fn missing(&self, key: &str, accepted: &str) -> ConfigError {
        self.error(
            key,
            format!("is required ({accepted}) but missing from [{}]", self.name),
        )
    }

    /// An integer key, in its range but from `min`, if given.
    fn int_from(&mut self, key: &keys::Int, min: i64) -> Result<Option<i64>, ConfigError> {
        match self.keys.get(key.name) {
            None => Ok(None),
            Some(toml::Value::Integer(n)) if (min..=key.max).contains(n) => Ok(Some(*n)),
            Some(other) if key.word.is_some() => Err(self.error(
                key.name,
                format!("must be {}, got {}", key.accepted(), describe(other)),
            )),
            Some(other) => Err(self.error(
                key.name,
                format!(
                    "must be an integer from {min} to {}, got {}",
                    key.max,
                    describe(other)
                ),
            )),
        }
    }

    /// An integer key, if given.
    fn int(&mut self, key: &keys::Int) -> Result<Option<i64>, ConfigError> {
        self.int_from(key, key.min)
    }

    /// An integer key, or its default.
    fn int_value(&mut self, key: &keys::Int) -> Result<i64, ConfigError> {
        let given = self.int(key)?;
        self.or_default(key.name, given, key.default, || key.accepted())
    }

    /// `given`, or else the default of the key.
    fn or_default<T>(
        &self,
        name: &str,
        given: Option<T>,
        default: Fallback<T>,
        accepted: impl FnOnce() -> String,
    ) -> Result<T, ConfigError> {
        match (given, default) {
            (Some(x), _) | (None, Fallback::Value(x)) => Ok(x),
            (None, _) => Err(self.missing(name, &accepted())),
        }
    }

    /// A count (an integer key whose range keeps it below 2^31), or its default.
    fn count(&mut self, key: &keys::Int) -> Result<u32, ConfigError> {
        self.int_value(key).map(count)
    }

    /// A count named `name`, one of the keys a pattern entry (`N1 .. NK`) stands for.
    fn count_named(&mut self, key: &keys::Int, name: &'static str) -> Result<u32, ConfigError> {
        self.int_value(&keys::Int { name, ..*key }).map(count)
    }

    /// Fails on a key of a species above `species` (`N3` or `s13` in a run of two), which
    /// would otherwise be an unknown key.
    fn beyond_species(&self, species: usize) -> Result<(), ConfigError> {
        let above = |name: &str| {
            let names = keys::lattice::POUR
                .iter()
                .chain(keys::lattice::SLOPES.iter().flatten());
            names.clone().position(|n| *n == name).is_some_and(|_| {
                name.bytes()
                    .filter(u8::is_ascii_digit)
                    .any(|d| usize::from(d - b'0') > species)
            })
        };
        match self.keys.table_keys().find(|k| above(k)) {
            Some(key) => Err(self.error(
                key,
                format!(
                    "names a species above {species}, but species = {species}; set `species` \
                     to the number of species of the run, or remove the key"
                ),
            )),
            None => Ok(()),
        }
    }

    /// Whether key `name` holds the string `word` (read if so; else its entry reads it,
    /// naming `word` among what it accepts).
    fn word(&mut self, name: &'static str, word: &str) -> bool {
        let found = self.keys.peek(name).and_then(toml::Value::as_str) == Some(word);
        if found {
            self.keys.get(name);
        }
        found
    }

    /// A window key, if given: its two ranges, each if given, the first at most `width`.
    fn window(
        &mut self,
        key: &keys::Window,
        width: f64,
    ) -> Result<Option<[Option<[f64; 2]>; 2]>, ConfigError> {
        let Some(value) = self.keys.get(key.name) else {
            return Ok(None);
        };
        let Some(table) = value.as_table() else {
            return Err(self.error(
                key.name,
                format!("must be {}, got {}", key.accepted(), describe(value)),
            ));
        };
        let names = key.parts.map(|p| p.name);
        if let Some(unknown) = table.keys().find(|k| !names.contains(&k.as_str())) {
            return Err(self.error(
                &format!("{}.{unknown}", key.name),
                format!("unknown key; {} accepts {}", key.name, names.join(", ")),
            ));
        }
        let mut ranges = [None; 2];
        for (range, (part, max)) in ranges
            .iter_mut()
            .zip(key.parts.iter().zip([width, f64::INFINITY]))
        {
            let Some(value) = table.get(part.name) else {
                continue;
            };
            let number = |v: &toml::Value| match v {
                toml::Value::Integer(n) => Some(*n as f64),
                toml::Value::Float(x) if !part.integer => Some(*x),
                _ => None,
            };
            let pair = match value.as_array().map(Vec::as_slice) {
                Some([lo, hi]) => number(lo).zip(number(hi)),
                _ => None,
            };
            let max = max.min(part.max);
            let ordered = |lo: f64, hi: f64| if part.closed { lo <= hi } else { lo < hi };
            match pair {
                Some((lo, hi)) if lo >= part.min && hi <= max && ordered(lo, hi) => {
                    *range = Some([lo, hi]);
                }
                _ => {
                    let bound = match part.max_key {
                        Some(name) => format!(" ({name} = {max})"),
                        None => String::new(),
                    };
                    return Err(self.error(
                        &format!("{}.{}", key.name, part.name),
                        format!("must be {}{bound}, got {value}", part.accepted()),
                    ));
                }
            }
        }
        Ok(Some(ranges))
    }

    /// A number key, if given (integers are accepted as numbers).
    fn num(&mut self, key: &keys::Num) -> Result<Option<f64>, ConfigError> {
        let value = match self.keys.get(key.name) {
            None => return Ok(None),
            Some(toml::Value::Float(x)) => Some(*x),
            Some(toml::Value::Integer(n)) => Some(*n as f64),
            Some(_) => None,
        };
        match value {
            Some(x) if key.admits(x) => Ok(Some(x)),
            _ => {
                let got = self.keys.peek(key.name).map(describe).unwrap_or_default();
                Err(self.error(key.name, format!("must be {}, got {got}", key.accepted())))
            }
        }
    }

    /// A number key, or its default.
    fn num_value(&mut self, key: &keys::Num) -> Result<f64, ConfigError> {
        let given = self.num(key)?;
        self.or_default(key.name, given, key.default, || key.accepted())
    }

    fn boolean(&mut self, key: &keys::Bool) -> Result<bool, ConfigError> {
        let value = self
            .keys
            .boolean(key.name)
            .map_err(|m| self.error(key.name, m))?;
        Ok(value.unwrap_or(key.default))
    }

    /// A string key, one of its choices, or its default.
    fn choice(&mut self, key: &keys::Choice) -> Result<&'static str, ConfigError> {
        let value = self
            .keys
            .choice(key.name, key.choices)
            .map_err(|m| self.error(key.name, m))?;
        Ok(value.unwrap_or(key.default))
    }

    /// The `regime` key.
    fn regime(&mut self) -> Result<Regime, ConfigError> {
        Ok(match self.choice(&keys::REGIME)? {
            "thin" => Regime::Thin,
            _ => Regime::Thick,
        })
    }

    /// The `boundary` key.
    fn boundary(&mut self) -> Result<Boundary, ConfigError> {
        Ok(match self.choice(&keys::BOUNDARY)? {
            "open" => Boundary::Open,
            _ => Boundary::Wall,
        })
    }

    /// Fails on the first key of the table that is not one of `accepted`, before any key
    /// is read: a misspelt `s222` is then named as unknown, not taken for a missing `s22`.
    fn refuse_unknown(&self, accepted: &[&str]) -> Result<(), ConfigError> {
        let unknown = self.keys.table_keys().find(|key| !accepted.contains(key));
        let Some(key) = unknown else {
            return Ok(());
        };
        let hint = suggestion(key, accepted);
        Err(self.error(
            key,
            format!(
                "unknown key{hint}; [{}] accepts {}",
                self.name,
                accepted.join(", ")
            ),
        ))
    }

    /// Fails on the first key of the table that was never read.
    fn finish(self) -> Result<(), ConfigError> {
        match self.keys.unread() {
            None => Ok(()),
            Some((key, hint)) => Err(self.error(
                key,
                format!(
                    "unknown key{hint}; [{}] accepts {}",
                    self.name,
                    self.keys.known().join(", ")
                ),
            )),
        }
    }
}

/// The names of `keys`.
fn names(keys: &[keys::Key]) -> Vec<&'static str> {
    keys.iter().map(|k| k.name()).collect()
}

/// A TOML parser's complaint as a message: where (`at line 2, column 11:`), then its
/// diagram of the line with a caret under the fault and what it expected, each line
/// indented, so that the caret stays under the fault.
pub fn syntax_message(error: &toml::de::Error) -> String {
    let text = error.to_string();
    let text = text.trim_end();
    let text = text.strip_prefix("TOML parse error ").unwrap_or(text);
    let mut lines = text.lines();
    let mut message = lines.next().unwrap_or_default().to_string();
    message.push(':');
    for line in lines {
        message.push_str("\n    ");
        message.push_str(line);
    }
    message
}

/// The second stage: a raw table into a typed run.
fn validate(source: &Source, root: &toml::Table) -> Result<RunConfig, ConfigError> {
    const TABLES: [&str; 4] = ["lattice", "continuum", "stop", "output"];
    const SWEEP: [&str; 4] = ["sweep", "base", "axis", "point"];
    if let Some(table) = root.keys().find(|k| SWEEP.contains(&k.as_str())) {
        return Err(source.file_error(format!(
            "is a sweep file (it has [{table}]), not a run file: `strata sweep {}` runs it",
            source.file
        )));
    }
    for (key, value) in root {
        if !TABLES.contains(&key.as_str()) {
            return Err(source.key_error(
                key,
                "unknown table; a run file holds [lattice] or [continuum], [stop], and \
                 optionally [output]"
                    .to_string(),
            ));
        }
        if !value.is_table() {
            return Err(source.key_error(key, format!("must be a table, got {}", describe(value))));
        }
    }
    let table = |name: &str| root.get(name).and_then(toml::Value::as_table);
    let empty = toml::Table::new();
    let mut warnings = Vec::new();
    if root.is_empty() {
        return Err(source.file_error(
            "is empty: a run file holds a [lattice] or a [continuum] table, and a [stop] table \
             (examples/fig3a.toml is one)"
                .into(),
        ));
    }
    let (model_table, lattice) = match (table("lattice"), table("continuum")) {
        (Some(_), Some(_)) => {
            return Err(source.file_error(
                "holds both [lattice] and [continuum]: a run file describes one model".into(),
            ))
        }
        (None, None) => {
            return Err(source.file_error(
                "no [lattice] or [continuum] table: a run file must describe a model".into(),
            ))
        }
        (Some(lattice), None) => (lattice, true),
        (None, Some(continuum)) => (continuum, false),
    };
    let stop = table("stop")
        .ok_or_else(|| source.file_error("no [stop] table: say when the run ends".into()))?;
    let model = if lattice {
        let (params, stop) = validate_lattice(source, model_table, stop, &mut warnings)?;
        ModelConfig::Lattice { params, stop }
    } else {
        let (params, stop) = validate_continuum(source, model_table, stop, &mut warnings)?;
        ModelConfig::Continuum { params, stop }
    };
    let width = match &model {
        ModelConfig::Lattice { params, .. } => params.columns as f64,
        ModelConfig::Continuum { params, .. } => params.length,
    };
    let output = validate_output(source, table("output").unwrap_or(&empty), lattice, width)?;
    Ok(RunConfig {
        model,
        output,
        warnings,
    })
}

/// Whether a key was given another value than its default (a resolved file writes every
/// default: the default given is as good as none).
fn not_default<T: PartialEq>(given: Option<T>, default: Fallback<T>) -> bool {
    match (given, default) {
        (Some(x), Fallback::Value(d)) => x != d,
        (given, _) => given.is_some(),
    }
}

/// Warnings for valid runs outside the paper's assumptions: `epsilon` given in thin flow
/// other than its default (`thin_epsilon`), and each of the paper's inequalities (`where`
/// it states them) that does not hold.
fn warn_unmet_assumptions(
    warnings: &mut Vec<String>,
    table: &str,
    thin_epsilon: bool,
    inequalities: [(bool, &str); 2],
    place: &str,
) {
    if thin_epsilon {
        warnings.push(format!(
            "{table}.epsilon is ignored in thin flow (it sets percolation in thick flow)"
        ));
    }
    for (holds, text) in inequalities {
        if !holds {
            warnings.push(format!(
                "the paper assumes {text} ({place}); this run does not"
            ));
        }
    }
}

fn count(n: i64) -> u32 {
    // Validated ranges keep every count below 2^31.
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn validate_lattice(
    source: &Source,
    table: &toml::Table,
    stop_table: &toml::Table,
    warnings: &mut Vec<String>,
) -> Result<(LatticeParams, LatticeStop), ConfigError> {
    let mut t = Section::new(source, "lattice", table);
    // The species first, which name the keys accepted: a misspelt `colums` is then named
    // as unknown, not taken for a missing `columns`.
    let species = t.int_value(&lk::SPECIES)? as usize;
    t.beyond_species(species)?;
    // The keys in the registry's order, `N1 .. NK` and `s11 .. sKK` spelt out.
    let mut accepted = Vec::new();
    for key in lk::SECTION.keys {
        match key.name() {
            name if name == lk::N_A.name => accepted.extend(&lk::POUR[..species]),
            name if name == lk::S_AB.name => {
                accepted.extend(lk::SLOPES[..species].iter().flat_map(|row| &row[..species]))
            }
            name => accepted.push(name),
        }
    }
    t.refuse_unknown(&accepted)?;
    let columns = t.int_value(&lk::COLUMNS)? as usize;
    let regime = t.regime()?;
    let pour = lk::POUR[..species]
        .iter()
        .map(|name| t.count_named(&lk::N_A, name))
        .collect::<Result<Vec<u32>, _>>()?;
    let epsilon_given = t.int(&lk::EPSILON)?;
    let epsilon = count(
        t.or_default("epsilon", epsilon_given, lk::EPSILON.default, || {
            lk::EPSILON.accepted()
        })?,
    );
    let slopes = lk::SLOPES[..species]
        .iter()
        .map(|row| {
            row[..species]
                .iter()
                .map(|name| t.count_named(&lk::S_AB, name))
                .collect::<Result<Vec<u32>, _>>()
        })
        .collect::<Result<Vec<Vec<u32>>, _>>()?;
    let substrate = t.count(&lk::SUBSTRATE)?;
    let boundary = t.boundary()?;
    let pouring = match t.choice(&lk::POURING)? {
        "random" => Pouring::Random,
        _ => Pouring::Packets,
    };
    let seed = t.int_value(&lk::SEED)? as u64;
    let slope_noise = t.count(&lk::SLOPE_NOISE)?;
    t.finish()?;
    if pour.iter().all(|&n| n == 0) {
        let last = lk::POUR[species - 1];
        return Err(source.key_error(
            &format!("lattice.{last}"),
            format!(
                "{} are all 0: nothing would be poured; set at least one to 1 or more",
                lk::POUR[..species].join(", ")
            ),
        ));
    }
    let params = LatticeParams::new(LatticeSpec {
        columns,
        regime,
        pour,
        epsilon,
        slopes,
        substrate,
        boundary,
        pouring,
        seed,
        slope_noise,
    })
    .map_err(|e| source.invalid("lattice", e))?;
    let s = |a: usize, b: usize| params.s(a, b);
    let big = species - 1;
    let inequalities = if species == 2 {
        [
            (
                s(1, 0) < s(0, 0),
                "s21 < s11: large grains roll more easily than small ones on small grains",
            ),
            (
                s(1, 1) < s(0, 1),
                "s22 < s12: large grains roll more easily than small ones on large grains",
            ),
        ]
    } else {
        // Section II's assumptions, for every pair of neighbouring species.
        [
            (
                (1..species).all(|a| (0..species).all(|b| s(a, b) < s(a - 1, b))),
                "that larger grains roll more easily than smaller ones on every surface \
                 (s_ab < s_(a-1)b)",
            ),
            (s(0, 0) < s(big, big), "s11 < sKK"),
        ]
    };
    warn_unmet_assumptions(
        warnings,
        "lattice",
        regime == Regime::Thin && not_default(epsilon_given, lk::EPSILON.default),
        inequalities,
        if species == 2 {
            "eqs. t2, t3"
        } else {
            "section II, for each pair of species"
        },
    );

    let mut t = Section::new(source, "stop", stop_table);
    t.refuse_unknown(&names(lk::STOP.keys))?;
    let max_height = t.int_from(&lk::MAX_HEIGHT, i64::from(substrate) + 1)?;
    let steps = t.int(&lk::STEPS)?;
    t.finish()?;
    let stop = LatticeStop::new(max_height.map(count), steps.map(|s| s as u64)).map_err(|_| {
        source.file_error(format!(
            "[stop] needs max_height ({}) and/or steps ({})",
            lk::MAX_HEIGHT.accepted(),
            lk::STEPS.accepted()
        ))
    })?;
    if let (Boundary::Open, Some(h), None) = (boundary, max_height, steps) {
        // With a free edge, h_i <= h_{i+1} + max s + 1 and the last column sits on the floor,
        // so column 1 can never exceed this: the run would not end.
        let reachable = i64::from(substrate) + columns as i64 * (i64::from(params.max_slope()) + 1);
        if h > reachable {
            return Err(source.key_error(
                "stop.max_height",
                format!(
                    "is {h}, but with boundary = \"open\" column 1 can never exceed {reachable} \
                     (substrate + columns * (largest s + 1)); lower it or set stop.steps"
                ),
            ));
        }
    }
    if grain_bound(&params, &stop) > u64::from(u32::MAX) {
        return Err(source.file_error(format!(
            "this run could pour up to {} grains, more than the {} a column's height can \
             count; {}",
            grain_bound(&params, &stop),
            u32::MAX,
            fewer_grains(&params, &stop)
        )));
    }
    Ok((params, stop))
}

/// An upper estimate of the grains a run can leave in the pile.
fn grain_bound(params: &LatticeParams, stop: &LatticeStop) -> u64 {
    let (by_steps, by_height) = grain_bounds(params, stop);
    match (by_steps, by_height) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 0,
    }
}

/// The grains a run can pour by its steps, and hold by its height: stopped by height,
/// columns stay below about max_height plus one pour ([`tallest_column`]).
fn grain_bounds(params: &LatticeParams, stop: &LatticeStop) -> (Option<u64>, Option<u64>) {
    let by_steps = stop.steps().map(|s| s.saturating_mul(params.flux()));
    let by_height = stop
        .max_height()
        .map(|h| (params.columns as u64).saturating_mul(tallest_column(params, h)));
    (by_steps, by_height)
}

/// About the tallest a column gets in a run stopped at `max_height`.
fn tallest_column(params: &LatticeParams, max_height: u32) -> u64 {
    u64::from(max_height) + params.flux() + 2
}

/// What to lower for a run to pour fewer grains: the stop that bounds them, or where its
/// height does, the larger of the pile's width and height.
fn fewer_grains(params: &LatticeParams, stop: &LatticeStop) -> String {
    let (by_steps, by_height) = grain_bounds(params, stop);
    let columns = params.columns as u64;
    match (stop.steps(), stop.max_height()) {
        (Some(steps), _) if by_height.is_none_or(|b| by_steps.is_some_and(|a| a <= b)) => {
            format!(
                "lower stop.steps ({steps} steps of {} grains)",
                params.flux()
            )
        }
        (_, Some(h)) if columns >= tallest_column(params, h) => format!(
            "lower lattice.columns ({columns} columns, each up to about {} grains high)",
            tallest_column(params, h)
        ),
        _ => format!(
            "lower stop.max_height or set stop.steps ({columns} columns up to about {} \
             grains high)",
            stop.max_height().map_or(0, |h| tallest_column(params, h))
        ),
    }
}

/// The `[output]` table of a lattice run or not, of a pile `width` columns or long.
fn validate_output(
    source: &Source,
    table: &toml::Table,
    lattice: bool,
    width: f64,
) -> Result<OutputOptions, ConfigError> {
    let mut t = Section::new(source, "output", table);
    let stretch = if lattice {
        t.num_value(&ok::STRETCH_LATTICE)?
    } else {
        t.num_value(&ok::STRETCH_CONTINUUM)?
    };
    let picture_pixels = t.count(&ok::PICTURE_PIXELS)?;
    let frames_every = if t.word(ok::FRAMES_EVERY_LATTICE.name, ok::AUTO) {
        Some(FrameSchedule::Auto(Auto::Auto))
    } else if lattice {
        t.int(&ok::FRAMES_EVERY_LATTICE)?
            .map(|k| FrameSchedule::Every(Every::Steps(k as u64)))
    } else {
        t.num(&ok::FRAMES_EVERY_CONTINUUM)?
            .map(|x| FrameSchedule::Every(Every::Time(x)))
    };
    let options = OutputOptions {
        stretch,
        picture_pixels,
        frames_every,
        frame_pixels: t.count(&ok::FRAME_PIXELS)?,
        max_frames: t.count(&ok::MAX_FRAMES)?,
        frame_delay: t.count(&ok::FRAME_DELAY)?,
        frame_pngs: t.boolean(&ok::FRAME_PNGS)?,
        profile_every: if lattice {
            None
        } else {
            t.num(&ok::PROFILE_EVERY)?
        },
        checkpoint_every: if lattice {
            t.int(&ok::CHECKPOINT_EVERY_LATTICE)?
                .map(|k| Every::Steps(k as u64))
        } else {
            t.num(&ok::CHECKPOINT_EVERY_CONTINUUM)?.map(Every::Time)
        },
        pictures: t.boolean(&ok::PICTURES)?,
        window: if lattice {
            t.window(&ok::WINDOW_LATTICE, width)?
                .map(|[columns, rows]| PictureWindow {
                    columns: columns.map(|r| r.map(|v| v as u64)),
                    rows: rows.map(|r| r.map(|v| v as u64)),
                    ..PictureWindow::default()
                })
        } else {
            t.window(&ok::WINDOW_CONTINUUM, width)?
                .map(|[x, h]| PictureWindow {
                    x,
                    h,
                    ..PictureWindow::default()
                })
        },
    };
    t.finish()?;
    Ok(options)
}

fn validate_continuum(
    source: &Source,
    table: &toml::Table,
    stop_table: &toml::Table,
    warnings: &mut Vec<String>,
) -> Result<(ContinuumParams, ContinuumStop), ConfigError> {
    let mut t = Section::new(source, "continuum", table);
    t.refuse_unknown(&names(ck::SECTION.keys))?;
    let length = t.num_value(&ck::LENGTH)?;
    let cells = t.int_value(&ck::CELLS)? as usize;
    let regime = t.regime()?;
    let r1_0 = t.num_value(&ck::R1_0)?;
    let r2_0 = t.num_value(&ck::R2_0)?;
    let epsilon_given = t.num(&ck::EPSILON)?;
    let epsilon = t.or_default("epsilon", epsilon_given, ck::EPSILON.default, || {
        ck::EPSILON.accepted()
    })?;
    let v = t.num_value(&ck::V)?;
    let theta11 = t.num_value(&ck::THETA11)?;
    let theta12 = t.num_value(&ck::THETA12)?;
    let theta21 = t.num_value(&ck::THETA21)?;
    let theta22 = t.num_value(&ck::THETA22)?;
    let g11 = t.num_value(&ck::G11)?;
    let g22 = t.num_value(&ck::G22)?;
    let g12 = t.num_value(&ck::G12)?;
    let g21 = t.num_value(&ck::G21)?;
    let boundary = t.boundary()?;
    let courant = t.num_value(&ck::COURANT)?;
    // The default row of the deposit is a cell's width.
    let deposit_dz = t.num(&ck::DEPOSIT_DZ)?.unwrap_or(length / cells as f64);
    let deposit_tolerance = t.num_value(&ck::DEPOSIT_TOLERANCE)?;
    t.finish()?;
    if r1_0 == 0.0 && r2_0 == 0.0 {
        return Err(source.key_error(
            "continuum.R2_0",
            "R1_0 and R2_0 are both 0: nothing would be poured; set at least one above 0".into(),
        ));
    }
    let params = ContinuumParams::new(ContinuumSpec {
        length,
        cells,
        regime,
        r1_0,
        r2_0,
        epsilon,
        v,
        theta11,
        theta12,
        theta21,
        theta22,
        g11,
        g22,
        g12,
        g21,
        boundary,
        courant,
        deposit_dz,
        deposit_tolerance,
    })
    .map_err(|e| source.invalid("continuum", e))?;
    warn_unmet_assumptions(
        warnings,
        "continuum",
        regime == Regime::Thin && not_default(epsilon_given, ck::EPSILON.default),
        [
            (
                theta21 < theta11,
                "theta21 < theta11: large grains roll more easily on small grains than small ones do",
            ),
            (
                theta22 < theta12,
                "theta22 < theta12: large grains roll more easily on large grains than small ones do",
            ),
        ],
        "section IV.A",
    );

    let mut t = Section::new(source, "stop", stop_table);
    t.refuse_unknown(&names(ck::STOP.keys))?;
    let time = t.num_value(&ck::TIME)?;
    t.finish()?;
    let stop = ContinuumStop::new(time).map_err(|e| source.invalid("stop", e))?;
    Ok((params, stop))
}
