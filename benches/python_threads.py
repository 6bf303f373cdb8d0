"""Runs from Python in threads against one after another, and the delay from Ctrl-C to
KeyboardInterrupt: `python benches/python_threads.py` from the repository root, with the
module installed (`pip install ./python`). Figures: docs/performance.md, "Python"."""
import time, statistics
from concurrent.futures import ThreadPoolExecutor
import strata
cfg = "examples/fig6a.toml"
sets = [{"continuum.cells": 800, "stop.time": 400 + k, "output.pictures": False} for k in range(4)]
def one(s): return strata.run(cfg, set=s).summary["steps"]
serial, threaded = [], []
for rep in range(3):
    t = time.perf_counter(); [one(s) for s in sets]; serial.append(time.perf_counter() - t)
    t = time.perf_counter()
    with ThreadPoolExecutor(2) as pool: list(pool.map(one, sets))
    threaded.append(time.perf_counter() - t)
print("serial", [round(x, 2) for x in serial], "2 threads", [round(x, 2) for x in threaded],
      "speed-up", round(statistics.median(serial) / statistics.median(threaded), 2))
# Ctrl-C latency without out
import os, signal, threading
lat = []
for rep in range(3):
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    t = time.perf_counter(); timer.start()
    try:
        strata.run(cfg, set={"continuum.cells": 1600, "stop.time": 5000, "output.pictures": False})
    except KeyboardInterrupt:
        lat.append(time.perf_counter() - t - 0.3)
print("Ctrl-C to KeyboardInterrupt", [round(x, 3) for x in lat])
