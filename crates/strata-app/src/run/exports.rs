//! The tables a run folder gets from the run's end, an entry each: a new output of a
//! finished run is its entry in its model's list here, with its format (writer and reader)
//! in `strata-files`. They are written after the picture, in the order of the list, and
//! `summary.json` lists them so.

use std::io::{self, Write};

use strata_core::continuum::Continuum;
use strata_core::lattice::Lattice;
use strata_core::model::Model;
use strata_files::table;

/// A file written from a model at its end and its record (`Model::Record`).
pub struct Export<M: Model> {
    pub name: &'static str,
    pub write: fn(&M, &M::Record, &mut dyn Write) -> io::Result<()>,
}

/// What a lattice run writes: `series.csv`, the kink's front every step (streamed: a run
/// of millions of steps writes tens of MB).
pub const LATTICE: &[Export<Lattice>] = &[Export {
    name: "series.csv",
    write: |_, fronts, mut out| table::write_lattice_series(&mut out, fronts),
}];

/// What a continuum run writes: `series.csv`, the kink's and the segregation front's
/// records.
pub const CONTINUUM: &[Export<Continuum>] = &[Export {
    name: "series.csv",
    write: |_, fronts, mut out| table::write_continuum_series(&mut out, fronts),
}];

/// Writes every export of `list` into `dir`, each added to `files`.
pub(super) fn write<M: Model>(
    dir: &crate::output::OutputDir,
    list: &[Export<M>],
    model: &M,
    record: &M::Record,
    files: &mut Vec<String>,
) -> anyhow::Result<()> {
    for export in list {
        super::write_file(&dir.file(export.name), |out| {
            (export.write)(model, record, out)
        })?;
        files.push(export.name.into());
    }
    Ok(())
}
