//! The command line: raw arguments (clap) first, then validated settings for each command.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use strata_core::config::RunConfig;

/// Stratification and segregation of a poured granular mixture in a two-dimensional silo
/// (Cizeau, Makse & Stanley, Phys. Rev. E 59, 4408, 1999). With no command, runs the demo.
#[derive(Debug, Parser)]
#[command(name = "strata", version, about, max_term_width = 100)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Runs the paper's Fig. 3a (stratification, with its dynamics) and Fig. 3b
    /// (segregation) and writes them under runs/demo/.
    Demo {
        /// Folder for the demo's runs.
        #[arg(long, default_value = "runs/demo")]
        out: PathBuf,
        /// Replace earlier results in that folder.
        #[arg(long)]
        force: bool,
    },
    /// Runs one configuration file.
    Run {
        /// The run file (TOML with a [lattice] and a [stop] table).
        config: PathBuf,
        /// Output folder [default: runs/<config file stem>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing, non-empty output folder.
        #[arg(long)]
        force: bool,
        /// Override a key of the file, e.g. --set lattice.N1=5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Analyses a saved pile (a run folder, or a pile.npy or deposit.npy file) and prints
    /// the result as JSON: verdict, wavelength, layers, segregation, kink.
    Analyze {
        /// The run folder or the .npy file.
        path: PathBuf,
    },
    /// Prints the analytical predictions of paper section V for a run file (steady state,
    /// kink, wavelength), or with --experiment for the experiment of section V.C.
    Theory(crate::theory::TheoryArgs),
    /// Runs the validation cases (the paper figure by figure, and its analytical results)
    /// and writes validation.md with its figures (validation/), replacing earlier ones.
    Validate {
        /// Folder for the report and its figures.
        #[arg(long, default_value = "docs")]
        out: PathBuf,
    },
    /// Runs the points of a parameter sweep in parallel, each into its run folder, and
    /// gathers them into sweep.csv and plots; resumes an interrupted sweep
    /// (docs/sweeps.md).
    Sweep(crate::sweep::SweepArgs),
    /// Validates a configuration file without running it.
    Check {
        config: PathBuf,
        /// Override a key of the file, e.g. --set lattice.N1=5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
}

/// A validated request to run one configuration.
#[derive(Debug)]
pub struct RunSettings {
    pub config: RunConfig,
    /// The file it came from, as given.
    pub config_file: PathBuf,
    pub out: PathBuf,
    pub force: bool,
}

impl RunSettings {
    /// Reads and validates the file with its overrides; the output folder defaults to
    /// `runs/<stem>`.
    pub fn new(
        config_file: &Path,
        out: Option<PathBuf>,
        force: bool,
        overrides: &[String],
    ) -> Result<RunSettings> {
        let config = RunConfig::load(config_file, overrides, memory_budget())?;
        let out = match out {
            Some(out) => out,
            None => {
                let stem = config_file
                    .file_stem()
                    .with_context(|| format!("{}: has no file name", config_file.display()))?;
                Path::new("runs").join(stem)
            }
        };
        if out.as_os_str().is_empty() {
            bail!("--out: the output folder must not be empty");
        }
        Ok(RunSettings {
            config,
            config_file: config_file.to_path_buf(),
            out,
            force,
        })
    }
}

/// Bytes a run may use: what the system reports as available, less a margin.
pub fn memory_budget() -> u64 {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
                .map(|kb| kb * 1024)
        });
    // Where the system does not say, assume a modest machine.
    available.map_or(4 << 30, |bytes| bytes / 10 * 8)
}
