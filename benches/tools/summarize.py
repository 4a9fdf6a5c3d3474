#!/usr/bin/env python3
"""Summarise criterion results (target/criterion, or the directory given) as a Markdown
table: median of the per-iteration sample times, and their min–max range over the
samples. `benches/tools/benchmarks.py` reads the same rows through `rows`."""
import json
import os
import sys


def fmt(ns):
    """A duration in nanoseconds with three significant digits and its unit."""
    for unit, f in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= f:
            return f"{ns / f:.3g} {unit}"
    return f"{ns:.3g} ns"


def rows(root):
    """(bench id, median, min, max) per benchmark under `root`, nanoseconds, sorted."""
    out = []
    for dirpath, _, files in os.walk(root):
        if "sample.json" in files and os.path.basename(dirpath) == "new":
            bench = os.path.relpath(os.path.dirname(dirpath), root)
            meta = os.path.join(dirpath, "benchmark.json")
            if os.path.exists(meta):
                bench = json.load(open(meta)).get("full_id", bench)
            s = json.load(open(os.path.join(dirpath, "sample.json")))
            per = sorted(t / i for t, i in zip(s["times"], s["iters"]))
            h = len(per) // 2
            med = per[h] if len(per) % 2 else 0.5 * (per[h - 1] + per[h])
            out.append((bench, med, per[0], per[-1]))
    return sorted(out)


if __name__ == "__main__":
    print("| bench | median | min – max |")
    print("|---|---|---|")
    for b, med, lo, hi in rows(sys.argv[1] if len(sys.argv) > 1 else "target/criterion"):
        print(f"| `{b}` | {fmt(med)} | {fmt(lo)} – {fmt(hi)} |")
