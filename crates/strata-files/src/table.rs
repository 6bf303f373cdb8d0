//! The CSV tables of a run folder, written and read here alone: `series.csv` (the kink's
//! front against time, and a continuum run's segregation front), `profile.csv` (a
//! continuum run's surface at the end) and `profiles.csv` (the same at the times of
//! `output.profile_every`, after a column `t`). Plain numbers, one header line, no
//! quoting; every number is written in the shortest form that reads back to the same
//! `f64`, so a table read back holds exactly what the run had.

use std::io::{self, Write};

use strata_core::analysis::{KinkRecord, StepFronts};
use strata_core::continuum::Continuum;
use strata_core::model::ContinuumFronts;

/// The columns of a lattice run's `series.csv`: the step, and the column (from 1) of the
/// downstream end of the rolling stream after it, 0 when nothing rolls.
pub const LATTICE_SERIES: [&str; 2] = ["step", "front"];

/// The columns of a continuum run's `series.csv`: the time, the kink's front and the
/// segregation front (NaN where the surface has none).
pub const CONTINUUM_SERIES: [&str; 3] = ["t", "front", "segregation_front"];

/// The columns of `profile.csv` (and, after `t`, of `profiles.csv`).
pub const PROFILE: [&str; 6] = ["x", "h", "R1", "R2", "phi1", "theta"];

/// Writes a lattice run's `series.csv`, a row per step (millions of rows of two integers:
/// formatted by hand, a few times faster than through `write!`).
pub fn write_lattice_series(out: &mut impl Write, fronts: &StepFronts) -> io::Result<()> {
    let mut line = Vec::with_capacity(48);
    writeln!(out, "{}", LATTICE_SERIES.join(","))?;
    for (step, &front) in fronts.0.iter().enumerate() {
        line.clear();
        push_decimal(&mut line, step as u64 + 1);
        line.push(b',');
        push_decimal(&mut line, u64::from(front));
        line.push(b'\n');
        out.write_all(&line)?;
    }
    Ok(())
}

/// Writes a continuum run's `series.csv`, a row per sample of its fronts.
pub fn write_continuum_series(out: &mut impl Write, fronts: &ContinuumFronts) -> io::Result<()> {
    writeln!(out, "{}", CONTINUUM_SERIES.join(","))?;
    let kink = &fronts.kink;
    let segregation = &fronts.segregation.positions;
    for ((t, f), s) in kink.times.iter().zip(&kink.fronts).zip(segregation) {
        writeln!(out, "{t},{f},{s}")?;
    }
    Ok(())
}

/// A continuum run's surface, cell by cell: what `profile.csv` holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    /// The centres of the cells.
    pub x: Vec<f64>,
    pub h: Vec<f64>,
    pub r1: Vec<f64>,
    pub r2: Vec<f64>,
    pub phi1: Vec<f64>,
    /// The local angle `-dh/dx`.
    pub theta: Vec<f64>,
}

impl Profile {
    /// The surface of `model` now.
    pub fn of(model: &Continuum) -> Profile {
        Profile {
            x: (0..model.h().len()).map(|i| model.x(i)).collect(),
            h: model.h().to_vec(),
            r1: model.r1().to_vec(),
            r2: model.r2().to_vec(),
            phi1: model.phi1().to_vec(),
            theta: model.theta(),
        }
    }

    /// Its columns in the order of [`PROFILE`].
    pub fn columns(&self) -> [&[f64]; 6] {
        [
            &self.x,
            &self.h,
            &self.r1,
            &self.r2,
            &self.phi1,
            &self.theta,
        ]
    }
}

/// Writes the header of `profile.csv`, or with `timed` that of `profiles.csv`.
pub fn write_profile_header(out: &mut impl Write, timed: bool) -> io::Result<()> {
    let t = if timed { "t," } else { "" };
    writeln!(out, "{t}{}", PROFILE.join(","))
}

/// Writes the rows of `profile`, each after `t,` where `t` is given (`profiles.csv`).
pub fn write_profile_rows(
    out: &mut impl Write,
    profile: &Profile,
    t: Option<f64>,
) -> io::Result<()> {
    let columns = profile.columns();
    for i in 0..profile.x.len() {
        if let Some(t) = t {
            write!(out, "{t},")?;
        }
        let [x, h, r1, r2, phi1, theta] = columns.map(|c| c[i]);
        writeln!(out, "{x},{h},{r1},{r2},{phi1},{theta}")?;
    }
    Ok(())
}

/// Writes `profile.csv`: the header, then a row per cell.
pub fn write_profile(out: &mut impl Write, profile: &Profile) -> io::Result<()> {
    write_profile_header(out, false)?;
    write_profile_rows(out, profile, None)
}

/// A table read back: its column names and its numbers, column by column.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

/// Why a table cannot be read.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("no header line")]
    Empty,
    #[error("line {line}: {found} fields, not the {expected} of the header")]
    Width {
        line: usize,
        found: usize,
        expected: usize,
    },
    #[error("line {line}, column {column}: {text:?} is not a number")]
    Number {
        line: usize,
        column: String,
        text: String,
    },
}

impl Table {
    /// Reads a table of numbers under a header line of names.
    pub fn read(text: &str) -> Result<Table, TableError> {
        let mut lines = text.lines();
        let header = lines
            .next()
            .filter(|h| !h.is_empty())
            .ok_or(TableError::Empty)?;
        let names: Vec<String> = header.split(',').map(str::to_string).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (k, row) in lines.enumerate() {
            let line = k + 2;
            let fields: Vec<&str> = row.split(',').collect();
            if fields.len() != names.len() {
                return Err(TableError::Width {
                    line,
                    found: fields.len(),
                    expected: names.len(),
                });
            }
            for ((column, field), name) in columns.iter_mut().zip(fields).zip(&names) {
                let value = field.parse::<f64>().map_err(|_| TableError::Number {
                    line,
                    column: name.clone(),
                    text: field.to_string(),
                })?;
                column.push(value);
            }
        }
        Ok(Table { names, columns })
    }

    /// The column named `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[k])
    }

    /// The kink's front of a `series.csv`: its first two columns, the time (or step) and
    /// the front.
    pub fn kink(&self) -> Option<KinkRecord> {
        match &self.columns[..] {
            [times, fronts, ..] => Some(KinkRecord {
                times: times.clone(),
                fronts: fronts.clone(),
            }),
            _ => None,
        }
    }
}

/// Appends the decimal digits of `n`.
fn push_decimal(out: &mut Vec<u8>, mut n: u64) {
    let mut digits = [0u8; 20];
    let mut k = digits.len();
    loop {
        k -= 1;
        digits[k] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[k..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals() {
        let mut out = Vec::new();
        for n in [0, 7, 10, 1234567890, u64::MAX] {
            push_decimal(&mut out, n);
            out.push(b' ');
        }
        assert_eq!(out, b"0 7 10 1234567890 18446744073709551615 ");
    }

    #[test]
    fn a_series_reads_back_to_what_was_written() {
        let fronts = StepFronts(vec![3, 0, 17]);
        let mut out = Vec::new();
        write_lattice_series(&mut out, &fronts).unwrap();
        assert_eq!(out, b"step,front\n1,3\n2,0\n3,17\n");
        let table = Table::read(std::str::from_utf8(&out).unwrap()).unwrap();
        assert_eq!(table.column("step"), Some(&[1.0, 2.0, 3.0][..]));
        assert_eq!(table.kink().unwrap().fronts, vec![3.0, 0.0, 17.0]);

        let mut continuum = ContinuumFronts::default();
        continuum.kink.times = vec![0.1, 1.0 / 3.0];
        continuum.kink.fronts = vec![2.5, 1e-300];
        continuum.segregation.times = continuum.kink.times.clone();
        continuum.segregation.positions = vec![f64::NAN, 7.0];
        let mut out = Vec::new();
        write_continuum_series(&mut out, &continuum).unwrap();
        let table = Table::read(std::str::from_utf8(&out).unwrap()).unwrap();
        assert_eq!(table.names, CONTINUUM_SERIES);
        assert_eq!(table.kink().unwrap(), continuum.kink);
        let s = table.column("segregation_front").unwrap();
        assert!(s[0].is_nan() && s[1] == 7.0);
    }

    #[test]
    fn bad_tables_say_where() {
        assert_eq!(Table::read(""), Err(TableError::Empty));
        assert!(matches!(
            Table::read("a,b\n1,2\n3\n"),
            Err(TableError::Width {
                line: 3,
                found: 1,
                expected: 2
            })
        ));
        let error = Table::read("a,b\n1,x\n").unwrap_err();
        assert_eq!(error.to_string(), "line 2, column b: \"x\" is not a number");
    }
}
