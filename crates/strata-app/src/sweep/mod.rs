//! `strata sweep`: the points of a sweep file run in parallel, each into a run folder of its
//! own; resumed after an interruption; split into shards for a cluster and merged; gathered
//! into `sweep.csv` and plots (docs/sweeps.md, docs/cluster.md).

mod folder;
mod plots;
mod progress;

use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use strata_files::sweep::Sweep;

use crate::interrupt::Cancel;
use crate::progress::Progress;
use crate::run::{memory_budget, Settings, Watch};
use folder::{Folder, Opened, Record, CSV, SWEEP_FILE};
use progress::PointProgress;
use strata_files::sweep::table::{self, PointResult};

/// What `strata sweep SWEEP.toml` is asked for (from the command line, validated here).
#[derive(Debug)]
pub struct Request {
    pub file: PathBuf,
    /// Output folder; `None`: `runs/<sweep file stem>`.
    pub out: Option<PathBuf>,
    /// Start afresh instead of resuming.
    pub force: bool,
    /// Runs at once; `None`: one per core.
    pub threads: Option<usize>,
    /// `K/N`: run only shard K of N.
    pub shard: Option<String>,
    /// `key.path=value` overrides of the base run.
    pub overrides: Vec<String>,
}

/// Runs the sweep a request asks for.
pub fn main(args: Request, command: &[String], cancel: &Cancel) -> Result<()> {
    let file = args.file;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let threads = match args.threads {
        Some(0) => bail!("--threads 0: give at least 1"),
        Some(n) => n,
        None => rayon::current_num_threads(),
    };
    let out = crate::output::folder_for(&file, args.out)?;
    let sweep = Sweep::load_with(&file, &args.overrides)?;
    let plan = Plan {
        force: args.force,
        threads,
        shard,
    };
    run_sweep(&sweep, &file, &out, &plan, command, cancel)
}

/// How a sweep's points are run: afresh (`force`), on how many threads, of which shard.
struct Plan {
    force: bool,
    threads: usize,
    shard: Option<(usize, usize)>,
}

/// `K/N` with `K < N`.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text.split_once('/').and_then(|(k, n)| {
        Some((
            k.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((k, n)) if n > 0 && k < n => Ok((k, n)),
        Some((k, n)) => bail!(
            "--shard {text}: shard {k} of {n} does not exist: shards are numbered 0 to N - 1, \
             with N at least 1"
        ),
        None => {
            bail!("--shard {text}: expected K/N, such as 0/4 (shard K of N, K from 0 to N - 1)")
        }
    }
}

/// Runs the points of `sweep`, read from `file` (of shard `K/N` only, if given), into
/// `out`. Ctrl-C stops the running points (each resumable) and starts no more; a rerun
/// goes on from there.
fn run_sweep(
    sweep: &Sweep,
    file: &Path,
    out: &Path,
    plan: &Plan,
    command: &[String],
    cancel: &Cancel,
) -> Result<()> {
    let Plan {
        force,
        threads,
        shard,
    } = *plan;
    // Points run side by side: each may use its share of the memory.
    let memory = memory_budget() / threads as u64;
    sweep.check_memory(memory)?;
    report_warnings(sweep);
    let _lock = folder::lock(out, shard)?;
    let opened = folder::open(out, sweep, force)?;
    let folder = Folder::new(out, sweep.points.len());
    let mine = |i: usize| shard.is_none_or(|(k, n)| i % n == k);
    folder.clean_leftovers(mine)?;
    let owned: Vec<usize> = (0..sweep.points.len()).filter(|&i| mine(i)).collect();
    let pending: Vec<usize> = owned.iter().copied().filter(|&i| !folder.done(i)).collect();
    let whose = match shard {
        Some((k, n)) => format!("shard {k}/{n}'s {}", points(owned.len())),
        None => points(owned.len()),
    };
    // (Shards starting together find the folder of their sweep with nothing of theirs done.)
    if matches!(opened, Opened::Resumed) && pending.len() < owned.len() {
        eprintln!(
            "strata: resuming the sweep in {}: {} of {whose} already done (--force starts \
             afresh)",
            out.display(),
            owned.len() - pending.len()
        );
    }

    let label = file
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let progress = Mutex::new(PointProgress::new(&label, pending.len()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the threads")?;
    let results: Vec<Result<()>> = pool.install(|| {
        use rayon::prelude::*;
        pending
            .par_iter()
            .map(|&i| {
                if cancel.is_cancelled() {
                    return Ok(());
                }
                let watch = Watch {
                    progress: Progress::hidden(),
                    memory,
                    cancel,
                    command,
                    live: None,
                };
                let failed = run_point(sweep, &folder, i, file, watch)?;
                if let Ok(mut progress) = progress.lock() {
                    progress.point_done(failed);
                }
                Ok(())
            })
            .collect()
    });
    if let Ok(mut progress) = progress.lock() {
        progress.finish();
    }
    results.into_iter().collect::<Result<()>>()?;
    if cancel.is_cancelled() {
        let done = owned.iter().filter(|&&i| folder.done(i)).count();
        eprintln!(
            "strata: sweep interrupted: {done} of {whose} done; the points that were running \
             stopped with a checkpoint. Run the same command again to go on from there."
        );
        return Ok(());
    }

    match shard {
        Some((k, n)) => {
            let failed = owned
                .iter()
                .filter(|&&i| matches!(folder.record(i), Ok(Record::Failed { .. })))
                .count();
            println!(
                "{label}: shard {k}/{n}: {} done in {}; `strata sweep merge` gathers the \
                 shards into {CSV}",
                points(owned.len() - failed),
                folder.points().display()
            );
            check_failures(
                failed,
                owned.len(),
                "their errors are in points/*.failed.json",
            )
        }
        None => {
            let records = (0..sweep.points.len())
                .map(|i| folder.record(i))
                .collect::<Result<Vec<_>>>()?;
            write_results(sweep, &records, out, &label)
        }
    }
}

/// Prints the runs' warnings once each, with the number of points they concern.
fn report_warnings(sweep: &Sweep) {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for point in &sweep.points {
        for warning in point.config.warnings() {
            match counts.iter_mut().find(|(w, _)| *w == warning.as_str()) {
                Some((_, n)) => *n += 1,
                None => counts.push((warning, 1)),
            }
        }
    }
    for (warning, n) in counts {
        eprintln!(
            "strata: warning: {}: {n} of {} points: {warning}",
            sweep.file,
            sweep.points.len()
        );
    }
}

/// Runs point `i` into its folder; records its error if it fails. Returns whether it failed;
/// an error only when the failure cannot be recorded.
fn run_point(sweep: &Sweep, folder: &Folder, i: usize, file: &Path, watch: Watch) -> Result<bool> {
    folder.clear_failure(i)?;
    let settings = Settings {
        config: sweep.points[i].config.clone(),
        config_file: file.to_path_buf(),
        out: folder.point(i),
        force: false,
    };
    let start = Instant::now();
    // A point stopped by an interruption (or killed after a checkpoint) goes on from its
    // checkpoint.
    let resumable = settings
        .out
        .join(strata_files::checkpoint::CHECKPOINT)
        .is_file();
    let result = panic::catch_unwind(AssertUnwindSafe(|| {
        if resumable {
            crate::run::resume_quietly(&settings.out, watch)
        } else {
            crate::run::run_watched(&settings, watch)
        }
    }));
    let error = match result {
        Ok(Ok(_)) => return Ok(false),
        // Another process ran it meanwhile (the same points started twice): it is done.
        Ok(Err(_)) if folder.done(i) => return Ok(false),
        Ok(Err(error)) => format!("{error:#}"),
        Err(panic) => {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            format!("the run panicked: {message}")
        }
    };
    folder.record_failure(i, &error, start.elapsed().as_secs_f64())?;
    Ok(true)
}

/// Writes `sweep.csv` and the plots into `out` from the records of every point.
fn write_results(sweep: &Sweep, records: &[Record], out: &Path, label: &str) -> Result<()> {
    let outcomes: Vec<PointResult> = records.iter().filter_map(Record::result).collect();
    if outcomes.len() != records.len() {
        let missing: Vec<String> = records
            .iter()
            .enumerate()
            .filter(|(_, r)| matches!(r, Record::Missing))
            .map(|(i, _)| i.to_string())
            .collect();
        let shown = missing
            .iter()
            .take(20)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        let more = if missing.len() > 20 {
            format!(" and {} more", missing.len() - 20)
        } else {
            String::new()
        };
        bail!(
            "{} of {} points have no result yet (points {shown}{more}): run the shards that \
             hold them (they resume) and merge again",
            missing.len(),
            records.len()
        );
    }
    folder::write_atomically(&out.join(CSV), table::csv(sweep, &outcomes).as_bytes())?;
    let drawn = plots::draw_all(sweep, &outcomes, out)?;
    let mut verdicts: Vec<(String, usize)> = Vec::new();
    for outcome in &outcomes {
        let name = match (&outcome.error, &outcome.verdict) {
            (Some(_), _) => "failed".to_string(),
            (None, Some(v)) => v.clone(),
            (None, None) => "no verdict".to_string(),
        };
        match verdicts.iter_mut().find(|(v, _)| *v == name) {
            Some((_, n)) => *n += 1,
            None => verdicts.push((name, 1)),
        }
    }
    let counts: Vec<String> = verdicts.iter().map(|(v, n)| format!("{n} {v}")).collect();
    let mut files = vec![CSV.to_string()];
    files.extend(drawn.iter().map(|d| d.file.clone()));
    println!(
        "{label}: {} ({}) -> {}/ ({})",
        points(outcomes.len()),
        counts.join(", "),
        out.display(),
        files.join(", ")
    );
    for note in drawn
        .iter()
        .filter_map(|d| d.note.as_ref().map(|n| (&d.file, n)))
    {
        println!("{label}: {}: fit {}", note.0, note.1);
    }
    let failed = outcomes.iter().filter(|o| o.error.is_some()).count();
    check_failures(
        failed,
        outcomes.len(),
        &format!(
            "their errors are in the error column of {}",
            out.join(CSV).display()
        ),
    )
}

/// `n points`, or `1 point`.
fn points(n: usize) -> String {
    format!("{n} point{}", if n == 1 { "" } else { "s" })
}

/// An error when points failed: the sweep went on, but its caller should know.
fn check_failures(failed: usize, total: usize, where_: &str) -> Result<()> {
    if failed > 0 {
        bail!("{failed} of {total} points failed; {where_}; running the sweep again retries them");
    }
    Ok(())
}

/// `strata sweep merge`: the points of the folders `dirs`, all of one sweep, into one
/// `sweep.csv` and its plots in `out` (default: the first folder).
pub fn merge(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<()> {
    let sweeps = dirs
        .iter()
        .map(|dir| {
            let path = dir.join(SWEEP_FILE);
            if !path.is_file() {
                bail!(
                    "{}: holds no {SWEEP_FILE}: not a sweep folder",
                    dir.display()
                );
            }
            Ok(Sweep::load(&path)?)
        })
        .collect::<Result<Vec<_>>>()?;
    let first = &sweeps[0];
    for (dir, other) in dirs.iter().zip(&sweeps).skip(1) {
        if let Some(difference) = first.difference(other) {
            bail!(
                "{} and {} hold different sweeps ({difference}): merge only the shards of one \
                 sweep",
                dirs[0].display(),
                dir.display()
            );
        }
    }
    let folders: Vec<Folder> = dirs
        .iter()
        .map(|d| Folder::new(d, first.points.len()))
        .collect();
    let mut records = Vec::with_capacity(first.points.len());
    for i in 0..first.points.len() {
        // A point done anywhere counts; else a failure recorded anywhere.
        let mut found = Record::Missing;
        for folder in &folders {
            match folder.record(i)? {
                done @ Record::Done(_) => {
                    found = done;
                    break;
                }
                failed @ Record::Failed { .. } if matches!(found, Record::Missing) => {
                    found = failed
                }
                _ => {}
            }
        }
        records.push(found);
    }
    let out = out.unwrap_or_else(|| dirs[0].clone());
    if !dirs.contains(&out) {
        folder::open(&out, first, false)?;
    }
    let label = out
        .file_name()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    write_results(first, &records, &out, &label)
}
