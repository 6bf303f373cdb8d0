//! The NumPy `.npy` format (version 1.0), written and read for the array types the models
//! export (written in C order; Fortran-order arrays are read too): `uint8` lattice piles (`pile.npy`) and `float32` continuum deposits
//! (`deposit.npy`), as docs/interface.md describes them.

use std::io::{self, Read, Write};

use strata_core::continuum::Deposit;
use strata_core::lattice::Pile;

/// Writes `pile` as `pile.npy`: `uint8`, shape `[max height, columns]`, row 0 the bottom,
/// the codes of [`strata_core::lattice::Cell`]; streamed a band of rows at a time.
pub fn write_pile(out: &mut impl Write, pile: &Pile) -> io::Result<()> {
    let shape = [pile.max_height() as usize, pile.columns()];
    out.write_all(&header(Dtype::U8, &shape))?;
    pile.for_each_band(256, |rows| out.write_all(rows))
}

/// Writes the record of a continuum deposit as `deposit.npy`: `float32 [rows, cells]` of
/// rows `dz` high, row 0 the bottom, `phi1` of the deposit, NaN where there is none.
pub fn write_deposit(out: &mut impl Write, deposit: &Deposit, dz: f64) -> io::Result<()> {
    let rows = deposit.rows(dz);
    write_f32(out, &[rows, deposit.cells()], &deposit.raster(dz, rows))
}

/// Element types of the arrays this crate exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    U8,
    F32,
}

impl Dtype {
    fn descr(self) -> &'static str {
        match self {
            Dtype::U8 => "|u1",
            Dtype::F32 => "<f4",
        }
    }
}

const MAGIC: &[u8] = b"\x93NUMPY";

/// The header of an array of `dtype` and `shape`, padded so the data starts at a multiple
/// of 64 bytes, as NumPy writes it.
pub fn header(dtype: Dtype, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
        dtype.descr()
    );
    let unpadded = MAGIC.len() + 2 + 2 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let mut out = Vec::with_capacity(dict.len() + 10);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes a whole `float32` array.
pub fn write_f32(out: &mut impl Write, shape: &[usize], data: &[f32]) -> io::Result<()> {
    out.write_all(&header(Dtype::F32, shape))?;
    let mut bytes = Vec::with_capacity(data.len() * 4);
    for x in data {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    out.write_all(&bytes)
}

/// An array read back from a `.npy` file.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    pub dtype: Dtype,
    pub shape: Vec<usize>,
    /// The raw little-endian data, C order.
    pub data: Vec<u8>,
}

impl Array {
    /// The elements of a `float32` array.
    pub fn to_f32(&self) -> Vec<f32> {
        self.data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }
}

/// The longest `.npy` header read.
const MAX_HEADER: usize = 1 << 16;

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, message)
}

/// Reads a C-order array of a supported dtype, written by NumPy or by this module.
pub fn read(input: &mut impl Read) -> io::Result<Array> {
    let mut preamble = [0u8; 10];
    input.read_exact(&mut preamble)?;
    if &preamble[..6] != MAGIC {
        return Err(invalid("not a .npy file (bad magic)".into()));
    }
    let header_len = match preamble[6] {
        1 => usize::from(u16::from_le_bytes([preamble[8], preamble[9]])),
        2 | 3 => {
            let mut more = [0u8; 2];
            input.read_exact(&mut more)?;
            u32::from_le_bytes([preamble[8], preamble[9], more[0], more[1]]) as usize
        }
        v => return Err(invalid(format!("unsupported .npy version {v}"))),
    };
    // NumPy writes headers of a few hundred bytes; a longer one is not a NumPy array.
    if header_len > MAX_HEADER {
        return Err(invalid(format!(
            "a header of {header_len} bytes (at most {MAX_HEADER})"
        )));
    }
    let mut dict = vec![0u8; header_len];
    input.read_exact(&mut dict)?;
    let dict = String::from_utf8_lossy(&dict);
    let field = |name: &str| -> io::Result<String> {
        let key = format!("'{name}':");
        let start = dict
            .find(&key)
            .ok_or_else(|| invalid(format!("header has no {name}")))?
            + key.len();
        Ok(dict[start..].trim_start().to_string())
    };
    let descr = field("descr")?;
    let descr = descr
        .strip_prefix('\'')
        .and_then(|d| d.split('\'').next())
        .ok_or_else(|| invalid("bad descr in header".into()))?;
    let dtype = match descr {
        "|u1" | "u1" => Dtype::U8,
        "<f4" => Dtype::F32,
        other => {
            return Err(invalid(format!(
                "an array of {} ('{other}'): strata reads piles as uint8 (the codes of \
                 pile.npy) and deposits as float32 (phi1); convert it first, e.g. with \
                 `a.astype(numpy.uint8)` or `a.astype(numpy.float32)`",
                dtype_name(other)
            )))
        }
    };
    let fortran = field("fortran_order")?.starts_with("True");
    let shape = field("shape")?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| invalid("bad shape in header".into()))?;
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| invalid(format!("bad dimension {s}")))
        })
        .collect::<io::Result<Vec<usize>>>()?;
    let width = if dtype == Dtype::F32 { 4 } else { 1 };
    let size = shape
        .iter()
        .try_fold(width, |size: usize, &d| size.checked_mul(d))
        .ok_or_else(|| invalid(format!("a shape {shape:?} too large to hold")))?;
    // Read as far as the file goes, so that a header announcing more than the file holds
    // allocates no more than the file's size.
    let mut data = Vec::with_capacity(size.min(1 << 24));
    input.take(size as u64).read_to_end(&mut data)?;
    if data.len() != size {
        return Err(invalid(format!(
            "the header announces {size} bytes of data; the file holds {}",
            data.len()
        )));
    }
    let data = match shape[..] {
        [rows, columns] if fortran && rows > 0 => c_order(&data, rows, columns, width),
        // A Fortran-order array of one dimension is the same bytes as a C-order one; one of
        // more than two is no pile, which the caller says from its shape.
        _ => data,
    };
    Ok(Array { dtype, shape, data })
}

/// The elements of a Fortran-order (column-major) `rows x columns` array, `width` bytes
/// each, in C (row-major) order.
fn c_order(data: &[u8], rows: usize, columns: usize, width: usize) -> Vec<u8> {
    let mut out = vec![0u8; data.len()];
    for (j, column) in data.chunks_exact(rows * width).enumerate() {
        for (i, element) in column.chunks_exact(width).enumerate() {
            let at = (i * columns + j) * width;
            out[at..at + width].copy_from_slice(element);
        }
    }
    out
}

/// NumPy's name of a dtype string such as `<i8` (int64), for messages.
fn dtype_name(descr: &str) -> String {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    let (kind, bytes) = code.split_at(code.len().min(1));
    let bits = bytes.parse::<u32>().map(|b| b * 8);
    match (kind, bits) {
        ("b", Ok(8)) => "bool".into(),
        ("i", Ok(bits)) => format!("int{bits}"),
        ("u", Ok(bits)) => format!("uint{bits}"),
        ("f", Ok(bits)) => format!("float{bits}"),
        ("c", Ok(bits)) => format!("complex{bits}"),
        _ => format!("dtype {descr}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header of `header(dtype, shape)` with its dtype or its order changed, its length
    /// kept.
    fn edited(dtype: Dtype, shape: &[usize], from: &str, to: &str) -> Vec<u8> {
        assert_eq!(from.len(), to.len());
        let mut bytes = header(dtype, shape);
        let text = String::from_utf8(bytes.split_off(10)).unwrap();
        bytes.extend_from_slice(text.replacen(from, to, 1).as_bytes());
        bytes
    }

    #[test]
    fn fortran_order_arrays_are_read_in_c_order() {
        // [[1, 2, 3], [4, 5, 6]] stored column by column.
        let mut file = edited(
            Dtype::U8,
            &[2, 3],
            "'fortran_order': False",
            "'fortran_order': True ",
        );
        file.extend_from_slice(&[1, 4, 2, 5, 3, 6]);
        let array = read(&mut file.as_slice()).unwrap();
        assert_eq!(array.shape, [2, 3]);
        assert_eq!(array.data, [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn other_dtypes_are_named() {
        let mut file = edited(Dtype::F32, &[1, 1], "'<f4'", "'<i8'");
        file.extend_from_slice(&[0; 8]);
        let error = read(&mut file.as_slice()).unwrap_err().to_string();
        assert!(error.starts_with("an array of int64 ('<i8')"), "{error}");
        assert!(!error.contains("fortran_order"), "{error}");
    }
}
