//! The folder of a sweep: `sweep.toml` (the resolved sweep), `points/NNNN/` (one run folder
//! per point, committed atomically by `run`), `points/NNNN.failed.json` (a point that
//! failed), then `sweep.csv` and the plots. A point is done when its run folder exists: the
//! folder appears, whole, only once the run has written everything.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use strata_files::summary::Summary;
use strata_files::sweep::table::PointResult;
use strata_files::sweep::Sweep;

use crate::output::SUMMARY;

/// The resolved sweep in every sweep folder.
pub const SWEEP_FILE: &str = "sweep.toml";
/// The table of results.
pub const CSV: &str = "sweep.csv";

/// The points of one sweep folder.
pub struct Folder {
    pub root: PathBuf,
    /// Digits of the point numbers in folder names.
    width: usize,
}

/// `points/NNNN.failed.json`: a point that failed, its error and the seconds it took.
#[derive(Serialize, Deserialize)]
struct Failure {
    point: usize,
    error: String,
    #[serde(deserialize_with = "strata_core::nan_as_null::deserialize")]
    wall_time: f64,
}

/// What a sweep folder holds for one point.
pub enum Record {
    /// Its run's `summary.json`.
    Done(Box<Summary>),
    /// Its error, and the time it took to fail.
    Failed { error: String, wall_time: f64 },
    /// Nothing yet.
    Missing,
}

impl Record {
    /// The point's row of `sweep.csv` (`None` for a missing point).
    pub fn result(&self) -> Option<PointResult> {
        match self {
            Record::Missing => None,
            Record::Failed { error, wall_time } => {
                Some(PointResult::failed(error.clone(), *wall_time))
            }
            Record::Done(summary) => Some(PointResult::done(summary)),
        }
    }
}

impl Folder {
    /// The folder `root` of a sweep of `points` points.
    pub fn new(root: &Path, points: usize) -> Folder {
        let digits = points.saturating_sub(1).to_string().len();
        Folder {
            root: root.to_path_buf(),
            width: digits.max(4),
        }
    }

    pub fn points(&self) -> PathBuf {
        self.root.join("points")
    }

    fn name(&self, i: usize) -> String {
        format!("{i:0width$}", width = self.width)
    }

    /// The run folder of point `i`.
    pub fn point(&self, i: usize) -> PathBuf {
        self.points().join(self.name(i))
    }

    fn failure(&self, i: usize) -> PathBuf {
        self.points().join(format!("{}.failed.json", self.name(i)))
    }

    /// Whether point `i` is done: it has a summary, and it was not interrupted (then its
    /// checkpoint resumes it).
    pub fn done(&self, i: usize) -> bool {
        let summary = self.point(i).join(SUMMARY);
        summary.is_file()
            && !fs::read_to_string(&summary)
                .is_ok_and(|text| text.contains("\"stop_reason\": \"interrupted\""))
    }

    /// What the folder holds for point `i`.
    pub fn record(&self, i: usize) -> Result<Record> {
        if self.done(i) {
            return Ok(Record::Done(Box::new(Summary::read(&self.point(i))?)));
        }
        let failure = self.failure(i);
        if failure.is_file() {
            let text = fs::read_to_string(&failure)
                .with_context(|| format!("cannot read {}", failure.display()))?;
            let failed: Failure = serde_json::from_str(&text).with_context(|| {
                format!("{}: not a record of a failed point", failure.display())
            })?;
            return Ok(Record::Failed {
                error: failed.error,
                wall_time: failed.wall_time,
            });
        }
        Ok(Record::Missing)
    }

    /// Records that point `i` failed with `error` after `wall_time` seconds.
    pub fn record_failure(&self, i: usize, error: &str, wall_time: f64) -> Result<()> {
        let record = serde_json::to_value(Failure {
            point: i,
            error: error.to_string(),
            wall_time,
        })?;
        write_atomically(&self.failure(i), format!("{record:#}\n").as_bytes())
    }

    /// Forgets an earlier failure of point `i`, before it runs again.
    pub fn clear_failure(&self, i: usize) -> Result<()> {
        let path = self.failure(i);
        match fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(e).with_context(|| format!("cannot remove {}", path.display()))
            }
            _ => Ok(()),
        }
    }

    /// Removes what interrupted processes left of the points `mine` says are this
    /// process's: hidden staging folders `.NNNN.partial-PID` and temporary files. Other
    /// points' are left alone: another shard may be writing them.
    pub fn clean_leftovers(&self, mine: impl Fn(usize) -> bool) -> Result<usize> {
        let points = self.points();
        let mut removed = 0;
        for entry in
            fs::read_dir(&points).with_context(|| format!("cannot read {}", points.display()))?
        {
            let entry = entry.with_context(|| format!("cannot read {}", points.display()))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(rest) = name.strip_prefix('.') else {
                continue;
            };
            let number = rest.split('.').next().and_then(|n| n.parse::<usize>().ok());
            let leftover = rest.contains(".partial-") || rest.contains(".tmp-");
            if let (Some(i), true) = (number, leftover) {
                if mine(i) {
                    remove(&entry.path())?;
                    removed += 1;
                }
            }
        }
        Ok(removed)
    }
}

/// The lock of a sweep folder, held by the one process running (a shard of) the sweep
/// there: `.lock-all`, or `.lock-K-of-N` for a shard, holding its process number. Removed
/// when dropped.
pub struct Lock {
    path: PathBuf,
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Takes the lock of `root` for `shard` (`None`: every point). Refused while a live process
/// holds a lock whose points may overlap (the whole sweep, the same shard, or a shard of
/// another count); a lock whose process is gone (killed) is stale, cleared with a message.
pub fn lock(root: &Path, shard: Option<(usize, usize)>) -> Result<Lock> {
    fs::create_dir_all(root).with_context(|| format!("cannot create folder {}", root.display()))?;
    let name = |shard: Option<(usize, usize)>| match shard {
        None => ".lock-all".to_string(),
        Some((k, n)) => format!(".lock-{k}-of-{n}"),
    };
    let parse = |file: &str| -> Option<Option<(usize, usize)>> {
        let rest = file.strip_prefix(".lock-")?;
        if rest == "all" {
            return Some(None);
        }
        let (k, n) = rest.split_once("-of-")?;
        Some(Some((k.parse().ok()?, n.parse().ok()?)))
    };
    let overlap = |other: Option<(usize, usize)>| match (shard, other) {
        (Some((k, n)), Some((k2, n2))) => n != n2 || k == k2,
        _ => true,
    };
    for entry in fs::read_dir(root).with_context(|| format!("cannot read {}", root.display()))? {
        let entry = entry.with_context(|| format!("cannot read {}", root.display()))?;
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(other) = parse(&file) else {
            continue;
        };
        let pid = fs::read_to_string(entry.path())
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok());
        let alive = pid.is_some_and(crate::output::is_alive);
        if !alive {
            if fs::remove_file(entry.path()).is_ok() {
                eprintln!(
                    "strata: removed the stale lock {} (its process is gone)",
                    entry.path().display()
                );
            }
        } else if overlap(other) {
            bail!(
                "{}: another strata sweep (process {}) is running into this folder ({}); \
                 wait for it, or stop it first",
                root.display(),
                pid.unwrap_or_default(),
                file
            );
        }
    }
    let path = root.join(name(shard));
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)
        .with_context(|| {
            format!(
                "{}: cannot take the lock {} (another process took it just now?)",
                root.display(),
                path.display()
            )
        })?;
    use std::io::Write;
    write!(file, "{}", std::process::id())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(Lock { path })
}

/// Removes a file or a folder.
fn remove(path: &Path) -> Result<()> {
    if path.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    }
    .with_context(|| format!("cannot remove {}", path.display()))
}

/// How a sweep folder was found.
pub enum Opened {
    Fresh,
    /// It holds this sweep already: finished points are kept.
    Resumed,
}

/// Prepares `root` for `sweep`: a new or empty folder starts fresh; a folder of the same
/// sweep resumes (with `force`, starts afresh); a folder of another sweep is refused unless
/// `force`; anything else is refused. Writes the resolved `sweep.toml` and `points/`.
pub fn open(root: &Path, sweep: &Sweep, force: bool) -> Result<Opened> {
    let opened = match fs::metadata(root) {
        Err(_) => Opened::Fresh,
        Ok(meta) if !meta.is_dir() => bail!(
            "{}: exists and is not a folder; choose another folder with --out",
            root.display()
        ),
        Ok(_) => {
            // Another shard starting at the same moment may be writing its sweep.toml.
            let empty = fs::read_dir(root)
                .with_context(|| format!("cannot read {}", root.display()))?
                .filter_map(|e| e.ok())
                .all(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    name.starts_with(&format!(".{SWEEP_FILE}.tmp-")) || name.starts_with(".lock-")
                });
            let stored = root.join(SWEEP_FILE);
            if empty {
                Opened::Fresh
            } else if !stored.is_file() {
                bail!(
                    "{}: not empty and holds no {SWEEP_FILE}, so it is not a strata sweep \
                     folder; choose another folder with --out",
                    root.display()
                );
            } else if force {
                // Everything but the locks, ours among them.
                for entry in fs::read_dir(root)
                    .with_context(|| format!("cannot read {}", root.display()))?
                    .filter_map(|e| e.ok())
                    .filter(|e| !e.file_name().to_string_lossy().starts_with(".lock-"))
                {
                    remove(&entry.path())?;
                }
                Opened::Fresh
            } else {
                let earlier = Sweep::load(&stored).with_context(|| {
                    format!(
                        "{}: its {SWEEP_FILE} cannot be read back; pass --force to start afresh",
                        root.display()
                    )
                })?;
                if let Some(difference) = sweep.difference(&earlier) {
                    bail!(
                        "{}: holds a different sweep ({difference}); pass --force to start \
                         afresh (its results are deleted), or choose another folder with --out",
                        root.display()
                    );
                }
                Opened::Resumed
            }
        }
    };
    fs::create_dir_all(root).with_context(|| format!("cannot create {}", root.display()))?;
    write_resolved(root, sweep)?;
    let points = root.join("points");
    fs::create_dir_all(&points).with_context(|| format!("cannot create {}", points.display()))?;
    Ok(opened)
}

/// Writes the resolved sweep as `root/sweep.toml`.
pub fn write_resolved(root: &Path, sweep: &Sweep) -> Result<()> {
    let text = format!(
        "# Resolved sweep written by strata {} from {}: every point and plot of it, the base\n\
         # run inline. `strata sweep` on this file runs the same points.\n{}",
        env!("CARGO_PKG_VERSION"),
        sweep.file,
        sweep.to_toml_string()
    );
    write_atomically(&root.join(SWEEP_FILE), text.as_bytes())
}

/// Writes `path` through a temporary file beside it renamed into place, so that readers
/// (and other shards) see the old file or the new, never half of one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let temporary = temporary(path);
    fs::write(&temporary, bytes)
        .with_context(|| format!("cannot write {}", temporary.display()))?;
    fs::rename(&temporary, path).with_context(|| format!("cannot write {}", path.display()))
}

/// A hidden temporary name beside `path`, private to this process.
pub fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}
