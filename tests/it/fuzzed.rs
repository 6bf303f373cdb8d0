//! The fuzz targets' bodies (`strata_files::fuzzing`) with the stable toolchain, on every
//! input the fuzzer found a panic, a hang or an unbounded allocation with
//! (`tests/inputs/fuzzed/TARGET/`, kept fixed), and on the repository's own inputs, which
//! the fuzzer started from (docs/reliability.md, "Fuzzing").

use std::path::{Path, PathBuf};

use strata_files::fuzzing;

/// The files of the folders `folders` of the repository (and of what the fuzzer found for
/// `target`), sorted.
fn inputs(target: &str, folders: &[&str]) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let found = format!("tests/inputs/fuzzed/{target}");
    let mut files: Vec<PathBuf> = folders
        .iter()
        .copied()
        .chain([found.as_str()])
        .flat_map(|folder| {
            std::fs::read_dir(root.join(folder))
                .map(|entries| {
                    entries
                        .map(|e| e.unwrap().path())
                        .filter(|p| p.is_file())
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default()
        })
        .collect();
    files.sort();
    files
}

/// The body of a fuzz target.
type Body = fn(&[u8]);

fn each(files: &[PathBuf], check: Body) {
    assert!(!files.is_empty());
    for file in files {
        let data = std::fs::read(file).unwrap();
        let outcome = std::panic::catch_unwind(|| check(&data));
        assert!(outcome.is_ok(), "{} panics", file.display());
    }
}

#[test]
fn run_files() {
    let files = inputs(
        "run_file",
        &["examples", "tests/inputs/bad", "tests/inputs/too-big"],
    );
    each(&files, fuzzing::run_file);
}

#[test]
fn sweep_files() {
    let files = inputs(
        "sweep_file",
        &["examples/sweeps", "tests/inputs/bad-sweeps"],
    );
    each(&files, fuzzing::sweep_file);
}

#[test]
fn npy_files() {
    each(&inputs("analyze_npy", &[]), fuzzing::analyze_npy);
}

/// Checkpoints of both models, written by small runs: whole and as their sealed middles
/// (which decode to a state that fits its parameters), then with every byte of the
/// middles flipped (every seventh of the continuum's, the larger): refused or decoded,
/// never a panic; likewise their tables and summaries, cut short or with bytes flipped.
/// And what the fuzzer found.
#[test]
fn checkpoints() {
    use strata_core::continuum::Continuum;
    use strata_core::lattice::Lattice;
    use strata_core::model::Model;
    use strata_files::checkpoint::{self, SavedRun};

    for file in inputs("checkpoint", &[]) {
        fuzzing::checkpoint(&std::fs::read(file).unwrap());
    }
    let dir = super::common::scratch("fuzzed-checkpoints");
    let runs: [(&str, &[&str], usize); 2] = [
        (
            "lattice",
            &[
                "examples/fig3a.toml",
                "--set",
                "lattice.columns=40",
                "--set",
                "stop.max_height=60",
            ],
            1,
        ),
        (
            "continuum",
            &[
                "examples/fig6a.toml",
                "--set",
                "continuum.cells=40",
                "--set",
                "stop.time=20",
            ],
            7,
        ),
    ];
    for (name, args, stride) in runs {
        let out = dir.join(name);
        let mut command = vec!["run"];
        command.extend(args);
        let out_text = out.display().to_string();
        command.extend(["--out", &out_text, "--set", "output.pictures=false"]);
        let done = super::common::strata(&command);
        assert!(
            done.status.success(),
            "{}",
            super::common::text(&done.stderr)
        );
        let whole = std::fs::read(out.join(checkpoint::CHECKPOINT)).unwrap();
        fuzzing::checkpoint(&whole);
        let middle = &whole[12..whole.len() - 4];
        assert_eq!(
            fuzzing::seal(middle),
            whole,
            "{name}: the sealed middle is the file"
        );
        let saved = checkpoint::decode(&whole, &out).unwrap();
        let fits = match name {
            "lattice" => {
                let run = saved.state::<SavedRun<Lattice>>().unwrap();
                run.model.check().is_ok() && run.model.check_record(&run.record).is_ok()
            }
            _ => {
                let run = saved.state::<SavedRun<Continuum>>().unwrap();
                run.model.check().is_ok() && run.model.check_record(&run.record).is_ok()
            }
        };
        assert!(
            fits,
            "{name}: the checkpoint's model does not fit its parameters"
        );
        for k in (0..middle.len()).step_by(stride) {
            let mut damaged = middle.to_vec();
            damaged[k] ^= 0x55;
            let outcome = std::panic::catch_unwind(|| fuzzing::checkpoint(&damaged));
            assert!(
                outcome.is_ok(),
                "{name}: byte {k} of the middle flipped panics"
            );
        }
        // The run's tables and summary, whole, cut short and with bytes flipped.
        let files: [(&str, Body); 3] = [
            ("series.csv", fuzzing::table),
            ("profile.csv", fuzzing::table),
            ("summary.json", fuzzing::summary),
        ];
        for (file, check) in files {
            let Ok(bytes) = std::fs::read(out.join(file)) else {
                continue;
            };
            check(&bytes);
            for k in (0..bytes.len()).step_by(bytes.len() / 200 + 1) {
                let mut damaged = bytes.clone();
                damaged[k] ^= 0x0f;
                for input in [&bytes[..k], &damaged[..]] {
                    let outcome = std::panic::catch_unwind(|| check(input));
                    assert!(outcome.is_ok(), "{name}: {file} damaged at byte {k} panics");
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The fuzzer's found inputs, and 3000 byte strings of a fixed pseudo-random sequence:
/// configurations of both models with values of every kind, most refused, the valid ones
/// run and checked for conservation.
#[test]
fn model_configurations() {
    let found = inputs("models", &[]);
    for file in &found {
        fuzzing::models(&std::fs::read(file).unwrap());
    }
    let mut seed = 2024u64;
    let mut ran = [0, 0];
    for case in 0..3000 {
        let data: Vec<u8> = (0..600)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let byte = (seed >> 56) as u8;
                // Half the cases of bytes 4 to 7 only: small values, mostly valid.
                if case % 2 == 0 {
                    byte
                } else {
                    4 + byte % 4
                }
            })
            .collect();
        if fuzzing::models(&data) {
            ran[usize::from(data[2] % 2 == 1)] += 1;
        }
    }
    assert!(ran[0] >= 20 && ran[1] >= 5, "runs of each model: {ran:?}");
}
