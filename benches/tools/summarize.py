#!/usr/bin/env python3
"""Summarise criterion results (target/criterion) as a Markdown table: median of the
per-iteration sample times, and their min–max range over the samples."""
import json, os, sys

root = sys.argv[1] if len(sys.argv) > 1 else "target/criterion"

def fmt(ns):
    for unit, f in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= f:
            return f"{ns / f:.3g} {unit}"
    return f"{ns:.3g} ns"

rows = []
for dirpath, _, files in os.walk(root):
    if "sample.json" in files and os.path.basename(dirpath) == "new":
        bench = os.path.relpath(os.path.dirname(dirpath), root)
        s = json.load(open(os.path.join(dirpath, "sample.json")))
        per = sorted(t / i for t, i in zip(s["times"], s["iters"]))
        med = per[len(per) // 2] if len(per) % 2 else 0.5 * (per[len(per) // 2 - 1] + per[len(per) // 2])
        rows.append((bench, med, per[0], per[-1]))
print("| bench | median | min – max |")
print("|---|---|---|")
for b, med, lo, hi in sorted(rows):
    print(f"| `{b}` | {fmt(med)} | {fmt(lo)} – {fmt(hi)} |")
