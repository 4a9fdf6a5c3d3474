"""The Python package's targets (issue 15), measured in one run beside the Rust numbers:

* ``controller.step(x)`` from Python: p50 and p99 over 100,000 calls (grid, m = 1);
* ``step_many`` on 10⁶ states of the grid's domain: steps per second (all cores);
* ``design(...)`` of the README's grid family from Python against the same design in
  Rust (``cargo run --release -p stmpc-engine --example design -- --repeat K``), medians.

Run from the repository root with the package installed (``bash .ci/run`` leaves one in
``target/venv``): ``target/venv/bin/python benches/python/bench_stmpc.py``.
"""

import os
import pathlib
import re
import subprocess
import sys
import time

import numpy as np

import stmpc

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from conftest import grid_spec  # noqa: E402


def main(repeat=21):
    spec = grid_spec()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        d = spec.build()
        times.append(time.perf_counter() - t)
    py_ms = 1e3 * float(np.median(times))
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "stmpc-engine", "--example", "design", "--",
         "--repeat", str(repeat)], cwd=ROOT, check=True, capture_output=True, text=True).stdout
    rust_ms = float(re.search(r"median over \d+ builds: ([0-9.]+) ms", out).group(1))
    print(f"design (grid, README): Python {py_ms:.2f} ms, Rust {rust_ms:.2f} ms, ratio {py_ms / rust_ms:.3f}")

    c = d.controller
    x = np.array([150.0, 0.0])
    for _ in range(1000):
        c.step(x)
    ns = np.empty(100_000)
    for i in range(len(ns)):
        t = time.perf_counter_ns()
        c.step(x)
        ns[i] = time.perf_counter_ns() - t
    print(f"step (grid, x = (150, 0), QP mode): p50 {np.percentile(ns, 50) / 1e3:.2f} µs, "
          f"p99 {np.percentile(ns, 99) / 1e3:.2f} µs")
    t0 = np.array([0.0, 0.0])
    for i in range(len(ns)):
        t = time.perf_counter_ns()
        c.step(t0)
        ns[i] = time.perf_counter_ns() - t
    print(f"step (grid, x = 0, terminal mode): p50 {np.percentile(ns, 50) / 1e3:.2f} µs")

    rng = np.random.default_rng(0)
    top = d.family[-1]
    lo, hi = top.bounding_box()
    pts = rng.uniform(lo, hi, size=(3_000_000, 2))
    pts = np.ascontiguousarray(pts[top.contains(pts)][:1_000_000])
    best = []
    for _ in range(3):
        t = time.perf_counter()
        idx, U, modes = c.step_many(pts)
        best.append(time.perf_counter() - t)
    dt = min(best)
    counts = np.bincount(modes, minlength=4)
    print(f"step_many: {len(pts)} states in {dt:.3f} s = {len(pts) / dt / 1e6:.2f} M steps/s "
          f"on {os.cpu_count()} cores (modes {dict(zip(stmpc.MODES, counts.tolist()))})")


if __name__ == "__main__":
    main()
