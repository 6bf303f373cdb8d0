//! Output folders that never hold half a result: a run writes into a hidden staging folder
//! beside the destination, which replaces the destination only once everything is written.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// The file every strata output folder holds; a folder without it is not replaced.
pub use strata_files::summary::SUMMARY;

/// The output folder of `--out`, or by default `runs/<stem of file>`.
pub fn folder_for(file: &Path, out: Option<PathBuf>) -> Result<PathBuf> {
    let out = match out {
        Some(out) => out,
        None => {
            let stem = file
                .file_stem()
                .with_context(|| format!("{}: has no file name", file.display()))?;
            Path::new("runs").join(stem)
        }
    };
    if out.as_os_str().is_empty() {
        bail!("--out: the output folder must not be empty");
    }
    Ok(out)
}

/// A run's output folder while it is being written.
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    force: bool,
    committed: bool,
}

impl OutputDir {
    /// Checks that `target` may be written (absent, empty, or an earlier result with
    /// `force`) and creates the staging folder.
    pub fn prepare(target: &Path, force: bool) -> Result<OutputDir> {
        check_replaceable(target, force)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .with_context(|| format!("{}: not a usable folder name", target.display()))?;
        fs::create_dir_all(&parent)
            .with_context(|| format!("cannot create folder {}", parent.display()))?;
        let staging = parent.join(format!(
            ".{}.partial-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        if staging.exists() {
            fs::remove_dir_all(&staging)
                .with_context(|| format!("cannot clear {}", staging.display()))?;
        }
        fs::create_dir(&staging)
            .with_context(|| format!("cannot create folder {}", staging.display()))?;
        Ok(OutputDir {
            target: target.to_path_buf(),
            staging,
            force,
            committed: false,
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

    /// Puts the finished output in place, replacing an earlier one if allowed.
    pub fn commit(mut self) -> Result<PathBuf> {
        // Checked again: something may have appeared while the run went on.
        check_replaceable(&self.target, self.force)?;
        if self.target.exists() {
            fs::remove_dir_all(&self.target)
                .with_context(|| format!("cannot remove {}", self.target.display()))?;
        }
        fs::rename(&self.staging, &self.target).with_context(|| {
            format!(
                "cannot move {} to {}",
                self.staging.display(),
                self.target.display()
            )
        })?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            // A failed run leaves nothing behind; there is nothing better to do on error.
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Whether `target` may receive a new result.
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
    if entries.next().is_none() {
        return Ok(());
    }
    if !force {
        bail!(
            "{}: already holds results; pass --force to replace them, or choose another folder \
             with --out",
            target.display()
        );
    }
    if !target.join(SUMMARY).is_file() {
        bail!(
            "{}: not replaced even with --force: it is not empty and holds no {SUMMARY}, so it \
             is not a strata output folder",
            target.display()
        );
    }
    Ok(())
}
