//! The command line as typed: raw arguments (clap), nothing validated yet. `main` turns them
//! into each command's request, which that command's module validates; no module but
//! `main` reads this one.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Stratification and segregation of a poured granular mixture in a two-dimensional silo
/// (Cizeau, Makse & Stanley, Phys. Rev. E 59, 4408, 1999). With no command, runs the demo,
/// or once it has run, says where it is and prints this help.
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
    /// Runs configuration files, each into its output folder (several side by side, on
    /// every core).
    #[command(
        long_about = "Runs configuration files, each into its output folder: a \
        lattice run (a [lattice] table: the cellular automaton of paper section II) or a \
        continuum run (a [continuum] table: the surface-flow equations of sections III and \
        IV), and a [stop] table; docs/configuration.md lists every key. Several files run \
        side by side on every core, each into its own folder. Pictures and the animation \
        are set in [output]: leave out `frames_every` for no animation, or set \
        `pictures = false` for data files only."
    )]
    Run {
        /// The run files (TOML: a [lattice] or [continuum] table and a [stop] table).
        #[arg(required = true, value_name = "CONFIG")]
        configs: Vec<PathBuf>,
        /// Output folder [default: runs/<config file stem>]; with several files, the folder
        /// that holds one folder per file, named by its stem [default: runs].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace existing, non-empty output folders.
        #[arg(long)]
        force: bool,
        /// Override a key of the file(s), e.g. --set lattice.N1=5 or --set
        /// continuum.theta22=0.7 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Goes on with an interrupted run from the checkpoint in its folder, to its stop, or
    /// extends a finished one to a later stop; the outputs are those of a run never
    /// interrupted.
    Resume {
        /// The run's output folder (it holds checkpoint.strata).
        dir: PathBuf,
        /// Change a stop key, e.g. --set stop.steps=20000 (repeatable; stop keys only).
        #[arg(long = "set", value_name = "stop.KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Analyses a saved pile (a run folder, or a pile.npy or deposit.npy file): verdict,
    /// wavelength, layers, kink speed and layered band in short on a terminal, everything
    /// as JSON otherwise or with --json.
    #[command(
        long_about = "Analyses a saved pile and writes nothing: of a run folder, the run's \
        own numbers (its summary.json's); of a pile.npy or deposit.npy file, the array \
        measured, with the run's parameters and front where a summary.json and series.csv \
        lie beside it. On a terminal it prints the verdict, wavelength, layers, kink speed \
        and layered band in short; otherwise (a pipe, a file) or with --json the whole \
        analysis as JSON (docs/analysis.md)."
    )]
    Analyze {
        /// The run folder or the .npy file.
        path: PathBuf,
        /// Print the whole analysis as JSON, also on a terminal.
        #[arg(long)]
        json: bool,
        /// The width of a cell of a deposit.npy with no summary.json beside it, in the run's
        /// units of length (its `length / cells`) [default: 1, lengths in cells].
        #[arg(long, requires = "dz", value_name = "DX")]
        dx: Option<f64>,
        /// The height of a row of that deposit.npy (the run's `deposit_dz`) [default: 1,
        /// lengths in rows].
        #[arg(long, requires = "dx", value_name = "DZ")]
        dz: Option<f64>,
        /// The thickness of that deposit's inflow, its run's R1_0 + R2_0: the length scale
        /// below which thin layers are streaks [default: DZ]. With it, --dx and --dz as the
        /// run's, the numbers are those of the deposit.npy in its run folder.
        #[arg(long, requires = "dx", value_name = "R0")]
        inflow: Option<f64>,
    },
    /// Prints the analytical predictions of paper section V for a run file (steady state,
    /// kink, wavelength), or with --experiment for the experiment of section V.C.
    Theory(TheoryArgs),
    /// Serves a local web page that runs either model and shows it growing: a form of
    /// every key, run, pause, step, stop, a speed, and a save that writes the run under
    /// runs/ as `strata run` does (docs/serve.md). Ctrl-C stops it.
    Serve {
        /// A run file to fill the form with.
        #[arg(value_name = "RUN_FILE")]
        config: Option<PathBuf>,
        /// The port [default: a free one].
        #[arg(long, default_value_t = 0)]
        port: u16,
        /// The address to listen on: the loopback unless you say otherwise (any other
        /// address lets other machines reach the page).
        #[arg(long, default_value = "127.0.0.1")]
        host: std::net::IpAddr,
    },
    /// Runs the validation cases (the paper figure by figure, and its analytical results)
    /// and writes validation.md with its figures (validation/), replacing earlier ones.
    Validate {
        /// Folder for the report and its figures (`--out docs` regenerates the report
        /// committed with the source).
        #[arg(long, default_value = "runs/validation")]
        out: PathBuf,
        /// Run only these cases (comma-separated: fig3, fig6, thin-transition,
        /// thick-transition, steady-state, stability, front, kink, wavelength,
        /// lattice-wavelength).
        #[arg(long, value_delimiter = ',', value_name = "CASES")]
        only: Vec<String>,
    },
    /// Runs the points of a parameter sweep in parallel, each into its run folder, and
    /// gathers them into sweep.csv and plots; resumes an interrupted sweep
    /// (docs/sweeps.md).
    Sweep(SweepArgs),
    /// Validates a run file without running it and prints it resolved, every default
    /// written out.
    Check {
        /// The run file.
        config: PathBuf,
        /// Override a key of the file, e.g. --set lattice.N1=5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
}

/// `strata theory`.
#[derive(Debug, clap::Args)]
pub struct TheoryArgs {
    /// The run file (continuum: everything; lattice: what applies without a collision rate).
    #[arg(required_unless_present = "experiment")]
    pub config: Option<PathBuf>,
    /// Override a key of the file, e.g. --set continuum.theta22=0.7 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Uphill speed of the kink [default: v in the continuum model; none in the lattice].
    #[arg(long = "v-up", value_name = "V_UP")]
    pub v_up: Option<f64>,
    /// Mean angle of the pile around the kink (continuum) [default: the middle of
    /// ((theta11 + theta21)/2, theta22)].
    #[arg(long)]
    pub theta0: Option<f64>,
    /// The experiment of section V.C (lengths in cm, times in s) instead of a run file.
    #[arg(long, conflicts_with_all = ["config", "overrides", "v_up", "theta0"])]
    pub experiment: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `strata sweep SWEEP.toml` and `strata sweep merge DIR...`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep file (TOML: a base run and [[axis]] or [[point]] tables).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// Output folder [default: runs/<sweep file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Start afresh, deleting the results of an earlier sweep in the output folder (without
    /// it, an interrupted sweep resumes).
    #[arg(long)]
    pub force: bool,
    /// Runs at once [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only shard K of N (from 0): the points i with i % N == K. No sweep.csv is written;
    /// `strata sweep merge` gathers the shards.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Override a key of the base run, e.g. --set stop.time=400 (repeatable; not a key an
    /// axis sets).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Gathers the points of sweep folders (the shards of one sweep, or one shared folder)
    /// into one sweep.csv and its plots.
    Merge {
        /// The sweep folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write sweep.csv and the plots [default: the first folder].
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
