//! The worked examples of docs/architecture.md, built: a new output of a finished run is
//! one entry of `run::exports`, and a new number of a model is its entry in `keys.rs` (with
//! where its value goes) plus its field.

use std::path::Path;

use strata_app::interrupt::Cancel;
use strata_app::progress::Progress;
use strata_app::run::exports::{self, Export};
use strata_app::run::{self, Ended, Watch};
use strata_core::lattice::Lattice;
use strata_files::config::RunConfig;
use strata_files::keys::{self, Goes, Key};

use super::common::{keep_section, scratch, strata};

// example: a new output
/// `heights.csv`: the height of every column of the pile at the end.
const HEIGHTS: Export<Lattice> = Export {
    name: "heights.csv",
    write: |lattice, _, out| {
        let pile = lattice.pile();
        writeln!(out, "column,height")?;
        for (i, h) in pile.heights()[..pile.columns()].iter().enumerate() {
            writeln!(out, "{},{h}", i + 1)?;
        }
        Ok(())
    },
};
// end of example

/// The lines of this file from the line `start` to the line `end`, as a Rust block.
fn quoted(start: &str, end: &str) -> String {
    let source = include_str!("architecture.rs");
    let from = source.find(start).unwrap() + start.len() + 1;
    let to = from + source[from..].find(end).unwrap();
    format!("```rust\n{}```\n", &source[from..to])
}

fn config(example: &str, overrides: &[String]) -> RunConfig {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{example}.toml"));
    RunConfig::load(&file, overrides).unwrap()
}

#[test]
fn a_new_output_is_one_entry_of_the_exports() {
    keep_section(
        "docs/architecture.md",
        "a new output",
        &quoted("// example: a new output", "// end of example"),
        "cargo test --release --test it -- architecture",
    );
    let config = config(
        "fig3a",
        &["lattice.columns=60".into(), "stop.max_height=120".into()],
    );
    let cancel = Cancel::new();
    let watch = Watch {
        progress: Progress::hidden(),
        memory: 1 << 30,
        cancel: &cancel,
        command: &[],
        live: None,
    };
    let outcome = run::run_in_memory(&config, "fig3a.toml", watch).unwrap();
    let Ended::Lattice { lattice, fronts } = &outcome.ended else {
        panic!("a lattice run ends as a lattice");
    };
    let mut bytes = Vec::new();
    (HEIGHTS.write)(lattice, fronts, &mut bytes).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let heights: Vec<u32> = text
        .lines()
        .skip(1)
        .map(|line| line.split_once(',').unwrap().1.parse().unwrap())
        .collect();
    assert_eq!(heights, lattice.pile().heights()[..60]);
    // The entries of the two models are the tables their run folders list after the
    // picture.
    for (model, names) in [
        (
            "fig3a",
            exports::LATTICE.iter().map(|e| e.name).collect::<Vec<_>>(),
        ),
        ("fig6a", exports::CONTINUUM.iter().map(|e| e.name).collect()),
    ] {
        let dir = scratch(&format!("exports-{model}"));
        let status = strata(&[
            "run",
            &format!("examples/{model}.toml"),
            "--out",
            dir.to_str().unwrap(),
            "--force",
            "--set",
            "output.pictures=false",
            "--set",
            if model == "fig3a" {
                "stop.max_height=60"
            } else {
                "stop.time=5"
            },
        ]);
        assert!(status.status.success(), "{status:?}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let files: Vec<&str> = summary["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap())
            .collect();
        for name in names {
            assert!(files.contains(&name), "{model}: {name} not in {files:?}");
            assert!(dir.join(name).is_file());
        }
    }
}

/// A value of `key` in its range and unlike its default, so that finding it in the
/// resolved configuration shows that it went where its entry says.
fn unusual(key: Key) -> Option<String> {
    match key {
        Key::Int(k) if !matches!(k.goes, Goes::Validator) => Some((k.min + 37).to_string()),
        Key::Num(k) if !matches!(k.goes, Goes::Validator) => {
            Some(format!("{}", k.min + 0.37 * (k.max.min(1.0) - k.min)))
        }
        _ => None,
    }
}

#[test]
fn every_number_of_a_model_reaches_the_field_its_entry_names() {
    keep_section(
        "docs/architecture.md",
        "a new parameter",
        &format!(
            "```rust\n{}\n```\n",
            quoted_entry(include_str!("../../crates/strata-files/src/keys.rs"), "V")
        ),
        "cargo test --release --test it -- architecture",
    );
    let mut reached = 0;
    for (example, section) in [
        ("fig3a", keys::lattice::SECTION),
        ("fig6a", keys::continuum::SECTION),
    ] {
        for &key in section.keys {
            let Some(value) = unusual(key) else {
                continue;
            };
            let set = format!("{}.{}={value}", section.table, key.name());
            let json = config(example, std::slice::from_ref(&set)).to_json();
            let got = &json[section.table][key.name()];
            assert_eq!(
                got.as_f64(),
                value.parse::<f64>().ok(),
                "{set} came back as {got}"
            );
            reached += 1;
        }
    }
    // Every lattice count but the species and the matrices, every continuum number but
    // deposit_dz (whose default is worked out from others).
    assert_eq!(reached, 5 + 16);
}

/// The text of `pub const NAME` in the continuum table of `keys.rs`.
fn quoted_entry(source: &str, name: &str) -> String {
    let module = &source[source.find("pub mod continuum {").unwrap()..];
    let start = module.find(&format!("    pub const {name}: ")).unwrap();
    let end = start + module[start..].find(");\n").unwrap() + 2;
    module[start..end].to_string()
}
