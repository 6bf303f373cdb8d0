//! Run files: every example is valid, every file of tests/inputs/bad is refused with the
//! message its first line states, and `--set` overrides go through the same validation.

use std::path::{Path, PathBuf};

use super::common::{expected_error, files_in, scratch, strata, text};
use strata_core::flow::Regime;
use strata_files::config::{ConfigError, ModelConfig, RunConfig};

/// The bad run files of `tests/inputs/bad/`.
pub fn bad_inputs() -> Vec<PathBuf> {
    files_in("tests/inputs/bad")
}

#[test]
fn every_bad_input_gives_its_stated_error() {
    let files = bad_inputs();
    assert!(files.len() >= 20);
    for path in files {
        let expected = expected_error(&path);
        let error = RunConfig::load(&path, &[])
            .err()
            .unwrap_or_else(|| panic!("{} was accepted", path.display()))
            .to_string();
        assert!(
            error.contains(&expected),
            "{}:\n  expected: {expected}\n  got:      {error}",
            path.display()
        );
        assert!(
            error.starts_with(&path.display().to_string()),
            "the message must name the file: {error}"
        );
    }
}

#[test]
fn every_example_is_valid() {
    let files = files_in("examples");
    assert!(files.len() >= 5);
    for path in files {
        let config =
            RunConfig::load(&path, &[]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            config.warnings().is_empty(),
            "{}: {:?}",
            path.display(),
            config.warnings()
        );
    }
}

fn fig3a() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fig3a.toml")
}

#[test]
fn overrides_change_keys_and_are_validated() {
    let overrides = [
        "lattice.N1=5".to_string(),
        "lattice.regime=thin".to_string(),
    ];
    let config = RunConfig::load(&fig3a(), &overrides).unwrap();
    let ModelConfig::Lattice { params, .. } = config.model() else {
        panic!("fig3a is a lattice run")
    };
    assert_eq!(params.pour[0], 5);
    assert_eq!(params.regime, Regime::Thin);

    let error = RunConfig::load(&fig3a(), &["lattice.N1=-3".into()]).unwrap_err();
    let text = error.to_string();
    assert!(text.contains("(--set lattice.N1)"), "{text}");
    assert!(
        text.contains("must be an integer from 0 to 1000000, got -3"),
        "{text}"
    );

    // A key of a table given whole on the command line names that --set.
    let window = "output.window={columns=[0,5]}".to_string();
    let error = RunConfig::load(&fig3a(), &[window])
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("(--set output.window): key `output.window.columns`"),
        "{error}"
    );

    let error = RunConfig::load(&fig3a(), &["lattice.N9=1".into()]).unwrap_err();
    assert!(
        error.to_string().contains("names a species above 2"),
        "{error}"
    );
    let error = RunConfig::load(&fig3a(), &["lattice.N10=1".into()]).unwrap_err();
    assert!(error.to_string().contains("unknown key"), "{error}");

    let error = RunConfig::load(&fig3a(), &["lattice.N1".into()]).unwrap_err();
    assert!(matches!(error, ConfigError::Override { .. }), "{error}");
    assert!(error.to_string().contains("expected KEY=VALUE"), "{error}");

    let error = RunConfig::load(&fig3a(), &["lattice.N1.x=1".into()]).unwrap_err();
    assert!(error.to_string().contains("is not a table"), "{error}");
}

#[test]
fn resolved_configuration_reads_back_the_same() {
    let config = RunConfig::load(&fig3a(), &["stop.steps=50".into()]).unwrap();
    let text = config.to_toml_string();
    let again = RunConfig::parse("resolved.toml", &text, &[]).unwrap();
    assert_eq!(config, again);
    // Defaults are written out: the resolved file states every key.
    for key in [
        "substrate = 1",
        "boundary = \"wall\"",
        "epsilon = 1",
        "steps = 50",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
}

/// `frames_every = "auto"` is kept as the word (a run works out its interval), in the
/// resolved file and in `summary.json`'s configuration; integers stay integers.
#[test]
fn frames_every_auto_reads_back_the_same() {
    use strata_files::config::{Auto, Every, FrameSchedule};
    for (value, expect) in [
        ("auto", FrameSchedule::Auto(Auto::Auto)),
        ("20", FrameSchedule::Every(Every::Steps(20))),
    ] {
        let set = [format!("output.frames_every={value}")];
        let config = RunConfig::load(&fig3a(), &set).unwrap();
        assert_eq!(config.output().frames_every, Some(expect));
        let text = config.to_toml_string();
        assert_eq!(
            RunConfig::parse("resolved.toml", &text, &[]).unwrap(),
            config
        );
        let json: strata_files::config::Resolved =
            serde_json::from_value(config.to_json()).unwrap();
        assert_eq!(json, config.resolved());
    }
    let continuum = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fig6a.toml");
    let config = RunConfig::load(&continuum, &["output.frames_every=\"auto\"".into()]).unwrap();
    assert_eq!(
        config.output().frames_every,
        Some(FrameSchedule::Auto(Auto::Auto))
    );
}

#[test]
fn warnings_for_the_papers_inequalities() {
    let overrides = [
        "lattice.s21=6".to_string(),
        "lattice.regime=thin".to_string(),
        "lattice.epsilon=2".to_string(),
    ];
    let config = RunConfig::load(&fig3a(), &overrides).unwrap();
    assert!(
        config.warnings().iter().any(|w| w.contains("s21 < s11")),
        "{:?}",
        config.warnings()
    );
    assert!(config
        .warnings()
        .iter()
        .any(|w| w.contains("epsilon is ignored")));
}

/// A thin-flow run's own resolved file, which writes `epsilon` at its default, reruns
/// without the warning that `epsilon` is ignored; another value given is warned of.
#[test]
fn a_resolved_thin_flow_file_is_not_warned_of_its_epsilon() {
    for (name, other) in [
        ("lattice-thin-segregated", "lattice.epsilon=3"),
        ("continuum-thin-stratified", "continuum.epsilon=0.5"),
    ] {
        let config = super::common::example(name);
        let text = config.to_toml_string();
        let again = RunConfig::parse("config.toml", &text, &[]).unwrap();
        assert_eq!(again.warnings(), &[] as &[String], "{name}");
        let given = RunConfig::parse("config.toml", &text, &[other.to_string()]).unwrap();
        assert!(
            given
                .warnings()
                .iter()
                .any(|w| w.contains("epsilon is ignored")),
            "{name}: {:?}",
            given.warnings()
        );
    }
}

/// A `--set` of the other model's key names the --set, not the file.
#[test]
fn a_set_of_the_other_models_key_names_the_set() {
    let error = RunConfig::load(&fig3a(), &["continuum.theta11=0.5".into()])
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("--set continuum.theta11=0.5: ")
            && error.contains("describes a lattice run, which has no [continuum] keys"),
        "{error}"
    );
}

/// The memory refusal says what to lower: what makes the run large.
#[test]
fn a_run_too_large_is_told_what_to_lower() {
    for (set, lower) in [
        (
            &["lattice.columns=10000000", "stop.max_height=30"][..],
            "lower lattice.columns (10000000 columns",
        ),
        (&[][..], "lower stop.max_height"),
        (
            &["stop.max_height=200000000", "stop.steps=200"][..],
            "lower stop.steps",
        ),
    ] {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let refusal = RunConfig::load(&fig3a(), &set)
            .unwrap()
            .memory_need()
            .refusal(1 << 10)
            .unwrap();
        assert!(refusal.contains(lower), "{set:?}: {refusal}");
    }
}

#[test]
fn the_memory_a_run_needs_is_checked_apart_from_validation() {
    // Valid on every machine; refused only where the memory is not there.
    let config = RunConfig::load(&fig3a(), &[]).unwrap();
    let need = config.memory_need();
    let refusal = need.refusal(1 << 16).expect("64 kB is too little");
    assert!(refusal.contains("would need about"), "{refusal}");
    assert!(refusal.contains("200 columns"), "{refusal}");
    assert_eq!(need.refusal(need.bytes), None);
    assert!(need.refusal(need.bytes - 1).is_some());
}

#[test]
fn a_run_larger_than_any_memory_is_refused_before_it_writes_anything() {
    let dir = scratch("too-big");
    for path in files_in("tests/inputs/too-big") {
        let out = dir.join(path.file_stem().unwrap());
        let output = strata(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = text(&output.stderr);
        assert!(!output.status.success(), "{}", path.display());
        assert!(stderr.contains(&expected_error(&path)), "{stderr}");
        assert!(stderr.contains(&path.display().to_string()), "{stderr}");
        // `strata check` accepts it: the file is valid, the machine too small.
        assert!(strata(&["check", path.to_str().unwrap()]).status.success());
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_whose_columns_could_overflow_is_refused_even_with_memory_to_spare() {
    let overrides = [
        "lattice.N1=1000000".to_string(),
        "lattice.N2=1000000".to_string(),
        "lattice.columns=10000".to_string(),
    ];
    let error = RunConfig::load(&fig3a(), &overrides)
        .unwrap_err()
        .to_string();
    assert!(error.contains("a column's height can count"), "{error}");
}

#[test]
fn the_reference_of_keys_is_written_from_the_table_the_validation_reads() {
    use strata_files::keys::{self, SECTIONS};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/configuration.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let fresh = keys::update_reference(&text);
    if std::env::var_os("STRATA_UPDATE_DOCS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    assert!(
        text == fresh,
        "docs/configuration.md's key tables are out of date: run \
         `STRATA_UPDATE_DOCS=1 cargo test --release -- reference`"
    );
    for section in SECTIONS {
        for key in section.keys {
            let row = format!("| `{}`", key.name());
            assert!(
                text.contains(&row),
                "{} not in docs/configuration.md",
                key.name()
            );
        }
    }
    // The resolved files state exactly the keys of the table (but for the optional ones
    // left out), so the table is all a run file can hold.
    for name in ["fig3a", "fig6a", "ternary"] {
        let resolved: toml::Table = super::common::example(name)
            .to_toml_string()
            .parse()
            .unwrap();
        for (table, values) in &resolved {
            // `N1 .. NK` and `s11 .. sKK` stand for the keys of every species.
            let patterns = keys::lattice::POUR
                .iter()
                .chain(keys::lattice::SLOPES.iter().flatten())
                .copied();
            let known: Vec<&str> = SECTIONS
                .iter()
                .filter(|s| s.table == table)
                .flat_map(|s| s.keys.iter().map(|k| k.name()))
                .chain(patterns)
                .collect();
            for key in values.as_table().unwrap().keys() {
                assert!(
                    known.contains(&key.as_str()),
                    "{table}.{key} is not in the table"
                );
            }
        }
    }
}
