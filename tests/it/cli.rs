//! The `strata` command as a user meets it: examples run and leave their outputs, results
//! are never overwritten without --force, bad input gives one clear paragraph (never a
//! panic), and the same configuration gives the same bytes.

use std::path::Path;

use serde_json::Value;
use strata_core::analysis::Verdict;
use strata_files::summary::{ModelRecord, Summary};

use super::common::{expected_error, scratch, strata, text};

/// The summary of a run folder, read through the typed [`Summary`].
fn summary(folder: &Path) -> Summary {
    Summary::read(folder).unwrap_or_else(|e| panic!("{e}"))
}

/// The summary as raw JSON: for the keys the interface promises, by name.
fn raw_summary(folder: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap()).unwrap()
}

fn example(name: &str) -> String {
    format!("examples/{name}.toml")
}

#[test]
fn every_example_runs_and_leaves_its_outputs() {
    let dir = scratch("examples");
    let examples = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"));
    for path in examples {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(&name);
        let result = strata(&[
            "run",
            &path.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ]);
        assert!(result.status.success(), "{name}: {}", text(&result.stderr));
        assert!(text(&result.stdout).contains(&out.display().to_string()));
        let s = summary(&out);
        // Read back and written again, the summary is the same bytes: the type holds all
        // the file says.
        assert_eq!(
            s.to_json_string().unwrap(),
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{name}: summary.json does not read back whole"
        );
        let (model, data) = match &s.run {
            ModelRecord::Lattice(_) => ("lattice", "pile.npy"),
            ModelRecord::Continuum(_) => ("continuum", "deposit.npy"),
        };
        let pictures = if model == "lattice" {
            &["pile.npy", "pile.png"][..]
        } else {
            &["deposit.npy", "deposit.png", "profile.csv"][..]
        };
        for file in ["summary.json", "config.toml"].iter().chain(pictures) {
            assert!(out.join(file).is_file(), "{name}: no {file}");
        }
        assert_eq!(s.version, env!("CARGO_PKG_VERSION"));
        assert!(s.command.len() >= 3);
        assert_eq!(
            (s.config.lattice.is_some(), s.config.continuum.is_some()),
            (model == "lattice", model == "continuum"),
            "{name}: config has no [{model}]"
        );
        let grains: Vec<[f64; 4]> = match &s.run {
            ModelRecord::Lattice(r) => (0..r.grains.species())
                .map(|a| r.grains.of_species(a).map(|n| n as f64))
                .collect(),
            ModelRecord::Continuum(r) => (0..2).map(|a| r.grains.of_species(a)).collect(),
        };
        for [poured, static_, rolling, outflow] in grains {
            let held = static_ + rolling + outflow;
            assert!(
                (poured - held).abs() <= 1e-9 * poured,
                "{name}: poured {poured} but {held} accounted for"
            );
        }
        // The resolved configuration reruns the run.
        let again = dir.join(format!("{name}-again"));
        let config = out.join("config.toml");
        let result = strata(&[
            "run",
            &config.to_string_lossy(),
            "--out",
            &again.to_string_lossy(),
        ]);
        assert!(result.status.success(), "{name}: {}", text(&result.stderr));
        assert_eq!(
            std::fs::read(out.join(data)).unwrap(),
            std::fs::read(again.join(data)).unwrap(),
            "{name}: rerun from config.toml differs"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reference_vector_through_the_command_line() {
    let dir = scratch("reference");
    let out = dir.join("fig3a");
    let result = strata(&["run", &example("fig3a"), "--out", &out.to_string_lossy()]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    // The keys the interface promises, by name (docs/interface.md).
    let s = raw_summary(&out);
    assert_eq!(s["model"], "lattice");
    assert_eq!(s["steps"], 3694);
    assert_eq!(s["stop_reason"], "max_height");
    assert_eq!(s["grains"]["static"]["small"], 36881);
    assert_eq!(s["grains"]["static"]["large"], 36592);
    assert_eq!(s["grains"]["rolling"]["small"], 59);
    assert_eq!(s["grains"]["rolling"]["large"], 348);
    assert!(out.join("dynamics.gif").is_file());
    // The analysis is folded into the summary under the keys of docs/interface.md.
    assert_eq!(s["verdict"], "stratified");
    assert!(
        s["wavelength"]
            .as_f64()
            .is_some_and(|w| w > 50.0 && w < 150.0),
        "{}",
        s["wavelength"]
    );
    assert!(s["layer_pairs"].as_f64().is_some_and(|n| n >= 2.0));
    // The kink climbs at about a quarter of a column per step (v = 1).
    let v_up = s["kink_speed"].as_f64().unwrap();
    assert!(v_up > 0.15 && v_up < 0.4, "kink_speed {v_up}");
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.starts_with("step,front\n"));
    assert_eq!(series.lines().count(), 3694 + 1);
    // The simulation alone: its 3694 steps take milliseconds, the animation's frames most
    // of the second the run takes.
    let (simulated, wall) = (s["simulation_time"].as_f64(), s["wall_time"].as_f64());
    assert!(
        simulated.unwrap() < wall.unwrap() / 4.0,
        "{simulated:?} of {wall:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `summary.json` holds no `-0.0` (a mean of zeros, signed by rounding): the far half of
/// Fig. 3b's slope holds no small grains.
#[test]
fn summaries_hold_no_negative_zero() {
    fn negative_zero(value: &Value) -> bool {
        match value {
            Value::Number(n) => n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()),
            Value::Array(items) => items.iter().any(negative_zero),
            Value::Object(entries) => entries.values().any(negative_zero),
            _ => false,
        }
    }
    let dir = scratch("negative-zero");
    let out = dir.join("fig3b");
    let result = strata(&["run", &example("fig3b"), "--out", &out.to_string_lossy()]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let summary = raw_summary(&out);
    assert_eq!(summary["phi1_by_tenth"][5], 0.0);
    assert!(!negative_zero(&summary), "{summary}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn identical_outputs_from_identical_runs() {
    let dir = scratch("determinism");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for out in [&a, &b] {
        let result = strata(&[
            "run",
            &example("fig3a"),
            "--out",
            &out.to_string_lossy(),
            "--set",
            "output.frames_every=200",
        ]);
        assert!(result.status.success(), "{}", text(&result.stderr));
    }
    for file in ["pile.npy", "pile.png", "dynamics.gif", "config.toml"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file} differs between two identical runs"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn results_are_not_overwritten_without_force() {
    let dir = scratch("force");
    let out = dir.join("run");
    let out_arg = out.to_string_lossy().into_owned();
    let args = [
        "run",
        "examples/fig3b.toml",
        "--out",
        &out_arg,
        "--set",
        "stop.steps=100",
    ];
    assert!(strata(&args).status.success());
    let before = std::fs::read(out.join("pile.npy")).unwrap();

    let mut again = args.to_vec();
    again[5] = "stop.steps=200";
    let refused = strata(&again);
    assert!(!refused.status.success());
    assert!(
        text(&refused.stderr).contains("--force"),
        "{}",
        text(&refused.stderr)
    );
    assert_eq!(std::fs::read(out.join("pile.npy")).unwrap(), before);

    again.push("--force");
    let forced = strata(&again);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    assert_eq!(summary(&out).steps(), 200);

    // What strata did not write is never removed, even with --force: a note and a
    // subfolder put into a run folder, or a folder that was never one.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::create_dir_all(out.join("mine/deeper")).unwrap();
    std::fs::write(out.join("mine/deeper/data.txt"), "mine too").unwrap();
    let forced = strata(&again);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    let stderr = text(&forced.stderr);
    assert!(
        stderr.contains("kept what strata did not write") && stderr.contains("notes.txt"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(out.join("mine/deeper/data.txt").is_file());
    assert_eq!(summary(&out).steps(), 200);
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let other_arg = other.to_string_lossy().into_owned();
    let refused = strata(&["run", "examples/fig3b.toml", "--out", &other_arg]);
    assert!(!refused.status.success());
    let forced = strata(&["run", "examples/fig3b.toml", "--out", &other_arg, "--force"]);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    assert!(other.join("notes.txt").is_file() && other.join("summary.json").is_file());
    // No staging folder is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_gives_a_clear_error_and_no_output() {
    let dir = scratch("bad");
    for path in super::config::bad_inputs() {
        let expected = expected_error(&path);
        let out = dir.join(path.file_stem().unwrap());
        for command in ["run", "check"] {
            let mut args = vec![command, path.to_str().unwrap()];
            let out_arg = out.to_string_lossy().into_owned();
            if command == "run" {
                args.extend(["--out", &out_arg]);
            }
            let result = strata(&args);
            let stderr = text(&result.stderr);
            assert_eq!(
                result.status.code(),
                Some(1),
                "{}: {stderr}",
                path.display()
            );
            assert!(stderr.starts_with("strata: error: "), "{stderr}");
            assert!(stderr.contains(&expected), "{}: {stderr}", path.display());
            assert!(!stderr.contains("panicked"), "{stderr}");
            assert!(!out.exists(), "{}: left an output folder", path.display());
        }
    }
    let missing = strata(&["run", "examples/no-such-file.toml"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(text(&missing.stderr).contains("examples/no-such-file.toml: cannot read it"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_validates_and_prints_the_resolved_configuration() {
    let result = strata(&["check", &example("fig3a"), "--set", "lattice.N2=3"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    assert!(stdout.contains("valid"), "{stdout}");
    assert!(stdout.contains("N2 = 3"), "{stdout}");
    assert!(stdout.contains("substrate = 1"), "{stdout}");
}

#[test]
fn demo_writes_both_figures() {
    let dir = scratch("demo");
    let out = dir.join("demo");
    let result = strata(&["demo", "--out", &out.to_string_lossy()]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    for (name, files) in [
        (
            "fig3a",
            &["pile.png", "dynamics.gif", "pile.npy", "summary.json"][..],
        ),
        ("fig3b", &["pile.png", "pile.npy", "summary.json"][..]),
    ] {
        assert!(
            stdout.contains(&out.join(name).display().to_string()),
            "{stdout}"
        );
        for file in files {
            assert!(out.join(name).join(file).is_file(), "{name}/{file}");
        }
    }
    assert_eq!(summary(&out.join("fig3a")).steps(), 3694);
    assert_eq!(summary(&out.join("fig3a")).verdict, Verdict::Stratified);
    assert_eq!(summary(&out.join("fig3b")).verdict, Verdict::Segregated);
    let again = strata(&["demo", "--out", &out.to_string_lossy()]);
    assert!(
        !again.status.success(),
        "the demo must not overwrite without --force"
    );
    let forced = strata(&["demo", "--out", &out.to_string_lossy(), "--force"]);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn analyze_reads_saved_piles() {
    let dir = scratch("analyze");
    let out = dir.join("fig3a");
    assert!(
        strata(&["run", &example("fig3a"), "--out", &out.to_string_lossy()])
            .status
            .success()
    );
    let s = raw_summary(&out);
    let analyze = |path: &Path| -> Value {
        let result = strata(&["analyze", &path.to_string_lossy()]);
        assert!(result.status.success(), "{}", text(&result.stderr));
        serde_json::from_slice(&result.stdout).unwrap()
    };
    // A run folder: the same numbers as the run's own summary, the kink from series.csv.
    let folder = analyze(&out);
    for key in ["verdict", "wavelength", "layer_pairs", "kink_speed"] {
        assert_eq!(folder[key], s[key], "{key}");
    }
    // The pile alone.
    let pile = analyze(&out.join("pile.npy"));
    assert_eq!(pile["verdict"], "stratified");
    assert_eq!(pile["wavelength"], s["wavelength"]);
    // Nothing was written.
    let files = std::fs::read_dir(&out).unwrap().count();
    assert_eq!(
        files,
        s["files"].as_array().unwrap().len() + 3,
        "summary, config and checkpoint only"
    );
    // A continuum deposit.
    let deposit = dir.join("fig6a");
    let args = [
        "run",
        "benches/continuum-fig6a.toml",
        "--out",
        &deposit.to_string_lossy(),
    ];
    assert!(strata(&args).status.success());
    assert_eq!(analyze(&deposit)["verdict"], "banded");
    // The composition by tenth of the slope, read independently off deposit.npy (rows of
    // equal height: the mean of the cells that hold a deposit), is the summary's.
    let array =
        strata_files::npy::read(&mut std::fs::File::open(deposit.join("deposit.npy")).unwrap())
            .unwrap();
    let (rows, cells) = (array.shape[0], array.shape[1]);
    let phi = array.to_f32();
    let by_tenth: Vec<f64> = (0..10)
        .map(|t| {
            let cells_here = t * cells / 10..(t + 1) * cells / 10;
            let held: Vec<f64> = (0..rows)
                .flat_map(|r| cells_here.clone().map(move |i| (r, i)))
                .map(|(r, i)| f64::from(phi[r * cells + i]))
                .filter(|p| !p.is_nan())
                .collect();
            held.iter().sum::<f64>() / held.len() as f64
        })
        .collect();
    let summary = summary(&deposit);
    for (t, (read, said)) in by_tenth.iter().zip(&summary.phi1_by_tenth).enumerate() {
        assert!(
            (read - said).abs() < 0.01,
            "tenth {t}: {read} read, {said} in the summary"
        );
    }
    assert_eq!(analyze(&deposit)["model"], "continuum");
    // Not a pile.
    let bad = strata(&["analyze", &dir.join("nothing-here").to_string_lossy()]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(text(&bad.stderr).contains("no such file or folder"));
    let not_a_run = strata(&["analyze", &dir.to_string_lossy()]);
    assert!(text(&not_a_run.stderr).contains("neither pile.npy nor deposit.npy"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn recording_frames_and_profiles_does_not_change_a_continuum_run() {
    let dir = scratch("recording");
    let plain = dir.join("plain");
    let recorded = dir.join("recorded");
    let file = example("continuum-thin-stratified");
    let base = [
        "run",
        &file,
        "--set",
        "stop.time=150",
        "--set",
        "continuum.cells=100",
    ];
    let out = strata(&[&base[..], &["--out", plain.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let extra = [
        "--set",
        "output.frames_every=7.0",
        "--set",
        "output.profile_every=13.0",
        "--out",
        recorded.to_str().unwrap(),
    ];
    let out = strata(&[&base[..], &extra[..]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    for file in ["deposit.npy", "profile.csv", "series.csv"] {
        assert!(
            std::fs::read(plain.join(file)).unwrap() == std::fs::read(recorded.join(file)).unwrap(),
            "{file} differs"
        );
    }
    assert_eq!(summary(&plain).steps(), summary(&recorded).steps());
    let profiles = std::fs::read_to_string(recorded.join("profiles.csv")).unwrap();
    let times: std::collections::BTreeSet<&str> = profiles
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times.len(), 11, "{times:?}"); // t = 13, 26, ..., 143
    std::fs::remove_dir_all(&dir).unwrap();
}
