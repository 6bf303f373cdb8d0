//! The one run driver through the library: a run kept in memory is the run that writes a
//! folder, value for value, and a cancel token stops a run after its step, into a folder
//! that resumes.

use std::path::Path;

use strata_app::interrupt::Cancel;
use strata_app::progress::Progress;
use strata_app::run::{self, Ended, Outcome, Settings, Watch};
use strata_files::config::RunConfig;
use strata_files::npy;
use strata_files::table::{self, Profile, Table};

use super::common::scratch;

fn watch<'a>(cancel: &'a Cancel, command: &'a [String]) -> Watch<'a> {
    Watch {
        progress: Progress::hidden(),
        memory: 1 << 30,
        cancel,
        command,
        live: None,
    }
}

fn config(example: &str, overrides: &[&str]) -> RunConfig {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{example}.toml"));
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    RunConfig::load(&file, &overrides).unwrap()
}

/// The summary as JSON, without what differs between two runs or between a run kept in
/// memory and one written: clock readings, and the files, picture and frames.
fn comparable(outcome: &Outcome) -> serde_json::Value {
    let mut value: serde_json::Value =
        serde_json::from_str(&outcome.summary.to_json_string().unwrap()).unwrap();
    let object = value.as_object_mut().unwrap();
    for key in [
        "wall_time",
        "simulation_time",
        "date",
        "files",
        "picture",
        "frames",
    ] {
        object.remove(key);
    }
    value
}

fn file_bytes(folder: &Path, name: &str) -> Vec<u8> {
    std::fs::read(folder.join(name)).unwrap()
}

#[test]
fn a_run_kept_in_memory_is_the_run_its_folder_holds() {
    let dir = scratch("driver-memory");
    let command = vec!["test".to_string()];
    let cancel = Cancel::new();
    let runs = [
        ("fig3a", vec!["lattice.columns=80", "stop.max_height=200"]),
        ("fig6a", vec!["continuum.cells=80", "stop.time=150"]),
    ];
    for (example, overrides) in runs {
        let config = config(example, &overrides);
        let kept = run::run_in_memory(&config, example, watch(&cancel, &command)).unwrap();
        assert!(!kept.interrupted);
        assert_eq!(kept.summary.files, Vec::<String>::new());
        assert!(kept.summary.picture.is_none() && kept.summary.frames.is_none());
        let settings = Settings {
            config,
            config_file: example.into(),
            out: dir.join(example),
            force: false,
        };
        let written = run::run_watched(&settings, watch(&cancel, &command)).unwrap();
        let folder = written.folder.clone();
        assert!(written
            .outcome
            .summary
            .files
            .contains(&"series.csv".to_string()));
        assert_eq!(comparable(&kept), comparable(&written.outcome), "{example}");
        let series =
            Table::read(&String::from_utf8(file_bytes(&folder, "series.csv")).unwrap()).unwrap();
        match kept.ended {
            Ended::Lattice { lattice, fronts } => {
                let mut pile = Vec::new();
                npy::write_pile(&mut pile, lattice.pile()).unwrap();
                assert_eq!(pile, file_bytes(&folder, "pile.npy"));
                let front: Vec<f64> = fronts.0.iter().map(|&f| f64::from(f)).collect();
                assert_eq!(series.column("front"), Some(&front[..]));
            }
            Ended::Continuum { continuum, fronts } => {
                let mut deposit = Vec::new();
                let dz = continuum.params().deposit_dz;
                npy::write_deposit(&mut deposit, continuum.deposit(), dz).unwrap();
                assert_eq!(deposit, file_bytes(&folder, "deposit.npy"));
                let mut profile = Vec::new();
                table::write_profile(&mut profile, &Profile::of(&continuum)).unwrap();
                assert_eq!(profile, file_bytes(&folder, "profile.csv"));
                assert_eq!(series.kink(), Some(fronts.kink));
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_cancel_token_stops_a_run_after_its_step_into_a_folder_that_resumes() {
    let dir = scratch("driver-cancel");
    let command = vec!["test".to_string()];
    // Set before the run: it stops before its first step.
    let cancelled = Cancel::new();
    cancelled.cancel();
    let fig3a = config("fig3a", &[]);
    let kept = run::run_in_memory(&fig3a, "fig3a", watch(&cancelled, &command)).unwrap();
    assert!(kept.interrupted);
    assert_eq!(kept.summary.steps(), 0);

    // Set while it runs, at its first progress report (after 256 steps): it stops short
    // of its stop, with a checkpoint from which it resumes to the run never stopped.
    let long = || config("fig6a", &["continuum.cells=200", "stop.time=400"]);
    let settings = Settings {
        config: long(),
        config_file: "fig6a".into(),
        out: dir.join("cut"),
        force: false,
    };
    let cancel = Cancel::new();
    let stopper = cancel.clone();
    let watched = Watch {
        progress: Progress::reporting(move |_| stopper.cancel()),
        ..watch(&cancel, &command)
    };
    let cut = run::run_watched(&settings, watched).unwrap();
    assert!(
        cut.outcome.interrupted,
        "the run ended before it was cancelled"
    );
    let Ended::Continuum { continuum, .. } = &cut.outcome.ended else {
        panic!("a continuum run ends as one");
    };
    assert_eq!(continuum.steps(), 256);
    let resumed = run::resume_quietly(&cut.folder, watch(&Cancel::new(), &command)).unwrap();
    assert!(!resumed.outcome.interrupted);
    let whole = run::run_in_memory(&long(), "fig6a", watch(&Cancel::new(), &command)).unwrap();
    assert_eq!(comparable(&resumed.outcome), comparable(&whole));
    std::fs::remove_dir_all(&dir).unwrap();
}
