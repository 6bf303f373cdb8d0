//! `checkpoint.strata`: the full state of a run, from which `strata resume` goes on as if
//! the run had never stopped (docs/reliability.md, "Checkpoints").
//!
//! The file, all integers little-endian:
//!
//! | bytes | what |
//! | --- | --- |
//! | 8 | [`MAGIC`], `strata\0C` |
//! | 4 | [`FORMAT`], the version of this layout |
//! | 4 + H | the [`Header`] as JSON, after its length `H` |
//! | 8 + S | the run's state, after its length `S`: its model (every array and counter) and its records, in the postcard encoding (postcard 1.x wire format) |
//! | 4, then per file 4 + N + 8 + B | the output files written as the run went (the animation so far, `profiles.csv` so far, frame PNGs): their count, then each one's name (after its length `N`) and its bytes (after their length `B`) |
//! | 4 | CRC-32 (IEEE) of every byte before it |
//!
//! A checkpoint is written whole to a hidden file beside its destination, synced to disk, and
//! renamed over it: a reader finds the old checkpoint or the new one, never a part of one.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use strata_core::model::Model;

/// The file name of a run's checkpoint in its output folder.
pub const CHECKPOINT: &str = "checkpoint.strata";

/// The first bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"strata\0C";

/// The version of the layout; a checkpoint of another is refused.
pub const FORMAT: u32 = 2;

/// What a checkpoint says of itself, readable without decoding the state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The version of strata that wrote it; another version's is refused (the state's
    /// encoding follows the code).
    pub version: String,
    /// `lattice` or `continuum`.
    pub model: String,
    /// The resolved configuration, as `config.toml` holds it.
    pub config: String,
    /// The run file it was read from, as given (`config_file` of `summary.json`).
    pub config_file: String,
    /// Where the run was: `step 1234` or `t = 12.5`.
    pub position: String,
}

/// A checkpoint read back: its header, its state still encoded, and its files.
#[derive(Debug)]
pub struct Checkpoint {
    pub header: Header,
    state: Vec<u8>,
    pub files: Vec<(String, Vec<u8>)>,
    path: PathBuf,
}

/// Why a checkpoint cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: not a strata checkpoint", path.display())]
    NotACheckpoint { path: PathBuf },
    #[error(
        "{}: a checkpoint of format {found}; this strata reads format {FORMAT} only",
        path.display()
    )]
    Format { path: PathBuf, found: u32 },
    #[error("{}: the checkpoint is damaged ({what}); it cannot be resumed", path.display())]
    Corrupt { path: PathBuf, what: String },
}

impl CheckpointError {
    fn corrupt(path: &Path, what: impl Into<String>) -> Self {
        CheckpointError::Corrupt {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }
}

/// A writer that keeps the CRC-32 of what passes through it.
struct Summed<W> {
    out: W,
    crc: crc32fast::Hasher,
}

impl<W: Write> Write for Summed<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.out.write(buf)?;
        self.crc.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Writes a checkpoint of `state` with `header` and the output files `files` (name,
/// bytes) to `path`, atomically; returns its size in bytes.
pub fn write<'a>(
    path: &Path,
    header: &Header,
    state: &impl Serialize,
    files: impl IntoIterator<Item = (&'a str, &'a [u8])>,
) -> Result<u64, CheckpointError> {
    let io_error = |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    };
    let encoded = postcard::to_allocvec(state)
        .map_err(|e| io_error(io::Error::new(io::ErrorKind::InvalidData, e)))?;
    let header = serde_json::to_vec(header)
        .map_err(|e| io_error(io::Error::new(io::ErrorKind::InvalidData, e)))?;
    let name = path
        .file_name()
        .map_or("checkpoint".into(), |n| n.to_string_lossy());
    let temporary = path.with_file_name(format!(".{name}.tmp"));
    let written = (|| -> io::Result<u64> {
        let file = File::create(&temporary)?;
        let mut out = Summed {
            out: BufWriter::with_capacity(1 << 20, file),
            crc: crc32fast::Hasher::new(),
        };
        out.write_all(&MAGIC)?;
        out.write_all(&FORMAT.to_le_bytes())?;
        out.write_all(&(header.len() as u32).to_le_bytes())?;
        out.write_all(&header)?;
        out.write_all(&(encoded.len() as u64).to_le_bytes())?;
        out.write_all(&encoded)?;
        let files: Vec<(&str, &[u8])> = files.into_iter().collect();
        out.write_all(&(files.len() as u32).to_le_bytes())?;
        let mut size = 8 + 4 + 4 + header.len() as u64 + 8 + encoded.len() as u64 + 4 + 4;
        for (name, bytes) in files {
            out.write_all(&(name.len() as u32).to_le_bytes())?;
            out.write_all(name.as_bytes())?;
            out.write_all(&(bytes.len() as u64).to_le_bytes())?;
            out.write_all(bytes)?;
            size += 4 + name.len() as u64 + 8 + bytes.len() as u64;
        }
        let crc = out.crc.clone().finalize();
        out.write_all(&crc.to_le_bytes())?;
        let file = out.out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(size)
    })();
    let size = match written {
        Ok(size) => size,
        Err(e) => {
            let _ = fs::remove_file(&temporary);
            return Err(CheckpointError::Io {
                path: temporary,
                source: e,
            });
        }
    };
    fs::rename(&temporary, path).map_err(|e| {
        let _ = fs::remove_file(&temporary);
        io_error(e)
    })?;
    // The rename itself reaches the disk with the folder's entry.
    if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if let Ok(folder) = File::open(folder) {
            let _ = folder.sync_all();
        }
    }
    Ok(size)
}

/// Reads the checkpoint at `path`, checking its magic, format and checksum.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}

/// The checkpoint held by `bytes` (read from `path`, which its errors name), checking its
/// magic, format and checksum.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    if bytes.len() < 8 || bytes[..8] != MAGIC {
        return Err(CheckpointError::NotACheckpoint {
            path: path.to_path_buf(),
        });
    }
    let mut reader = Reader { bytes, at: 8, path };
    let format = reader.u32("the format")?;
    if format != FORMAT {
        return Err(CheckpointError::Format {
            path: path.to_path_buf(),
            found: format,
        });
    }
    let (body, crc) = bytes.split_at(bytes.len().saturating_sub(4).max(12));
    let stored = crc
        .try_into()
        .map(u32::from_le_bytes)
        .map_err(|_| CheckpointError::corrupt(path, "cut short"))?;
    if crc32fast::hash(body) != stored {
        return Err(CheckpointError::corrupt(
            path,
            "its checksum does not match",
        ));
    }
    reader.bytes = body;
    let length = reader.u32("the header")? as usize;
    let header = serde_json::from_slice(reader.take(length, "the header")?)
        .map_err(|e| CheckpointError::corrupt(path, format!("its header: {e}")))?;
    let length = reader.u64("the state")?;
    let state = reader.take(length, "the state")?.to_vec();
    let count = reader.u32("the files")?;
    let mut files = Vec::new();
    for _ in 0..count {
        let length = reader.u32("a file name")? as usize;
        let name = String::from_utf8(reader.take(length, "a file name")?.to_vec())
            .map_err(|_| CheckpointError::corrupt(path, "a file name"))?;
        let length = reader.u64("a file")?;
        files.push((name, reader.take(length, "a file")?.to_vec()));
    }
    if reader.at != body.len() {
        return Err(CheckpointError::corrupt(path, "bytes after its files"));
    }
    Ok(Checkpoint {
        header,
        state,
        files,
        path: path.to_path_buf(),
    })
}

/// What a checkpoint's state holds of a run of model `M`: the model, the record of its
/// fronts, and the animation's state where it records one.
#[derive(Deserialize)]
#[serde(bound = "M: Model")]
pub struct SavedRun<M: Model> {
    pub model: M,
    pub record: M::Record,
    pub frames: Option<FramesState>,
}

/// [`SavedRun`] borrowed from a running run: the same encoding, nothing copied.
#[derive(Serialize)]
#[serde(bound = "M: Model")]
pub struct SavedRunRef<'a, M: Model> {
    pub model: &'a M,
    pub record: &'a M::Record,
    pub frames: Option<FramesState>,
}

/// The animation's part of a checkpoint: frames so far, and the canvas (kept when a run is
/// extended, so the animation goes on at its size).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FramesState {
    pub count: u32,
    pub width: u32,
    pub height: u32,
    /// Rows of the pile (or of `dz`, of the deposit) the canvas shows.
    pub rows: u64,
}

impl Checkpoint {
    /// The run's state, decoded.
    pub fn state<T: DeserializeOwned>(&self) -> Result<T, CheckpointError> {
        postcard::from_bytes(&self.state)
            .map_err(|e| CheckpointError::corrupt(&self.path, format!("its state: {e}")))
    }
}

/// Reads the parts of a checkpoint in order, refusing lengths that run past its end.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn take(
        &mut self,
        length: impl TryInto<usize>,
        what: &str,
    ) -> Result<&'a [u8], CheckpointError> {
        let length = length.try_into().ok();
        match length.and_then(|n| self.at.checked_add(n)) {
            Some(end) if end <= self.bytes.len() => {
                let part = &self.bytes[self.at..end];
                self.at = end;
                Ok(part)
            }
            _ => Err(CheckpointError::corrupt(
                self.path,
                format!("{what} runs past its end"),
            )),
        }
    }

    fn u32(&mut self, what: &str) -> Result<u32, CheckpointError> {
        let bytes = self.take(4usize, what)?;
        Ok(u32::from_le_bytes(bytes.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, what: &str) -> Result<u64, CheckpointError> {
        let bytes = self.take(8usize, what)?;
        Ok(u64::from_le_bytes(bytes.try_into().expect("8 bytes")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            version: "0.1.0".into(),
            model: "lattice".into(),
            config: "[lattice]\n".into(),
            config_file: "run.toml".into(),
            position: "step 12".into(),
        }
    }

    #[test]
    fn round_trip_and_damage() {
        let dir = std::env::temp_dir().join(format!("strata-checkpoint-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CHECKPOINT);
        let state = (vec![1u32, 2, 3], f64::NAN.to_bits(), -0.0f64);
        let files = [
            ("dynamics.gif", &b"GIF89a"[..]),
            ("frames/00001.png", &[0u8; 3][..]),
        ];
        let size = write(&path, &header(), &state, files).unwrap();
        assert_eq!(size, fs::metadata(&path).unwrap().len());
        let back = read(&path).unwrap();
        assert_eq!(back.header, header());
        let decoded: (Vec<u32>, u64, f64) = back.state().unwrap();
        assert_eq!(decoded.0, state.0);
        assert_eq!(decoded.1, state.1);
        assert_eq!(decoded.2.to_bits(), state.2.to_bits());
        assert_eq!(back.files[1], ("frames/00001.png".to_string(), vec![0; 3]));
        assert!(!dir.join(".checkpoint.strata.tmp").exists());

        // Every single flipped byte and every cut is refused, never a panic.
        let bytes = fs::read(&path).unwrap();
        for k in 0..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[k] ^= 0x40;
            fs::write(&path, &damaged).unwrap();
            assert!(read(&path).is_err(), "byte {k} flipped");
            fs::write(&path, &bytes[..k]).unwrap();
            assert!(read(&path).is_err(), "cut at {k}");
        }
        fs::remove_dir_all(&dir).unwrap();
    }
}
