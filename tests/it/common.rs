//! What the test modules share: running the binary, scratch folders, and the folders of
//! input files that state the error they must give.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `strata` binary from the repository root.
pub fn strata(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("strata runs")
}

/// Runs the `strata` binary from `dir`, as a user would from a folder of their own.
pub fn strata_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("strata runs")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("strata-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `.toml` files of a folder of the repository, sorted.
pub fn files_in(folder: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// The message a bad input file says it must produce (its first line, `# error: ...`).
pub fn expected_error(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let first = text.lines().next().unwrap_or_default();
    first
        .strip_prefix("# error: ")
        .unwrap_or_else(|| panic!("{}: first line must be `# error: ...`", path.display()))
        .to_string()
}

/// The validated run of `examples/NAME.toml`.
pub fn example(name: &str) -> strata_files::config::RunConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{name}.toml"));
    strata_files::config::RunConfig::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The lattice of `examples/NAME.toml`, and its stop.
pub fn lattice_example(
    name: &str,
) -> (
    strata_core::lattice::LatticeParams,
    strata_core::lattice::LatticeStop,
) {
    match example(name).into_model() {
        strata_files::config::ModelConfig::Lattice { params, stop } => (params, stop),
        _ => panic!("examples/{name}.toml is not a lattice run"),
    }
}

/// The continuum model of `examples/NAME.toml`, and its stop.
pub fn continuum_example(
    name: &str,
) -> (
    strata_core::continuum::ContinuumParams,
    strata_core::continuum::ContinuumStop,
) {
    match example(name).into_model() {
        strata_files::config::ModelConfig::Continuum { params, stop } => (params, stop),
        _ => panic!("examples/{name}.toml is not a continuum run"),
    }
}

/// The paper's Fig. 3a (also the reference vector) and Fig. 3b, from `examples/`.
pub fn fig3a() -> strata_core::lattice::LatticeParams {
    lattice_example("fig3a").0
}

pub fn fig3b() -> strata_core::lattice::LatticeParams {
    lattice_example("fig3b").0
}

/// The paper's Fig. 6a and Fig. 6b on 400 cells of a silo of length 50, from `examples/`.
pub fn fig6a() -> strata_core::continuum::ContinuumParams {
    continuum_example("fig6a").0
}

pub fn fig6b() -> strata_core::continuum::ContinuumParams {
    continuum_example("fig6b").0
}

/// Whether the document `doc` (a path from the repository root) says `text`, line breaks
/// and runs of spaces read as one space: the check that keeps a number a doc quotes equal
/// to what the command it names gives.
pub fn doc_says(doc: &str, text: &str) -> bool {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(doc)).unwrap();
    let words = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    words(&doc).contains(&words(text))
}

/// Keeps the section of `doc` (a path from the repository root) between the markers
/// `<!-- NAME: written by a test -->` and `<!-- end of NAME -->` equal to `fresh`, what the
/// test computed: with `STRATA_UPDATE_DOCS=1` it rewrites the section, else it fails,
/// saying `command` regenerates it and showing the fresh text.
pub fn keep_section(doc: &str, name: &str, fresh: &str, command: &str) {
    let open = format!("<!-- {name}: written by a test -->\n");
    let close = format!("<!-- end of {name} -->");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(doc);
    let text = std::fs::read_to_string(&file).unwrap();
    let start = text
        .find(&open)
        .unwrap_or_else(|| panic!("{doc}: no marker {open}"))
        + open.len();
    let end = text
        .find(&close)
        .unwrap_or_else(|| panic!("{doc}: no marker {close}"));
    if std::env::var_os("STRATA_UPDATE_DOCS").is_some() {
        std::fs::write(&file, format!("{}{fresh}{}", &text[..start], &text[end..])).unwrap();
    } else {
        assert!(
            text[start..end] == *fresh,
            "{doc}: {name} is out of date: run `STRATA_UPDATE_DOCS=1 {command}`; it is now:\n{fresh}"
        );
    }
}
