//! Run files: every example is valid, every file of tests/inputs/bad is refused with the
//! message its first line states, and `--set` overrides go through the same validation.

use std::path::{Path, PathBuf};

use super::common::{expected_error, files_in};
use strata_core::config::{ConfigError, Model, RunConfig};
use strata_core::flow::Regime;

const BUDGET: u64 = 8 << 30;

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
        let error = RunConfig::load(&path, &[], BUDGET)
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
        let config = RunConfig::load(&path, &[], BUDGET)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            config.warnings.is_empty(),
            "{}: {:?}",
            path.display(),
            config.warnings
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
    let config = RunConfig::load(&fig3a(), &overrides, BUDGET).unwrap();
    let Model::Lattice { params, .. } = &config.model else {
        panic!("fig3a is a lattice run")
    };
    assert_eq!(params.n1, 5);
    assert_eq!(params.regime, Regime::Thin);

    let error = RunConfig::load(&fig3a(), &["lattice.N1=-3".into()], BUDGET).unwrap_err();
    let text = error.to_string();
    assert!(text.contains("(--set lattice.N1)"), "{text}");
    assert!(
        text.contains("must be an integer from 0 to 1000000, got -3"),
        "{text}"
    );

    let error = RunConfig::load(&fig3a(), &["lattice.N9=1".into()], BUDGET).unwrap_err();
    assert!(error.to_string().contains("unknown key"), "{error}");

    let error = RunConfig::load(&fig3a(), &["lattice.N1".into()], BUDGET).unwrap_err();
    assert!(matches!(error, ConfigError::Override { .. }), "{error}");
    assert!(error.to_string().contains("expected KEY=VALUE"), "{error}");

    let error = RunConfig::load(&fig3a(), &["lattice.N1.x=1".into()], BUDGET).unwrap_err();
    assert!(error.to_string().contains("is not a table"), "{error}");
}

#[test]
fn resolved_configuration_reads_back_the_same() {
    let config = RunConfig::load(&fig3a(), &["stop.steps=50".into()], BUDGET).unwrap();
    let text = config.to_toml_string();
    let again = RunConfig::parse("resolved.toml", &text, &[], BUDGET).unwrap();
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

#[test]
fn warnings_for_the_papers_inequalities() {
    let overrides = [
        "lattice.s21=6".to_string(),
        "lattice.regime=thin".to_string(),
    ];
    let config = RunConfig::load(&fig3a(), &overrides, BUDGET).unwrap();
    assert!(
        config.warnings.iter().any(|w| w.contains("s21 < s11")),
        "{:?}",
        config.warnings
    );
    assert!(config
        .warnings
        .iter()
        .any(|w| w.contains("epsilon is ignored")));
}

#[test]
fn a_run_larger_than_memory_is_refused_up_front() {
    let error = RunConfig::load(&fig3a(), &[], 1 << 16)
        .unwrap_err()
        .to_string();
    assert!(error.contains("would need about"), "{error}");
}

#[test]
fn a_run_whose_columns_could_overflow_is_refused_even_with_memory_to_spare() {
    let overrides = [
        "lattice.N1=1000000".to_string(),
        "lattice.N2=1000000".to_string(),
        "lattice.columns=10000".to_string(),
    ];
    let error = RunConfig::load(&fig3a(), &overrides, u64::MAX)
        .unwrap_err()
        .to_string();
    assert!(error.contains("a column's height can count"), "{error}");
}
