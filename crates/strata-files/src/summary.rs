//! `summary.json`, the record of a finished run: written by `strata run`, read back by
//! `strata analyze`, `strata sweep`, `strata validate` and the tests, always through
//! [`Summary`], so that a renamed key fails to compile instead of reading as nothing.
//! The keys are listed in docs/interface.md.
//!
//! The file is written with its keys in alphabetical order at every level (as a JSON
//! object without a fixed order is printed), NaN as `null`.

use std::path::Path;

use serde::{Deserialize, Serialize};
use strata_core::analysis::{Band, Findings, Verdict};
use strata_core::lattice::StopReason;
use strata_core::nan_as_null;
use strata_core::segregation::FrontSummary;

use crate::config::{Every, Resolved};

/// The file name of the summary in a run folder.
pub const SUMMARY: &str = "summary.json";

/// Everything a run's folder says about it in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The model's own record, with `model` ("lattice" or "continuum") naming it.
    #[serde(flatten)]
    pub run: ModelRecord,
    /// The verdict on the pile, confirmed by the kink: "stratified", "segregated" or
    /// "mixed".
    pub verdict: Verdict,
    /// Layer-pair thickness, measured vertically (`null` without layer pairs).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub wavelength: f64,
    /// Complete layer pairs crossed per vertical.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub layer_pairs: f64,
    /// `v_up`, the uphill speed of the kink (`null` without climbs, or where its steady
    /// climbs disagree: `analysis.kink.note` then says so).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub kink_speed: f64,
    /// The standard deviation of the speeds of the climbs `kink_speed` is taken from
    /// (`null` with fewer than two).
    #[serde(
        default = "not_a_number",
        deserialize_with = "nan_as_null::deserialize"
    )]
    pub kink_speed_spread: f64,
    /// The deposit's mean `phi1` in each tenth of the slope.
    #[serde(with = "nan_as_null::tenths")]
    pub phi1_by_tenth: [f64; 10],
    /// The stretch of the slope that is layered, as fractions of `L` (`null`: no layers).
    pub layered_band: Option<Band>,
    /// The whole analysis of the pile, with the kink as `analysis.kink`.
    pub analysis: Findings,
    /// The size of the picture, when one was drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub picture: Option<Size>,
    /// The animation, when one was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<Frames>,
    /// The files of the folder, in the order they were written.
    pub files: Vec<String>,
    /// The resolved configuration (as `config.toml` holds it).
    pub config: Resolved,
    /// The run file, as given on the command line.
    pub config_file: String,
    /// Advice about parameters outside the paper's assumptions.
    pub warnings: Vec<String>,
    /// The version of strata that ran it, and its command line.
    pub version: String,
    pub command: Vec<String>,
    /// The commit of strata's source it was built from ("unknown" outside a git
    /// repository), and whether that source had changes not committed (`null`: unknown).
    #[serde(default)]
    pub commit: String,
    #[serde(default)]
    pub source_modified: Option<bool>,
    /// When the run ended, in UTC (RFC 3339, to the second).
    #[serde(default)]
    pub date: String,
    /// Seconds of the model's steps alone (with the front recorded after each; not the
    /// frames, checkpoints and outputs), and of the whole run with its outputs.
    pub simulation_time: f64,
    pub wall_time: f64,
}

fn not_a_number() -> f64 {
    f64::NAN
}

/// What only one of the models records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "lowercase")]
pub enum ModelRecord {
    Lattice(LatticeRecord),
    Continuum(ContinuumRecord),
}

/// Amounts of each species, the smallest first. In `summary.json`, an object keyed by
/// species: `{"small": .., "large": ..}` for two species, `{"1": .., "2": .., ...}` for
/// three or more.
#[derive(Clone, Debug, PartialEq)]
pub struct Species<T>(pub Vec<T>);

impl<T: Copy> Species<T> {
    /// Species 1, the small grains.
    pub fn small(&self) -> T {
        self.0[0]
    }

    /// The largest species.
    pub fn large(&self) -> T {
        self.0[self.0.len() - 1]
    }
}

/// The names of the species of a run of `k` in `summary.json`.
fn species_names(k: usize) -> Vec<String> {
    if k == 2 {
        vec!["small".into(), "large".into()]
    } else {
        (1..=k).map(|a| a.to_string()).collect()
    }
}

impl<T: Serialize> Serialize for Species<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, value) in species_names(self.0.len()).iter().zip(&self.0) {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Species<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut map = std::collections::BTreeMap::<String, T>::deserialize(d)?;
        let names = species_names(if map.contains_key("small") {
            2
        } else {
            map.len()
        });
        let values: Option<Vec<T>> = names.iter().map(|n| map.remove(n)).collect();
        match values {
            Some(values) if map.is_empty() && values.len() >= 2 => Ok(Species(values)),
            _ => Err(serde::de::Error::custom(
                "expected the species small and large, or 1 to K",
            )),
        }
    }
}

/// Where the grains are: `poured = static + rolling + outflow` for each species (counts of
/// grains in the lattice, exactly; volumes in the continuum model, to rounding).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grains<T> {
    pub poured: Species<T>,
    #[serde(rename = "static")]
    pub static_: Species<T>,
    pub rolling: Species<T>,
    pub outflow: Species<T>,
}

impl<T: Copy> Grains<T> {
    /// From the models' per-species counts of each (the smallest species first).
    pub fn of(poured: Vec<T>, static_: Vec<T>, rolling: Vec<T>, outflow: Vec<T>) -> Self {
        Grains {
            poured: Species(poured),
            static_: Species(static_),
            rolling: Species(rolling),
            outflow: Species(outflow),
        }
    }

    /// Species `a`'s `[poured, static, rolling, outflow]`.
    pub fn of_species(&self, a: usize) -> [T; 4] {
        [&self.poured, &self.static_, &self.rolling, &self.outflow].map(|s| s.0[a])
    }

    /// The number of species.
    pub fn species(&self) -> usize {
        self.poured.0.len()
    }
}

/// A lattice run's own record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatticeRecord {
    pub steps: u64,
    pub stop_reason: StopReason,
    pub grains: Grains<u64>,
    /// Grains of substrate (`columns * substrate`), in none of the counts above.
    pub substrate_grains: u64,
    pub pile: PileRecord,
}

/// The size of a lattice pile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PileRecord {
    pub columns: usize,
    /// The tallest column, substrate included: the rows of `pile.npy`.
    pub height: u32,
    pub height_at_column_1: u32,
    /// Runs of one species the pile is stored as.
    pub runs: usize,
}

/// A continuum run's own record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuumRecord {
    pub steps: u64,
    /// Simulated time at the end.
    pub time: f64,
    pub grains: Grains<f64>,
    pub conservation: Conservation,
    /// Height of a row of `deposit.npy`.
    pub deposit_dz: f64,
    pub deposit: DepositRecord,
    /// The shortest and the longest time step taken.
    pub dt: Range,
    /// Cells updated, over all steps (idle cells are skipped).
    pub cell_updates: u64,
    /// Why the run ended: `time` (its stop) or `interrupted` (a signal; `strata resume`
    /// goes on). Summaries written before it was recorded read as `time`.
    #[serde(default)]
    pub stop_reason: ContinuumStopReason,
    /// The segregation front over the second half of the run: settled or not, its range
    /// and the period of its swing (docs/analysis.md). Absent from summaries written
    /// before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<FrontSummary>,
}

/// Why a continuum run ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContinuumStopReason {
    /// It reached `stop.time`.
    #[default]
    Time,
    /// A signal (Ctrl-C, SIGTERM) stopped it after a step.
    Interrupted,
}

/// How well the run kept its grains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Conservation {
    /// The largest of the two species' `|poured - held| / poured`.
    pub relative_imbalance: f64,
}

/// The size of a continuum deposit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepositRecord {
    /// Rows of `deposit.npy`.
    pub rows: usize,
    pub cells: usize,
    /// Layers of the record (before it is rasterized).
    pub layers: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

/// The size of a picture, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

/// The animation of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frames {
    /// Steps (lattice) or time (continuum) between frames.
    pub every: Option<Every>,
    pub count: u32,
}

/// Replaces every `-0.0` in `value` with `0.0`: a mean of nothing but zeros, or a
/// difference of equal numbers, signed by rounding, says nothing negative.
pub fn positive_zeros(value: &mut serde_json::Value) {
    use serde_json::Value;
    match value {
        Value::Number(n) if n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()) => {
            *value = Value::from(0.0);
        }
        Value::Array(items) => items.iter_mut().for_each(positive_zeros),
        Value::Object(entries) => entries.values_mut().for_each(positive_zeros),
        _ => {}
    }
}

/// A summary that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    #[error("cannot read {file}: {source}")]
    Read {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: not a strata summary: {source}")]
    Parse {
        file: String,
        source: serde_json::Error,
    },
}

impl Summary {
    /// Steps the run took.
    pub fn steps(&self) -> u64 {
        match &self.run {
            ModelRecord::Lattice(r) => r.steps,
            ModelRecord::Continuum(r) => r.steps,
        }
    }

    /// The text of `summary.json`: pretty JSON, keys in alphabetical order, no negative
    /// zero (`-0.0` reads as 0.0), a final newline.
    pub fn to_json_string(&self) -> Result<String, serde_json::Error> {
        // Through a `Value`, whose objects keep their keys sorted.
        let mut value = serde_json::to_value(self)?;
        positive_zeros(&mut value);
        let mut text = serde_json::to_string_pretty(&value)?;
        text.push('\n');
        Ok(text)
    }

    /// Reads a summary from its text.
    pub fn from_json(text: &str) -> Result<Summary, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// Reads `summary.json` of the run folder `folder`.
    pub fn read(folder: &Path) -> Result<Summary, SummaryError> {
        let path = folder.join(SUMMARY);
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|source| SummaryError::Read {
            file: file.clone(),
            source,
        })?;
        Self::from_json(&text).map_err(|source| SummaryError::Parse { file, source })
    }
}
