//! The segregation front (`strata_core::segregation`, docs/analysis.md): the thin-flow silo with
//! `delta = -0.2` swings, over a few units with weak cross rates and over 17 with strong
//! ones, as the validation case reports; every continuum run records it in `series.csv` and `summary.json`.

use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_core::segregation::{self, FrontSummary, SegregationRecord};
use strata_files::config::{ModelConfig, RunConfig};
use strata_files::summary::{ModelRecord, Summary};

use super::common::{scratch, strata, text};

const SILO: &str = "examples/continuum-thin-segregated.toml";

/// The silo of the validation case: thin flow, theta11 = 0.7, theta12 = 0.9, theta21 = 0.3,
/// theta22 = 0.5, L = 50, wall, cross rates `g`, on `cells` cells.
fn silo(cells: usize, g: f64) -> (ContinuumParams, SegregationRecord) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(SILO);
    let overrides = [
        format!("continuum.cells={cells}"),
        "continuum.theta11=0.7".into(),
        "continuum.theta21=0.3".into(),
        "continuum.theta22=0.5".into(),
        format!("continuum.g12={g}"),
        format!("continuum.g21={g}"),
    ];
    let ModelConfig::Continuum { params, .. } = RunConfig::load(&path, &overrides)
        .unwrap_or_else(|e| panic!("{e}"))
        .into_model()
    else {
        panic!("{SILO} is not a continuum run")
    };
    let mut model = Continuum::new(params.clone());
    let mut series = SegregationRecord::default();
    assert!(model.run(&ContinuumStop::new(3000.0).unwrap(), &mut series));
    // The last sample is the model's own front at the end.
    let last = *series.positions.last().unwrap();
    assert_eq!(Some(last), segregation::of(&model));
    (params, series)
}

#[test]
fn the_weakly_cross_amplified_silo_swings_over_a_narrow_range() {
    // With the surface iterated within each step the front of this silo no longer settles:
    // it swings over a few units, fast, where the strongly cross-amplified one swings over
    // 17 units with a period of about 46 (docs/numerics.md, "What moved"; at courant 0.9
    // the explicit scheme of 0.2.0 settled it, at small steps it swung too).
    let (params, series) = silo(200, 0.02);
    let s = series.summary(params.length);
    assert!(!s.settled, "{s:?}");
    assert!(s.min > 21.0 && s.max < 31.0, "{s:?}");
    assert!(s.max - s.min < 10.0, "{s:?}");
    let period = s.period.unwrap_or_else(|| panic!("no period: {s:?}"));
    assert!(period > 8.0 && period < 25.0, "{period}");
    let mean = series.mean();
    assert!(mean > s.min && mean < s.max, "{mean}");
}

#[test]
fn the_strongly_cross_amplified_silo_swings_between_20_and_38() {
    for cells in [200, 400] {
        let (params, series) = silo(cells, 0.1);
        let s = series.summary(params.length);
        assert!(!s.settled, "{cells}: {s:?}");
        // The validation case's note: about x = 21 to 38.
        assert!(s.min > 19.0 && s.min < 24.0, "{cells}: {s:?}");
        assert!(s.max > 34.0 && s.max < 39.0, "{cells}: {s:?}");
        // About 46 time units a cycle (docs/validation.md: 46.2 and 46.5).
        let period = s
            .period
            .unwrap_or_else(|| panic!("{cells}: no period: {s:?}"));
        assert!(period > 45.0 && period < 56.0, "{cells}: {period}");
        // The front has a position at every step of the second half.
        let (_, x) = series.second_half();
        assert!(x.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn every_continuum_run_records_its_front() {
    let dir = scratch("front");
    let out = dir.join("silo");
    let result = strata(&[
        "run",
        SILO,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "continuum.cells=100",
        "--set",
        "stop.time=300",
        "--set",
        "output.pictures=false",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let summary = Summary::read(&out).unwrap_or_else(|e| panic!("{e}"));
    let ModelRecord::Continuum(record) = &summary.run else {
        panic!("not a continuum summary")
    };
    let front = record.front.expect("summary.json has front");
    // The key as docs/interface.md names it, with its four fields.
    let raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["settled", "min", "max", "period"] {
        assert!(raw["front"].get(key).is_some(), "front.{key}");
    }
    // series.csv: the segregation front in a third column, one row per step, and the
    // summary is the analysis of that column.
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = series.lines();
    assert_eq!(lines.next(), Some("t,front,segregation_front"));
    let mut record_again = SegregationRecord::default();
    for line in lines {
        let fields: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        assert_eq!(fields.len(), 3, "{line}");
        record_again.push(fields[0], Some(fields[2]).filter(|x| x.is_finite()));
    }
    assert_eq!(record_again.times.len() as u64, summary.steps());
    let again = record_again.summary(50.0);
    assert_eq!(again.settled, front.settled);
    assert_eq!((again.min, again.max), (front.min, front.max));
    // `strata analyze` still reads the kink's column.
    let analyzed = strata(&["analyze", out.to_str().unwrap()]);
    assert!(analyzed.status.success(), "{}", text(&analyzed.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_front_without_a_position_is_null_in_the_summary() {
    let s = FrontSummary {
        settled: false,
        min: f64::NAN,
        max: f64::NAN,
        period: None,
    };
    let text = serde_json::to_string(&s).unwrap();
    assert_eq!(
        text,
        r#"{"settled":false,"min":null,"max":null,"period":null}"#
    );
    let back: FrontSummary = serde_json::from_str(&text).unwrap();
    assert!(back.min.is_nan() && back.max.is_nan() && back.period.is_none());
}
