//! Parameter sweeps: a base run configuration and axes over its keys, expanded into points.
//! Every point is validated exactly as `strata run` validates a run file with `--set`
//! overrides, and a sweep with an invalid point is refused whole, before anything runs.
//! The format is described in docs/sweeps.md; running the points is the binary's business.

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

/// A measured quantity of a run, as a column of `sweep.csv` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Wavelength,
    LayerPairs,
    KinkSpeed,
    SegregationIndex,
    Steps,
    WallTime,
}

impl Quantity {
    pub const ALL: [Quantity; 6] = [
        Quantity::Wavelength,
        Quantity::LayerPairs,
        Quantity::KinkSpeed,
        Quantity::SegregationIndex,
        Quantity::Steps,
        Quantity::WallTime,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Quantity::Wavelength => "wavelength",
            Quantity::LayerPairs => "layer_pairs",
            Quantity::KinkSpeed => "kink_speed",
            Quantity::SegregationIndex => "segregation_index",
            Quantity::Steps => "steps",
            Quantity::WallTime => "wall_time",
        }
    }

    fn from_name(name: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == name)
    }
}

/// What colours the cells of a phase diagram.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colour {
    /// The verdict: stratified, segregated, mixed, or failed.
    Verdict,
    /// A measured quantity, on a colour scale.
    Quantity(Quantity),
}

impl Colour {
    pub fn name(self) -> &'static str {
        match self {
            Colour::Verdict => "verdict",
            Colour::Quantity(q) => q.name(),
        }
    }
}

/// A phase diagram: a cell per point over two columns.
#[derive(Clone, Debug, PartialEq)]
pub struct PhasePlot {
    pub x: String,
    pub y: String,
    pub colour: Colour,
    pub title: Option<String>,
}

/// A measured quantity against one column, with its least-squares line if `fit`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    pub x: String,
    pub y: Quantity,
    pub fit: bool,
    pub title: Option<String>,
}

/// The format of the plots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

/// The plots drawn beside `sweep.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plots {
    pub phases: Vec<PhasePlot>,
    pub lines: Vec<LinePlot>,
    pub format: Format,
}

impl PhasePlot {
    /// Its file name, without extension.
    pub fn stem(&self) -> String {
        format!("phase-{}", self.colour.name())
    }
}

impl LinePlot {
    /// Its file name, without extension.
    pub fn stem(&self) -> String {
        format!("{}-vs-{}", self.y.name(), self.x)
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

/// One table of a sweep file, read key by key; keys never read are errors.
struct Reader<'a> {
    ctx: &'a Context<'a>,
    /// `[[axis]] 2: ` or empty.
    place: String,
    /// The dotted path of the table, for keys in messages (empty inside `[[...]]` tables).
    prefix: String,
    keys: Keys<'a>,
}

impl<'a> Reader<'a> {
    /// The table at `path` (empty for the entries of an array of tables, named by `place`).
    fn new(ctx: &'a Context<'a>, place: &str, path: &str, table: &'a toml::Table) -> Self {
        Reader {
            ctx,
            place: place.to_string(),
            prefix: if path.is_empty() {
                String::new()
            } else {
                format!("{path}.")
            },
            keys: Keys::new(table),
        }
    }

    fn error(&self, key: &str, message: String) -> SweepError {
        self.ctx
            .key(&self.place, &format!("{}{key}", self.prefix), message)
    }

    fn get(&mut self, key: &'static str) -> Option<&'a toml::Value> {
        self.keys.get(key)
    }

    fn string(&mut self, key: &'static str) -> Result<Option<&'a str>, SweepError> {
        self.keys.string(key).map_err(|m| self.error(key, m))
    }

    fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, SweepError> {
        self.keys.boolean(key).map_err(|m| self.error(key, m))
    }

    fn choice(
        &mut self,
        key: &'static str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, SweepError> {
        self.keys
            .choice(key, choices)
            .map_err(|m| self.error(key, m))
    }

    /// A number (integer or float).
    fn number(&mut self, key: &'static str) -> Result<Option<&'a toml::Value>, SweepError> {
        match self.get(key) {
            None => Ok(None),
            Some(v @ (toml::Value::Integer(_) | toml::Value::Float(_))) if finite(v) => Ok(Some(v)),
            Some(other) => Err(self.error(
                key,
                format!("must be a finite number, got {}", describe(other)),
            )),
        }
    }

    fn finish(self) -> Result<(), SweepError> {
        match self.keys.unread() {
            None => Ok(()),
            Some((key, hint)) => Err(self.error(
                key,
                format!(
                    "unknown key{hint}; accepted: {}",
                    self.keys.known().join(", ")
                ),
            )),
        }
    }
}

fn finite(value: &toml::Value) -> bool {
    match value {
        toml::Value::Float(x) => x.is_finite(),
        _ => true,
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

fn parse_axis(ctx: &Context, number: usize, table: &toml::Table) -> Result<Axis, SweepError> {
    let place = format!("[[axis]] {number}: ");
    let mut t = Reader::new(ctx, &place, "", table);
    let key = t.string("key")?;
    let keys = t.get("keys");
    let label = t.string("name")?.map(str::to_string);
    let offset = t.number("offset")?.cloned();
    let values = t.get("values");
    let from = t.number("from")?;
    let to = t.number("to")?;
    let step = t.number("step")?;
    let count = t.get("count");
    t.finish()?;
    let err = |key: &str, message: String| ctx.key(&place, key, message);

    let keys: Vec<String> = match (key, keys) {
        (Some(_), Some(_)) => {
            return Err(err(
                "keys",
                "give `key` (one key) or `keys` (keys that move together), not both".into(),
            ))
        }
        (None, None) => {
            return Err(err(
                "key",
                "is missing: say which key of the run the axis sets, such as \
                 key = \"lattice.s22\""
                    .into(),
            ))
        }
        (Some(key), None) => vec![key.to_string()],
        (None, Some(toml::Value::Array(items))) if !items.is_empty() => items
            .iter()
            .map(|v| match v {
                toml::Value::String(s) => Ok(s.clone()),
                other => Err(err(
                    "keys",
                    format!("must be a list of strings, got {}", describe(other)),
                )),
            })
            .collect::<Result<_, _>>()?,
        (None, Some(other)) => {
            return Err(err(
                "keys",
                format!(
                    "must be a non-empty list of strings, got {}",
                    describe(other)
                ),
            ))
        }
    };
    for key in &keys {
        check_run_key(key).map_err(|m| err(if keys.len() > 1 { "keys" } else { "key" }, m))?;
    }

    let ranged = from.is_some() || to.is_some() || step.is_some() || count.is_some();
    let values = match (values, ranged) {
        (Some(_), true) => {
            return Err(err(
                "values",
                "give `values` (a list) or a range (`from`, `to` and `step` or `count`), \
                 not both"
                    .into(),
            ))
        }
        (Some(toml::Value::Array(items)), false) => {
            if items.is_empty() {
                return Err(err(
                    "values",
                    "is empty: an axis needs at least one value".into(),
                ));
            }
            for item in items {
                let scalar = matches!(
                    item,
                    toml::Value::Integer(_)
                        | toml::Value::Float(_)
                        | toml::Value::String(_)
                        | toml::Value::Boolean(_)
                );
                if !scalar || !finite(item) {
                    return Err(err(
                        "values",
                        format!(
                            "must hold finite numbers, strings or booleans, got {}",
                            describe(item)
                        ),
                    ));
                }
            }
            items.clone()
        }
        (Some(other), false) => {
            return Err(err(
                "values",
                format!("must be a list, got {}", describe(other)),
            ))
        }
        (None, true) => {
            let missing = |key| {
                err(
                    key,
                    "is missing: a range needs from, to, and step or count".into(),
                )
            };
            let from = from.ok_or_else(|| missing("from"))?;
            let to = to.ok_or_else(|| missing("to"))?;
            range(from, to, step, count).map_err(|(key, message)| err(key, message))?
        }
        (None, false) => {
            return Err(err(
                "values",
                "is missing: give the axis `values = [...]` or a range (from, to, and step \
                 or count)"
                    .into(),
            ))
        }
    };
    if offset.is_some() {
        if let Some(bad) = values
            .iter()
            .find(|v| !matches!(v, toml::Value::Integer(_) | toml::Value::Float(_)))
        {
            return Err(err(
                "offset",
                format!(
                    "applies to numbers, but the axis has the value {}",
                    describe(bad)
                ),
            ));
        }
    }
    Ok(Axis {
        label,
        keys,
        values,
        offset,
    })
}

/// The values of a range `from..=to` by `step`, or `count` values evenly spaced. Integer
/// `from`, `to` and `step` (or integer `from`, `to` with whole steps) give integers;
/// otherwise floats computed as `from + i * step` (never by accumulation), those between the
/// ends rounded to nine digits below the step, so that `0.1` steps give `0.3`, not
/// `0.30000000000000004`; `to` is included, exactly, when the grid reaches it (to within a
/// billionth of a step).
fn range(
    from: &toml::Value,
    to: &toml::Value,
    step: Option<&toml::Value>,
    count: Option<&toml::Value>,
) -> Result<Vec<toml::Value>, (&'static str, String)> {
    let count = match count {
        None => None,
        Some(toml::Value::Integer(n)) if (1..=MAX_POINTS as i64).contains(n) => Some(*n as usize),
        Some(other) => {
            return Err((
                "count",
                format!(
                    "must be an integer from 1 to {MAX_POINTS}, got {}",
                    describe(other)
                ),
            ))
        }
    };
    let too_many = |n: f64| {
        (
            "step",
            format!("gives about {n:.0} values, more than the {MAX_POINTS} a sweep may have"),
        )
    };
    let as_f64 = |v: &toml::Value| match v {
        toml::Value::Integer(n) => *n as f64,
        toml::Value::Float(x) => *x,
        _ => f64::NAN,
    };
    match (step, count) {
        (Some(_), Some(_)) => Err(("count", "give `step` or `count`, not both".into())),
        (None, None) => Err(("step", "is missing: a range needs `step` or `count`".into())),
        (Some(step), None) => {
            if let (toml::Value::Integer(a), toml::Value::Integer(b), toml::Value::Integer(s)) =
                (from, to, step)
            {
                let (a, b, s) = (i128::from(*a), i128::from(*b), i128::from(*s));
                check_step(a == b, s == 0, (b - a).signum() * s.signum() < 0)?;
                let n = if s == 0 { 1 } else { (b - a) / s + 1 };
                if n > MAX_POINTS as i128 {
                    return Err(too_many(n as f64));
                }
                return Ok((0..n)
                    .map(|i| toml::Value::Integer((a + i * s) as i64))
                    .collect());
            }
            let (a, b, s) = (as_f64(from), as_f64(to), as_f64(step));
            check_step(a == b, s == 0.0, (b - a) * s < 0.0)?;
            let span = if s == 0.0 { 0.0 } else { (b - a) / s };
            if span + 1.0 > MAX_POINTS as f64 {
                return Err(too_many(span + 1.0));
            }
            let n = (span + 1e-9).floor() as usize + 1;
            Ok((0..n)
                .map(|i| {
                    let x = a + i as f64 * s;
                    toml::Value::Float(if i == 0 {
                        a
                    } else if (x - b).abs() <= 1e-9 * s.abs() {
                        b
                    } else {
                        round_below(x, s)
                    })
                })
                .collect())
        }
        (None, Some(n)) => {
            if n == 1 {
                return if as_f64(from) == as_f64(to) {
                    Ok(vec![from.clone()])
                } else {
                    Err((
                        "count",
                        "is 1, but from and to differ: give count >= 2".into(),
                    ))
                };
            }
            if let (toml::Value::Integer(a), toml::Value::Integer(b)) = (from, to) {
                let (a, b, gaps) = (i128::from(*a), i128::from(*b), (n - 1) as i128);
                if (b - a) % gaps != 0 {
                    return Err((
                        "count",
                        format!(
                            "from = {a}, to = {b} and count = {n} do not give whole steps; \
                             choose another count, or write from and to as floats ({a}.0) \
                             for a float key"
                        ),
                    ));
                }
                let s = (b - a) / gaps;
                return Ok((0..n as i128)
                    .map(|i| toml::Value::Integer((a + i * s) as i64))
                    .collect());
            }
            let (a, b) = (as_f64(from), as_f64(to));
            let s = (b - a) / (n - 1) as f64;
            Ok((0..n)
                .map(|i| {
                    toml::Value::Float(match i {
                        0 => a,
                        i if i == n - 1 => b,
                        i => round_below(a + i as f64 * s, s),
                    })
                })
                .collect())
        }
    }
}

/// Refuses a zero step (unless `from = to`) and a step away from `to`.
fn check_step(same: bool, zero: bool, away: bool) -> Result<(), (&'static str, String)> {
    if zero && !same {
        Err(("step", "must not be 0".into()))
    } else if away {
        Err((
            "step",
            "goes away from `to`: its sign must be that of to - from".into(),
        ))
    } else {
        Ok(())
    }
}

/// `x` rounded to nine decimal digits below the magnitude of `step` (`x` itself for a step
/// of 0), with -0 written as 0.
fn round_below(x: f64, step: f64) -> f64 {
    if step == 0.0 {
        return x;
    }
    let digits = (9.0 - step.abs().log10().floor()).clamp(0.0, 300.0) as usize;
    let rounded: f64 = format!("{x:.digits$}").parse().unwrap_or(x);
    rounded + 0.0
}

/// `a + b` for two numbers: integers stay integers; floats are rounded to 12 significant
/// digits of the larger, so that decimal inputs give decimal sums.
fn add(a: &toml::Value, b: &toml::Value) -> toml::Value {
    match (a, b) {
        (toml::Value::Integer(x), toml::Value::Integer(y)) => match x.checked_add(*y) {
            Some(sum) => toml::Value::Integer(sum),
            None => toml::Value::Float(*x as f64 + *y as f64),
        },
        _ => {
            let f = |v: &toml::Value| match v {
                toml::Value::Integer(n) => *n as f64,
                toml::Value::Float(x) => *x,
                _ => f64::NAN,
            };
            let (x, y) = (f(a), f(b));
            let scale = x.abs().max(y.abs());
            let sum = x + y;
            if scale == 0.0 || !sum.is_finite() {
                return toml::Value::Float(sum);
            }
            let digits = (11.0 - scale.log10().floor()).clamp(0.0, 300.0) as usize;
            toml::Value::Float(format!("{sum:.digits$}").parse::<f64>().unwrap_or(sum) + 0.0)
        }
    }
}

/// No key may be set by two axes.
fn check_distinct_keys(ctx: &Context, axes: &[Axis]) -> Result<(), SweepError> {
    let mut seen = BTreeMap::new();
    for (i, axis) in axes.iter().enumerate() {
        for key in &axis.keys {
            if let Some(first) = seen.insert(key.as_str(), i + 1) {
                return Err(ctx.key(
                    &format!("[[axis]] {}: ", i + 1),
                    "key",
                    format!(
                        "{key} is already set by [[axis]] {first}: a key can move with one \
                         axis only (list keys that move together in one axis's `keys`)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The columns of a sweep over axes: each axis's name, then its keys not already named.
fn axis_columns(axes: &[Axis]) -> Vec<Column> {
    let mut columns: Vec<Column> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| Column::Axis(i, a.name().to_string()))
        .collect();
    for axis in axes {
        for key in &axis.keys {
            if !columns.iter().any(|c| c.name() == key) {
                columns.push(Column::Key(key.clone()));
            }
        }
    }
    columns
}

/// Column names are distinct and fit in a CSV header unquoted.
fn check_column_names(ctx: &Context, columns: &[Column]) -> Result<(), SweepError> {
    let mut seen = BTreeSet::new();
    let reserved = ["point", "status", "verdict", "error"];
    for column in columns {
        let name = column.name();
        let plain = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
        let clash = reserved.contains(&name) || Quantity::from_name(name).is_some();
        if !plain || clash || !seen.insert(name) {
            return Err(ctx.file_error(format!(
                "the column name \"{name}\" (an axis's name or key) {}",
                if !plain {
                    "may hold only letters, digits, `_`, `.` and `-`"
                } else if clash {
                    "is the name of a column of the results"
                } else {
                    "is used twice"
                }
            )));
        }
    }
    Ok(())
}

/// The coordinates and assignments of every point of the axes.
/// The keys a point sets, with their values.
type Assignments = Vec<(String, toml::Value)>;

fn expand(
    ctx: &Context,
    axes: &[Axis],
    mode: Mode,
) -> Result<(Vec<Vec<toml::Value>>, Vec<Assignments>), SweepError> {
    let indices: Vec<Vec<usize>> = match mode {
        Mode::Product => {
            let total = axes.iter().try_fold(1usize, |n, a| {
                n.checked_mul(a.values.len()).filter(|&n| n <= MAX_POINTS)
            });
            if total.is_none() {
                let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
                return Err(ctx.file_error(format!(
                    "the product of the axes ({} values) has more than the {MAX_POINTS} points a \
                     sweep may have",
                    sizes.join(" x ")
                )));
            }
            let mut all = vec![Vec::new()];
            for axis in axes {
                all = all
                    .into_iter()
                    .flat_map(|prefix| {
                        (0..axis.values.len()).map(move |j| {
                            let mut next = prefix.clone();
                            next.push(j);
                            next
                        })
                    })
                    .collect();
            }
            all
        }
        Mode::Points => {
            let n = axes[0].values.len();
            if let Some((i, axis)) = axes.iter().enumerate().find(|(_, a)| a.values.len() != n) {
                return Err(ctx.file_error(format!(
                    "mode = \"points\" takes the i-th value of every axis together, but \
                     [[axis]] 1 has {n} values and [[axis]] {} has {}",
                    i + 1,
                    axis.values.len()
                )));
            }
            (0..n).map(|j| vec![j; axes.len()]).collect()
        }
    };
    let mut coordinates = Vec::with_capacity(indices.len());
    let mut assignments = Vec::with_capacity(indices.len());
    for index in indices {
        let here: Vec<toml::Value> = index
            .iter()
            .zip(axes)
            .map(|(&j, a)| a.values[j].clone())
            .collect();
        let mut set = Vec::new();
        for (value, axis) in here.iter().zip(axes) {
            let value = match &axis.offset {
                Some(offset) => add(value, offset),
                None => value.clone(),
            };
            for key in &axis.keys {
                set.push((key.clone(), value.clone()));
            }
        }
        coordinates.push(here);
        assignments.push(set);
    }
    Ok((coordinates, assignments))
}

/// A `[[point]]` table as `(dotted key, value)` pairs, in key order.
fn flatten_point(
    ctx: &Context,
    number: usize,
    table: &toml::Table,
) -> Result<Vec<(String, toml::Value)>, SweepError> {
    fn walk(
        prefix: &str,
        table: &toml::Table,
        out: &mut Vec<(String, toml::Value)>,
    ) -> Result<(), (String, String)> {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(inner) => walk(&path, inner, out)?,
                v @ (toml::Value::Integer(_)
                | toml::Value::Float(_)
                | toml::Value::String(_)
                | toml::Value::Boolean(_))
                    if finite(v) =>
                {
                    check_run_key(&path).map_err(|m| (path.clone(), m))?;
                    out.push((path, v.clone()));
                }
                other => {
                    return Err((
                        path,
                        format!(
                            "must be a finite number, a string or a boolean, got {}",
                            describe(other)
                        ),
                    ))
                }
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk("", table, &mut out)
        .map_err(|(key, message)| ctx.key(&format!("[[point]] {number}: "), &key, message))?;
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Sets `key` (dotted) in `table`, creating the tables on the way.
fn insert_dotted(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut here = table;
    for part in parts {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Table::new().into());
        if !entry.is_table() {
            *entry = toml::Table::new().into();
        }
        let toml::Value::Table(next) = entry else {
            return;
        };
        here = next;
    }
    here.insert(last.to_string(), value);
}

/// A point's invalid configuration, said as the sweep's: its number, its values, and the
/// run's message (without the file when the key at fault is one the point sets).
fn point_error(
    file: &str,
    point: usize,
    assignments: &[(String, toml::Value)],
    error: ConfigError,
) -> SweepError {
    let values = values_of(assignments);
    let message = match &error {
        ConfigError::Key { key, message, .. } if assignments.iter().any(|(k, _)| k == key) => {
            format!("key `{key}`: {message}")
        }
        _ => error.to_string(),
    };
    SweepError::Point {
        file: file.to_string(),
        point,
        values,
        message,
    }
}

/// The keys a point sets, with their values, for messages: `lattice.s22 = 5, ...`.
fn values_of(assignments: &[(String, toml::Value)]) -> String {
    assignments
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A JSON object as `dotted.key -> value` for its leaves.
fn flat(value: &serde_json::Value) -> BTreeMap<String, serde_json::Value> {
    fn walk(
        prefix: &str,
        value: &serde_json::Value,
        out: &mut BTreeMap<String, serde_json::Value>,
    ) {
        match value {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let path = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&path, v, out);
                }
            }
            leaf => {
                out.insert(prefix.to_string(), leaf.clone());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", value, &mut out);
    out
}

/// The plots when none are chosen: the phase diagram of the first two columns, or the
/// wavelength against the only one.
fn default_plots(names: &[&str], format: Format) -> Plots {
    let (phases, lines) = match names {
        [x] => (
            Vec::new(),
            vec![LinePlot {
                x: x.to_string(),
                y: Quantity::Wavelength,
                fit: false,
                title: None,
            }],
        ),
        [x, y, ..] => (
            vec![PhasePlot {
                x: x.to_string(),
                y: y.to_string(),
                colour: Colour::Verdict,
                title: None,
            }],
            Vec::new(),
        ),
        [] => (Vec::new(), Vec::new()),
    };
    Plots {
        phases,
        lines,
        format,
    }
}

/// The `[plot]` table; says whether it chooses the plots (`phase` or `line` given, if only
/// as empty lists), else the defaults are drawn in its format.
fn parse_plots(
    ctx: &Context,
    table: &toml::Table,
    names: &[&str],
) -> Result<(Plots, bool), SweepError> {
    let mut t = Reader::new(ctx, "", "plot", table);
    let format = match t.choice("format", &["svg", "png"])? {
        Some("png") => Format::Png,
        _ => Format::Svg,
    };
    let phase = t.get("phase");
    let line = t.get("line");
    t.finish()?;
    if phase.is_none() && line.is_none() {
        return Ok((default_plots(names, format), false));
    }
    let column = |place: &str, key: &str, value: Option<&str>| -> Result<String, SweepError> {
        let value = value.ok_or_else(|| {
            ctx.key(
                place,
                key,
                format!("is missing: one of {}", names.join(", ")),
            )
        })?;
        if names.contains(&value) {
            Ok(value.to_string())
        } else {
            Err(ctx.key(
                place,
                key,
                format!(
                    "\"{value}\" is not a column of this sweep; its columns are {}",
                    names.join(", ")
                ),
            ))
        }
    };
    let quantity_names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
    let quantity = |place: &str, key: &str, value: &str| {
        Quantity::from_name(value).ok_or_else(|| {
            ctx.key(
                place,
                key,
                format!(
                    "\"{value}\" is not a measured quantity; accepted: {}",
                    quantity_names.join(", ")
                ),
            )
        })
    };

    let mut phases: Vec<PhasePlot> = Vec::new();
    if let Some(value) = phase {
        for (i, table) in ctx
            .array_of_tables("plot.", "phase", value)?
            .into_iter()
            .enumerate()
        {
            let place = format!("[[plot.phase]] {}: ", i + 1);
            let mut t = Reader::new(ctx, &place, "", table);
            let x = column(&place, "x", t.string("x")?)?;
            let y = column(&place, "y", t.string("y")?)?;
            let colour = match t.string("colour")? {
                None | Some("verdict") => Colour::Verdict,
                Some(name) => Colour::Quantity(quantity(&place, "colour", name).map_err(|_| {
                    ctx.key(
                        &place,
                        "colour",
                        format!(
                            "\"{name}\" is neither \"verdict\" nor a measured quantity ({})",
                            quantity_names.join(", ")
                        ),
                    )
                })?),
            };
            let title = t.string("title")?.map(str::to_string);
            t.finish()?;
            if x == y {
                return Err(ctx.key(&place, "y", "must differ from x".into()));
            }
            if phases.iter().any(|p| p.colour == colour) {
                return Err(ctx.key(
                    &place,
                    "colour",
                    format!(
                        "two phase diagrams coloured by {} would share the file phase-{}; \
                         colour them differently",
                        colour.name(),
                        colour.name()
                    ),
                ));
            }
            phases.push(PhasePlot {
                x,
                y,
                colour,
                title,
            });
        }
    }
    let mut lines: Vec<LinePlot> = Vec::new();
    if let Some(value) = line {
        for (i, table) in ctx
            .array_of_tables("plot.", "line", value)?
            .into_iter()
            .enumerate()
        {
            let place = format!("[[plot.line]] {}: ", i + 1);
            let mut t = Reader::new(ctx, &place, "", table);
            let x = column(&place, "x", t.string("x")?)?;
            let y = match t.string("y")? {
                Some(name) => quantity(&place, "y", name)?,
                None => {
                    return Err(ctx.key(
                        &place,
                        "y",
                        format!("is missing: one of {}", quantity_names.join(", ")),
                    ))
                }
            };
            let fit = t.boolean("fit")?.unwrap_or(false);
            let title = t.string("title")?.map(str::to_string);
            t.finish()?;
            let plot = LinePlot { x, y, fit, title };
            if lines.iter().any(|l| l.stem() == plot.stem()) {
                return Err(ctx.key(&place, "y", format!("{} is plotted twice", plot.stem())));
            }
            lines.push(plot);
        }
    }
    Ok((
        Plots {
            phases,
            lines,
            format,
        },
        true,
    ))
}

/// The `[plot]` table of the resolved sweep.
fn plots_table(plots: &Plots) -> toml::Table {
    let mut table = toml::Table::new();
    table.insert("format".into(), plots.format.extension().into());
    let title = |t: &mut toml::Table, title: &Option<String>| {
        if let Some(title) = title {
            t.insert("title".into(), title.clone().into());
        }
    };
    let phases: Vec<toml::Value> = plots
        .phases
        .iter()
        .map(|p| {
            let mut t = toml::Table::new();
            t.insert("x".into(), p.x.clone().into());
            t.insert("y".into(), p.y.clone().into());
            t.insert("colour".into(), p.colour.name().into());
            title(&mut t, &p.title);
            t.into()
        })
        .collect();
    let lines: Vec<toml::Value> = plots
        .lines
        .iter()
        .map(|l| {
            let mut t = toml::Table::new();
            t.insert("x".into(), l.x.clone().into());
            t.insert("y".into(), l.y.name().into());
            t.insert("fit".into(), l.fit.into());
            title(&mut t, &l.title);
            t.into()
        })
        .collect();
    table.insert("phase".into(), phases.into());
    table.insert("line".into(), lines.into());
    table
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
