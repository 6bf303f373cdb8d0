//! The command line as a researcher lives with it: several run files in one call, the
//! messages of everyday mistakes (each said once, plainly), the commands that take a run
//! folder, and where commands write when run from a folder of one's own.

use std::path::Path;

use super::common::{scratch, strata, strata_in, text};
use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn example(name: &str) -> String {
    root()
        .join(format!("examples/{name}.toml"))
        .to_string_lossy()
        .into_owned()
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Fails unless the call failed with one `strata: error:` paragraph holding `expected`.
fn refused(result: &std::process::Output, expected: &str) -> String {
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("strata: error: "), "{stderr}");
    assert!(
        stderr.contains(expected),
        "expected {expected:?} in {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

#[test]
fn several_run_files_run_side_by_side_each_into_its_folder() {
    let dir = scratch("several");
    let out = dir.join("out");
    let out_arg = out.to_string_lossy();
    let (a, b) = (example("fig3a"), example("lattice-thin-segregated"));
    let result = strata(&[
        "run",
        &a,
        &b,
        "--out",
        &out_arg,
        "--set",
        "stop.max_height=300",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    for name in ["fig3a", "lattice-thin-segregated"] {
        let summary = json(&out.join(name).join("summary.json"));
        assert_eq!(summary["config"]["stop"]["max_height"], 300, "{name}");
        assert!(stdout.contains(&format!("{name}: ")), "{stdout}");
    }
    // The same runs one at a time give the same piles.
    let alone = dir.join("alone");
    let result = strata(&[
        "run",
        &a,
        "--out",
        &alone.to_string_lossy(),
        "--set",
        "stop.max_height=300",
    ]);
    assert!(result.status.success());
    assert_eq!(
        std::fs::read(alone.join("pile.npy")).unwrap(),
        std::fs::read(out.join("fig3a/pile.npy")).unwrap()
    );
    // Again without --force, with a third file: refused before anything runs; two files
    // of one name: refused.
    let c = example("fig3b");
    refused(
        &strata(&["run", &c, &a, &b, "--out", &out_arg]),
        "already holds results",
    );
    assert!(!out.join("fig3b").exists());
    refused(
        &strata(&["run", &a, &a, "--out", &dir.join("twice").to_string_lossy()]),
        "would both write into",
    );
    assert!(!dir.join("twice").exists());
    // A bad file among them: refused before any runs.
    let bad = root().join("tests/inputs/bad/misspelt-slope.toml");
    let none = dir.join("none");
    refused(
        &strata(&[
            "run",
            &a,
            &bad.to_string_lossy(),
            "--out",
            &none.to_string_lossy(),
        ]),
        "unknown key (did you mean `s22`?)",
    );
    assert!(!none.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn everyday_mistakes_are_said_once_and_plainly() {
    let dir = scratch("mistakes");
    // A folder for a run file; a missing file: the OS's words once.
    let stderr = refused(
        &strata_in(&dir, &["run", "."]),
        "is a folder, not a run file",
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let stderr = refused(
        &strata_in(&dir, &["run", "no.toml"]),
        "no.toml: cannot read it",
    );
    assert_eq!(stderr.matches("os error 2").count(), 1, "{stderr}");
    // A syntax error keeps its diagram: the caret under the fault, on its own line.
    std::fs::write(dir.join("syntax.toml"), "[lattice]\ncolumns = = 3\n").unwrap();
    let stderr = refused(
        &strata_in(&dir, &["run", "syntax.toml"]),
        "not valid TOML at line 2",
    );
    let lines: Vec<&str> = stderr.lines().collect();
    let code = lines
        .iter()
        .position(|l| l.ends_with("2 | columns = = 3"))
        .unwrap();
    let caret = lines[code + 1].find('^').unwrap();
    assert_eq!(&lines[code][caret..caret + 1], "=", "{stderr}");
    // An empty file: it names no model.
    std::fs::write(dir.join("empty.toml"), "").unwrap();
    refused(
        &strata_in(&dir, &["check", "empty.toml"]),
        "is empty: a run file holds",
    );

    // A folder of other files: not "already holds results", and --force writes into it.
    let other = dir.join("notes");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let args = [
        "run",
        &example("fig3a"),
        "--out",
        "notes",
        "--set",
        "stop.max_height=100",
    ];
    refused(
        &strata_in(&dir, &args),
        "is not empty and holds no strata run",
    );
    let forced = strata_in(&dir, &[&args[..], &["--force"]].concat());
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    assert!(other.join("summary.json").is_file() && other.join("notes.txt").is_file());
    // `--out .`: the folder it stands for.
    let here = dir.join("here");
    std::fs::create_dir(&here).unwrap();
    let dot = [
        "run",
        &example("fig3a"),
        "--out",
        ".",
        "--set",
        "stop.max_height=100",
    ];
    let result = strata_in(&here, &dot);
    assert!(result.status.success(), "{}", text(&result.stderr));
    assert!(here.join("pile.npy").is_file());
    refused(&strata_in(&here, &dot), "already holds results");
    assert!(strata_in(&here, &[&dot[..], &["--force"]].concat())
        .status
        .success());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The NumPy header of a 2 x 3 array of `descr`, in Fortran order or not.
fn npy(descr: &str, fortran: bool, data: &[u8]) -> Vec<u8> {
    let order = if fortran { "True" } else { "False" };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': {order}, 'shape': (2, 3), }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend_from_slice(data);
    out
}

#[test]
fn analyze_names_dtypes_reads_fortran_order_and_says_its_resolution() {
    let dir = scratch("arrays");
    let write = |name: &str, bytes: Vec<u8>| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path.to_string_lossy().into_owned()
    };
    let int64 = write("int64.npy", npy("<i8", false, &[0; 48]));
    let stderr = refused(&strata(&["analyze", &int64]), "an array of int64 ('<i8')");
    assert!(!stderr.contains("fortran_order"), "{stderr}");
    // The same pile (substrate, then a small and a large grain) in both orders.
    let c = write("c.npy", npy("|u1", false, &[3, 3, 3, 1, 2, 0]));
    let f = write("f.npy", npy("|u1", true, &[3, 1, 3, 2, 3, 0]));
    let read = |path: &str| {
        let result = strata(&["analyze", path]);
        assert!(result.status.success(), "{}", text(&result.stderr));
        let mut report: Value = serde_json::from_slice(&result.stdout).unwrap();
        report.as_object_mut().unwrap().remove("source");
        report
    };
    let report = read(&c);
    assert_eq!(report, read(&f));
    assert_eq!(report["resolution"]["source"], "lattice cells");
    // A deposit with nothing beside it: the cell it assumed.
    let nan = f32::NAN.to_le_bytes();
    let half = 0.5f32.to_le_bytes();
    let deposit: Vec<u8> = [half, half, half, nan, nan, nan].concat();
    let report = read(&write("deposit.npy", npy("<f4", false, &deposit)));
    assert_eq!(report["resolution"]["dx"], 1.0);
    assert!(report["resolution"]["source"]
        .as_str()
        .unwrap()
        .starts_with("assumed"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_folder_answers_for_its_run() {
    let dir = scratch("folder");
    let run = dir.join("fig6a");
    let args = [
        "run",
        &example("fig6a"),
        "--out",
        &run.to_string_lossy(),
        "--set",
        "continuum.cells=100",
        "--set",
        "stop.time=300",
        "--set",
        "output.pictures=false",
    ];
    assert!(strata(&args).status.success());
    let summary = json(&run.join("summary.json"));
    // Provenance: the commit, whether the source had changes, the UTC date.
    assert_eq!(
        summary["commit"].as_str().unwrap().len(),
        40,
        "{}",
        summary["commit"]
    );
    assert!(summary["source_modified"].is_boolean());
    let date = summary["date"].as_str().unwrap();
    assert!(
        date.len() == 20 && date.ends_with('Z') && date.starts_with("20"),
        "{date}"
    );

    // `analyze` of the folder: the run's own numbers.
    let result = strata(&["analyze", &run.to_string_lossy()]);
    let report: Value = serde_json::from_slice(&result.stdout).unwrap();
    for key in ["verdict", "wavelength", "layer_pairs"] {
        assert_eq!(report[key], summary[key], "{key}");
    }
    assert_eq!(report["analysis"], summary["analysis"]);
    assert!(report["source"]
        .as_str()
        .unwrap()
        .ends_with("(the run's own analysis)"));
    assert_eq!(report["resolution"]["dx"], 0.5);

    // `theory` of the folder: its configuration and the kink speed it measured.
    let v_up = summary["kink_speed"].as_f64().unwrap();
    let result = strata(&["theory", &run.to_string_lossy(), "--json"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let theory: Value = serde_json::from_slice(&result.stdout).unwrap();
    let result = strata(&[
        "theory",
        &example("fig6a"),
        "--set",
        "continuum.cells=100",
        "--v-up",
        &v_up.to_string(),
        "--json",
    ]);
    let by_hand: Value = serde_json::from_slice(&result.stdout).unwrap();
    assert_eq!(theory["wavelength"]["v_up"].as_f64(), Some(v_up));
    assert_eq!(theory["wavelength"], by_hand["wavelength"]);

    // Its config.toml rerun is labelled by the folder, not "config".
    let rerun = dir.join("rerun");
    let result = strata(&[
        "run",
        &run.join("config.toml").to_string_lossy(),
        "--out",
        &rerun.to_string_lossy(),
    ]);
    assert!(
        text(&result.stdout).starts_with("fig6a: "),
        "{}",
        text(&result.stdout)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn commands_run_elsewhere_write_where_they_say() {
    let dir = scratch("elsewhere");
    let result = strata_in(&dir, &["validate", "--only", "steady-state"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    assert!(dir.join("runs/validation/validation.md").is_file());
    assert!(!dir.join("docs").exists());
    // Every command says what it does in `strata --help`.
    let help = text(&strata(&["--help"]).stdout);
    let commands = help
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap();
    // A command's line is indented by two; its description's continuations, more.
    let named = |l: &&str| l.starts_with("  ") && !l.starts_with("   ");
    for line in commands.lines().filter(named) {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert!(words.len() >= 3, "a command without a description: {line}");
    }
    assert!(commands.contains("check"), "{commands}");
    // `run --help` names both models and says how to leave the animation out.
    let help = text(&strata(&["run", "--help"]).stdout);
    for words in [
        "[continuum]",
        "frames_every",
        "pictures = false",
        "Several files",
    ] {
        assert!(help.contains(words), "{words}: {help}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The licences Cargo.toml names are there, and CITATION.cff cites this version of strata
/// with the paper among its references.
#[test]
fn licences_and_citation_are_there() {
    for file in ["LICENSE-MIT", "LICENSE-APACHE"] {
        assert!(root().join(file).is_file(), "{file}");
    }
    let citation = std::fs::read_to_string(root().join("CITATION.cff")).unwrap();
    let version = format!("version: {}\n", env!("CARGO_PKG_VERSION"));
    assert!(citation.contains(&version), "CITATION.cff: {version}");
    assert!(citation.contains("doi: \"10.1103/PhysRevE.59.4408\""));
}

/// The commands of the README's "Using it", as written, from a folder holding the examples:
/// each succeeds, and all they write lies under `runs/`.
#[test]
fn the_readme_commands_work_as_written() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = &readme[readme.find("## Using it").unwrap()..];
    let block = section.split("```").nth(1).unwrap();
    let commands: Vec<Vec<&str>> = block
        .lines()
        .map(|line| line.split('#').next().unwrap().trim())
        .filter(|line| !line.is_empty())
        .map(|line| line.split_whitespace().collect())
        .collect();
    assert!(commands.len() >= 10, "{block}");
    let dir = scratch("readme");
    std::os::unix::fs::symlink(root().join("examples"), dir.join("examples")).unwrap();
    for command in &commands {
        assert_eq!(command[0], "strata", "{command:?}");
        let result = strata_in(&dir, &command[1..]);
        assert!(
            result.status.success(),
            "{}: {}",
            command.join(" "),
            text(&result.stderr)
        );
    }
    let mut written: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written, ["examples", "runs"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The examples' names say their model where the paper's figure does not: the lattice's and
/// the continuum's thin-flow pairs are told apart by their first word.
#[test]
fn example_names_say_their_model() {
    for path in super::common::files_in("examples") {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let config = strata_files::config::RunConfig::load(&path, &[]).unwrap();
        let lattice = matches!(
            config.model(),
            strata_files::config::ModelConfig::Lattice { .. }
        );
        for (prefix, is_lattice) in [
            ("lattice-", true),
            ("continuum-", false),
            ("fig3", true),
            ("fig6", false),
        ] {
            if stem.starts_with(prefix) {
                assert_eq!(lattice, is_lattice, "{stem}");
            }
        }
        assert!(!stem.starts_with("thin-"), "{stem}: name its model");
    }
}

/// `strata` alone, from a folder of one's own: the demo, recording that its settings are
/// built in (no examples/ there); again, where its results are and the commands, the
/// results untouched.
#[test]
fn strata_alone_runs_the_demo_then_says_where_it_is() {
    let dir = scratch("alone");
    let first = strata_in(&dir, &[]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let summary = dir.join("runs/demo/fig3a/summary.json");
    assert_eq!(
        json(&summary)["config_file"],
        "examples/fig3a.toml (built into strata)"
    );
    let before = std::fs::read(&summary).unwrap();
    let again = strata_in(&dir, &[]);
    let stdout = text(&again.stdout);
    assert!(again.status.success(), "{}", text(&again.stderr));
    for words in [
        "runs/demo/fig3a/",
        "strata demo --force",
        "Commands:",
        "resume",
    ] {
        assert!(stdout.contains(words), "{words}: {stdout}");
    }
    assert_eq!(std::fs::read(&summary).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}
