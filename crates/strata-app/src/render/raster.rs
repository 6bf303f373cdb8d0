//! A plotters backend that paints into an [`Image`], for PNG plots: the same charts the SVG
//! backend draws, rasterized by plotters' own pixel routines, with text in a built-in 5x7
//! bitmap font (plotters' bitmap backend would need a font library to draw text).

use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::OnceLock;

use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

use super::Image;

/// Glyphs of printable ASCII, 5 columns wide, rows top down (`#` ink): 7 rows from the cap
/// line to the baseline, and up to two rows of descender.
const FONT: &str = "
  ..... ..... ..... ..... ..... ..... .....
! ..#.. ..#.. ..#.. ..#.. ..#.. ..... ..#..
\" .#.#. .#.#. ..... ..... ..... ..... .....
# .#.#. .#.#. ##### .#.#. ##### .#.#. .#.#.
$ ..#.. .#### #.#.. .###. ..#.# ####. ..#..
% ##..# ##.#. ...#. ..#.. .#... .#.## #..##
& .##.. #..#. #.#.. .#... #.#.# #..#. .##.#
' ..#.. ..#.. ..... ..... ..... ..... .....
( ...#. ..#.. .#... .#... .#... ..#.. ...#.
) .#... ..#.. ...#. ...#. ...#. ..#.. .#...
* ..... ..#.. #.#.# .###. #.#.# ..#.. .....
+ ..... ..#.. ..#.. ##### ..#.. ..#.. .....
, ..... ..... ..... ..... ..... ..#.. ..#.. .#...
- ..... ..... ..... ##### ..... ..... .....
. ..... ..... ..... ..... ..... ..... ..#..
/ ....# ....# ...#. ..#.. .#... #.... #....
0 .###. #...# #..## #.#.# ##..# #...# .###.
1 ..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.
2 .###. #...# ....# ...#. ..#.. .#... #####
3 ##### ...#. ..#.. ...#. ....# #...# .###.
4 ...#. ..##. .#.#. #..#. ##### ...#. ...#.
5 ##### #.... ####. ....# ....# #...# .###.
6 ..##. .#... #.... ####. #...# #...# .###.
7 ##### ....# ...#. ..#.. .#... .#... .#...
8 .###. #...# #...# .###. #...# #...# .###.
9 .###. #...# #...# .#### ....# ...#. .##..
: ..... ..#.. ..... ..... ..... ..#.. .....
; ..... ..#.. ..... ..... ..... ..#.. ..#.. .#...
< ...#. ..#.. .#... #.... .#... ..#.. ...#.
= ..... ..... ##### ..... ##### ..... .....
> .#... ..#.. ...#. ....# ...#. ..#.. .#...
? .###. #...# ....# ...#. ..#.. ..... ..#..
@ .###. #...# ....# .##.# #.#.# #.#.# .###.
A .###. #...# #...# ##### #...# #...# #...#
B ####. #...# #...# ####. #...# #...# ####.
C .###. #...# #.... #.... #.... #...# .###.
D ###.. #..#. #...# #...# #...# #..#. ###..
E ##### #.... #.... ####. #.... #.... #####
F ##### #.... #.... ####. #.... #.... #....
G .###. #...# #.... #.### #...# #...# .####
H #...# #...# #...# ##### #...# #...# #...#
I .###. ..#.. ..#.. ..#.. ..#.. ..#.. .###.
J ..### ...#. ...#. ...#. ...#. #..#. .##..
K #...# #..#. #.#.. ##... #.#.. #..#. #...#
L #.... #.... #.... #.... #.... #.... #####
M #...# ##.## #.#.# #.#.# #...# #...# #...#
N #...# #...# ##..# #.#.# #..## #...# #...#
O .###. #...# #...# #...# #...# #...# .###.
P ####. #...# #...# ####. #.... #.... #....
Q .###. #...# #...# #...# #.#.# #..#. .##.#
R ####. #...# #...# ####. #.#.. #..#. #...#
S .#### #.... #.... .###. ....# ....# ####.
T ##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#..
U #...# #...# #...# #...# #...# #...# .###.
V #...# #...# #...# #...# #...# .#.#. ..#..
W #...# #...# #...# #.#.# #.#.# #.#.# .#.#.
X #...# #...# .#.#. ..#.. .#.#. #...# #...#
Y #...# #...# .#.#. ..#.. ..#.. ..#.. ..#..
Z ##### ....# ...#. ..#.. .#... #.... #####
[ .###. .#... .#... .#... .#... .#... .###.
\\ #.... #.... .#... ..#.. ...#. ....# ....#
] .###. ...#. ...#. ...#. ...#. ...#. .###.
^ ..#.. .#.#. #...# ..... ..... ..... .....
_ ..... ..... ..... ..... ..... ..... #####
` .#... ..#.. ..... ..... ..... ..... .....
a ..... ..... .###. ....# .#### #...# .####
b #.... #.... #.##. ##..# #...# #...# ####.
c ..... ..... .###. #.... #.... #...# .###.
d ....# ....# .##.# #..## #...# #...# .####
e ..... ..... .###. #...# ##### #.... .###.
f ..##. .#..# .#... ###.. .#... .#... .#...
g ..... ..... .#### #...# #...# .#### ....# ....# .###.
h #.... #.... #.##. ##..# #...# #...# #...#
i ..#.. ..... .##.. ..#.. ..#.. ..#.. .###.
j ...#. ..... ..##. ...#. ...#. ...#. ...#. #..#. .##..
k #.... #.... #..#. #.#.. ##... #.#.. #..#.
l .##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###.
m ..... ..... ##.#. #.#.# #.#.# #.#.# #.#.#
n ..... ..... #.##. ##..# #...# #...# #...#
o ..... ..... .###. #...# #...# #...# .###.
p ..... ..... ####. #...# #...# ####. #.... #.... #....
q ..... ..... .#### #...# #...# .#### ....# ....# ....#
r ..... ..... #.##. ##..# #.... #.... #....
s ..... ..... .###. #.... .###. ....# ####.
t .#... .#... ###.. .#... .#... .#..# ..##.
u ..... ..... #...# #...# #...# #..## .##.#
v ..... ..... #...# #...# #...# .#.#. ..#..
w ..... ..... #...# #...# #.#.# #.#.# .#.#.
x ..... ..... #...# .#.#. ..#.. .#.#. #...#
y ..... ..... #...# #...# #...# .#### ....# ....# .###.
z ..... ..... ##### ...#. ..#.. .#... #####
{ ...#. ..#.. ..#.. .#... ..#.. ..#.. ...#.
| ..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#..
} .#... ..#.. ..#.. ...#. ..#.. ..#.. .#...
~ ..... ..... .#... #.#.# ...#. ..... .....
";

/// Glyph columns, the gap after each, and rows (cap height plus descender).
const GLYPH_WIDTH: i32 = 5;
const ADVANCE: i32 = GLYPH_WIDTH + 1;
const ROWS: i32 = 9;

/// A glyph: per row, five bits, the leftmost column highest.
type Glyph = [u8; ROWS as usize];

fn glyphs() -> &'static HashMap<char, Glyph> {
    static GLYPHS: OnceLock<HashMap<char, Glyph>> = OnceLock::new();
    GLYPHS.get_or_init(|| {
        FONT.lines()
            .filter_map(|line| {
                let mut chars = line.chars();
                let c = chars.next()?;
                let mut glyph = [0u8; ROWS as usize];
                for (row, bits) in chars
                    .as_str()
                    .split_whitespace()
                    .enumerate()
                    .take(ROWS as usize)
                {
                    glyph[row] = bits
                        .bytes()
                        .fold(0, |acc, b| (acc << 1) | u8::from(b == b'#'));
                }
                Some((c, glyph))
            })
            .collect()
    })
}

/// The glyph of `c`; a box for characters the font lacks.
fn glyph(c: char) -> Glyph {
    const MISSING: Glyph = [31, 17, 17, 17, 17, 17, 31, 0, 0];
    glyphs().get(&c).copied().unwrap_or(MISSING)
}

/// Pixels per font pixel for a font of `size` pixels, smaller where `text` would take more
/// than four fifths of the `width` of the picture (the font is wider than the SVG estimate
/// the charts are laid out for, and a title must fit).
fn scale(size: f64, text: &str, width: u32) -> i32 {
    let wanted = ((size / 10.0).floor() as i32).max(1);
    let n = text.chars().count().max(1) as i32;
    wanted.min(width as i32 * 4 / 5 / (n * ADVANCE)).max(1)
}

/// A picture that plotters draws into.
pub struct Raster<'a> {
    image: &'a mut Image,
}

impl<'a> Raster<'a> {
    /// A backend that draws over `image`.
    pub fn new(image: &'a mut Image) -> Raster<'a> {
        Raster { image }
    }

    /// Blends `color` over pixel `(x, y)`, if it lies in the picture.
    fn blend(&mut self, (x, y): BackendCoord, color: BackendColor) {
        let (width, height) = (self.image.width as i32, self.image.height as i32);
        if x < 0 || y < 0 || x >= width || y >= height {
            return;
        }
        let alpha = color.alpha.clamp(0.0, 1.0);
        let (r, g, b) = color.rgb;
        for (dst, src) in self
            .image
            .pixel_mut(x as u32, y as u32)
            .iter_mut()
            .zip([r, g, b])
        {
            *dst = (f64::from(src) * alpha + f64::from(*dst) * (1.0 - alpha)).round() as u8;
        }
    }
}

impl DrawingBackend for Raster<'_> {
    type ErrorType = Infallible;

    fn get_size(&self) -> (u32, u32) {
        (self.image.width, self.image.height)
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Infallible>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Infallible>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Infallible>> {
        self.blend(point, color);
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        (x0, y0): BackendCoord,
        (x1, y1): BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Infallible>> {
        let color = style.color();
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        for y in ya..=yb {
            for x in xa..=xb {
                if fill || y == ya || y == yb || x == xa || x == xb {
                    self.blend((x, y), color);
                }
            }
        }
        Ok(())
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Infallible>> {
        let s = scale(style.size(), text, self.image.width);
        let n = text.chars().count() as i32;
        Ok((((n * ADVANCE - 1).max(0) * s) as u32, (ROWS * s) as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Infallible>> {
        let color = style.color();
        let s = scale(style.size(), text, self.image.width);
        let (w, h) = self.estimate_text_size(text, style)?;
        let (w, h) = (w as i32, h as i32);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let transform = style.transform();
        for (k, c) in text.chars().enumerate() {
            let rows = glyph(c);
            for (row, bits) in rows.iter().enumerate() {
                for col in 0..GLYPH_WIDTH {
                    if bits & (1 << (GLYPH_WIDTH - 1 - col)) == 0 {
                        continue;
                    }
                    for py in 0..s {
                        for px in 0..s {
                            let x = dx + (k as i32 * ADVANCE + col) * s + px;
                            let y = dy + row as i32 * s + py;
                            let (x, y) = transform.transform(x, y);
                            self.blend((pos.0 + x, pos.1 + y), color);
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_printable_character_has_a_glyph() {
        for c in ' '..='~' {
            assert!(glyphs().contains_key(&c), "no glyph for {c:?}");
        }
        assert_eq!(glyphs().len(), 95);
        // The rows are five columns wide.
        for line in FONT.lines().filter(|l| !l.is_empty()) {
            for bits in line[1..].split_whitespace() {
                assert_eq!(bits.len(), 5, "{line}");
            }
        }
    }
}
