//! Writing a picture as a PNG file.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use super::{with_path, Image};

/// Writes an RGB PNG (8-bit, fast compression) atomically enough: to `path` directly;
/// errors as io::Error with the path in the message.
pub fn write_png(path: &Path, image: &Image) -> io::Result<()> {
    image.check(path)?;
    let file = File::create(path).map_err(|e| with_path(path, e))?;
    encode_png(BufWriter::new(file), image).map_err(|e| with_path(path, e))
}

/// `image` as an RGB PNG (8-bit, fast compression) into `out`.
pub fn encode_png(out: impl io::Write, image: &Image) -> io::Result<()> {
    let mut encoder = ::png::Encoder::new(out, image.width, image.height);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_compression(::png::Compression::Fast);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&image.rgb)?;
    writer.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use strata_core::lattice::{Cell, Pile};

    use super::super::render_pile;
    use super::super::tests::{temp_path, unscaled};
    use super::*;

    #[test]
    fn png_decodes_back() {
        let path = temp_path("pile.png");
        let mut pile = Pile::new(30, 2, 2);
        pile.push(3, Cell::SMALL, 7);
        let image = render_pile(&pile, None, None, &unscaled());
        write_png(&path, &image).unwrap();
        let decoder = ::png::Decoder::new(File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (image.width, image.height));
        assert_eq!(info.color_type, ::png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], image.rgb.as_slice());
        std::fs::remove_file(&path).unwrap();

        let missing = temp_path("no-such-dir").join("pile.png");
        let err = write_png(&missing, &image).unwrap_err();
        assert!(err.to_string().contains("no-such-dir"), "{err}");
    }
}
