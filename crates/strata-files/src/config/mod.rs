//! Run files, in two stages: a TOML file (with `--set` overrides applied to it) is first
//! parsed into a raw table, then validated into a typed [`RunConfig`]. No model code ever
//! sees raw input, and every complaint names the file, the key and what is accepted.

mod continuum;
mod lattice;
mod output;
mod resolved;
mod section;

use continuum::*;
use lattice::*;
use output::*;
pub use resolved::*;
use section::*;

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
    /// Axes, legend and notes on the pictures; `false`, the bare picture. (Absent from the
    /// configurations of strata before it, whose pictures were bare.)
    #[serde(default)]
    pub annotate: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<PictureWindow>,
}

/// The TOML table of a run file `text` (read from `file`).
fn toml_table(file: &str, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse()
        .map_err(|e: toml::de::Error| ConfigError::Syntax {
            file: file.to_string(),
            message: syntax_message(&e),
        })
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
        Self::from_table(file, toml_table(file, text)?, overrides)
    }

    /// The values a run file `text` (read from `file`) states, table by table, as written
    /// and not resolved: for a form to show. Only its TOML is checked.
    pub fn stated(file: &str, text: &str) -> Result<serde_json::Value, ConfigError> {
        serde_json::to_value(toml_table(file, text)?).map_err(|e| ConfigError::File {
            file: file.to_string(),
            message: e.to_string(),
        })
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
            ModelConfig::Lattice { params, stop } => MemoryNeed {
                bytes: params.memory_bound(grain_bound(params, stop)),
                what: format!(
                    "{} columns, up to {} grains",
                    params.columns,
                    grain_bound(params, stop)
                ),
                advice: fewer_grains(params, stop),
            },
            ModelConfig::Continuum { params, stop } => MemoryNeed {
                bytes: params.memory_bound(stop.time()),
                what: format!(
                    "{} cells, a deposit of about {:.0} rows of continuum.deposit_dz = {}",
                    params.cells,
                    params.deposit_rows(stop.time()),
                    params.deposit_dz
                ),
                advice: "use fewer cells or a larger deposit_dz".into(),
            },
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

/// Whether a key's value is other than its default (a resolved file writes every default:
/// the default given is as good as none).
fn not_default<T: PartialEq>(value: T, default: Fallback<T>) -> bool {
    !matches!(default, Fallback::Value(d) if d == value)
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
