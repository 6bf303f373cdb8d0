"""The strata Python module: every function, the errors, Ctrl-C, threads, and the identity
with the command line (`STRATA_BIN`, the `strata` binary built by `cargo build --release`)."""

import json
import os
import signal
import subprocess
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
    monkeypatch.chdir(tmp_path)
    run = strata.run(EXAMPLES / "fig3a.toml")
    assert run.folder is None
    assert list(tmp_path.iterdir()) == []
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
        assert without_timings(ours.summary) == without_timings(written)


def test_out_writes_the_run_folder_byte_for_byte(tmp_path):
    ours = strata.run(SMALL, out=tmp_path / "py")
    assert ours.folder is not None
    (tmp_path / "small.toml").write_text(
        (tmp_path / "py" / "config.toml").read_text())
    done = cli("run", tmp_path / "small.toml", "--out", tmp_path / "cli")
    assert done.returncode == 0, done.stderr
    for name in ["pile.npy", "series.csv", "config.toml"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with pytest.raises(RuntimeError, match="--force"):
        strata.run(SMALL, out=tmp_path / "py")
    strata.run(SMALL, out=tmp_path / "py", force=True)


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
    with pytest.raises(TypeError):
        strata.run(SMALL, set={"lattice.N1": object()})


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
    with pytest.raises(TypeError):
        strata.analyze(np.zeros((3, 3), dtype=np.int64))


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
