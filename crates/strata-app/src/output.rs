//! Output folders that never hold half a result: a run writes into a hidden staging folder
//! beside the destination, whose files move into the destination only once everything is
//! written; what strata did not write there is never touched.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// The file every finished strata output folder holds, written last.
pub use strata_files::summary::SUMMARY;

use strata_files::checkpoint::CHECKPOINT;

use crate::interrupt::Cancel;

/// The name of the run of `file`: its stem, or for the `config.toml` of a run folder
/// (rerunning a run), the folder's name.
pub fn label_for(file: &Path) -> Result<String> {
    let stem = file
        .file_stem()
        .with_context(|| format!("{}: has no file name", file.display()))?;
    let folder = file.parent().filter(|p| p.join(SUMMARY).is_file());
    let name = match folder.and_then(|f| fs::canonicalize(f).ok()) {
        Some(folder) if file.file_name() == Some("config.toml".as_ref()) => {
            folder.file_name().map(|n| n.to_os_string())
        }
        _ => None,
    };
    Ok(name
        .as_deref()
        .unwrap_or(stem)
        .to_string_lossy()
        .into_owned())
}

/// The output folder of `--out`, or by default `runs/<label of file>` ([`label_for`]).
pub fn folder_for(file: &Path, out: Option<PathBuf>) -> Result<PathBuf> {
    let out = match out {
        Some(out) => out,
        None => Path::new("runs").join(label_for(file)?),
    };
    if out.as_os_str().is_empty() {
        bail!("--out: the output folder must not be empty");
    }
    Ok(out)
}

/// A run's output folder while it is being written: its files go to a hidden staging
/// folder beside the destination, and move into it (replacing the run's own earlier files,
/// keeping anything else) only once everything is written. The checkpoints written as the
/// run goes go straight to the destination, each atomically; the one it ends with moves in
/// with its files, which it names there.
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
    /// The token of the run writing it, which an abort removes the staging folder through.
    cancel: Cancel,
}

impl OutputDir {
    /// Checks that `target` may be written (absent, empty, or with `force` any folder),
    /// clears what killed runs left beside it, and creates the staging folder.
    /// The staging folder is registered with `cancel`, whose abort removes it.
    pub fn prepare(target: &Path, force: bool, cancel: &Cancel) -> Result<OutputDir> {
        check_writable(target, force)?;
        Self::stage(target, cancel)
    }

    /// The output folder of a run being resumed: its own earlier files are replaced.
    pub fn resume(target: &Path, cancel: &Cancel) -> Result<OutputDir> {
        Self::stage(target, cancel)
    }

    fn stage(target: &Path, cancel: &Cancel) -> Result<OutputDir> {
        // `.` or `a/..` name no folder of their own: the folder they stand for does.
        let canonical;
        let target = if target.file_name().is_none() {
            canonical = fs::canonicalize(target)
                .with_context(|| format!("{}: not a usable folder", target.display()))?;
            canonical.as_path()
        } else {
            target
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .with_context(|| format!("{}: not a usable folder name", target.display()))?;
        fs::create_dir_all(&parent)
            .with_context(|| format!("cannot create folder {}", parent.display()))?;
        let prefix = format!(".{}.partial-", name.to_string_lossy());
        clear_leftovers(&parent, &prefix, target);
        let staging = parent.join(format!("{prefix}{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging)
                .with_context(|| format!("cannot clear {}", staging.display()))?;
        }
        // Registered first, so that an abort from here on removes it.
        cancel.stage(staging.clone());
        if let Err(e) = fs::create_dir(&staging) {
            cancel.unstage(&staging);
            return Err(e).with_context(|| format!("cannot create folder {}", staging.display()));
        }
        Ok(OutputDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
            cancel: cancel.clone(),
        })
    }

    /// Where to write the file `name` of this output.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Creates a subfolder of the output.
    pub fn subfolder(&self, name: &str) -> Result<PathBuf> {
        let path = self.staging.join(name);
        fs::create_dir_all(&path).with_context(|| format!("cannot create {}", path.display()))?;
        Ok(path)
    }

    /// Where the run's checkpoint goes: in the destination itself (created if need be), so
    /// that it outlives a run killed outright.
    pub fn checkpoint(&self) -> Result<PathBuf> {
        fs::create_dir_all(&self.target)
            .with_context(|| format!("cannot create folder {}", self.target.display()))?;
        Ok(self.target.join(CHECKPOINT))
    }

    /// Moves the finished output into place: the run's own earlier files (those its
    /// `summary.json` lists) are replaced, anything else in the folder is kept and named;
    /// `summary.json` comes last, so a folder holding one is complete.
    pub fn commit(mut self) -> Result<PathBuf> {
        fs::create_dir_all(&self.target)
            .with_context(|| format!("cannot create folder {}", self.target.display()))?;
        let own = own_entries(&self.target);
        for name in &own {
            remove(&self.target.join(name))?;
        }
        let staged: Vec<String> = fs::read_dir(&self.staging)
            .with_context(|| format!("cannot read {}", self.staging.display()))?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        // The checkpoint follows the files it names by their hash, and summary.json goes
        // last; a run killed in between leaves its earlier checkpoint, which holds its files.
        let rank = |name: &String| match name.as_str() {
            SUMMARY => 2,
            CHECKPOINT => 1,
            _ => 0,
        };
        let mut staged = staged;
        staged.sort_by_key(rank);
        for name in &staged {
            let (from, to) = (self.staging.join(name), self.target.join(name));
            remove(&to)?;
            fs::rename(&from, &to)
                .with_context(|| format!("cannot move {} to {}", from.display(), to.display()))?;
        }
        fs::remove_dir(&self.staging)
            .with_context(|| format!("cannot remove {}", self.staging.display()))?;
        self.cancel.unstage(&self.staging);
        self.committed = true;
        let foreign: Vec<String> = fs::read_dir(&self.target)
            .map(|entries| {
                entries
                    .filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| !staged.contains(n) && n != CHECKPOINT)
                    .collect()
            })
            .unwrap_or_default();
        if !foreign.is_empty() {
            eprintln!(
                "strata: kept what strata did not write in {}: {}",
                self.target.display(),
                foreign.join(", ")
            );
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            // A failed run leaves nothing behind; there is nothing better to do on error.
            let _ = fs::remove_dir_all(&self.staging);
            self.cancel.unstage(&self.staging);
        }
    }
}

/// The entries of an output folder that an earlier run wrote: what its `summary.json`
/// lists under `files`, with `summary.json` and `config.toml` (not its checkpoint, which
/// the new run replaces itself).
fn own_entries(folder: &Path) -> Vec<String> {
    let mut own = vec![SUMMARY.to_string(), "config.toml".to_string()];
    let listed = fs::read_to_string(folder.join(SUMMARY))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|summary| {
            summary.get("files")?.as_array().map(|files| {
                files
                    .iter()
                    .filter_map(|f| f.as_str())
                    .map(|f| f.trim_end_matches('/').to_string())
                    .collect::<Vec<_>>()
            })
        })
        .unwrap_or_default();
    // Only plain names in the folder itself: a damaged list cannot reach outside it.
    own.extend(
        listed
            .into_iter()
            .filter(|f| !f.is_empty() && !f.contains(['/', '\\']) && f != ".." && f != "."),
    );
    own
}

/// Removes a file or a folder, if there is one.
fn remove(path: &Path) -> Result<()> {
    let result = match fs::symlink_metadata(path) {
        Err(_) => return Ok(()),
        Ok(meta) if meta.is_dir() => fs::remove_dir_all(path),
        Ok(_) => fs::remove_file(path),
    };
    result.with_context(|| format!("cannot remove {}", path.display()))
}

/// Removes the staging folders `parent/PREFIX<pid>` of runs that are no longer alive (killed
/// outright, so that they could not clean up), and a checkpoint half-written in `target`.
fn clear_leftovers(parent: &Path, prefix: &str, target: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.filter_map(|e| e.ok()) {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix(prefix)
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        let alive = pid != std::process::id() && is_alive(pid);
        if !alive && fs::remove_dir_all(entry.path()).is_ok() {
            eprintln!(
                "strata: removed {}, left by a run that was killed (process {pid})",
                entry.path().display()
            );
        }
    }
    clear_half_written(target);
}

/// Whether process `pid` is running: it exists and is not a zombie (killed, or exited, but
/// not yet reaped by its parent, as under a PID 1 that reaps nothing) or dead.
pub fn is_alive(pid: u32) -> bool {
    let Ok(stat) = fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return false;
    };
    // `PID (NAME) STATE ...`: the name may hold spaces and parentheses, the state follows
    // the last `)`.
    let state = stat
        .rsplit_once(')')
        .and_then(|(_, rest)| rest.split_whitespace().next());
    !matches!(state, Some("Z" | "X" | "x"))
}

/// Removes the checkpoint a killed run was writing in `target`, if any.
fn clear_half_written(target: &Path) {
    let half_written = target.join(format!(".{CHECKPOINT}.tmp"));
    if fs::remove_file(&half_written).is_ok() {
        eprintln!(
            "strata: removed {}, a checkpoint a killed run was writing",
            half_written.display()
        );
    }
}

/// Whether `target` may receive a new run ([`check_replaceable`]), a checkpoint a killed
/// run was writing there cleared first (it is no result). For runs started together, all
/// their folders are checked before any starts.
pub fn check_writable(target: &Path, force: bool) -> Result<()> {
    clear_half_written(target);
    check_replaceable(target, force)
}

/// Whether `target` may receive a new result: absent or empty, or with `force` any
/// folder (the run replaces its own earlier files and keeps the rest).
fn check_replaceable(target: &Path, force: bool) -> Result<()> {
    let Ok(meta) = fs::metadata(target) else {
        return Ok(());
    };
    if !meta.is_dir() {
        bail!(
            "{}: exists and is not a folder; choose another output folder with --out",
            target.display()
        );
    }
    let mut entries =
        fs::read_dir(target).with_context(|| format!("cannot read {}", target.display()))?;
    if entries.next().is_none() || force {
        return Ok(());
    }
    if target.join(CHECKPOINT).is_file() && !target.join(SUMMARY).is_file() {
        bail!(
            "{}: holds the checkpoint of a run that did not finish: `strata resume {}` goes on \
             with it; pass --force to start afresh, or choose another folder with --out",
            target.display(),
            target.display()
        );
    }
    if target.join(SUMMARY).is_file() {
        bail!(
            "{}: already holds results; pass --force to replace them (what strata did not \
             write there is kept), or choose another folder with --out",
            target.display()
        )
    }
    bail!(
        "{}: is not empty and holds no strata run; pass --force to write the run into it \
         anyway (nothing of what is there is touched), or choose another folder with --out",
        target.display()
    )
}
