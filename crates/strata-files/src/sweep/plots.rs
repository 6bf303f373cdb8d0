//! The plots a sweep draws of its table: a phase diagram of the verdict over two axes, or
//! lines of a quantity against one, in SVG or PNG; those of the file's `[plot]` section,
//! or by default one per pair of axes.

use super::*;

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

    pub(super) fn from_name(name: &str) -> Option<Quantity> {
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

/// The plots when none are chosen: the phase diagram of the first two columns, or the
/// wavelength against the only one.
pub(super) fn default_plots(names: &[&str], format: Format) -> Plots {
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
pub(super) fn parse_plots(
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
pub(super) fn plots_table(plots: &Plots) -> toml::Table {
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
