//! Run files, in two stages: a TOML file (with `--set` overrides applied to it) is first
//! parsed into a raw table, then validated into a typed [`RunConfig`]. No model code ever
//! sees raw input, and every complaint names the file, the key and what is accepted.

use std::collections::BTreeSet;
use std::path::Path;

use serde::Serialize;
use thiserror::Error;

use crate::continuum::{ContinuumParams, ContinuumStop};
use crate::flow::{Boundary, Regime};
use crate::lattice::{LatticeParams, LatticeStop};
use crate::toml_keys::{describe, Keys};

/// Largest number of lattice columns accepted.
pub const MAX_COLUMNS: i64 = 100_000_000;
/// Largest per-step pour, repose slope, substrate depth or `epsilon` accepted.
pub const MAX_COUNT: i64 = 1_000_000;
/// Largest `max_height` accepted (heights are stored as 32-bit counts).
pub const MAX_HEIGHT: i64 = 2_000_000_000;
/// Largest number of steps accepted.
pub const MAX_STEPS: i64 = 1_000_000_000_000;

/// A bad run file or override.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("{file}: cannot read it: {source}")]
    Read {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: not valid TOML: {message}")]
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
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    pub model: Model,
    pub output: OutputOptions,
    /// Advice about parameters that are valid but break the paper's assumptions.
    pub warnings: Vec<String>,
}

/// Which model a run uses, with what it needs.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Every {
    Steps(u64),
    Time(f64),
}

/// Settings of the pictures and animations a run writes (the `[output]` table).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutputOptions {
    /// Horizontal stretch of pictures: the width drawn for one column (lattice) or one unit
    /// of length (continuum), in units of the height drawn for one row or one unit of height.
    pub stretch: f64,
    /// Longest side of the pile picture, in pixels; larger piles are downsampled.
    pub picture_pixels: u32,
    /// Record the pile every this many steps (lattice) or time units (continuum) for an
    /// animation (none if absent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames_every: Option<Every>,
    /// Longest side of an animation frame, in pixels.
    pub frame_pixels: u32,
    /// At most this many frames are recorded.
    pub max_frames: u32,
    /// Time each frame is shown, in hundredths of a second.
    pub frame_delay: u32,
    /// Also write every frame as a numbered PNG.
    pub frame_pngs: bool,
    /// Continuum: write the profile every this many time units into `profiles.csv`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile_every: Option<f64>,
    /// Draw the pictures, plots and animation; `false` writes only the data files and the
    /// summary (sweeps of many runs save the space).
    pub pictures: bool,
}

impl OutputOptions {
    /// The defaults for a model: lattice pictures are stretched 8 times horizontally (slopes
    /// of 2 to 7 cells per column), continuum pictures are drawn to scale.
    fn defaults(lattice: bool) -> Self {
        OutputOptions {
            stretch: if lattice { 8.0 } else { 1.0 },
            picture_pixels: 2400,
            frames_every: None,
            frame_pixels: 1000,
            max_frames: 600,
            frame_delay: 5,
            frame_pngs: false,
            profile_every: None,
            pictures: true,
        }
    }
}

impl RunConfig {
    /// Reads, overrides and validates a run file. `overrides` are `key.path=value` strings
    /// (`--set lattice.N1=5`); the value is a TOML value, or a bare word taken as a string.
    /// `memory_budget` is the number of bytes the run may use; larger runs are refused.
    pub fn load(
        path: &Path,
        overrides: &[String],
        memory_budget: u64,
    ) -> Result<RunConfig, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: file.clone(),
            source,
        })?;
        Self::parse(&file, &text, overrides, memory_budget)
    }

    /// As [`RunConfig::load`], from the text of a file named `file` in messages.
    pub fn parse(
        file: &str,
        text: &str,
        overrides: &[String],
        memory_budget: u64,
    ) -> Result<RunConfig, ConfigError> {
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ConfigError::Syntax {
                    file: file.to_string(),
                    message: e.to_string().trim().replace('\n', " "),
                })?;
        let mut overridden = BTreeSet::new();
        for arg in overrides {
            overridden.insert(apply_override(&mut table, arg)?);
        }
        let source = Source {
            file,
            overridden: &overridden,
        };
        validate(&source, &table, memory_budget)
    }

    /// The resolved configuration as TOML: every key, defaults filled in. Written beside a
    /// run's outputs, it reruns the run exactly.
    pub fn to_toml_string(&self) -> String {
        self.to_toml().to_string()
    }

    fn to_toml(&self) -> toml::Table {
        let mut root = toml::Table::new();
        match &self.model {
            Model::Lattice { params, stop } => {
                root.insert("lattice".into(), to_toml_value(params));
                root.insert("stop".into(), to_toml_value(stop));
            }
            Model::Continuum { params, stop } => {
                root.insert("continuum".into(), to_toml_value(params));
                root.insert("stop".into(), to_toml_value(stop));
            }
        }
        root.insert("output".into(), to_toml_value(&self.output));
        root
    }

    /// The resolved configuration as JSON, for `summary.json`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self.to_toml()).unwrap_or(serde_json::Value::Null)
    }
}

fn to_toml_value<T: Serialize>(value: &T) -> toml::Value {
    // Serializing plain structs of numbers, strings and booleans cannot fail.
    toml::Value::try_from(value).unwrap_or_else(|_| toml::Value::Table(toml::Table::new()))
}

/// Applies one `key.path=value` override to the raw table; returns the dotted key.
fn apply_override(table: &mut toml::Table, arg: &str) -> Result<String, ConfigError> {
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
        let file = if self.overridden.contains(key) {
            format!("{} (--set {key})", self.file)
        } else {
            self.file.to_string()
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

/// One table of a run file, read key by key; keys never read are errors.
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

    fn path(&self, key: &str) -> String {
        format!("{}.{key}", self.name)
    }

    fn error(&self, key: &str, message: String) -> ConfigError {
        self.source.key_error(&self.path(key), message)
    }

    fn get(&mut self, key: &'static str) -> Option<&'a toml::Value> {
        self.keys.get(key)
    }

    fn missing(&self, key: &str, accepted: &str) -> ConfigError {
        self.source.key_error(
            &self.path(key),
            format!("is required ({accepted}) but missing from [{}]", self.name),
        )
    }

    /// An integer key in `min..=max`.
    fn int(&mut self, key: &'static str, min: i64, max: i64) -> Result<Option<i64>, ConfigError> {
        let accepted = format!("an integer from {min} to {max}");
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Integer(n)) if (min..=max).contains(n) => Ok(Some(*n)),
            Some(other) => {
                Err(self.error(key, format!("must be {accepted}, got {}", describe(other))))
            }
        }
    }

    fn required_int(&mut self, key: &'static str, min: i64, max: i64) -> Result<i64, ConfigError> {
        self.int(key, min, max)?
            .ok_or_else(|| self.missing(key, &format!("an integer from {min} to {max}")))
    }

    /// A finite float key in `min..=max` (integers are accepted as floats).
    fn float(&mut self, key: &'static str, min: f64, max: f64) -> Result<Option<f64>, ConfigError> {
        let accepted = format!("a number from {min} to {max}");
        let value = match self.get(key) {
            None => return Ok(None),
            Some(toml::Value::Float(x)) => Some(*x),
            Some(toml::Value::Integer(n)) => Some(*n as f64),
            Some(_) => None,
        };
        match value {
            Some(x) if x.is_finite() && (min..=max).contains(&x) => Ok(Some(x)),
            _ => {
                let got = self.keys.peek(key).map(describe).unwrap_or_default();
                Err(self.error(key, format!("must be {accepted}, got {got}")))
            }
        }
    }

    fn required_float(
        &mut self,
        key: &'static str,
        min: f64,
        max: f64,
    ) -> Result<f64, ConfigError> {
        self.float(key, min, max)?
            .ok_or_else(|| self.missing(key, &format!("a number from {min} to {max}")))
    }

    /// A finite float key above 0, at most `max`.
    fn positive(&mut self, key: &'static str, max: f64) -> Result<Option<f64>, ConfigError> {
        let accepted = format!("a number above 0, at most {max}");
        let value = match self.get(key) {
            None => return Ok(None),
            Some(toml::Value::Float(x)) => Some(*x),
            Some(toml::Value::Integer(n)) => Some(*n as f64),
            Some(_) => None,
        };
        match value {
            Some(x) if x.is_finite() && x > 0.0 && x <= max => Ok(Some(x)),
            _ => {
                let got = self.keys.peek(key).map(describe).unwrap_or_default();
                Err(self.error(key, format!("must be {accepted}, got {got}")))
            }
        }
    }

    fn required_positive(&mut self, key: &'static str, max: f64) -> Result<f64, ConfigError> {
        self.positive(key, max)?
            .ok_or_else(|| self.missing(key, &format!("a number above 0, at most {max}")))
    }

    fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, ConfigError> {
        self.keys.boolean(key).map_err(|m| self.error(key, m))
    }

    /// A string key, one of `choices`.
    fn choice(
        &mut self,
        key: &'static str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, ConfigError> {
        self.keys
            .choice(key, choices)
            .map_err(|m| self.error(key, m))
    }

    /// The `regime` key: `"thin"` or `"thick"` (the default).
    fn regime(&mut self) -> Result<Regime, ConfigError> {
        Ok(match self.choice("regime", &["thin", "thick"])? {
            Some("thin") => Regime::Thin,
            _ => Regime::Thick,
        })
    }

    /// The `boundary` key: `"wall"` (the default) or `"open"`.
    fn boundary(&mut self) -> Result<Boundary, ConfigError> {
        Ok(match self.choice("boundary", &["wall", "open"])? {
            Some("open") => Boundary::Open,
            _ => Boundary::Wall,
        })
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

/// The second stage: a raw table into a typed run.
fn validate(
    source: &Source,
    root: &toml::Table,
    memory_budget: u64,
) -> Result<RunConfig, ConfigError> {
    const TABLES: [&str; 4] = ["lattice", "continuum", "stop", "output"];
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
    let stop = table("stop")
        .ok_or_else(|| source.file_error("no [stop] table: say when the run ends".into()))?;
    let (model, lattice) = match (table("lattice"), table("continuum")) {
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
        (Some(lattice), None) => {
            let (params, stop) =
                validate_lattice(source, lattice, stop, memory_budget, &mut warnings)?;
            (Model::Lattice { params, stop }, true)
        }
        (None, Some(continuum)) => {
            let (params, stop) =
                validate_continuum(source, continuum, stop, memory_budget, &mut warnings)?;
            (Model::Continuum { params, stop }, false)
        }
    };
    let output = validate_output(source, table("output").unwrap_or(&empty), lattice)?;
    Ok(RunConfig {
        model,
        output,
        warnings,
    })
}

/// Warnings for valid runs outside the paper's assumptions: `epsilon` given in thin flow
/// (`thin_epsilon`), and each of the paper's inequalities (`where` it states them) that
/// does not hold.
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
    memory_budget: u64,
    warnings: &mut Vec<String>,
) -> Result<(LatticeParams, LatticeStop), ConfigError> {
    let mut t = Section::new(source, "lattice", table);
    let columns = t.required_int("columns", 2, MAX_COLUMNS)? as usize;
    let regime = t.regime()?;
    let n1 = count(t.required_int("N1", 0, MAX_COUNT)?);
    let n2 = count(t.required_int("N2", 0, MAX_COUNT)?);
    let epsilon_given = t.int("epsilon", 0, MAX_COUNT)?;
    let s11 = count(t.required_int("s11", 0, MAX_COUNT)?);
    let s12 = count(t.required_int("s12", 0, MAX_COUNT)?);
    let s21 = count(t.required_int("s21", 0, MAX_COUNT)?);
    let s22 = count(t.required_int("s22", 0, MAX_COUNT)?);
    let substrate = count(t.int("substrate", 0, MAX_COUNT)?.unwrap_or(1));
    let boundary = t.boundary()?;
    t.finish()?;
    if n1 == 0 && n2 == 0 {
        return Err(source.key_error(
            "lattice.N2",
            "N1 and N2 are both 0: nothing would be poured; set at least one to 1 or more".into(),
        ));
    }
    warn_unmet_assumptions(
        warnings,
        "lattice",
        regime == Regime::Thin && epsilon_given.is_some(),
        [
            (
                s21 < s11,
                "s21 < s11: large grains roll more easily than small ones on small grains",
            ),
            (
                s22 < s12,
                "s22 < s12: large grains roll more easily than small ones on large grains",
            ),
        ],
        "eqs. t2, t3",
    );
    let params = LatticeParams {
        columns,
        regime,
        n1,
        n2,
        epsilon: count(epsilon_given.unwrap_or(1)),
        s11,
        s12,
        s21,
        s22,
        substrate,
        boundary,
    };

    let mut t = Section::new(source, "stop", stop_table);
    let min_height = i64::from(substrate) + 1;
    let max_height = t.int("max_height", min_height, MAX_HEIGHT)?;
    let steps = t.int("steps", 1, MAX_STEPS)?;
    t.finish()?;
    if max_height.is_none() && steps.is_none() {
        return Err(source.file_error(
            "[stop] needs max_height (an integer from substrate + 1 to 2000000000) and/or steps \
             (an integer from 1 to 1000000000000)"
                .into(),
        ));
    }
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
    let stop = LatticeStop {
        max_height: max_height.map(count),
        steps: steps.map(|s| s as u64),
    };
    let need = lattice_memory_estimate(&params, &stop);
    if need > memory_budget {
        return Err(source.file_error(format!(
            "this run would need about {:.1} MB ({columns} columns, up to {} grains) but only \
             {:.1} MB can be had; make it smaller",
            need as f64 / 1e6,
            grain_bound(&params, &stop),
            memory_budget as f64 / 1e6
        )));
    }
    if grain_bound(&params, &stop) > u64::from(u32::MAX) {
        return Err(source.file_error(format!(
            "this run could pour up to {} grains, more than the {} a column's height can \
             count; lower stop.steps or stop.max_height",
            grain_bound(&params, &stop),
            u32::MAX
        )));
    }
    Ok((params, stop))
}

/// An upper estimate of the grains a run can leave in the pile.
fn grain_bound(params: &LatticeParams, stop: &LatticeStop) -> u64 {
    let per_step = u64::from(params.n1) + u64::from(params.n2);
    let by_steps = stop.steps.map(|s| s.saturating_mul(per_step));
    // Stopped by height, columns stay below about max_height plus one pour.
    let by_height = stop
        .max_height
        .map(|h| (params.columns as u64).saturating_mul(u64::from(h) + per_step + 2));
    match (by_steps, by_height) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 0,
    }
}

/// Bytes a lattice run may need: per-column state, and the pile at worst one 4-byte run
/// per grain (layers make it far less in practice).
fn lattice_memory_estimate(params: &LatticeParams, stop: &LatticeStop) -> u64 {
    let per_column = 64u64;
    (params.columns as u64)
        .saturating_mul(per_column)
        .saturating_add(grain_bound(params, stop).saturating_mul(4))
}

fn validate_output(
    source: &Source,
    table: &toml::Table,
    lattice: bool,
) -> Result<OutputOptions, ConfigError> {
    let d = OutputOptions::defaults(lattice);
    let mut t = Section::new(source, "output", table);
    let stretch = t.float("stretch", 0.01, 100.0)?.unwrap_or(d.stretch);
    let picture_pixels = t
        .int("picture_pixels", 16, 16384)?
        .map_or(d.picture_pixels, count);
    let frames_every = if lattice {
        t.int("frames_every", 1, MAX_STEPS)?
            .map(|k| Every::Steps(k as u64))
    } else {
        t.positive("frames_every", MAX_TIME)?.map(Every::Time)
    };
    let options = OutputOptions {
        stretch,
        picture_pixels,
        frames_every,
        frame_pixels: t
            .int("frame_pixels", 16, 4096)?
            .map_or(d.frame_pixels, count),
        max_frames: t.int("max_frames", 1, 100_000)?.map_or(d.max_frames, count),
        frame_delay: t.int("frame_delay", 1, 1000)?.map_or(d.frame_delay, count),
        frame_pngs: t.boolean("frame_pngs")?.unwrap_or(d.frame_pngs),
        profile_every: if lattice {
            None
        } else {
            t.positive("profile_every", MAX_TIME)?
        },
        pictures: t.boolean("pictures")?.unwrap_or(d.pictures),
    };
    t.finish()?;
    Ok(options)
}

/// Largest simulated time, length or rate accepted by the continuum model.
pub const MAX_TIME: f64 = 1e9;

fn validate_continuum(
    source: &Source,
    table: &toml::Table,
    stop_table: &toml::Table,
    memory_budget: u64,
    warnings: &mut Vec<String>,
) -> Result<(ContinuumParams, ContinuumStop), ConfigError> {
    let mut t = Section::new(source, "continuum", table);
    let length = t.required_positive("length", MAX_TIME)?;
    let cells = t.required_int("cells", 2, 10_000_000)? as usize;
    let regime = t.regime()?;
    let r1_0 = t.required_float("R1_0", 0.0, 1e6)?;
    let r2_0 = t.required_float("R2_0", 0.0, 1e6)?;
    let epsilon_given = t.float("epsilon", 0.0, 1e6)?;
    let v = t.required_positive("v", 1e6)?;
    let theta11 = t.required_float("theta11", 0.0, 1e3)?;
    let theta12 = t.required_float("theta12", 0.0, 1e3)?;
    let theta21 = t.required_float("theta21", 0.0, 1e3)?;
    let theta22 = t.required_float("theta22", 0.0, 1e3)?;
    let g11 = t.required_float("g11", 0.0, 1e6)?;
    let g22 = t.required_float("g22", 0.0, 1e6)?;
    let g12 = t.required_float("g12", 0.0, 1e6)?;
    let g21 = t.required_float("g21", 0.0, 1e6)?;
    let boundary = t.boundary()?;
    let courant = t.float("courant", 0.01, 1.0)?.unwrap_or(0.9);
    let dx = length / cells as f64;
    let deposit_dz = t.positive("deposit_dz", MAX_TIME)?.unwrap_or(dx);
    let deposit_tolerance = t.float("deposit_tolerance", 0.0, 1.0)?.unwrap_or(0.01);
    t.finish()?;
    if r1_0 == 0.0 && r2_0 == 0.0 {
        return Err(source.key_error(
            "continuum.R2_0",
            "R1_0 and R2_0 are both 0: nothing would be poured; set at least one above 0".into(),
        ));
    }
    warn_unmet_assumptions(
        warnings,
        "continuum",
        regime == Regime::Thin && epsilon_given.is_some(),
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
    let params = ContinuumParams {
        length,
        cells,
        regime,
        r1_0,
        r2_0,
        epsilon: epsilon_given.unwrap_or(0.25),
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
    };

    let mut t = Section::new(source, "stop", stop_table);
    let time = t
        .positive("time", MAX_TIME)?
        .ok_or_else(|| t.missing("time", &format!("a number above 0, at most {MAX_TIME}")))?;
    t.finish()?;
    let stop = ContinuumStop { time };

    // The fields, and the deposit as exported: rows up to the mean height poured plus the
    // steepest slope over the length.
    let poured = v * (r1_0 + r2_0) * time;
    let top = poured / length + theta11.max(theta12).max(theta21).max(theta22) * length;
    let rows = top / deposit_dz + 1.0;
    // Per cell: the fields and scratch; per deposit row and cell, the exported raster and
    // its picture (20 bytes).
    let need = cells as f64 * (160.0 + 20.0 * rows);
    if need > memory_budget as f64 {
        return Err(source.file_error(format!(
            "this run would need about {:.1} MB ({cells} cells, a deposit of about {rows:.0} \
             rows of continuum.deposit_dz = {deposit_dz}) but only {:.1} MB can be had; use \
             fewer cells or a larger deposit_dz",
            need / 1e6,
            memory_budget as f64 / 1e6
        )));
    }
    Ok((params, stop))
}
