"""Whole-process wall times of stmpc commands, as a user's shell sees them: each command
run `--runs` times, interleaved (one run of each per round, so that a change in the
machine's load touches all alike), into a fresh output directory each run.

    python3 benches/tools/process_time.py --bin target/release/stmpc --runs 30 > times.json

Prints JSON: one entry per command with its argv, median, min and p90 in milliseconds.
"""

import argparse
import json
import shutil
import statistics
import subprocess
import tempfile
import time

GRID = "apps/scenarios/grid.toml"


def commands(bin_):
    """(name, argv with OUT for a fresh directory, what it writes)."""
    return [
        ("startup", [bin_, "--version"], "nothing (the process alone)"),
        ("family npz", [bin_, "family", "--scenario", GRID, "--format", "npz", "--quiet", "--out", "OUT"],
         "family.npz"),
        ("family json", [bin_, "family", "--scenario", GRID, "--quiet", "--out", "OUT"],
         "family.json and family.svg (+ PNG)"),
        ("certify npz", [bin_, "certify", "FILE", "--quiet"], "nothing (the certificate)"),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/stmpc")
    ap.add_argument("--runs", type=int, default=30)
    a = ap.parse_args()
    if a.runs < 1:
        ap.error("--runs must be at least 1")
    keep = tempfile.mkdtemp()
    # the file `certify` reads, written once
    subprocess.run([a.bin, "family", "--scenario", GRID, "--format", "npz", "--quiet", "--out", keep],
                   check=True, capture_output=True)
    cmds = commands(a.bin)
    times = {name: [] for name, _, _ in cmds}
    for _ in range(a.runs):
        for name, argv, _ in cmds:
            out = tempfile.mkdtemp()
            argv = [out if x == "OUT" else f"{keep}/family.npz" if x == "FILE" else x for x in argv]
            t = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            times[name].append(1e3 * (time.perf_counter() - t))
            shutil.rmtree(out)
    shutil.rmtree(keep)
    print(json.dumps([{
        "name": name, "argv": " ".join(argv).replace(a.bin, "stmpc"), "writes": writes, "runs": a.runs,
        "median_ms": statistics.median(times[name]), "min_ms": min(times[name]),
        "p90_ms": sorted(times[name])[int(0.9 * (len(times[name]) - 1))],
    } for name, argv, writes in cmds], indent=1))


if __name__ == "__main__":
    main()
