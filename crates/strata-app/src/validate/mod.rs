//! `strata validate`: runs a fixed set of cases, each a statement of the paper, and writes
//! `validation.md` with its figures: every case beside the statement it tests, with its
//! parameters, its numbers and an explicit pass or fail. Nothing is tuned to pass: the
//! cases and their tolerances are fixed here, and a case that fails says so.

mod continuum;
mod front;
mod lattice;
mod species;
mod theory;
mod timestep;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use strata_files::config::RunConfig;

use crate::interrupt::Cancel;

use strata_files::summary::Summary;

/// One case of the report.
pub struct Case {
    pub title: String,
    /// What the paper states, which the case tests (quoted or paraphrased with its place).
    pub claim: String,
    /// The parameters of the runs.
    pub setup: String,
    pub figures: Vec<Figure>,
    pub checks: Vec<Check>,
    /// What the numbers say beyond the checks.
    pub notes: Vec<String>,
}

/// A figure of a case: a file in the figures folder and its caption.
pub struct Figure {
    pub file: String,
    pub caption: String,
}

/// One pass-or-fail comparison.
pub struct Check {
    pub what: String,
    pub measured: String,
    pub expected: String,
    pub pass: bool,
}

impl Check {
    pub fn new(what: &str, measured: String, expected: String, pass: bool) -> Check {
        Check {
            what: what.into(),
            measured,
            expected,
            pass,
        }
    }
}

/// Where a case writes: the figures folder (as the report links it) and a scratch folder
/// for its runs.
pub struct Workspace {
    figures: PathBuf,
    scratch: PathBuf,
    command: Vec<String>,
}

impl Workspace {
    /// The path of a figure file.
    pub fn figure(&self, name: &str) -> PathBuf {
        self.figures.join(name)
    }

    /// Runs one of the built-in configurations with `overrides` through `strata run`'s
    /// pipeline into the scratch folder `name`; returns the folder and its summary.
    pub fn run(
        &self,
        name: &str,
        file: &str,
        text: &str,
        overrides: &[String],
    ) -> Result<(PathBuf, Summary)> {
        let config = RunConfig::parse(file, text, overrides)?;
        let settings = crate::run::Settings {
            config,
            config_file: file.into(),
            out: self.scratch.join(name),
            force: false,
        };
        let finished = crate::run::run(&settings, name, &self.command, &Cancel::new())?;
        let summary = Summary::read(&finished.folder)?;
        Ok((finished.folder, summary))
    }

    /// Copies a file of a run folder into the figures as `name`.
    pub fn keep(&self, from: &Path, name: &str) -> Result<Figure> {
        std::fs::copy(from, self.figure(name))
            .with_context(|| format!("cannot copy {}", from.display()))?;
        Ok(Figure {
            file: name.into(),
            caption: String::new(),
        })
    }
}

/// A function that makes one or more cases.
type CaseFn = fn(&Workspace) -> Result<Vec<Case>>;

/// Folder of the figures, beside the report.
const FIGURES: &str = "validation";
/// The report's file name.
const REPORT: &str = "validation.md";

/// The functions that make the cases, in the order of the report, each with the name
/// `--only` selects it by.
const CASES: [(&str, CaseFn); 13] = [
    ("fig3", lattice::fig3_and_fig4),
    ("fig6", continuum::fig5_and_fig6),
    ("thin-transition", continuum::thin_flow_transition),
    ("thick-transition", continuum::thick_flow_transition),
    ("time-step", timestep::time_step),
    ("steady-state", theory::steady_state),
    ("stability", theory::stability),
    ("front", front::front),
    ("kink", theory::kink),
    ("wavelength", theory::wavelength_against_flux),
    ("lattice-wavelength", lattice::wavelength_against_flux),
    ("ternary", species::ternary),
    ("noise", species::noise),
];

/// The names of the cases `--only` accepts, in the order of the report.
pub fn case_names() -> Vec<&'static str> {
    CASES.iter().map(|(name, _)| *name).collect()
}

/// Runs the cases (those named in `only`, or all) and writes `out/validation.md` and
/// `out/validation/`, replacing earlier ones; returns the number of checks that passed and
/// the number of checks.
pub fn validate(out: &Path, only: &[String], command: &[String]) -> Result<(usize, usize)> {
    if let Some(unknown) = only.iter().find(|n| !case_names().contains(&n.as_str())) {
        bail!(
            "--only {unknown}: no such case; the cases are {}",
            case_names().join(", ")
        );
    }
    let start = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let staging = out.join(format!(".validation.partial-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging)?;
    }
    let work = Workspace {
        figures: staging.join(FIGURES),
        scratch: staging.join("runs"),
        command: command.to_vec(),
    };
    std::fs::create_dir_all(&work.figures)?;
    std::fs::create_dir_all(&work.scratch)?;
    // In the order of the report; each gives one or more cases.
    let cases: Vec<CaseFn> = CASES
        .iter()
        .filter(|(name, _)| only.is_empty() || only.iter().any(|n| n == name))
        .map(|(_, case)| *case)
        .collect();
    let done: Vec<Result<Vec<Case>>> = cases.par_iter().map(|case| case(&work)).collect();
    let cases: Vec<Case> = done
        .into_iter()
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    let text = report(&cases);
    std::fs::write(staging.join(REPORT), &text)?;
    std::fs::remove_dir_all(&work.scratch)?;

    // Replace the earlier report and figures by the new ones.
    let old = out.join(FIGURES);
    if old.exists() {
        if !old.is_dir() {
            bail!("{}: exists and is not a folder of figures", old.display());
        }
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("cannot replace {}", old.display()))?;
    }
    std::fs::rename(&work.figures, &old)?;
    std::fs::rename(staging.join(REPORT), out.join(REPORT))?;
    std::fs::remove_dir_all(&staging)?;
    let checks: Vec<&Check> = cases.iter().flat_map(|c| &c.checks).collect();
    let passed = checks.iter().filter(|c| c.pass).count();
    eprintln!(
        "strata: validation: {passed} of {} checks pass, {:.0} s",
        checks.len(),
        start.elapsed().as_secs_f64()
    );
    Ok((passed, checks.len()))
}

/// The report in Markdown.
fn report(cases: &[Case]) -> String {
    let mut md = String::new();
    let checks = cases.iter().flat_map(|c| &c.checks);
    let passed = checks.clone().filter(|c| c.pass).count();
    let _ = writeln!(
        md,
        "# Validation report\n\n\
         The models against the paper (Cizeau, Makse & Stanley, Phys. Rev. E 59, 4408 \
         (1999)), case by case. Written by `strata validate` (strata {}); regenerate it \
         with `cargo run --release -- validate --out docs`. Each case states what the paper says, the \
         parameters, the figures and the checks with their numbers. The tolerances are \
         fixed in `crates/strata-app/src/validate/`; a failed check is a disagreement between the model, as \
         docs/model.md specifies it, and the paper, and is reported as such.\n\n\
         **{passed} of {} checks pass.**\n",
        env!("CARGO_PKG_VERSION"),
        checks.clone().count(),
    );
    let _ = writeln!(md, "| case | checks passed |\n| --- | --- |");
    for case in cases {
        let ok = case.checks.iter().filter(|c| c.pass).count();
        let _ = writeln!(
            md,
            "| [{}](#{}) | {ok} of {} |",
            case.title,
            anchor(&case.title),
            case.checks.len()
        );
    }
    for case in cases {
        let _ = writeln!(md, "\n## {}\n", case.title);
        for line in case.claim.lines() {
            let _ = writeln!(md, "> {line}");
        }
        let _ = writeln!(md, "\n**Setup.** {}\n", case.setup);
        for figure in &case.figures {
            let _ = writeln!(
                md,
                "![{}]({FIGURES}/{})\n\n*{}*\n",
                figure.caption, figure.file, figure.caption
            );
        }
        let _ = writeln!(
            md,
            "| check | measured | expected | result |\n| --- | --- | --- | --- |"
        );
        for check in &case.checks {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                check.what,
                check.measured,
                check.expected,
                if check.pass { "pass" } else { "**FAIL**" }
            );
        }
        if !case.notes.is_empty() {
            md.push('\n');
        }
        for note in &case.notes {
            let _ = writeln!(md, "- {note}");
        }
    }
    md
}

/// GitHub's anchor of a heading.
fn anchor(title: &str) -> String {
    title
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            'a'..='z' | '0'..='9' | '-' | '_' => Some(c),
            ' ' => Some('-'),
            _ => None,
        })
        .collect()
}

/// A number for the report, with `digits` decimals, or "none".
pub fn num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "none".into()
    }
}

/// The least-squares line `y = a x + b` through `points` as `(a, b, R^2)`, NaN without two
/// distinct `x` (the project's one fit, [`strata_core::analysis::fit_line`]).
pub fn fit(points: &[(f64, f64)]) -> (f64, f64, f64) {
    strata_core::analysis::fit_line(points).map_or((f64::NAN, f64::NAN, f64::NAN), |l| {
        (l.slope, l.intercept, l.r2)
    })
}

/// The relative difference of `a` from `b`.
pub fn off(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
