//! Parameter sweeps: a base run configuration and axes over its keys, expanded into points.
//! Every point is validated exactly as `strata run` validates a run file with `--set`
//! overrides, and a sweep with an invalid point is refused whole, before anything runs.
//! The format is described in docs/sweeps.md; running the points is the binary's business.

mod axes;
mod expand;
mod plots;
mod reader;
pub mod table;

use axes::*;
use expand::*;
pub use plots::*;
use reader::*;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use thiserror::Error;

use crate::config::{ConfigError, RunConfig};
use crate::reader::{describe, Keys};

/// Most points a sweep may have.
pub const MAX_POINTS: usize = 100_000;

/// A bad sweep file, or a point of it that is not a valid run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// (The OS error is part of the message, not a source, so that it is said once.)
    #[error("{file}: cannot read it: {error}")]
    Read { file: String, error: std::io::Error },
    #[error("{file}: not valid TOML {message}")]
    Syntax { file: String, message: String },
    /// `place` is empty or names the table the key is in, such as `[[axis]] 2: `.
    #[error("{file}: {place}key `{key}`: {message}")]
    Key {
        file: String,
        place: String,
        key: String,
        message: String,
    },
    #[error("{file}: {message}")]
    File { file: String, message: String },
    /// Point `point` (from 0, as its folder `points/NNNN` is numbered), which sets `values`,
    /// is not a valid run.
    #[error("{file}: point {point} ({values}): {message}")]
    Point {
        file: String,
        point: usize,
        values: String,
        message: String,
    },
}

/// How the axes make points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Every combination of the axes' values, the first axis varying slowest.
    Product,
    /// The axes' values taken together, the i-th of each (axes of equal length), or the
    /// explicit `[[point]]` tables.
    Points,
}

/// One axis: a variable taking each of `values` in turn, written into every one of `keys`
/// (plus `offset`, when given).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The name given to the variable, if any; see [`Axis::name`].
    pub label: Option<String>,
    pub keys: Vec<String>,
    pub values: Vec<toml::Value>,
    /// Added to the value before it is written into the keys (numbers only).
    pub offset: Option<toml::Value>,
}

impl Axis {
    /// The name of its column in `sweep.csv`: the name given, or its first key.
    pub fn name(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.keys[0])
    }
}

/// A column of `sweep.csv` that says where a point is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Column {
    /// The value of an axis (by index), named as the axis is.
    Axis(usize, String),
    /// The value a key of the run has at the point, from its resolved configuration.
    Key(String),
}

impl Column {
    pub fn name(&self) -> &str {
        match self {
            Column::Axis(_, name) | Column::Key(name) => name,
        }
    }
}

/// One run of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The value of each axis at this point (none for explicit `[[point]]` tables).
    pub coordinates: Vec<toml::Value>,
    /// The keys this point sets, with their values, as `--set` would set them.
    pub assignments: Vec<(String, toml::Value)>,
    /// The validated run.
    pub config: RunConfig,
}

impl Point {
    /// The value of `column` at this point (`Null` where the run has no such key).
    pub fn value(&self, column: &Column) -> serde_json::Value {
        match column {
            Column::Axis(i, _) => self
                .coordinates
                .get(*i)
                .and_then(|v| serde_json::to_value(v).ok())
                .unwrap_or(serde_json::Value::Null),
            Column::Key(key) => {
                let mut here = self.config.to_json();
                for part in key.split('.') {
                    here = here
                        .get_mut(part)
                        .map(serde_json::Value::take)
                        .unwrap_or(serde_json::Value::Null);
                }
                here
            }
        }
    }
}

/// A validated sweep: the base run, its axes or explicit points, every point validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The file it came from, for messages.
    pub file: String,
    /// The base run table as read; not validated on its own, since the axes may supply keys
    /// it lacks.
    pub base: toml::Table,
    /// The base run's name in messages: its file, or `FILE [base]`.
    pub base_name: String,
    pub mode: Mode,
    /// Empty for a sweep of explicit `[[point]]` tables.
    pub axes: Vec<Axis>,
    /// The columns of `sweep.csv` that say where each point is.
    pub columns: Vec<Column>,
    pub points: Vec<Point>,
    /// `[output] pictures`: when given, every point's `output.pictures`.
    pub pictures: Option<bool>,
    pub plots: Plots,
}

impl Sweep {
    /// Reads and validates a sweep file; a base run file it names is read relative to it.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        Self::load_with(path, &[])
    }

    /// As [`Sweep::load`], with `key.path=value` overrides of the base run (`strata sweep
    /// --set`), applied before the axes (a key an axis sets cannot be overridden).
    pub fn load_with(path: &Path, base_overrides: &[String]) -> Result<Sweep, SweepError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| SweepError::Read {
            file: file.clone(),
            error,
        })?;
        let folder = path.parent().unwrap_or(Path::new(""));
        Self::parse_with(&file, &text, folder, base_overrides)
    }

    /// As [`Sweep::load`], from the text of a file named `file` in messages, with a base run
    /// file read relative to `folder`.
    pub fn parse(file: &str, text: &str, folder: &Path) -> Result<Sweep, SweepError> {
        Self::parse_with(file, text, folder, &[])
    }

    /// As [`Sweep::parse`], with overrides of the base run (see [`Sweep::load_with`]).
    pub fn parse_with(
        file: &str,
        text: &str,
        folder: &Path,
        base_overrides: &[String],
    ) -> Result<Sweep, SweepError> {
        let root: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SweepError::Syntax {
                file: file.to_string(),
                message: crate::config::syntax_message(&e),
            })?;
        let ctx = Context { file };
        const RUN: [&str; 3] = ["lattice", "continuum", "stop"];
        if let Some(table) = root.keys().find(|k| RUN.contains(&k.as_str())) {
            return Err(ctx.file_error(format!(
                "is a run file (it has [{table}]), not a sweep file: `strata run {file}` runs \
                 it (a sweep file names it as its base: sweep.base = \"...\")"
            )));
        }
        const TABLES: [&str; 6] = ["sweep", "base", "axis", "point", "output", "plot"];
        if let Some(key) = root.keys().find(|k| !TABLES.contains(&k.as_str())) {
            return Err(ctx.key(
                "",
                key,
                "unknown table; a sweep file holds [sweep], a base run (sweep.base or [base]), \
                 [[axis]] or [[point]] tables, and optionally [output] and [plot]"
                    .into(),
            ));
        }
        let empty = toml::Table::new();
        let sweep_table = ctx.table(&root, "", "sweep")?.unwrap_or(&empty);
        let mut t = Reader::new(&ctx, "", "sweep", sweep_table);
        let base_path = t.string("base")?;
        let mode = t.choice("mode", &["product", "points"])?;
        t.finish()?;
        let (base, base_name) = match (base_path, ctx.table(&root, "", "base")?) {
            (Some(_), Some(_)) => {
                return Err(ctx.file_error(
                    "gives both sweep.base (a run file) and a [base] table: give one".into(),
                ))
            }
            (None, None) => {
                return Err(ctx.file_error(
                    "no base run: set sweep.base to a run file (relative to this file) or \
                     write the run in a [base] table"
                        .into(),
                ))
            }
            (Some(path), None) => read_base(&ctx, &folder.join(path))?,
            (None, Some(table)) => (table.clone(), format!("{file} [base]")),
        };
        let mut base = base;
        let mut overridden = Vec::new();
        for arg in base_overrides {
            let key = crate::config::apply_override(&mut base, arg)
                .map_err(|e| ctx.file_error(format!("the base run: {e}")))?;
            overridden.push((arg, key));
        }

        let axes = match root.get("axis") {
            None => Vec::new(),
            Some(value) => {
                let list = ctx.array_of_tables("", "axis", value)?;
                let mut axes = Vec::with_capacity(list.len());
                for (i, table) in list.iter().enumerate() {
                    axes.push(parse_axis(&ctx, i + 1, table)?);
                }
                axes
            }
        };
        if let Some((arg, key)) = overridden
            .iter()
            .find(|(_, key)| axes.iter().any(|a: &Axis| a.keys.contains(key)))
        {
            return Err(ctx.file_error(format!(
                "--set {arg}: an axis sets `{key}` at every point; change the axis instead"
            )));
        }
        let explicit = match root.get("point") {
            None => None,
            Some(value) => {
                let list = ctx.array_of_tables("", "point", value)?;
                let mut points = Vec::with_capacity(list.len());
                for (i, table) in list.iter().enumerate() {
                    points.push(flatten_point(&ctx, i + 1, table)?);
                }
                Some(points)
            }
        };
        let mode = match (mode, &explicit) {
            (Some("product"), Some(_)) => {
                return Err(ctx.key(
                    "",
                    "sweep.mode",
                    "is \"product\", but [[point]] tables list the points one by one; use \
                     mode = \"points\" or leave it out"
                        .into(),
                ))
            }
            (Some("points"), _) | (None, Some(_)) => Mode::Points,
            _ => Mode::Product,
        };
        check_distinct_keys(&ctx, &axes)?;
        let (coordinates, assignments, columns) = match explicit {
            Some(_) if !axes.is_empty() => {
                return Err(ctx.file_error(
                    "holds both [[axis]] and [[point]] tables: a sweep's points come from one \
                     or the other"
                        .into(),
                ))
            }
            Some(points) if points.is_empty() => return Err(no_points(&ctx)),
            Some(points) => {
                let keys: BTreeSet<&String> = points.iter().flatten().map(|(k, _)| k).collect();
                let columns = keys.into_iter().map(|k| Column::Key(k.clone())).collect();
                (vec![Vec::new(); points.len()], points, columns)
            }
            None if axes.is_empty() => return Err(no_points(&ctx)),
            None => {
                let (coordinates, assignments) = expand(&ctx, &axes, mode)?;
                (coordinates, assignments, axis_columns(&axes))
            }
        };
        check_column_names(&ctx, &columns)?;

        let output = ctx.table(&root, "", "output")?.unwrap_or(&empty);
        let mut t = Reader::new(&ctx, "", "output", output);
        let pictures = t.boolean("pictures")?;
        t.finish()?;

        let mut points = Vec::with_capacity(assignments.len());
        for (index, (coordinates, assignments)) in
            coordinates.into_iter().zip(assignments).enumerate()
        {
            let mut overrides: Vec<String> = assignments
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect();
            if let Some(pictures) = pictures {
                overrides.push(format!("output.pictures={pictures}"));
            }
            let config = RunConfig::from_table(&base_name, base.clone(), &overrides)
                .map_err(|error| point_error(file, index, &assignments, error))?;
            points.push(Point {
                coordinates,
                assignments,
                config,
            });
        }

        let names: Vec<&str> = columns.iter().map(Column::name).collect();
        let (plots, chosen) = match ctx.table(&root, "", "plot")? {
            Some(table) => parse_plots(&ctx, table, &names)?,
            None => (default_plots(&names, Format::Svg), false),
        };
        let mut sweep = Sweep {
            file: file.to_string(),
            base,
            base_name,
            mode,
            axes,
            columns,
            points,
            pictures,
            plots,
        };
        match sweep.check_plots() {
            Err(error) if chosen => return Err(error),
            // Default plots that do not fit the sweep (text columns, cells shared) are left out.
            Err(_) => sweep.plots = default_plots(&[], sweep.plots.format),
            Ok(()) => {}
        }
        Ok(sweep)
    }

    /// Refuses the sweep, naming the first point that would need more than `available`
    /// bytes of memory (the share of each point running at once). A run step, not part of
    /// validation: a sweep file is valid or not whatever the machine.
    pub fn check_memory(&self, available: u64) -> Result<(), SweepError> {
        for (index, point) in self.points.iter().enumerate() {
            if let Some(refusal) = point.config.memory_need().refusal(available) {
                return Err(SweepError::Point {
                    file: self.file.clone(),
                    point: index,
                    values: values_of(&point.assignments),
                    message: format!("{}: {refusal}", self.base_name),
                });
            }
        }
        Ok(())
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name() == name)
    }

    /// The columns of the plots hold numbers, and a phase diagram has at most one point per
    /// cell.
    fn check_plots(&self) -> Result<(), SweepError> {
        let error = |key: &str, message: String| SweepError::Key {
            file: self.file.clone(),
            place: String::new(),
            key: key.to_string(),
            message,
        };
        let numeric = |key: &str, name: &str| -> Result<(), SweepError> {
            let Some(column) = self.column(name) else {
                return Ok(());
            };
            for (i, point) in self.points.iter().enumerate() {
                let value = point.value(column);
                if !value.is_number() {
                    return Err(error(
                        key,
                        format!(
                            "plots need numbers, but {name} is {value} at point {i}; plot \
                             another column"
                        ),
                    ));
                }
            }
            Ok(())
        };
        for plot in &self.plots.lines {
            numeric("plot.line", &plot.x)?;
        }
        for plot in &self.plots.phases {
            numeric("plot.phase", &plot.x)?;
            numeric("plot.phase", &plot.y)?;
            let (Some(x), Some(y)) = (self.column(&plot.x), self.column(&plot.y)) else {
                continue;
            };
            let mut seen = BTreeMap::new();
            for (i, point) in self.points.iter().enumerate() {
                let cell = (point.value(x).to_string(), point.value(y).to_string());
                if let Some(first) = seen.insert(cell.clone(), i) {
                    return Err(error(
                        "plot.phase",
                        format!(
                            "points {first} and {i} fall in the same cell ({} = {}, {} = {}): \
                             a phase diagram needs one point per pair of values; sweep the \
                             other keys in another sweep",
                            plot.x, cell.0, plot.y, cell.1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The first difference between the runs of two sweeps, in words (`None`: they run the
    /// same points, with the same columns). Plots may differ.
    pub fn difference(&self, other: &Sweep) -> Option<String> {
        let names = |s: &Sweep| s.columns.iter().map(|c| c.name().to_string()).collect();
        let (a, b): (Vec<String>, Vec<String>) = (names(self), names(other));
        if a != b {
            return Some(format!(
                "the columns are {} in {} and {} in {}",
                a.join(", "),
                self.file,
                b.join(", "),
                other.file
            ));
        }
        if self.points.len() != other.points.len() {
            return Some(format!(
                "{} has {} points and {} has {}",
                self.file,
                self.points.len(),
                other.file,
                other.points.len()
            ));
        }
        for (i, (p, q)) in self.points.iter().zip(&other.points).enumerate() {
            let (fp, fq) = (flat(&p.config.to_json()), flat(&q.config.to_json()));
            let keys: BTreeSet<&String> = fp.keys().chain(fq.keys()).collect();
            for key in keys {
                let (x, y) = (fp.get(key), fq.get(key));
                if x != y {
                    let show = |v: Option<&serde_json::Value>| {
                        v.map_or("absent".to_string(), |v| v.to_string())
                    };
                    return Some(format!(
                        "point {i}: {key} is {} in {} and {} in {}",
                        show(x),
                        self.file,
                        show(y),
                        other.file
                    ));
                }
            }
            if p.coordinates != q.coordinates {
                return Some(format!(
                    "point {i}: the axes stand at different values in {} and {}",
                    self.file, other.file
                ));
            }
        }
        None
    }

    /// The sweep resolved: the base run inline, the axes' values (ranges written out) or the
    /// points, and the plots, defaults included. Read back, it gives the same sweep.
    pub fn to_toml_string(&self) -> String {
        let mut root = toml::Table::new();
        let mut sweep = toml::Table::new();
        let mode = match self.mode {
            Mode::Product => "product",
            Mode::Points => "points",
        };
        sweep.insert("mode".into(), mode.into());
        root.insert("sweep".into(), sweep.into());
        root.insert("base".into(), self.base.clone().into());
        if self.axes.is_empty() {
            let points: Vec<toml::Value> = self
                .points
                .iter()
                .map(|p| {
                    let mut table = toml::Table::new();
                    for (key, value) in &p.assignments {
                        insert_dotted(&mut table, key, value.clone());
                    }
                    table.into()
                })
                .collect();
            root.insert("point".into(), points.into());
        } else {
            let axes: Vec<toml::Value> = self
                .axes
                .iter()
                .map(|axis| {
                    let mut table = toml::Table::new();
                    if let Some(label) = &axis.label {
                        table.insert("name".into(), label.clone().into());
                    }
                    let keys: Vec<toml::Value> =
                        axis.keys.iter().map(|k| k.clone().into()).collect();
                    table.insert("keys".into(), keys.into());
                    table.insert("values".into(), axis.values.clone().into());
                    if let Some(offset) = &axis.offset {
                        table.insert("offset".into(), offset.clone());
                    }
                    table.into()
                })
                .collect();
            root.insert("axis".into(), axes.into());
        }
        if let Some(pictures) = self.pictures {
            let mut output = toml::Table::new();
            output.insert("pictures".into(), pictures.into());
            root.insert("output".into(), output.into());
        }
        root.insert("plot".into(), plots_table(&self.plots).into());
        root.to_string()
    }
}

/// Where messages come from.
struct Context<'a> {
    file: &'a str,
}

impl Context<'_> {
    fn key(&self, place: &str, key: &str, message: String) -> SweepError {
        SweepError::Key {
            file: self.file.to_string(),
            place: place.to_string(),
            key: key.to_string(),
            message,
        }
    }

    fn file_error(&self, message: String) -> SweepError {
        SweepError::File {
            file: self.file.to_string(),
            message,
        }
    }

    /// The table `name` of `parent` (at `prefix`), if present.
    fn table<'t>(
        &self,
        parent: &'t toml::Table,
        prefix: &str,
        name: &str,
    ) -> Result<Option<&'t toml::Table>, SweepError> {
        match parent.get(name) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => Ok(Some(t)),
            Some(other) => Err(self.key(
                "",
                &format!("{prefix}{name}"),
                format!("must be a table, got {}", describe(other)),
            )),
        }
    }

    /// A `[[name]]` array of tables; a single `[name]` table counts as one.
    fn array_of_tables<'t>(
        &self,
        prefix: &str,
        name: &str,
        value: &'t toml::Value,
    ) -> Result<Vec<&'t toml::Table>, SweepError> {
        let bad = || {
            self.key(
                "",
                &format!("{prefix}{name}"),
                format!("must be [[{prefix}{name}]] tables, got {}", describe(value)),
            )
        };
        match value {
            toml::Value::Table(t) => Ok(vec![t]),
            toml::Value::Array(items) => {
                items.iter().map(|v| v.as_table().ok_or_else(bad)).collect()
            }
            _ => Err(bad()),
        }
    }
}

/// Reads the base run file as a raw table; returns it with its name for messages.
fn read_base(ctx: &Context, path: &Path) -> Result<(toml::Table, String), SweepError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        ctx.key(
            "",
            "sweep.base",
            format!("cannot read the base run file {name}: {e}"),
        )
    })?;
    let table = text
        .parse::<toml::Table>()
        .map_err(|e| SweepError::Syntax {
            file: name.clone(),
            message: crate::config::syntax_message(&e),
        })?;
    Ok((table, name))
}

fn no_points(ctx: &Context) -> SweepError {
    ctx.file_error(
        "no points: give [[axis]] tables (a key and its values) or [[point]] tables".into(),
    )
}

/// A dotted key of a run file, such as `lattice.s22`: at least a table and a key, each of
/// letters, digits and underscores.
fn check_run_key(key: &str) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let word = |p: &&str| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if parts.len() >= 2 && parts.iter().all(word) {
        Ok(())
    } else {
        Err(format!(
            "\"{key}\" is not a key of a run file; write it as table.key, such as lattice.s22 \
             or continuum.g12"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats(values: &[toml::Value]) -> Vec<f64> {
        values.iter().map(|v| v.as_float().unwrap()).collect()
    }

    #[test]
    fn float_ranges_land_on_decimals() {
        let r = range(&(-0.6).into(), &0.2.into(), Some(&0.1.into()), None).unwrap();
        assert_eq!(
            floats(&r),
            [-0.6, -0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2]
        );
        assert!(floats(&r)[6].is_sign_positive());
        let r = range(
            &0.0.into(),
            &1.0.into(),
            None,
            Some(&toml::Value::Integer(4)),
        )
        .unwrap();
        assert_eq!(floats(&r), [0.0, 0.3333333333, 0.6666666667, 1.0]);
    }

    #[test]
    fn sums_of_decimals_are_decimals() {
        assert_eq!(add(&0.8.into(), &(-0.3).into()), toml::Value::Float(0.5));
        assert_eq!(add(&0.1.into(), &0.2.into()), toml::Value::Float(0.3));
        assert_eq!(
            add(&toml::Value::Integer(2), &toml::Value::Integer(3)),
            toml::Value::Integer(5)
        );
    }
}
