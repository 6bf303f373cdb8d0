//! The `[output]` section validated into `OutputOptions`.

use super::*;

/// The `[output]` table of a lattice run or not, of a pile `width` columns or long.
pub(super) fn validate_output(
    source: &Source,
    table: &toml::Table,
    lattice: bool,
    width: f64,
) -> Result<OutputOptions, ConfigError> {
    let mut t = Section::new(source, "output", table);
    let stretch = if lattice {
        t.num_value(&ok::STRETCH_LATTICE)?
    } else {
        t.num_value(&ok::STRETCH_CONTINUUM)?
    };
    let picture_pixels = t.count(&ok::PICTURE_PIXELS)?;
    let frames_every = if t.word(ok::FRAMES_EVERY_LATTICE.name, ok::AUTO) {
        Some(FrameSchedule::Auto(Auto::Auto))
    } else if lattice {
        t.int(&ok::FRAMES_EVERY_LATTICE)?
            .map(|k| FrameSchedule::Every(Every::Steps(k as u64)))
    } else {
        t.num(&ok::FRAMES_EVERY_CONTINUUM)?
            .map(|x| FrameSchedule::Every(Every::Time(x)))
    };
    let options = OutputOptions {
        stretch,
        picture_pixels,
        frames_every,
        frame_pixels: t.count(&ok::FRAME_PIXELS)?,
        max_frames: t.count(&ok::MAX_FRAMES)?,
        frame_delay: t.count(&ok::FRAME_DELAY)?,
        frame_pngs: t.boolean(&ok::FRAME_PNGS)?,
        profile_every: if lattice {
            None
        } else {
            t.num(&ok::PROFILE_EVERY)?
        },
        checkpoint_every: if lattice {
            t.int(&ok::CHECKPOINT_EVERY_LATTICE)?
                .map(|k| Every::Steps(k as u64))
        } else {
            t.num(&ok::CHECKPOINT_EVERY_CONTINUUM)?.map(Every::Time)
        },
        pictures: t.boolean(&ok::PICTURES)?,
        annotate: t.boolean(&ok::ANNOTATE)?,
        window: if lattice {
            t.window(&ok::WINDOW_LATTICE, width)?
                .map(|[columns, rows]| PictureWindow {
                    columns: columns.map(|r| r.map(|v| v as u64)),
                    rows: rows.map(|r| r.map(|v| v as u64)),
                    ..PictureWindow::default()
                })
        } else {
            t.window(&ok::WINDOW_CONTINUUM, width)?
                .map(|[x, h]| PictureWindow {
                    x,
                    h,
                    ..PictureWindow::default()
                })
        },
    };
    t.finish()?;
    Ok(options)
}
