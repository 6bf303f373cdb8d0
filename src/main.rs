//! `strata`: the command line of the strata toolkit. The models live in `strata-core`, the
//! files they read and write in `strata-files`, the runs, pictures, progress and output
//! folders in `strata-app` (`crates/strata-app/`, shared with the Python module); this
//! binary turns the command line into requests (here) and runs them.

mod cli;

use std::path::Path;
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::Parser;
use strata_files::config::RunConfig;

use cli::{Args, Command, SweepCommand};
use strata_app::interrupt::{self, Cancel};
use strata_app::{analyze, output, run, sweep, theory, validate};

/// The demo: the paper's Fig. 3a with its dynamics (Fig. 4) and Fig. 3b, from the files in
/// `examples/`, built in so that the demo needs no file.
const DEMO: [(&str, &str); 2] = [
    ("fig3a", include_str!("../examples/fig3a.toml")),
    ("fig3b", include_str!("../examples/fig3b.toml")),
];

fn main() -> ExitCode {
    let args = Args::parse();
    let command: Vec<String> = std::env::args().collect();
    // The commands whose runs stop cleanly on Ctrl-C or SIGTERM, into resumable folders.
    // (The validation's cases, compared with the paper, are not resumable: Ctrl-C ends it.)
    let runs_models = matches!(
        args.command,
        None | Some(Command::Demo { .. } | Command::Run { .. } | Command::Resume { .. })
            | Some(Command::Sweep(_) | Command::Serve { .. })
    );
    // Ctrl-C and SIGTERM set this token, which every run of the command is given.
    let cancel = Cancel::new();
    if runs_models {
        if let Err(error) = interrupt::install(&cancel) {
            eprintln!("strata: warning: Ctrl-C will not stop runs cleanly: {error}");
        }
    }
    let result = dispatch(args, &command, &cancel);
    if cancel.is_cancelled() {
        match result {
            // The signal came while the outputs were written: nothing was cut short.
            Ok(true) => {
                eprintln!(
                    "strata: the interrupt came after the run had reached its stop: its \
                     outputs are all written, the run is complete"
                );
                return ExitCode::SUCCESS;
            }
            Ok(false) => {}
            Err(error) => eprintln!("strata: error: {error:#}"),
        }
        return ExitCode::from(interrupt::EXIT_STATUS);
    }
    match result {
        Ok(_) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("strata: error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

/// The second stage of the command line: each command's raw arguments into its request.
/// Returns whether the command started runs and every one of them reached its stop and wrote
/// all its outputs.
fn dispatch(args: Args, command: &[String], cancel: &Cancel) -> Result<bool> {
    match args.command {
        None => first_steps(Path::new("runs/demo"), command, cancel),
        Some(Command::Demo { out, force }) => demo(&out, force, command, cancel),
        Some(Command::Run {
            configs,
            out,
            force,
            overrides,
        }) => {
            if let [config] = &configs[..] {
                let settings = run::Settings::new(config, out, force, &overrides)?;
                let label = output::label_for(config)?;
                let finished = run::run(&settings, &label, command, cancel)?;
                report(&label, &finished);
                return Ok(!finished.outcome.interrupted);
            }
            // Every file is read and checked before any runs.
            let parent = out.unwrap_or_else(|| "runs".into());
            let mut runs: Vec<(run::Settings, String)> = Vec::new();
            for config in &configs {
                let label = output::label_for(config)?;
                let folder = parent.join(&label);
                if let Some((other, _)) = runs.iter().find(|(s, _)| s.out == folder) {
                    bail!(
                        "{} and {} would both write into {}: run them in separate calls, or \
                         rename one",
                        other.config_file.display(),
                        config.display(),
                        folder.display()
                    );
                }
                let settings = run::Settings::new(config, Some(folder), force, &overrides)?;
                runs.push((settings, label));
            }
            run_all(&runs, command, cancel)
        }
        Some(Command::Resume { dir, overrides }) => {
            let finished = run::resume(&dir, &overrides, command, cancel)?;
            let label = dir
                .file_name()
                .map_or("run".into(), |s| s.to_string_lossy().into_owned());
            report(&label, &finished);
            Ok(!finished.outcome.interrupted)
        }
        Some(Command::Analyze {
            path,
            json,
            dx,
            dz,
            inflow,
        }) => {
            let cells = dx.zip(dz).map(|(dx, dz)| analyze::Cells { dx, dz, inflow });
            analyze::print(&analyze::report(&path, cells)?, json)?;
            Ok(false)
        }
        Some(Command::Theory(args)) => {
            theory::run(&theory::Request {
                config: args.config.filter(|_| !args.experiment),
                overrides: args.overrides,
                v_up: args.v_up,
                theta0: args.theta0,
                json: args.json,
            })?;
            Ok(false)
        }
        Some(Command::Serve { config, port, host }) => {
            let initial = match config {
                Some(file) => {
                    // Checked as `strata check` checks it, before the page is served.
                    let text = std::fs::read_to_string(&file)
                        .map_err(|e| anyhow::anyhow!("{}: cannot read it: {e}", file.display()))?;
                    RunConfig::parse(&file.display().to_string(), &text, &[])?;
                    Some((file.display().to_string(), text))
                }
                None => None,
            };
            if !host.is_loopback() {
                eprintln!(
                    "strata: warning: serving on {host}, not the loopback: other machines that \
                     reach this address can use the page"
                );
            }
            let settings = strata_app::serve::ServeSettings {
                host,
                port,
                initial,
                runs: std::path::PathBuf::from("runs"),
                grace: std::time::Duration::from_secs(5),
            };
            strata_app::serve::serve(settings, cancel, |address| {
                println!("strata serve: {address} (Ctrl-C stops it)");
            })?;
            Ok(false)
        }
        Some(Command::Validate { out, only }) => {
            let (passed, checks) = validate::validate(&out, &only, command)?;
            println!(
                "validation: {passed} of {checks} checks pass -> {}",
                out.join("validation.md").display()
            );
            Ok(false)
        }
        Some(Command::Sweep(args)) => {
            match (args.command, args.file) {
                (Some(SweepCommand::Merge { dirs, out }), _) => sweep::merge(&dirs, out),
                (None, Some(file)) => sweep::main(
                    sweep::Request {
                        file,
                        out: args.out,
                        force: args.force,
                        threads: args.threads,
                        shard: args.shard,
                        overrides: args.overrides,
                    },
                    command,
                    cancel,
                ),
                // clap requires the file when there is no subcommand.
                (None, None) => anyhow::bail!("give a sweep file, or `merge` and sweep folders"),
            }?;
            Ok(false)
        }
        Some(Command::Check { config, overrides }) => {
            let checked = RunConfig::load(&config, &overrides)?;
            for warning in checked.warnings() {
                eprintln!("strata: warning: {}: {warning}", config.display());
            }
            println!("{}: valid; resolved configuration:", config.display());
            print!("{}", checked.to_toml_string());
            Ok(false)
        }
    }
}

/// `strata` alone: the demo into `out` (returning whether both runs reached their stops), or,
/// where it has run already, where it is and the commands.
fn first_steps(out: &Path, command: &[String], cancel: &Cancel) -> Result<bool> {
    let folders: Vec<_> = DEMO.iter().map(|(name, _)| out.join(name)).collect();
    if !folders.iter().all(|f| f.join(output::SUMMARY).is_file()) {
        return demo(out, false, command, cancel);
    }
    let shown: Vec<String> = folders
        .iter()
        .map(|f| format!("{}/", f.display()))
        .collect();
    println!(
        "The demo has run: its results are in {} (`strata demo --force` runs it again).\n",
        shown.join(" and ")
    );
    <Args as clap::CommandFactory>::command().print_help()?;
    Ok(false)
}

/// Runs the demo's configurations side by side, one output folder each under `out`;
/// returns whether both reached their stops.
fn demo(out: &Path, force: bool, command: &[String], cancel: &Cancel) -> Result<bool> {
    let runs = DEMO
        .iter()
        .map(|(name, text)| {
            // Built in: the file of that name need not be there, nor be the same.
            let file = format!("examples/{name}.toml (built into strata)");
            let config = RunConfig::parse(&file, text, &[])?;
            let settings = run::Settings {
                config,
                config_file: file.into(),
                out: out.join(name),
                force,
            };
            Ok((settings, name.to_string()))
        })
        .collect::<Result<Vec<_>>>()?;
    run_all(&runs, command, cancel)
}

/// Runs several configurations side by side and reports each; an error of one does not
/// stop the others, and is said after them. Returns whether every run reached its stop.
fn run_all(runs: &[(run::Settings, String)], command: &[String], cancel: &Cancel) -> Result<bool> {
    let results = run::run_several(runs, command, cancel)?;
    let (mut failed, mut complete) = (0, true);
    for ((_, label), result) in runs.iter().zip(results) {
        match result {
            Ok(finished) => {
                report(label, &finished);
                complete &= !finished.outcome.interrupted;
            }
            Err(error) => {
                eprintln!("strata: error: {label}: {error:#}");
                failed += 1;
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} runs failed", runs.len());
    }
    Ok(complete)
}

fn report(label: &str, finished: &run::Finished) {
    let outcome = &finished.outcome;
    if outcome.interrupted {
        println!(
            "{label}: interrupted: {} -> {}/ (resume with `strata resume {}`)",
            outcome.headline,
            finished.folder.display(),
            finished.folder.display()
        );
        return;
    }
    println!(
        "{label}: {} -> {}/ ({})",
        outcome.headline,
        finished.folder.display(),
        outcome.summary.files.join(", ")
    );
}
