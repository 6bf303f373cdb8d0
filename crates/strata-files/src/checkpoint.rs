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
//! | 4, then per file 4 + N + 1 + ... | the output files written as the run went (the animation so far, `profiles.csv` so far, frame PNGs): their count, then each one's name (after its length `N`) and a tag: 0, then its bytes after their length (8 + B), for a file the checkpoint holds ([`SavedFile::Held`]); 1, then its length and the SHA-256 of that many first bytes (8 + 32), for a file left in the run's folder ([`SavedFile::InFolder`]) |
//! | 4 | CRC-32 (IEEE) of every byte before it |
//!
//! A checkpoint is written whole to a hidden file beside its destination, synced to disk, and
//! renamed over it: a reader finds the old checkpoint or the new one, never a part of one.
//!
//! The checkpoints written while a run goes hold its files, which are then in its staging
//! folder (gone with a run killed outright); the one a finished or interrupted run ends
//! with names them in its folder, where they are, and a resumed run checks them there.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use strata_core::model::Model;

/// The file name of a run's checkpoint in its output folder.
pub const CHECKPOINT: &str = "checkpoint.strata";

/// The first bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"strata\0C";

/// The version of the layout; a checkpoint of another is refused.
pub const FORMAT: u32 = 3;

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
    pub files: Vec<(String, SavedFile)>,
    path: PathBuf,
}

/// An output file as a checkpoint keeps it: the first `length` bytes of a file that only
/// grows (the animation, `profiles.csv`) or a whole one (a frame PNG).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SavedFile {
    /// Its bytes, in the checkpoint.
    Held(Vec<u8>),
    /// Left in the run's folder: its length and the SHA-256 of that many first bytes.
    InFolder { length: u64, sha256: [u8; 32] },
}

impl SavedFile {
    /// `bytes`, known by their length and hash.
    pub fn in_folder(bytes: &[u8]) -> Self {
        SavedFile::InFolder {
            length: bytes.len() as u64,
            sha256: Sha256::digest(bytes).into(),
        }
    }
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
    #[error(
        "{}: {what} since the checkpoint was written, which goes on from its first {length} \
         bytes; the run cannot be resumed (rerun it with `strata run`)",
        path.display()
    )]
    Changed {
        path: PathBuf,
        what: &'static str,
        length: u64,
    },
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

/// Writes a checkpoint of `state` with `header` and the output files `files` to `path`,
/// atomically; returns its size in bytes.
pub fn write(
    path: &Path,
    header: &Header,
    state: &impl Serialize,
    files: &[(String, SavedFile)],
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
        out.write_all(&(files.len() as u32).to_le_bytes())?;
        let mut size = 8 + 4 + 4 + header.len() as u64 + 8 + encoded.len() as u64 + 4 + 4;
        for (name, file) in files {
            out.write_all(&(name.len() as u32).to_le_bytes())?;
            out.write_all(name.as_bytes())?;
            size += 4 + name.len() as u64 + 1 + 8;
            match file {
                SavedFile::Held(bytes) => {
                    out.write_all(&[0])?;
                    out.write_all(&(bytes.len() as u64).to_le_bytes())?;
                    out.write_all(bytes)?;
                    size += bytes.len() as u64;
                }
                SavedFile::InFolder { length, sha256 } => {
                    out.write_all(&[1])?;
                    out.write_all(&length.to_le_bytes())?;
                    out.write_all(sha256)?;
                    size += 32;
                }
            }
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
        let file = match reader.take(1usize, "a file")?[0] {
            0 => {
                let length = reader.u64("a file")?;
                SavedFile::Held(reader.take(length, "a file")?.to_vec())
            }
            1 => SavedFile::InFolder {
                length: reader.u64("a file")?,
                sha256: reader
                    .take(32usize, "a file's hash")?
                    .try_into()
                    .expect("32 bytes"),
            },
            _ => return Err(CheckpointError::corrupt(path, "a file's tag")),
        };
        files.push((name, file));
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

    /// The bytes of the output files the run had written at the checkpoint: those it holds,
    /// and the first bytes of those left in its folder, refused unless they are the bytes
    /// the checkpoint was written after (their length and SHA-256).
    pub fn file_bytes(self) -> Result<Vec<(String, Vec<u8>)>, CheckpointError> {
        let folder = self.path.parent().unwrap_or(Path::new("."));
        self.files
            .into_iter()
            .map(|(name, file)| {
                let (length, sha256) = match file {
                    SavedFile::Held(bytes) => return Ok((name, bytes)),
                    SavedFile::InFolder { length, sha256 } => (length, sha256),
                };
                let path = folder.join(&name);
                let changed = |what| CheckpointError::Changed {
                    path: path.clone(),
                    what,
                    length,
                };
                let mut bytes = match fs::read(&path) {
                    Ok(bytes) => bytes,
                    Err(e) if e.kind() == io::ErrorKind::NotFound => {
                        return Err(changed("removed"))
                    }
                    Err(source) => return Err(CheckpointError::Io { path, source }),
                };
                if (bytes.len() as u64) < length {
                    return Err(changed("cut short"));
                }
                bytes.truncate(length as usize);
                if <[u8; 32]>::from(Sha256::digest(&bytes)) != sha256 {
                    return Err(changed("changed"));
                }
                Ok((name, bytes))
            })
            .collect()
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
            (
                "dynamics.gif".to_string(),
                SavedFile::Held(b"GIF89a".to_vec()),
            ),
            (
                "frames/00001.png".to_string(),
                SavedFile::in_folder(&[0u8; 3]),
            ),
        ];
        let size = write(&path, &header(), &state, &files).unwrap();
        assert_eq!(size, fs::metadata(&path).unwrap().len());
        let back = read(&path).unwrap();
        assert_eq!(back.header, header());
        let decoded: (Vec<u32>, u64, f64) = back.state().unwrap();
        assert_eq!(decoded.0, state.0);
        assert_eq!(decoded.1, state.1);
        assert_eq!(decoded.2.to_bits(), state.2.to_bits());
        assert_eq!(back.files, files);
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

    #[test]
    fn files_left_in_the_folder_are_read_back_only_as_they_were() {
        let dir = std::env::temp_dir().join(format!("strata-in-folder-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CHECKPOINT);
        let animation = b"GIF89a and frames".to_vec();
        let files = [
            (
                "profiles.csv".to_string(),
                SavedFile::Held(b"t,x\n".to_vec()),
            ),
            ("dynamics.gif".to_string(), SavedFile::in_folder(&animation)),
        ];
        write(&path, &header(), &0u8, &files).unwrap();
        let bytes_back = || read(&path).unwrap().file_bytes();

        // The folder's file grew after the checkpoint (the animation's last frame and its
        // trailer): its first bytes are what the run goes on from.
        let grown = [&animation[..], b";"].concat();
        fs::write(dir.join("dynamics.gif"), &grown).unwrap();
        let back = bytes_back().unwrap();
        assert_eq!(back[0], ("profiles.csv".to_string(), b"t,x\n".to_vec()));
        assert_eq!(back[1], ("dynamics.gif".to_string(), animation.clone()));

        // Changed, cut short or removed: refused, naming the file and what became of it.
        let mut edited = grown.clone();
        edited[3] ^= 1;
        for (bytes, what) in [
            (Some(&edited[..]), "changed"),
            (Some(&animation[..5]), "cut short"),
            (None, "removed"),
        ] {
            match bytes {
                Some(bytes) => fs::write(dir.join("dynamics.gif"), bytes).unwrap(),
                None => fs::remove_file(dir.join("dynamics.gif")).unwrap(),
            }
            let message = bytes_back().unwrap_err().to_string();
            assert!(
                message.contains("dynamics.gif: ")
                    && message.contains(&format!("{what} since the checkpoint was written"))
                    && message.contains(&format!("first {} bytes", animation.len())),
                "{message}"
            );
        }
        fs::remove_dir_all(&dir).unwrap();
    }
}
