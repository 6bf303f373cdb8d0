//! What docs/reliability.md promises, tried from outside as a user would: signals sent to
//! the running binary, killed runs, resumed runs compared byte for byte with runs never
//! interrupted, damaged checkpoints, unwritable folders.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use super::common::{scratch, strata, text};

/// A lattice run of about a second: Fig. 3a on 1000 columns, with frames spread over the
/// run (their interval estimated from the stop) and frame PNGs.
const LATTICE: &[&str] = &[
    "examples/fig3a.toml",
    "--set",
    "lattice.columns=1000",
    "--set",
    "stop.max_height=4000",
    "--set",
    "output.frames_every=auto",
    "--set",
    "output.frame_pngs=true",
    "--set",
    "output.checkpoint_every=20000",
];

/// A continuum run of about a second: Fig. 6a on 800 cells, with frames, frame PNGs and
/// profiles.
const CONTINUUM: &[&str] = &[
    "examples/fig6a.toml",
    "--set",
    "continuum.cells=800",
    "--set",
    "stop.time=400",
    "--set",
    "output.profile_every=50",
    "--set",
    "output.frame_pngs=true",
    "--set",
    "output.checkpoint_every=60",
];

fn path(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// `strata run` of `args` into `out`, started in the background.
fn start(args: &[&str], out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .arg("run")
        .args(args)
        .args(["--out", &path(out)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("strata starts")
}

/// Runs `args` into `out` to the end; returns its wall time.
fn reference(args: &[&str], out: &Path) -> Duration {
    let begun = Instant::now();
    let done = start(args, out).wait_with_output().unwrap();
    assert!(done.status.success(), "{}", text(&done.stderr));
    begun.elapsed()
}

fn signal(child: &Child, name: &str) {
    let sent = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}

/// Every file of `a` is in `b` with the same bytes (`summary.json` but for its timings and
/// command; the checkpoints aside), and `b` holds nothing else.
fn assert_same_outputs(a: &Path, b: &Path) {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let (mut left, mut right) = (Vec::new(), Vec::new());
    walk(a, a, &mut left);
    walk(b, b, &mut right);
    left.sort();
    right.sort();
    assert_eq!(left, right, "the same files");
    for name in left {
        let (x, y) = (a.join(&name), b.join(&name));
        if name == Path::new("summary.json") {
            let read = |p: &Path| {
                let mut v: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
                for key in ["wall_time", "simulation_time", "command", "date"] {
                    v.as_object_mut().unwrap().remove(key);
                }
                v
            };
            assert_eq!(read(&x), read(&y), "{}", name.display());
        } else if name != Path::new("checkpoint.strata") {
            let same = std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap();
            assert!(same, "{} differs", name.display());
        }
    }
}

/// No hidden staging folder beside the run folders.
fn assert_no_staging(dir: &Path) {
    let leftovers: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn resume(out: &Path) -> Output {
    strata(&["resume", &path(out)])
}

fn stop_reason(out: &Path) -> String {
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    summary["stop_reason"].as_str().unwrap().to_string()
}

/// Ctrl-C (or SIGTERM) at three moments of a run of each model: exit 130 with the state reached written
/// (`stop_reason = "interrupted"`), no staging folder; resumed, the outputs of a run never
/// interrupted.
#[test]
fn interrupted_runs_resume_to_the_outputs_of_an_uninterrupted_run() {
    for (name, args) in [("lattice", LATTICE), ("continuum", CONTINUUM)] {
        let dir = scratch(&format!("interrupt-{name}"));
        let whole = dir.join("whole");
        let took = reference(args, &whole);
        let mut interrupted = 0;
        for (k, fraction) in [0.25, 0.5, 0.75].into_iter().enumerate() {
            // On a loaded machine a run can take less than its reference did and end before
            // the signal: then again, sooner, up to four times.
            for attempt in 0..4 {
                let out = dir.join(format!("cut{k}-{attempt}"));
                let child = start(args, &out);
                std::thread::sleep(took.mul_f64(fraction / f64::from(1 << attempt)));
                // A cluster's time limit sends SIGTERM; Ctrl-C, SIGINT.
                signal(&child, if k == 1 { "TERM" } else { "INT" });
                let done = child.wait_with_output().unwrap();
                let stderr = text(&done.stderr);
                assert!(!stderr.contains("panicked"), "{stderr}");
                assert_no_staging(&dir);
                // A signal that comes once the stop is reached (while the outputs are
                // written) ends nothing early: the run is complete, says it stopped on
                // time and exits 0.
                let cut = done.status.code() == Some(130) && stop_reason(&out) == "interrupted";
                if cut {
                    interrupted += 1;
                    assert!(out.join("checkpoint.strata").is_file());
                    let resumed = resume(&out);
                    assert!(resumed.status.success(), "{}", text(&resumed.stderr));
                } else {
                    assert_eq!(done.status.code(), Some(0), "{name}: {stderr}");
                }
                assert_same_outputs(&whole, &out);
                if cut {
                    break;
                }
            }
        }
        assert!(
            interrupted >= 2,
            "{name}: only {interrupted} runs interrupted"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// Ctrl-C while several run files run side by side (`strata run A B C`): exit 130, each
/// run that started is written with what it reached and resumes to the outputs of a run
/// never interrupted, and none starts after the signal.
#[test]
fn interrupted_runs_of_several_files_each_resume() {
    let dir = scratch("interrupt-several");
    let files = [
        "examples/fig6a.toml",
        "examples/fig6b.toml",
        "examples/continuum-thin-stratified.toml",
    ];
    let set = [
        "--set",
        "continuum.cells=400",
        "--set",
        "stop.time=300",
        "--set",
        "output.frame_pngs=true",
    ];
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let several = |out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_strata"))
            .arg("run")
            .args(files)
            .args(set)
            .args(["--set", "output.frames_every=auto", "--out", &path(out)])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("strata starts")
    };
    let begun = Instant::now();
    let done = several(&whole).wait_with_output().unwrap();
    assert!(done.status.success(), "{}", text(&done.stderr));
    let took = begun.elapsed();

    let child = several(&cut);
    std::thread::sleep(took.mul_f64(0.3));
    signal(&child, "INT");
    let done = child.wait_with_output().unwrap();
    let stderr = text(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_no_staging(&cut);
    let (mut started, mut interrupted) = (0, 0);
    for name in ["fig6a", "fig6b", "continuum-thin-stratified"] {
        let out = cut.join(name);
        if !out.exists() {
            assert!(
                stderr.contains("not started: interrupted before its turn"),
                "{stderr}"
            );
            continue;
        }
        started += 1;
        if stop_reason(&out) == "interrupted" {
            interrupted += 1;
            let resumed = resume(&out);
            assert!(resumed.status.success(), "{}", text(&resumed.stderr));
        }
        assert_same_outputs(&whole.join(name), &out);
    }
    assert!(
        started >= 1 && interrupted >= 1,
        "{started} started, {interrupted} interrupted"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SIGKILL at three moments, then `strata resume` from the last checkpoint
/// (`output.checkpoint_every`): the outputs of a run never killed. The staging folder the
/// killed run left is cleared, with a message.
#[test]
fn killed_runs_resume_from_their_last_checkpoint() {
    for (name, args) in [("lattice", LATTICE), ("continuum", CONTINUUM)] {
        let dir = scratch(&format!("kill-{name}"));
        let whole = dir.join("whole");
        let took = reference(args, &whole);
        let mut resumed = 0;
        for (k, fraction) in [0.4, 0.6, 0.8].into_iter().enumerate() {
            let out = dir.join(format!("killed{k}"));
            let mut child = start(args, &out);
            std::thread::sleep(took.mul_f64(fraction));
            child.kill().unwrap();
            let status = child.wait().unwrap();
            if status.success() {
                assert_same_outputs(&whole, &out);
                continue;
            }
            if !out.join("checkpoint.strata").is_file() {
                continue;
            }
            resumed += 1;
            let again = resume(&out);
            let stderr = text(&again.stderr);
            assert!(again.status.success(), "{stderr}");
            assert!(stderr.contains("left by a run that was killed"), "{stderr}");
            assert_no_staging(&dir);
            assert_same_outputs(&whole, &out);
        }
        assert!(resumed >= 1, "{name}: no killed run had a checkpoint");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A finished run extended by raising its stop: the outputs of a run straight to the later
/// stop, but for the animation, which keeps the first run's canvas.
#[test]
fn finished_runs_extend_as_if_never_stopped() {
    let dir = scratch("extend");
    for (name, short, long) in [
        ("lattice", "stop.max_height=400", "stop.max_height=900"),
        ("continuum", "stop.time=150", "stop.time=300"),
    ] {
        let example = if name == "lattice" {
            "examples/fig3a.toml"
        } else {
            "examples/fig6a.toml"
        };
        let base = ["--set", "output.pictures=false"];
        let (whole, part) = (dir.join(format!("{name}-whole")), dir.join(name));
        let mut args = vec![example, "--set", long];
        args.extend(base);
        reference(&args, &whole);
        let mut args = vec![example, "--set", short];
        args.extend(base);
        reference(&args, &part);
        let extended = strata(&["resume", &path(&part), "--set", long]);
        assert!(extended.status.success(), "{}", text(&extended.stderr));
        assert_same_outputs(&whole, &part);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A second Ctrl-C aborts at once: nothing more is written, no staging folder survives.
#[test]
fn a_second_interrupt_aborts_without_leftovers() {
    let dir = scratch("abort");
    let out = dir.join("run");
    let child = start(CONTINUUM, &out);
    std::thread::sleep(Duration::from_millis(150));
    signal(&child, "INT");
    signal(&child, "INT");
    let done = child.wait_with_output().unwrap();
    assert_eq!(done.status.code(), Some(130), "{}", text(&done.stderr));
    assert_no_staging(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A damaged checkpoint, one of another version, one whose folder holds another
/// configuration, a resume that would change more than the stop, and one that would end
/// before the checkpoint: each refused with a clear error, nothing changed.
#[test]
fn resume_refuses_what_it_cannot_continue() {
    use strata_files::checkpoint::{self, Header};
    let dir = scratch("refuse");
    let out = dir.join("run");
    let args = ["examples/fig3b.toml", "--set", "stop.steps=300"];
    reference(
        &[&args[..], &["--set", "output.frames_every=50"]].concat(),
        &out,
    );
    let saved = out.join("checkpoint.strata");
    let bytes = std::fs::read(&saved).unwrap();
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    let refused = |args: &[&str], says: &str| {
        let result = strata(args);
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(says), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    };
    let run = path(&out);
    refused(
        &["resume", &run, "--set", "lattice.N1=3"],
        "changes only the stop",
    );
    refused(
        &["resume", &run, "--set", "stop.steps=100"],
        "not shortened",
    );
    let mut damaged = bytes.clone();
    let middle = damaged.len() / 2;
    damaged[middle] ^= 1;
    std::fs::write(&saved, &damaged).unwrap();
    refused(&["resume", &run], "damaged");
    std::fs::write(&saved, &bytes[..bytes.len() / 3]).unwrap();
    refused(&["resume", &run], "damaged");
    let header = Header {
        version: "0.0.1".into(),
        model: "lattice".into(),
        config: String::new(),
        config_file: String::new(),
        position: "step 1".into(),
    };
    checkpoint::write(&saved, &header, &(), &[]).unwrap();
    refused(&["resume", &run], "written by strata 0.0.1");
    std::fs::write(&saved, &bytes).unwrap();
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    std::fs::write(out.join("config.toml"), config.replace("N1 = 10", "N1 = 9")).unwrap();
    refused(&["resume", &run], "another configuration");
    std::fs::write(out.join("config.toml"), &config).unwrap();
    // The finished run's checkpoint names its animation in the folder, by its length and
    // hash; the animation changed, cut or removed is refused.
    let files = checkpoint::read(&saved).unwrap().files;
    assert!(files.iter().any(|(name, _)| name == "dynamics.gif"));
    assert!(files
        .iter()
        .all(|(_, file)| matches!(file, checkpoint::SavedFile::InFolder { .. })));
    let gif = out.join("dynamics.gif");
    let animation = std::fs::read(&gif).unwrap();
    let mut edited = animation.clone();
    edited[animation.len() / 2] ^= 1;
    for (bytes, says) in [
        (
            Some(&edited[..]),
            "dynamics.gif: changed since the checkpoint",
        ),
        (
            Some(&animation[..100]),
            "dynamics.gif: cut short since the checkpoint",
        ),
        (None, "dynamics.gif: removed since the checkpoint"),
    ] {
        match bytes {
            Some(bytes) => std::fs::write(&gif, bytes).unwrap(),
            None => std::fs::remove_file(&gif).unwrap(),
        }
        refused(&["resume", &run], says);
    }
    std::fs::write(&gif, &animation).unwrap();
    let fine = resume(&out);
    assert!(fine.status.success(), "{}", text(&fine.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A run whose outputs cannot be written says which file, and leaves nothing half-written:
/// an output folder under a file, and a disk that fills (a file-size limit, `ulimit -f`).
#[test]
fn unwritable_outputs_are_named_and_leave_nothing() {
    let dir = scratch("unwritable");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let under = path(&blocker.join("run"));
    let result = strata(&["run", "examples/fig3b.toml", "--out", &under]);
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("a-file"), "{stderr}");

    // 64 blocks of 512 bytes: the summary fits, pile.npy (2 MB) does not.
    let out = dir.join("full");
    let shell = format!(
        "ulimit -f 64; trap '' XFSZ; exec '{}' run examples/fig3a.toml --out '{}' --set \
         output.pictures=false",
        env!("CARGO_BIN_EXE_strata"),
        path(&out)
    );
    let result = Command::new("sh")
        .args(["-c", &shell])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("pile.npy") || stderr.contains("checkpoint"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.join("summary.json").exists());
    assert_no_staging(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every file of a folder, by name, with its bytes.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

/// A resume to a stop the run has already passed is refused for every stop key of both
/// models, the folder left byte for byte as it was; the same stop, or a later one, goes on.
#[test]
fn resume_never_shortens_a_run_and_a_refusal_changes_nothing() {
    let dir = scratch("shorten");
    let check = |name: &str, args: &[&str], shorter: &[&str], later: &[&str]| {
        let out = dir.join(name);
        let mut args = args.to_vec();
        args.extend(["--set", "output.pictures=false"]);
        reference(&args, &out);
        let before = contents(&out);
        for set in shorter {
            let result = strata(&["resume", &path(&out), "--set", set]);
            let stderr = text(&result.stderr);
            assert_eq!(result.status.code(), Some(1), "{name} {set}: {stderr}");
            assert!(stderr.contains("not shortened"), "{name} {set}: {stderr}");
            assert!(contents(&out) == before, "{name} {set}: the folder changed");
            assert_no_staging(&dir);
        }
        for set in later {
            let result = strata(&["resume", &path(&out), "--set", set]);
            let stderr = text(&result.stderr);
            assert!(result.status.success(), "{name} {set}: {stderr}");
        }
    };
    check(
        "lattice",
        &[
            "examples/fig3a.toml",
            "--set",
            "stop.max_height=1200",
            "--set",
            "stop.steps=1000000",
        ],
        &[
            "stop.max_height=500",
            "stop.max_height=1199",
            "stop.steps=100",
        ],
        &["stop.max_height=1200", "stop.max_height=1300"],
    );
    check(
        "continuum",
        &[
            "examples/fig6a.toml",
            "--set",
            "continuum.cells=100",
            "--set",
            "stop.time=100",
        ],
        &["stop.time=50"],
        &["stop.time=100", "stop.time=120"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The state letter of process `pid` (`/proc/PID/stat`), if it exists.
fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    stat.rsplit_once(')')?.1.trim_start().chars().next()
}

/// A process killed or exited whose parent has not reaped it (a zombie: what a PID 1 that
/// reaps nothing leaves of `timeout -s KILL`) is gone: its staging folder is cleared by the
/// next run into the same folder, as a vanished process's is.
#[test]
fn the_staging_folder_of_a_zombie_is_cleared() {
    let dir = scratch("zombie");
    // Not waited on until the end: it stays a zombie of this test meanwhile.
    let mut exited = Command::new("true").spawn().unwrap();
    let pid = exited.id();
    let begun = Instant::now();
    while process_state(pid) != Some('Z') {
        assert!(begun.elapsed() < Duration::from_secs(10), "no zombie");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(!strata_app::output::is_alive(pid));
    let mut running = Command::new("sleep").arg("30").spawn().unwrap();
    assert!(strata_app::output::is_alive(running.id()));

    let out = dir.join("run");
    let staging = dir.join(format!(".run.partial-{pid}"));
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::write(staging.join("pile.npy"), "half").unwrap();
    let result = strata(&[
        "run",
        "examples/fig3b.toml",
        "--out",
        &path(&out),
        "--set",
        "stop.steps=10",
    ]);
    let stderr = text(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(stderr.contains("left by a run that was killed"), "{stderr}");
    assert_no_staging(&dir);
    running.kill().unwrap();
    running.wait().unwrap();
    exited.wait().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A signal that comes once the run has reached its stop, while its outputs are written,
/// cuts nothing short: the run is complete (`stop_reason = "max_height"`), it exits 0 and
/// says so, as its summary does.
#[test]
fn an_interrupt_while_the_outputs_are_written_leaves_a_finished_run() {
    use std::io::{BufRead, BufReader, Read};
    let dir = scratch("late-interrupt");
    let out = dir.join("run");
    // About two seconds of frames (the progress, and its line that the outputs are being
    // written, shows after a second), then a large picture to draw.
    let args = [
        "examples/fig3b.toml",
        "--set",
        "lattice.columns=1000",
        "--set",
        "stop.max_height=4000",
        "--set",
        "output.frames_every=40",
        "--set",
        "output.max_frames=100000",
        "--set",
        "output.picture_pixels=8000",
    ];
    // The signal is sent on the line that says the outputs are being written; should the
    // run be done before it lands, it is tried again.
    for attempt in 0.. {
        assert!(attempt < 3, "the run was always done before the signal");
        let _ = std::fs::remove_dir_all(&out);
        let mut child = start(&args, &out);
        let mut stderr = BufReader::new(child.stderr.take().unwrap());
        let mut said = String::new();
        let mut line = String::new();
        while stderr.read_line(&mut line).unwrap() > 0 {
            said.push_str(&line);
            if line.contains("finished the run in") {
                break;
            }
            line.clear();
        }
        assert!(said.contains("writing its outputs"), "{said}");
        let sent = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        stderr.read_to_string(&mut said).unwrap();
        let status = child.wait().unwrap();
        if !said.contains("strata: interrupted") {
            assert!(status.success(), "{said}");
            continue;
        }
        assert!(sent.success());
        assert_eq!(status.code(), Some(0), "{said}");
        assert!(said.contains("the run is complete"), "{said}");
        assert_eq!(stop_reason(&out), "max_height");
        assert_no_staging(&dir);
        break;
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
