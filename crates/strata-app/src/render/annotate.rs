//! Pictures a physicist can read: a picture of a pile framed by axes in the run's units, a
//! legend of its colours, and notes (the stretch, the step or time of a frame). The frame
//! ([`Chrome`]) is drawn once, through plotters on a [`Raster`], and each picture is set
//! into it, so an animation's frames differ only where the pile and the note do.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::raster::Raster;
use super::Image;

/// An axis of a picture: its name and the run's values at the picture's two edges (left
/// and right, or bottom and top); an `integer` axis is ticked at whole numbers only.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: String,
    pub from: f64,
    pub to: f64,
    pub integer: bool,
}

/// An entry of a legend.
#[derive(Clone, Debug, PartialEq)]
pub enum Key {
    /// A colour and what it shows.
    Swatch([u8; 3], String),
    /// A colour bar from `from` to `to`, named, with the values at its ends.
    Ramp {
        name: String,
        from: ([u8; 3], String),
        to: ([u8; 3], String),
    },
}

/// What is written around a picture.
#[derive(Clone, Debug, PartialEq)]
pub struct Annotation {
    pub x: Axis,
    pub y: Axis,
    pub legend: Vec<Key>,
    /// A line above the legend (the stretch); an animation's frames add their step or time.
    pub notes: Vec<String>,
}

impl Annotation {
    /// The annotation of a lattice picture of `species` species showing columns
    /// `columns.0..columns.1` (from 0) and rows `rows.0..rows.1`, a column drawn `stretch`
    /// rows wide; with the colours of the rolling grains where they are drawn, and of the
    /// substrate where there is some.
    pub fn lattice(
        species: usize,
        columns: (usize, usize),
        rows: (u64, u64),
        stretch: f64,
        rolling: bool,
        substrate: bool,
    ) -> Annotation {
        let colours = super::lattice_colours(species);
        let mut legend: Vec<Key> = if species == 2 {
            vec![
                Key::Swatch(colours[1], "small".into()),
                Key::Swatch(colours[2], "large".into()),
            ]
        } else {
            (1..=species)
                .map(|a| {
                    let name = match a {
                        1 => "species 1 (smallest)".to_string(),
                        a if a == species => format!("species {a} (largest)"),
                        a => format!("species {a}"),
                    };
                    Key::Swatch(colours[a], name)
                })
                .collect()
        };
        if substrate {
            legend.push(Key::Swatch(colours[species + 1], "substrate".into()));
        }
        if rolling {
            let (first, last) = (colours[species + 2], colours[2 * species + 1]);
            if species == 2 {
                legend.push(Key::Swatch(first, "small, rolling".into()));
                legend.push(Key::Swatch(last, "large, rolling".into()));
            } else {
                legend.push(Key::Ramp {
                    name: "rolling, species".into(),
                    from: (first, "1".into()),
                    to: (last, species.to_string()),
                });
            }
        }
        Annotation {
            x: Axis {
                name: "column".into(),
                from: columns.0 as f64,
                to: columns.1 as f64,
                integer: true,
            },
            y: Axis {
                name: "height (grains)".into(),
                from: rows.0 as f64,
                to: rows.1 as f64,
                integer: true,
            },
            legend,
            notes: stretched("a column drawn", stretch, " rows wide"),
        }
    }

    /// The annotation of a continuum picture of cells `cells.0..cells.1` of width `dx` and
    /// rows `rows.0..rows.1` of height `dz`, drawn to scale times `stretch` horizontally;
    /// with the colours of the rolling layers where they are drawn.
    pub fn deposit(
        dx: f64,
        dz: f64,
        cells: (usize, usize),
        rows: (u64, u64),
        stretch: f64,
        rolling: bool,
    ) -> Annotation {
        let mut legend = vec![Key::Ramp {
            name: "phi1".into(),
            from: (super::LARGE_COLOUR, "0 (all large)".into()),
            to: (super::SMALL_COLOUR, "1 (all small)".into()),
        }];
        if rolling {
            legend.push(Key::Swatch(
                super::ROLLING_SMALL_COLOUR,
                "small, rolling".into(),
            ));
            legend.push(Key::Swatch(
                super::ROLLING_LARGE_COLOUR,
                "large, rolling".into(),
            ));
        }
        Annotation {
            x: Axis {
                name: "x".into(),
                from: cells.0 as f64 * dx,
                to: cells.1 as f64 * dx,
                integer: false,
            },
            y: Axis {
                name: "h".into(),
                from: rows.0 as f64 * dz,
                to: rows.1 as f64 * dz,
                integer: false,
            },
            legend,
            notes: stretched("x drawn", stretch, " times its scale"),
        }
    }
}

/// The note of a picture stretched `stretch` times horizontally, none when it is not: the
/// slopes look that many times shallower.
fn stretched(what: &str, stretch: f64, unit: &str) -> Vec<String> {
    if stretch == 1.0 {
        return Vec::new();
    }
    let (factor, look) = if stretch > 1.0 {
        (stretch, "shallower")
    } else {
        (1.0 / stretch, "steeper")
    };
    vec![format!(
        "{what} {}{unit}: slopes look {} times {look}",
        tick_label(stretch, false),
        tick_label(factor, false)
    )]
}

/// Font pixels of a glyph cell (the raster's built-in 5x7 font): advance and height.
const ADVANCE: u32 = 6;
const GLYPH_ROWS: u32 = 9;

/// The frame of pictures of one size: the axes, the legend and the notes drawn around a
/// blank where the picture goes.
#[derive(Clone, Debug)]
pub struct Chrome {
    template: Image,
    /// Where the picture's top left pixel goes, and its size.
    at: (u32, u32),
    picture: (u32, u32),
    /// Where the per-frame note starts, and the font's scale.
    note_at: (i32, i32),
    scale: u32,
}

impl Chrome {
    /// The frame of pictures of `(width, height)` pixels, annotated by `annotation`.
    pub fn new((width, height): (u32, u32), annotation: &Annotation) -> Chrome {
        let scale = if width >= 480 { 2 } else { 1 };
        let font = f64::from(10 * scale);
        let char_width = ADVANCE * scale;
        let line = (GLYPH_ROWS + 3) * scale;
        let label = |v: f64, integer: bool| tick_label(v, integer).chars().count() as u32;
        let y_chars = label(annotation.y.from, annotation.y.integer)
            .max(label(annotation.y.to, annotation.y.integer))
            .max(label((annotation.y.from + annotation.y.to) / 2.0, false));
        let left = y_chars * char_width + line + 10 * scale;
        let bottom = 2 * line + 8 * scale;
        let right = 4 * char_width;
        // Notes on the first line, if any, the legend on the lines after it, wrapped to the
        // width.
        let total_width = left + width + right;
        let legend = lay_out(&annotation.legend, total_width - 2 * scale, scale);
        let legend_lines = legend.iter().map(|&(_, line)| line + 1).max().unwrap_or(0);
        let notes_lines = u32::from(!annotation.notes.is_empty());
        let top = (notes_lines + legend_lines) * line + 4 * scale;
        let total_height = top + height + bottom;
        let mut template = Image::filled(total_width, total_height, [255; 3]);
        {
            let root = Raster::new(&mut template).into_drawing_area();
            let text = |s: &str, x: i32, y: i32, colour: RGBColor| {
                let style = TextStyle::from(("sans-serif", font).into_font())
                    .color(&colour)
                    .pos(Pos::new(HPos::Left, VPos::Top));
                let _ = root.draw_text(s, &style, (x, y));
            };
            let notes = annotation.notes.join("; ");
            text(&notes, (2 * scale) as i32, (2 * scale) as i32, BLACK);
            for (&(x, row), key) in legend.iter().zip(&annotation.legend) {
                let y = ((notes_lines + row) * line + 2 * scale) as i32;
                let side = (7 * scale) as i32;
                let swatch = |x: i32, colour: [u8; 3]| {
                    let rgb = RGBColor(colour[0], colour[1], colour[2]);
                    let _ = root.draw(&Rectangle::new(
                        [(x, y), (x + side, y + side)],
                        rgb.filled(),
                    ));
                    let _ = root.draw(&Rectangle::new([(x, y), (x + side, y + side)], BLACK));
                };
                match key {
                    Key::Swatch(colour, name) => {
                        swatch(x as i32, *colour);
                        text(name, x as i32 + side + 3 * scale as i32, y, BLACK);
                    }
                    Key::Ramp { name, from, to } => {
                        let mut x = x as i32;
                        text(name, x, y, BLACK);
                        x += ((name.chars().count() as u32 + 1) * char_width) as i32;
                        text(&from.1, x, y, BLACK);
                        x += (from.1.chars().count() as u32 * char_width + scale) as i32;
                        let steps = RAMP_WIDTH * scale;
                        for k in 0..steps {
                            let f = f64::from(k) / f64::from(steps - 1);
                            let c = [0, 1, 2].map(|i| {
                                (f64::from(from.0[i]) * (1.0 - f) + f64::from(to.0[i]) * f).round()
                                    as u8
                            });
                            let px = x + k as i32;
                            let _ = root.draw(&PathElement::new(
                                [(px, y), (px, y + side)],
                                RGBColor(c[0], c[1], c[2]),
                            ));
                        }
                        let _ = root.draw(&Rectangle::new(
                            [(x, y), (x + steps as i32 - 1, y + side)],
                            BLACK,
                        ));
                        text(&to.1, x + (steps + char_width / 2) as i32, y, BLACK);
                    }
                }
            }
            let axes = ChartBuilder::on(&root)
                .margin_top(top)
                .margin_right(right)
                .set_label_area_size(LabelAreaPosition::Left, left)
                .set_label_area_size(LabelAreaPosition::Bottom, bottom)
                .build_cartesian_2d(
                    annotation.x.from..annotation.x.to,
                    annotation.y.from..annotation.y.to,
                );
            if let Ok(mut chart) = axes {
                let ticks = |axis: &Axis, pixels: u32, spacing: u32| {
                    let wanted = (pixels / spacing).clamp(2, 10) as usize;
                    let span = (axis.to - axis.from).abs();
                    if axis.integer {
                        wanted.min(span as usize + 1).max(2)
                    } else {
                        wanted
                    }
                };
                let (x_integer, y_integer) = (annotation.x.integer, annotation.y.integer);
                let x_format = move |v: &f64| tick_label(*v, x_integer);
                let y_format = move |v: &f64| tick_label(*v, y_integer);
                let _ = chart
                    .configure_mesh()
                    .disable_mesh()
                    .x_labels(ticks(&annotation.x, width, 60 * scale))
                    .y_labels(ticks(&annotation.y, height, 30 * scale))
                    .x_label_formatter(&x_format)
                    .y_label_formatter(&y_format)
                    .label_style(("sans-serif", font))
                    .axis_desc_style(("sans-serif", font))
                    .x_desc(annotation.x.name.as_str())
                    .y_desc(annotation.y.name.as_str())
                    .draw();
            }
        }
        Chrome {
            template,
            at: (left, top),
            picture: (width, height),
            // Bottom left, beside the name of the horizontal axis: the changes of a pile's
            // frames reach down to the floor at its toe, so a frame's changed rectangle
            // grows by no more than the bottom margin for it.
            note_at: ((2 * scale) as i32, (total_height - line) as i32),
            scale,
        }
    }

    /// The size of the framed picture.
    pub fn size(&self) -> (u32, u32) {
        (self.template.width, self.template.height)
    }

    /// `picture` (of the size the frame was made for) in the frame, with `note` (a frame's
    /// step or time) at the bottom left.
    pub fn frame(&self, picture: &Image, note: Option<&str>) -> Image {
        let mut framed = self.template.clone();
        let (w, h) = self.picture;
        let (w, h) = (
            w.min(picture.width) as usize,
            h.min(picture.height) as usize,
        );
        let total = framed.width as usize;
        for y in 0..h {
            let from = y * picture.width as usize * 3;
            let to = ((self.at.1 as usize + y) * total + self.at.0 as usize) * 3;
            framed.rgb[to..to + w * 3].copy_from_slice(&picture.rgb[from..from + w * 3]);
        }
        if let Some(note) = note {
            let root = Raster::new(&mut framed).into_drawing_area();
            let style = TextStyle::from(("sans-serif", f64::from(10 * self.scale)).into_font())
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Top));
            let _ = root.draw_text(note, &style, self.note_at);
        }
        framed
    }
}

/// Font pixels of a colour bar's ramp.
const RAMP_WIDTH: u32 = 40;

/// Where each key of `legend` goes: its left pixel and its line, the lines `width` wide.
fn lay_out(legend: &[Key], width: u32, scale: u32) -> Vec<(u32, u32)> {
    let char_width = ADVANCE * scale;
    let text = |s: &str| s.chars().count() as u32 * char_width;
    let (mut x, mut line) = (2 * scale, 0);
    let mut placed = Vec::with_capacity(legend.len());
    for key in legend {
        let wide = match key {
            Key::Swatch(_, name) => 10 * scale + text(name),
            Key::Ramp { name, from, to } => {
                text(name) + char_width + text(&from.1) + text(&to.1) + (RAMP_WIDTH + 3) * scale
            }
        } + 4 * char_width;
        if x > 2 * scale && x + wide > width {
            (x, line) = (2 * scale, line + 1);
        }
        placed.push((x, line));
        x += wide;
    }
    placed
}

/// The label of a tick at `v`: a whole number on an integer axis (none between), else the
/// shortest of up to four decimals.
pub(crate) fn tick_label(v: f64, integer: bool) -> String {
    if integer {
        return if (v - v.round()).abs() < 1e-9 {
            format!("{}", v.round() as i64)
        } else {
            String::new()
        };
    }
    let text = format!("{v:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    match text {
        "-0" => "0".to_string(),
        _ => text.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn annotation() -> Annotation {
        Annotation {
            x: Axis {
                name: "column".into(),
                from: 0.0,
                to: 300.0,
                integer: true,
            },
            y: Axis {
                name: "height".into(),
                from: 0.0,
                to: 7.0,
                integer: true,
            },
            legend: vec![
                Key::Swatch([160; 3], "small".into()),
                Key::Swatch([0; 3], "large".into()),
            ],
            notes: vec!["columns stretched 8x".into()],
        }
    }

    #[test]
    fn ticks_of_integer_axes_are_whole_numbers() {
        assert_eq!(tick_label(500.0, true), "500");
        assert_eq!(tick_label(2.5, true), "");
        assert_eq!(tick_label(12.5, false), "12.5");
        assert_eq!(tick_label(-0.0, false), "0");
        assert_eq!(tick_label(0.30000000000000004, false), "0.3");
    }

    /// The picture is set into the frame pixel for pixel, and the frame is the same for
    /// every picture but for the note.
    #[test]
    fn a_framed_picture_holds_the_picture_unchanged() {
        let (w, h) = (600, 90);
        let picture = Image {
            width: w,
            height: h,
            rgb: (0..w * h * 3).map(|i| (i % 251) as u8).collect(),
        };
        let chrome = Chrome::new((w, h), &annotation());
        let framed = chrome.frame(&picture, None);
        assert_eq!(chrome.size(), (framed.width, framed.height));
        assert!(framed.width > w && framed.height > h);
        let (x0, y0) = chrome.at;
        for y in 0..h {
            let at = (((y0 + y) * framed.width + x0) * 3) as usize;
            let row = &picture.rgb[(y * w * 3) as usize..((y + 1) * w * 3) as usize];
            assert_eq!(&framed.rgb[at..at + row.len()], row, "row {y}");
        }
        // Something is drawn around it: the axes, their labels, the legend and the notes.
        let ink = framed.rgb.chunks(3).filter(|p| *p == [0, 0, 0]).count();
        let inside = picture.rgb.chunks(3).filter(|p| *p == [0, 0, 0]).count();
        assert!(ink > inside + 500, "{ink} black pixels");
        let noted = chrome.frame(&picture, Some("step 1200"));
        assert_ne!(noted.rgb, framed.rgb);
        let differ = noted
            .rgb
            .chunks(3)
            .zip(framed.rgb.chunks(3))
            .position(|(a, b)| a != b)
            .unwrap() as u32;
        assert!(
            differ / framed.width >= chrome.at.1 + h,
            "the note is below the picture"
        );
    }
}
