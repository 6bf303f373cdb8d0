//! Parameter sweeps: how sweep files expand into points, every bad sweep file refused with
//! the message it states, and the command: shards merged equal the whole sweep, an
//! interrupted sweep resumes to the same table, a failing point is recorded while the others
//! finish, and the thread count changes nothing but the timings.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use super::common::{self, expected_error, files_in, strata, text};
use strata_files::config::ModelConfig;
use strata_files::sweep::{Column, Mode, Sweep};

pub(super) fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `strata sweep ARGS` and insists that it succeeds.
pub(super) fn sweep_ok(args: &[&str]) -> Output {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    let out = strata(&all);
    assert!(
        out.status.success(),
        "strata {}: {}",
        all.join(" "),
        text(&out.stderr)
    );
    out
}

/// A fresh, empty scratch folder for one test of this module.
pub(super) fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("sweep-{name}"))
}

pub(super) fn path(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Writes a sweep file into `dir`.
fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let file = dir.join(name);
    std::fs::write(&file, body).unwrap();
    file
}

/// A small lattice base run: each point takes about a millisecond.
const LATTICE: &str = "
[base.lattice]
columns = 60
N1 = 4
N2 = 4
s11 = 4
s12 = 7
s21 = 2
s22 = 5

[base.stop]
max_height = 400
";

/// A thin-flow continuum base run of `cells` cells to `time`.
fn continuum(cells: u32, time: f64) -> String {
    format!(
        "
[base.continuum]
length = 50.0
cells = {cells}
regime = \"thin\"
R1_0 = 0.5
R2_0 = 0.5
v = 1.0
theta11 = 0.6
theta12 = 1.0
theta21 = 0.2
theta22 = 0.6
g11 = 1.0
g22 = 1.0
g12 = 0.1
g21 = 0.1

[base.stop]
time = {time:?}
"
    )
}

fn parse(body: &str) -> Sweep {
    Sweep::parse("test.toml", body, root()).unwrap_or_else(|e| panic!("{e}"))
}

/// The value point `i` gives `key`, as a number.
fn at(sweep: &Sweep, i: usize, key: &str) -> f64 {
    sweep.points[i]
        .value(&Column::Key(key.into()))
        .as_f64()
        .unwrap()
}

fn names(sweep: &Sweep) -> Vec<&str> {
    sweep.columns.iter().map(Column::name).collect()
}

#[test]
fn a_product_of_axes_varies_the_first_axis_slowest() {
    let sweep = parse(&format!(
        "{LATTICE}
[[axis]]
key = \"lattice.s11\"
values = [3, 4]

[[axis]]
key = \"lattice.s22\"
from = 4
to = 6
step = 1
"
    ));
    assert_eq!(sweep.mode, Mode::Product);
    assert_eq!(names(&sweep), ["lattice.s11", "lattice.s22"]);
    let pairs: Vec<(f64, f64)> = (0..sweep.points.len())
        .map(|i| (at(&sweep, i, "lattice.s11"), at(&sweep, i, "lattice.s22")))
        .collect();
    assert_eq!(
        pairs,
        [(3., 4.), (3., 5.), (3., 6.), (4., 4.), (4., 5.), (4., 6.)]
    );
    // Each point is a validated run with the values set.
    let ModelConfig::Lattice { params, .. } = sweep.points[4].config.model() else {
        panic!("a lattice sweep")
    };
    assert_eq!((params.s(0, 0), params.s(1, 1), params.columns), (4, 5, 60));
}

#[test]
fn points_mode_zips_the_axes_and_linked_keys_move_together() {
    let sweep = parse(&format!(
        "[sweep]
mode = \"points\"
{LATTICE}
[[axis]]
name = \"N\"
keys = [\"lattice.N1\", \"lattice.N2\"]
values = [2, 4, 6]

[[axis]]
key = \"lattice.columns\"
values = [20, 30, 40]
"
    ));
    assert_eq!(sweep.points.len(), 3);
    assert_eq!(
        names(&sweep),
        ["N", "lattice.columns", "lattice.N1", "lattice.N2"]
    );
    for (i, (n, l)) in [(2., 20.), (4., 30.), (6., 40.)].into_iter().enumerate() {
        assert_eq!(sweep.points[i].value(&sweep.columns[0]).as_f64(), Some(n));
        assert_eq!(at(&sweep, i, "lattice.N1"), n);
        assert_eq!(at(&sweep, i, "lattice.N2"), n);
        assert_eq!(at(&sweep, i, "lattice.columns"), l);
    }
}

#[test]
fn explicit_points_set_their_own_keys() {
    let sweep = parse(&format!(
        "{LATTICE}
[[point]]
lattice.s22 = 6

[[point]]
lattice = {{ s11 = 3, s22 = 4 }}
"
    ));
    assert_eq!(sweep.mode, Mode::Points);
    assert_eq!(names(&sweep), ["lattice.s11", "lattice.s22"]);
    // A key a point leaves alone keeps the base's value.
    assert_eq!(at(&sweep, 0, "lattice.s11"), 4.0);
    assert_eq!(at(&sweep, 0, "lattice.s22"), 6.0);
    assert_eq!(at(&sweep, 1, "lattice.s11"), 3.0);
    assert_eq!(at(&sweep, 1, "lattice.s22"), 4.0);
}

#[test]
fn ranges_land_on_their_decimals_and_integer_keys_get_integers() {
    let sweep = parse(&format!(
        "{}
[[axis]]
name = \"delta\"
keys = [\"continuum.theta22\"]
offset = 0.6
from = -0.3
to = 0.3
step = 0.1

[[axis]]
keys = [\"continuum.g12\", \"continuum.g21\"]
from = 0.5
to = 1.0
count = 6
",
        continuum(50, 10.0)
    ));
    let delta = &sweep.axes[0].values;
    let delta: Vec<f64> = delta.iter().map(|v| v.as_float().unwrap()).collect();
    assert_eq!(delta, [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]);
    let theta: Vec<f64> = (0..sweep.points.len())
        .step_by(6)
        .map(|i| at(&sweep, i, "continuum.theta22"))
        .collect();
    assert_eq!(theta, [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]);
    let g: Vec<f64> = (0..6).map(|i| at(&sweep, i, "continuum.g21")).collect();
    assert_eq!(g, [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);

    // Integer ranges stay integers (the lattice refuses 4.0 for a slope), downwards too;
    // `to` is left out when the steps do not land on it.
    let sweep = parse(&format!(
        "{LATTICE}
[[axis]]
key = \"lattice.columns\"
from = 40
to = 10
step = -15

[[axis]]
key = \"lattice.s22\"
from = 3
to = 6
step = 2
"
    ));
    let points: Vec<(f64, f64)> = (0..sweep.points.len())
        .map(|i| {
            (
                at(&sweep, i, "lattice.columns"),
                at(&sweep, i, "lattice.s22"),
            )
        })
        .collect();
    assert_eq!(
        points,
        [
            (40., 3.),
            (40., 5.),
            (25., 3.),
            (25., 5.),
            (10., 3.),
            (10., 5.)
        ]
    );
    assert!(sweep.axes[1].values.iter().all(|v| v.is_integer()));
}

#[test]
fn the_resolved_sweep_reads_back_the_same_and_a_change_is_named() {
    let body = "[sweep]
base = \"examples/fig3a.toml\"

[[axis]]
key = \"lattice.s11\"
from = 3
to = 5
step = 1

[[axis]]
name = \"N\"
keys = [\"lattice.N1\", \"lattice.N2\"]
values = [4, 8]

[output]
pictures = false

[[plot.line]]
x = \"N\"
y = \"wavelength\"
fit = true
";
    let sweep = parse(body);
    assert!(sweep.points.iter().all(|p| !p.config.output().pictures));
    let resolved = sweep.to_toml_string();
    let again = Sweep::parse("resolved.toml", &resolved, Path::new("/nonexistent"))
        .unwrap_or_else(|e| panic!("{e}\n{resolved}"));
    assert_eq!(sweep.difference(&again), None);
    assert_eq!(sweep.plots, again.plots);
    assert_eq!(sweep.points, again.points);

    let changed = parse(&body.replace("values = [4, 8]", "values = [4, 9]"));
    let difference = sweep.difference(&changed).expect("a difference");
    assert!(
        difference.contains("point 1: lattice.N1 is 8 in test.toml and 9 in test.toml"),
        "{difference}"
    );
}

#[test]
fn every_bad_sweep_file_gives_its_stated_error_and_runs_nothing() {
    let files = files_in("tests/inputs/bad-sweeps");
    assert!(files.len() >= 30, "{} files", files.len());
    let dir = scratch("bad");
    let out = dir.join("out");
    for file in files {
        let name = Path::new("tests/inputs/bad-sweeps").join(file.file_name().unwrap());
        let expected = expected_error(&file);
        let error = Sweep::load(&name)
            .err()
            .unwrap_or_else(|| panic!("{} was accepted", name.display()))
            .to_string();
        assert!(
            error.contains(&expected) && error.starts_with(&path(&name)),
            "{}:\n  expected: {expected}\n  got:      {error}",
            name.display()
        );
        let result = strata(&["sweep", &path(&name), "--out", &path(&out)]);
        let stderr = text(&result.stderr);
        assert_eq!(
            result.status.code(),
            Some(1),
            "{}: {stderr}",
            name.display()
        );
        assert!(stderr.contains(&expected), "{}: {stderr}", name.display());
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.exists(), "{}: left {}", name.display(), out.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sweep_whose_point_needs_more_memory_than_any_machine_is_refused_before_it_runs() {
    let dir = scratch("memory");
    let base = root().join("tests/inputs/too-big/continuum-huge-deposit.toml");
    let file = write(
        &dir,
        "huge.toml",
        &format!(
            "[sweep]\nbase = \"{}\"\n\n[[axis]]\nkey = \"continuum.g12\"\nvalues = [0.1, 0.2]\n",
            base.display()
        ),
    );
    // Valid: the sweep file and its points are fine on any machine.
    let sweep = Sweep::load(&file).unwrap_or_else(|e| panic!("{e}"));
    assert!(sweep.check_memory(u64::MAX).is_ok());
    let out = dir.join("out");
    let result = strata(&["sweep", &path(&file), "--out", &path(&out)]);
    let stderr = text(&result.stderr);
    assert!(!result.status.success());
    assert!(
        stderr.contains("point 0 (continuum.g12 = 0.1)") && stderr.contains("would need about"),
        "{stderr}"
    );
    assert!(!out.exists(), "left {}", out.display());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_shards_and_thread_counts_are_refused() {
    let dir = scratch("bad-args");
    let file = write(
        &dir,
        "s.toml",
        &format!("{LATTICE}\n[[axis]]\nkey = \"lattice.s22\"\nvalues = [5]\n"),
    );
    for (args, message) in [
        (&["--shard", "2/2"][..], "shard 2 of 2 does not exist"),
        (&["--shard", "1/0"][..], "shard 1 of 0 does not exist"),
        (&["--shard", "half"][..], "expected K/N"),
        (&["--threads", "0"][..], "--threads 0"),
    ] {
        let mut all = vec!["sweep", file.to_str().unwrap()];
        all.extend_from_slice(args);
        let result = strata(&all);
        assert_eq!(result.status.code(), Some(1));
        assert!(
            text(&result.stderr).contains(message),
            "{}",
            text(&result.stderr)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `sweep.csv` without its last column, `wall_time`.
fn without_timings(folder: &Path) -> String {
    let csv = std::fs::read_to_string(folder.join("sweep.csv")).unwrap();
    assert!(csv.starts_with("point,"), "{csv}");
    assert!(csv.lines().next().unwrap().ends_with(",error,wall_time"));
    csv.lines()
        .map(|line| line.rsplit_once(',').unwrap().0)
        .collect::<Vec<_>>()
        .join("\n")
}

/// The rows of `sweep.csv` as fields (no field of these tests holds a comma).
fn rows(folder: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(folder.join("sweep.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn committed_points(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder.join("points"))
        .map(|entries| {
            entries
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| !n.starts_with('.') && !n.ends_with(".json"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// A continuum sweep of 3 x 3 points over delta and the cross rate, small and quick.
fn small_continuum_sweep(dir: &Path) -> PathBuf {
    write(
        dir,
        "cont.toml",
        &format!(
            "{}
[[axis]]
name = \"delta\"
keys = [\"continuum.theta22\"]
offset = 0.6
values = [-0.3, 0.0, 0.2]

[[axis]]
name = \"g\"
keys = [\"continuum.g12\", \"continuum.g21\"]
values = [0.0, 0.05, 0.1]

[output]
pictures = false

[plot.phase]
x = \"delta\"
y = \"g\"
colour = \"kink_speed\"
",
            continuum(100, 300.0)
        ),
    )
}

#[test]
fn two_shards_merged_equal_the_whole_sweep() {
    let dir = scratch("shards");
    let file = path(&small_continuum_sweep(&dir));
    let whole = dir.join("whole");
    sweep_ok(&[&file, "--out", &path(&whole)]);
    assert_eq!(rows(&whole).len(), 10);
    assert!(whole.join("phase-kink_speed.svg").is_file());

    // Each shard in a folder of its own, as on machines without a shared disk.
    let (a, b) = (dir.join("a"), dir.join("b"));
    let out = sweep_ok(&[
        &file,
        "--out",
        &path(&a),
        "--shard",
        "0/2",
        "--threads",
        "1",
    ]);
    assert!(text(&out.stdout).contains("strata sweep merge"));
    sweep_ok(&[
        &file,
        "--out",
        &path(&b),
        "--shard",
        "1/2",
        "--threads",
        "1",
    ]);
    assert_eq!(
        committed_points(&a),
        ["0000", "0002", "0004", "0006", "0008"]
    );
    assert_eq!(committed_points(&b), ["0001", "0003", "0005", "0007"]);
    assert!(!a.join("sweep.csv").exists(), "a shard writes no sweep.csv");
    let merged = dir.join("merged");
    let out = strata(&[
        "sweep",
        "merge",
        &path(&a),
        &path(&b),
        "--out",
        &path(&merged),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(without_timings(&merged), without_timings(&whole));
    assert!(merged.join("phase-kink_speed.svg").is_file());

    // One shard alone cannot be merged: the other's points are missing.
    let out = strata(&[
        "sweep",
        "merge",
        &path(&a),
        "--out",
        &path(&dir.join("half")),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("4 of 9 points have no result yet (points 1, 3, 5, 7)"),
        "{}",
        text(&out.stderr)
    );
    // Nor the shards of different sweeps.
    let other = write(
        &dir,
        "other.toml",
        &std::fs::read_to_string(&file)
            .unwrap()
            .replace("0.2]", "0.25]"),
    );
    let c = dir.join("c");
    sweep_ok(&[&path(&other), "--out", &path(&c), "--shard", "1/2"]);
    let out = strata(&["sweep", "merge", &path(&a), &path(&c)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("hold different sweeps"),
        "{}",
        text(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_slurm_array_script_runs_as_its_tasks_would() {
    // The commands docs/cluster.md submits, run as Slurm would run them: each array task
    // with its SLURM_ARRAY_TASK_ID, all into one shared folder, then the merge.
    let dir = scratch("slurm");
    let file = path(&small_continuum_sweep(&dir));
    let shared = dir.join("shared");
    let script = |name: &str, args: &[&str], task: Option<usize>| {
        let mut command = Command::new("bash");
        command
            .arg(root().join("examples/cluster").join(name))
            .args(args)
            .current_dir(root())
            .env("STRATA", env!("CARGO_BIN_EXE_strata"))
            .env("SLURM_CPUS_PER_TASK", "1");
        if let Some(task) = task {
            command
                .env("SLURM_ARRAY_TASK_ID", task.to_string())
                .env("SLURM_ARRAY_TASK_COUNT", "3");
        }
        let out = command.output().unwrap();
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
    };
    for task in [2, 0, 1] {
        script("sweep-array.sh", &[&file, &path(&shared)], Some(task));
    }
    assert_eq!(committed_points(&shared).len(), 9);
    script("sweep-merge.sh", &[&path(&shared)], None);
    let whole = dir.join("whole");
    sweep_ok(&[&file, "--out", &path(&whole), "--threads", "2"]);
    assert_eq!(without_timings(&shared), without_timings(&whole));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A lattice sweep of 8 points.
fn lattice_sweep(dir: &Path, extra: &str) -> PathBuf {
    write(
        dir,
        "lat.toml",
        &format!(
            "{LATTICE}
[[axis]]
key = \"lattice.s11\"
values = [3, 5]

[[axis]]
key = \"lattice.s22\"
from = 3
to = 6
step = 1
{extra}"
        ),
    )
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let dir = scratch("threads");
    let file = path(&lattice_sweep(&dir, "\n[plot]\nformat = \"png\"\n"));
    let (one, two) = (dir.join("one"), dir.join("two"));
    sweep_ok(&[&file, "--out", &path(&one), "--threads", "1"]);
    sweep_ok(&[&file, "--out", &path(&two), "--threads", "2"]);
    assert_eq!(without_timings(&one), without_timings(&two));
    let rows = rows(&one);
    assert_eq!(rows.len(), 9);
    assert_eq!(
        rows[0],
        [
            "point",
            "lattice.s11",
            "lattice.s22",
            "status",
            "verdict",
            "wavelength",
            "layer_pairs",
            "kink_speed",
            "segregation_index",
            "steps",
            "error",
            "wall_time"
        ]
    );
    // Large grains rougher (s22 > s11): layers; else segregation (paper section II).
    for row in &rows[1..] {
        let (s11, s22): (u32, u32) = (row[1].parse().unwrap(), row[2].parse().unwrap());
        let expected = if s22 > s11 {
            "stratified"
        } else {
            "segregated"
        };
        assert_eq!(
            (row[3].as_str(), row[4].as_str()),
            ("ok", expected),
            "{row:?}"
        );
    }
    // Pictures are on unless the sweep says otherwise; the plots are PNG as asked.
    assert!(one.join("points/0000/pile.png").is_file());
    let png = std::fs::read(one.join("phase-verdict.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A continuum sweep over the cross rates from 0 to `to` by 0.02, points of about a
/// quarter of a second each, without pictures.
fn slow_sweep(dir: &Path, to: f64) -> PathBuf {
    write(
        dir,
        "slow.toml",
        &format!(
            "{}
[[axis]]
keys = [\"continuum.g12\", \"continuum.g21\"]
from = 0.0
to = {to}
step = 0.02

[output]
pictures = false
",
            continuum(400, 1200.0)
        ),
    )
}

#[test]
fn an_interrupted_sweep_resumes_to_the_same_result() {
    let dir = scratch("interrupt");
    let file = path(&slow_sweep(&dir, 0.18));
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["sweep", &file, "--out", &path(&out), "--threads", "1"])
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while committed_points(&out).len() < 2 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it could be interrupted"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no point finished"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = committed_points(&out).len();
    assert!(
        (2..10).contains(&done),
        "{done} points done at the interruption"
    );
    assert!(!out.join("sweep.csv").exists());

    let resumed = sweep_ok(&[&file, "--out", &path(&out)]);
    let stderr = text(&resumed.stderr);
    assert!(
        stderr.contains(&format!("resuming the sweep in {}: ", out.display()))
            && stderr.contains("of 10 points already done"),
        "{stderr}"
    );
    assert_eq!(committed_points(&out).len(), 10);
    let leftovers: Vec<String> = std::fs::read_dir(out.join("points"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let whole = dir.join("whole");
    sweep_ok(&[&file, "--out", &path(&whole)]);
    assert_eq!(without_timings(&out), without_timings(&whole));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failing_point_is_recorded_and_the_others_finish() {
    let dir = scratch("failing");
    let file = path(&lattice_sweep(&dir, "\n[output]\npictures = false\n"));
    let out = dir.join("out");
    sweep_ok(&[&file, "--out", &path(&out)]);
    assert!(!out.join("points/0000/pile.png").exists());
    let good = without_timings(&out);

    // Point 2's folder cannot be written: its run fails, the others are kept.
    std::fs::remove_dir_all(out.join("points/0002")).unwrap();
    std::fs::write(out.join("points/0002"), "in the way").unwrap();
    let result = strata(&["sweep", &file, "--out", &path(&out)]);
    assert_eq!(result.status.code(), Some(1));
    let stderr = text(&result.stderr);
    assert!(stderr.contains("1 of 8 points failed"), "{stderr}");
    let table = rows(&out);
    assert_eq!(table.len(), 9);
    assert_eq!(table[3][3], "failed");
    assert!(
        table[3][10].contains("points/0002: exists and is not a folder"),
        "{:?}",
        table[3]
    );
    assert!(table.iter().skip(1).filter(|r| r[3] == "ok").count() == 7);
    assert!(out.join("points/0002.failed.json").is_file());

    // Running it again retries the failed point.
    std::fs::remove_file(out.join("points/0002")).unwrap();
    sweep_ok(&[&file, "--out", &path(&out)]);
    assert_eq!(without_timings(&out), good);
    assert!(!out.join("points/0002.failed.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_changed_sweep_is_not_resumed_but_force_starts_afresh() {
    let dir = scratch("changed");
    let file = lattice_sweep(&dir, "");
    let out = dir.join("out");
    sweep_ok(&[&path(&file), "--out", &path(&out)]);

    // New plots need no new runs.
    let body = std::fs::read_to_string(&file).unwrap();
    std::fs::write(
        &file,
        format!("{body}\n[[plot.line]]\nx = \"lattice.s22\"\ny = \"layer_pairs\"\n"),
    )
    .unwrap();
    let again = sweep_ok(&[&path(&file), "--out", &path(&out)]);
    assert!(text(&again.stderr).contains("8 of 8 points already done"));
    assert!(out.join("layer_pairs-vs-lattice.s22.svg").is_file());

    std::fs::write(&file, body.replace("values = [3, 5]", "values = [3, 4]")).unwrap();
    let refused = strata(&["sweep", &path(&file), "--out", &path(&out)]);
    assert_eq!(refused.status.code(), Some(1));
    let stderr = text(&refused.stderr);
    assert!(
        stderr.contains("holds a different sweep (point 4: lattice.s11 is 4 in")
            && stderr.contains("pass --force to start afresh"),
        "{stderr}"
    );
    sweep_ok(&[&path(&file), "--out", &path(&out), "--force"]);
    assert_eq!(rows(&out)[5][1], "4");

    // A folder that is not a sweep's is never replaced.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let refused = strata(&["sweep", &path(&file), "--out", &path(&other), "--force"]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(text(&refused.stderr).contains("not a strata sweep folder"));
    assert!(other.join("notes.txt").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Ctrl-C stops the running points after their step, each with a checkpoint, and starts no
/// more (exit 130); the same command then resumes them and runs the rest, to the result of
/// a sweep never interrupted. Meanwhile a second process is refused the folder, and a lock
/// left by a killed one is cleared.
#[test]
fn ctrl_c_stops_a_sweep_that_resumes_and_a_lock_keeps_one_process_per_folder() {
    let dir = scratch("ctrl-c");
    let file = path(&slow_sweep(&dir, 0.1));
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["sweep", &file, "--out", &path(&out), "--threads", "2"])
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while committed_points(&out).is_empty() {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no point started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = strata(&["sweep", &file, "--out", &path(&out)]);
    let stderr = text(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("another strata sweep"), "{stderr}");
    let interrupted = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    let done = child.wait_with_output().unwrap();
    let stderr = text(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("sweep interrupted"), "{stderr}");
    assert!(!out.join("sweep.csv").exists());
    assert!(!out.join(".lock-all").exists(), "the lock is released");

    std::fs::write(out.join(".lock-all"), "4194302").unwrap();
    let resumed = sweep_ok(&[&file, "--out", &path(&out)]);
    let stderr = text(&resumed.stderr);
    assert!(stderr.contains("removed the stale lock"), "{stderr}");
    let whole = dir.join("whole");
    sweep_ok(&[&file, "--out", &path(&whole)]);
    assert_eq!(without_timings(&out), without_timings(&whole));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `strata sweep --set` changes the base run of every point, not a key an axis sets.
#[test]
fn set_on_a_sweep_applies_to_its_base() {
    let dir = scratch("sweep-set");
    let file = lattice_sweep(&dir, "");
    let file = path(&file);
    let out = dir.join("out");
    sweep_ok(&[&file, "--out", &path(&out), "--set", "stop.steps=77"]);
    for point in committed_points(&out) {
        let summary =
            strata_files::summary::Summary::read(&out.join("points").join(&point)).unwrap();
        assert_eq!(summary.steps(), 77, "point {point}");
    }
    let refused = strata(&[
        "sweep",
        &file,
        "--out",
        &path(&dir.join("no")),
        "--set",
        "lattice.s11=3",
    ]);
    let stderr = text(&refused.stderr);
    assert_eq!(refused.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("an axis sets `lattice.s11`"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}
