"""The strata Python module: every function, the errors, Ctrl-C, threads, and the identity
with the command line (`STRATA_BIN`, the `strata` binary built by `cargo build --release`)."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import strata

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
BIN = os.environ.get("STRATA_BIN", str(ROOT / "target" / "release" / "strata"))

# A small lattice run, as a dict shaped like the TOML.
SMALL = {
    "lattice": {
        "columns": 60, "regime": "thick", "N1": 4, "N2": 4, "epsilon": 1,
        "s11": 4, "s12": 7, "s21": 2, "s22": 5, "substrate": 1, "boundary": "wall",
    },
    "stop": {"steps": 400},
    "output": {"pictures": False},
}


def cli(*args):
    """Runs the command line; returns its completed process."""
    assert Path(BIN).is_file(), f"{BIN}: build it with cargo build --release, or set STRATA_BIN"
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, cwd=ROOT)


def without_timings(summary):
    return {k: v for k, v in summary.items()
            if k not in ("wall_time", "simulation_time", "command", "config_file", "date")}


def test_run_of_a_path_leaves_nothing_behind(tmp_path, monkeypatch):
    # Neither where it runs nor in the temporary folder: the run is kept in memory.
    (tmp_path / "cwd").mkdir()
    (tmp_path / "tmp").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    seen = []  # what the temporary folder held while the run went on, and at its stop
    run = strata.run(EXAMPLES / "fig3a.toml",
                     progress=lambda p: seen.append(list((tmp_path / "tmp").iterdir())))
    assert run.folder is None
    assert seen and all(listing == [] for listing in seen)
    assert sorted(tmp_path.rglob("*")) == [tmp_path / "cwd", tmp_path / "tmp"]
    # Nothing drawn: fig3a.toml asks for pictures and an animation, which only a folder gets.
    assert run.summary["files"] == [] and "picture" not in run.summary
    assert "frames" not in run.summary
    assert run.summary["verdict"] == "stratified"
    assert run.pile.dtype == np.uint8 and run.pile.ndim == 2
    assert run.pile.shape[1] == 200
    assert run.deposit is None and run.profile is None
    assert set(run.series) == {"step", "front"}
    assert len(run.series["step"]) == run.summary["steps"]


def test_the_arrays_and_summary_are_the_command_lines(tmp_path):
    for example, array in [("fig3a", "pile.npy"), ("fig6a", "deposit.npy")]:
        done = cli("run", EXAMPLES / f"{example}.toml", "--out", tmp_path / example,
                   "--set", "output.pictures=false")
        assert done.returncode == 0, done.stderr
        ours = strata.run(EXAMPLES / f"{example}.toml", set={"output.pictures": False})
        theirs = np.load(tmp_path / example / array)
        mine = ours.pile if array == "pile.npy" else ours.deposit
        assert mine.dtype == theirs.dtype and mine.shape == theirs.shape
        assert mine.tobytes() == theirs.tobytes()
        written = json.loads((tmp_path / example / "summary.json").read_text())
        # The same summary, but for the files: a run kept in memory wrote none.
        assert ours.summary["files"] == []
        assert without_timings(ours.summary) == {**without_timings(written), "files": []}


def test_out_writes_the_run_folder_byte_for_byte(tmp_path):
    ours = strata.run(SMALL, out=tmp_path / "py")
    assert ours.folder is not None
    (tmp_path / "small.toml").write_text(
        (tmp_path / "py" / "config.toml").read_text())
    done = cli("run", tmp_path / "small.toml", "--out", tmp_path / "cli")
    assert done.returncode == 0, done.stderr
    for name in ["pile.npy", "series.csv", "config.toml"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    strata.run(SMALL, out=tmp_path / "py", force=True)


def test_an_existing_folder_raises_file_exists_error_in_python_terms(tmp_path):
    strata.run(SMALL, out=tmp_path / "a")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    (tmp_path / "file").write_text("a file")
    for target in ["a", "other", "file"]:
        with pytest.raises(FileExistsError) as error:
            strata.run(SMALL, out=tmp_path / target)
        message = str(error.value)
        assert "--force" not in message and "--out" not in message, message
        if target != "file":
            assert "force=True" in message, message
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"


def test_run_folder_is_a_path_and_series_steps_are_integers(tmp_path):
    run = strata.run(SMALL, out=tmp_path / "a")
    assert isinstance(run.folder, Path) and run.folder == tmp_path / "a"
    assert strata.load(tmp_path / "a").folder == tmp_path / "a"
    assert run.series["step"].dtype == np.int64
    assert run.series["front"].dtype == np.int64
    assert run.series["step"].tolist() == list(range(1, 401))
    continuum = strata.run(EXAMPLES / "fig6a.toml", set={"continuum.cells": 50, "stop.time": 5})
    assert continuum.series["t"].dtype == np.float64


def test_load_gives_the_same_run(tmp_path):
    written = strata.run(EXAMPLES / "fig6a.toml", out=tmp_path / "c",
                         set={"continuum.cells": 100, "stop.time": 100})
    loaded = strata.load(tmp_path / "c")
    assert loaded.summary == written.summary
    assert np.array_equal(loaded.deposit, written.deposit, equal_nan=True)
    assert set(loaded.profile) == {"x", "h", "R1", "R2", "phi1", "theta"}
    assert len(loaded.profile["x"]) == 100
    assert set(loaded.series) == {"t", "front", "segregation_front"}


def test_set_overrides_keys_of_every_kind():
    run = strata.run(SMALL, set={"lattice.N1": 2, "stop.steps": 123, "lattice.regime": "thin"})
    config = run.summary["config"]
    assert config["lattice"]["N1"] == 2
    assert config["lattice"]["regime"] == "thin"
    assert run.summary["steps"] == 123


def test_a_toml_string_is_a_configuration():
    text = (EXAMPLES / "fig3b.toml").read_text()
    resolved = strata.check(text, set={"stop.max_height": 50})
    assert resolved["stop"]["max_height"] == 50
    assert resolved["lattice"]["columns"] == 200


def test_bad_configurations_raise_config_error_naming_the_key():
    with pytest.raises(strata.ConfigError, match="N1") as error:
        strata.run(SMALL, set={"lattice.N1": -1})
    assert isinstance(error.value, ValueError)
    with pytest.raises(strata.ConfigError, match="colums"):
        strata.check({**SMALL, "lattice": {**SMALL["lattice"], "colums": 3}})
    with pytest.raises(strata.ConfigError, match="no-such-file.toml"):
        strata.run("no-such-file.toml")
    with pytest.raises(TypeError, match="lattice.N1"):
        strata.run(SMALL, set={"lattice.N1": object()})


def test_python_values_that_no_run_file_holds_are_named():
    # A key that is not a string: named, with the table and what keys are.
    with pytest.raises(TypeError, match=r"key 1 in `lattice` is of type int: the keys .* strings"):
        strata.check({"lattice": {1: 2}, "stop": {"steps": 5}})
    # An integer beyond 64 bits: the key and its range, from the run file's keys.
    with pytest.raises(strata.ConfigError,
                       match=r"key `lattice.columns`: 10{30} is out of range: an integer "
                             r"from 2 to 100000000"):
        strata.check({**SMALL, "lattice": {**SMALL["lattice"], "columns": 10**30}})
    with pytest.raises(strata.ConfigError, match=r"`lattice.N1`.*from 0 to 1000000"):
        strata.check(SMALL, set={"lattice.N1": -10**30})
    # An empty path.
    for empty in ["", " "]:
        with pytest.raises(strata.ConfigError, match="an empty path; give a path to a run file"):
            strata.run(empty)


def test_set_takes_key_value_strings_as_the_command_line_does():
    by_dict = strata.check(SMALL, set={"lattice.N1": 2, "stop.steps": 123})
    assert strata.check(SMALL, set=["lattice.N1=2", "stop.steps=123"]) == by_dict
    assert strata.check(SMALL, set=("lattice.N1=2", "stop.steps = 123")) == by_dict
    assert strata.check(SMALL, set="stop.steps=123")["stop"]["steps"] == 123
    with pytest.raises(TypeError, match=r"'lattice.N1' is not a \"key=value\" string"):
        strata.check(SMALL, set=["lattice.N1"])
    with pytest.raises(TypeError, match=r"set: of type int; set= takes a dict"):
        strata.check(SMALL, set=5)
    # The library's messages say set=, not --set.
    with pytest.raises(strata.ConfigError) as error:
        strata.check(SMALL, set=["lattice.N1=-1"])
    assert "--set" not in str(error.value) and "(set lattice.N1)" in str(error.value)
    with pytest.raises(strata.ConfigError) as error:
        strata.check(SMALL, set=["lattice..N1=1"])
    assert str(error.value).startswith('set "lattice..N1=1": ')


def test_analyze_a_folder_a_file_and_an_array(tmp_path):
    run = strata.run(EXAMPLES / "fig3a.toml", out=tmp_path / "a")
    by_folder = strata.analyze(tmp_path / "a")
    by_array = strata.analyze(run.pile)
    done = cli("analyze", tmp_path / "a")
    assert done.returncode == 0, done.stderr
    assert by_folder == json.loads(done.stdout)
    assert by_array["verdict"] == by_folder["verdict"] == "stratified"
    assert by_array["wavelength"] == by_folder["wavelength"]
    deposit = strata.run(EXAMPLES / "fig6b.toml", set={"continuum.cells": 100}).deposit
    assert strata.analyze(deposit)["model"] == "continuum"
    with pytest.raises(TypeError, match="int64"):
        strata.analyze(np.zeros((3, 3), dtype=np.int64))


def same_analysis(a, b):
    """Whether two analyses agree: the verdict and every number (NaN as NaN)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_analyze_reads_every_layout_numpy_hands_over():
    pile = strata.run(EXAMPLES / "fig3a.toml").pile
    deposit = strata.run(EXAMPLES / "fig6a.toml", set={"continuum.cells": 100}).deposit
    for array in (pile, deposit):
        c_ordered = strata.analyze(array)
        wide = np.zeros((array.shape[0], 2 * array.shape[1]), dtype=array.dtype)
        wide[:, ::2] = array
        for other in (np.asfortranarray(array), array.astype(array.dtype.newbyteorder(">")),
                      wide[:, ::2]):
            assert same_analysis(strata.analyze(other), c_ordered)
        for view in (array[::2], array[:, ::-1], array[:, 1::3]):
            assert same_analysis(strata.analyze(view),
                                 strata.analyze(np.ascontiguousarray(view)))
    assert strata.analyze(np.asfortranarray(pile))["verdict"] == "stratified"
    assert strata.analyze(np.asfortranarray(deposit))["verdict"] == c_ordered["verdict"]


def test_analysis_errors_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match=r"the array: an array of shape \[5\], not \[rows, "):
        strata.analyze(np.zeros(5, dtype=np.uint8))
    np.save(tmp_path / "codes.npy", np.zeros((3, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="codes.npy: not a pile or deposit array"):
        strata.analyze(tmp_path / "codes.npy")
    with pytest.raises(FileNotFoundError, match="no such file or folder"):
        strata.analyze(tmp_path / "absent")


def test_theory_is_strata_theory_json():
    ours = strata.theory(EXAMPLES / "continuum-thin-segregated.toml")
    done = cli("theory", EXAMPLES / "continuum-thin-segregated.toml", "--json")
    assert done.returncode == 0, done.stderr
    theirs = json.loads(done.stdout)
    assert ours.keys() == theirs.keys()
    assert ours["model"] == "continuum"
    assert strata.theory()["model"] == "experiment"
    assert strata.theory(EXAMPLES / "fig3a.toml", v_up=0.26)["model"] == "lattice"


def test_a_lattice_stepped_from_python_is_the_run():
    sim = strata.Lattice(SMALL)
    assert sim.steps == 0 and not sim.done
    sim.step(150)
    sim.step(250)
    assert sim.steps == 400 and sim.done
    assert sim.heights.dtype == np.uint32 and sim.heights.shape == (60,)
    assert sim.rolling.shape == (60, 2)
    run = strata.run(SMALL)
    assert sim.pile.tobytes() == run.pile.tobytes()
    assert int(sim.heights[0]) == run.summary["pile"]["height_at_column_1"]
    with pytest.raises(strata.ConfigError):
        strata.Lattice(EXAMPLES / "fig6a.toml")


def test_a_lattice_stepped_from_python_stops_at_its_stop():
    config = {**SMALL, "stop": {"max_height": 40}}
    run = strata.run(config)
    sim = strata.Lattice(config)
    while not sim.done:
        sim.step(200)
    assert int(sim.heights[0]) == run.summary["pile"]["height_at_column_1"] == 40
    assert sim.steps == run.summary["steps"]
    assert sim.pile.tobytes() == run.pile.tobytes()
    assert sim.step(100) == run.summary["steps"] and sim.step() == run.summary["steps"]
    # A stop by steps, in one call.
    sim = strata.Lattice(SMALL)
    assert sim.step(10**6) == 400 and sim.done
    assert sim.step(0) == 400


def test_step_counts_below_zero_are_refused():
    for sim in (strata.Lattice(SMALL), strata.Continuum(EXAMPLES / "fig6a.toml")):
        with pytest.raises(ValueError, match="steps must be >= 0, not -1"):
            sim.step(-1)
        assert sim.steps == 0
    assert "time reached" in strata.Continuum.time.__doc__
    assert "steps taken" in strata.Continuum.steps.__doc__.lower()
    assert "none past the configuration's stop" in strata.Lattice.step.__doc__


def test_three_species_from_python():
    sim = strata.Lattice(EXAMPLES / "ternary.toml", set={"lattice.columns": 40})
    sim.step(300)
    assert sim.rolling.shape == (40, 3)
    codes = set(np.unique(sim.pile).tolist())
    assert codes <= {0, 1, 2, 3, 4} and {1, 2, 3, 4} <= codes
    run = strata.run(EXAMPLES / "ternary.toml", set={"lattice.columns": 40, "stop.steps": 300})
    assert run.pile.tobytes() == sim.pile.tobytes()
    assert set(run.summary["grains"]["poured"]) == {"1", "2", "3"}


def test_a_continuum_stepped_from_python():
    sim = strata.Continuum(EXAMPLES / "fig6a.toml", set={"continuum.cells": 50, "stop.time": 5})
    while not sim.done:
        sim.step(100)
    assert sim.time == 5
    for field in (sim.x, sim.h, sim.R1, sim.R2, sim.phi1):
        assert field.shape == (50,) and field.dtype == np.float64
    assert sim.deposit.shape[1] == 50
    run = strata.run(EXAMPLES / "fig6a.toml", set={"continuum.cells": 50, "stop.time": 5})
    assert np.array_equal(sim.h, run.profile["h"])


# A continuum run of about 0.3 s, and a longer one (1 s on a 2-core machine).
BRIEF = {"continuum.cells": 400, "stop.time": 1000, "output.pictures": False}
LONG = {**BRIEF, "stop.time": 5000}


def test_a_progress_callable_is_told_where_the_run_is():
    seen = []
    run = strata.run(EXAMPLES / "fig6a.toml", set=BRIEF, progress=seen.append)
    assert len(seen) >= 2 and all(isinstance(p, strata.Progress) for p in seen)
    fractions = [p.fraction for p in seen]
    assert fractions == sorted(fractions) and 0 < fractions[0] < 1 and fractions[-1] == 1
    assert [p.time for p in seen] == sorted(p.time for p in seen)
    assert all(p.step is None and p.time == pytest.approx(p.fraction * 1000) for p in seen[:-1])
    assert seen[-1].time == run.summary["time"] == 1000 and seen[-1].left == 0
    assert seen[0].rate > 0 and seen[0].detail.startswith("t = ")
    # A lattice: steps, from the run's own estimate of the work done.
    seen.clear()
    run = strata.run(SMALL, set={"stop.steps": 200_000}, progress=seen.append)
    assert all(isinstance(p.step, int) and p.time is None for p in seen)
    assert [p.step for p in seen] == sorted(p.step for p in seen)
    assert seen[-1].step == 200_000 and seen[-1].fraction == 1
    assert seen[-1].detail == f"step 200000, h1 = {run.summary['pile']['height_at_column_1']}"


def test_an_exception_from_the_progress_callable_stops_the_run(tmp_path):
    def enough(progress):
        raise ArithmeticError(f"enough at {progress.fraction:.2f}")
    started = time.monotonic()
    with pytest.raises(ArithmeticError, match="enough at"):
        strata.run(EXAMPLES / "fig6a.toml", set=LONG, out=tmp_path / "cut", progress=enough)
    assert time.monotonic() - started < 1.0
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert summary["stop_reason"] == "interrupted"
    with pytest.raises(TypeError, match="progress: 'yes'"):
        strata.run(SMALL, progress="yes")


def test_a_run_shows_its_progress_unless_progress_is_false(capsys, monkeypatch):
    # Runs under a second show nothing.
    strata.run(EXAMPLES / "fig6a.toml", set=BRIEF)
    assert capsys.readouterr().err == ""
    # The others a line on stderr (every few seconds where it is not a terminal).
    from strata import _progress
    monkeypatch.setattr(_progress, "QUIET_FOR", 0.0)
    strata.run(EXAMPLES / "fig6a.toml", set=BRIEF)
    shown = capsys.readouterr().err.splitlines()
    assert shown[0].startswith("strata: continuum run: ") and "% after " in shown[0], shown
    assert "time units/s" in shown[0] and "to the stop" in shown[0], shown
    assert shown[-1].startswith("strata: continuum run: done in "), shown
    assert shown[-1].endswith("(t = 1000.0; banded)"), shown
    strata.run(EXAMPLES / "fig6a.toml", set=BRIEF, progress=False)
    assert capsys.readouterr().err == ""


def test_in_a_notebook_without_ipywidgets_the_progress_is_a_text_updated_in_place(monkeypatch):
    import types
    from strata import _progress
    shown = []

    class Handle:
        def update(self, text):
            shown.append(text)

    ipython = types.ModuleType("IPython")
    ipython.get_ipython = lambda: types.SimpleNamespace(kernel=object())
    display = types.ModuleType("IPython.display")
    display.display = lambda obj, display_id=False: Handle()
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    monkeypatch.setitem(sys.modules, "ipywidgets", None)
    shower = _progress.reporter(None, "lattice")
    shower.update(0.5, 1000.0, 2.0, 500.0, 2.0, "step 1000, h1 = 30")
    shower.close({"steps": 2000, "pile": {"height_at_column_1": 40}, "verdict": "stratified"})
    assert shown[0].startswith("[" + "#" * 15 + "-" * 15 + "] strata: lattice run:  50%")
    assert "step 2000, h1 = 40; stratified" in shown[-1]


def interrupted_after(seconds, **kwargs):
    """Runs a long continuum run, sends Ctrl-C after `seconds`; returns the delay from the
    signal to KeyboardInterrupt."""
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    started = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        strata.run(EXAMPLES / "fig6a.toml",
                   set={"continuum.cells": 1600, "stop.time": 5000, "output.pictures": False},
                   **kwargs)
    return time.monotonic() - started - seconds


def test_ctrl_c_raises_keyboard_interrupt_within_a_fraction_of_a_second(tmp_path):
    waited = interrupted_after(0.5)
    assert waited < 0.3, f"{waited:.2f} s from Ctrl-C to KeyboardInterrupt"
    # The next run is not stopped by the old interruption.
    assert strata.run(SMALL).summary["steps"] == 400
    # With a folder: what was reached, and a checkpoint to resume from.
    waited = interrupted_after(0.5, out=tmp_path / "cut")
    assert waited < 1.0, f"{waited:.2f} s from Ctrl-C to KeyboardInterrupt"
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert summary["stop_reason"] == "interrupted"
    assert (tmp_path / "cut" / "checkpoint.strata").is_file()


def test_threads_run_at_once():
    from concurrent.futures import ThreadPoolExecutor
    configs = [{**SMALL, "stop": {"steps": 3000 + k}} for k in range(4)]
    with ThreadPoolExecutor(4) as pool:
        runs = list(pool.map(strata.run, configs))
    assert [r.summary["steps"] for r in runs] == [3000, 3001, 3002, 3003]


def test_help_shows_docstrings():
    assert "ConfigError" in strata.run.__doc__
    assert "stepped from Python" in strata.Lattice.__doc__
    assert strata.__version__


def test_colours_are_the_command_lines_by_cell_code(tmp_path):
    two = strata.colours()
    assert two.dtype == np.uint8 and two.shape == (6, 3)
    # Empty, small, large, substrate, rolling small, rolling large: the pure colours of
    # pile.png and dynamics.gif.
    assert two[0].tolist() == [255, 255, 255]
    assert two[1].tolist() == [160, 160, 160] and two[2].tolist() == [0, 0, 0]
    assert strata.colours(3).shape == (8, 3)
    # output.annotate = false: pile.png is the bare picture; annotated, it is framed.
    sizes = {}
    for annotate in (False, True):
        run = strata.run(EXAMPLES / "fig3b.toml", out=tmp_path / str(annotate),
                         set={"stop.steps": 40, "output.annotate": annotate})
        ihdr = (tmp_path / str(annotate) / "pile.png").read_bytes()[16:24]
        size = (int.from_bytes(ihdr[:4], "big"), int.from_bytes(ihdr[4:], "big"))
        assert size == (run.summary["picture"]["width"], run.summary["picture"]["height"])
        sizes[annotate] = size
    assert sizes[True][0] > sizes[False][0] and sizes[True][1] > sizes[False][1]
    for bad in (1, 10):
        with pytest.raises(ValueError, match="species"):
            strata.colours(bad)
