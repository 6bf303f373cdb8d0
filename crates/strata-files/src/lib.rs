//! strata-files: the files of strata, read and written.
//!
//! - [`config`]: run files (TOML, with `--set` overrides), validated into run descriptions
//!   of `strata-core`, and written back resolved;
//! - [`keys`]: the one table of every key of a run file (type, range, default, meaning),
//!   which the validation reads and docs/configuration.md is written from;
//! - [`sweep`]: sweep files, expanded into validated runs;
//! - [`summary`]: `summary.json`, the typed record of a finished run;
//! - [`npy`]: NumPy `.npy` arrays (`pile.npy`, `deposit.npy`);
//! - [`table`]: the CSV tables of a run folder (`series.csv`, `profile.csv`,
//!   `profiles.csv`);
//! - [`checkpoint`]: `checkpoint.strata`, the full state of a run, for `strata resume`;
//! - `fuzzing` (feature `fuzzing`): the bodies of the fuzz targets, which the regression
//!   tests run too; not in the command line or the Python module.
//!
//! The models never see raw input: only what this crate has validated.

pub mod checkpoint;
pub mod config;
#[cfg(feature = "fuzzing")]
pub mod fuzzing;
pub mod keys;
pub mod npy;
mod reader;
pub mod summary;
pub mod sweep;
pub mod table;
