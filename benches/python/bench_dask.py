"""Dask where it pays (issue 32): classes that take about a second each, designed in one
process and on a two-worker ``LocalCluster``, side by side in the same run.

The classes are coupled 4-D vehicles (``apps/scenarios/vehicle4_coupled.toml``: drag and a
yaw-rate coupling between the velocity axes, m = 2) under a facet budget of 500, with a
drag, coupling and input limit that vary by class. In one process the classes are designed
one after the other, each design using both cores for its own parallel parts (the engine's
default). On the cluster each worker designs a class on one core (``threads=1`` in the
spec would change its hash, so the workers' pools are sized by ``RAYON_NUM_THREADS=1``).
The families are compared set by set (equal rows).

Run from the repository root with the package installed (``bash .ci/run`` leaves one in
``target/venv``): ``target/venv/bin/python benches/python/bench_dask.py [--classes 8]``.
"""

import argparse
import os
import time

import numpy as np

import stmpc
from stmpc.distributed import precompute_fleet


def vehicle_class(k: int) -> stmpc.DesignSpec:
    """Class k: drag c, yaw-rate coupling w and input limit a vary with k."""
    c = 0.1 + 0.02 * (k % 4)
    w = 0.2 + 0.05 * (k // 4)
    a = 2.0 + 0.25 * (k % 3)
    Ac = [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, -c, w], [0, 0, -w, -c]]
    Bc = [[0, 0], [0, 0], [1, 0], [0, 1]]
    X = stmpc.Polytope.from_box([-20, -20, -5, -5], [20, 20, 5, 5])
    U = stmpc.Polytope.from_box([-a, -a], [a, a])
    D = stmpc.Polytope.from_box([-0.005, -0.005, -0.01, -0.01], [0.005, 0.005, 0.01, 0.01])
    sys = stmpc.System.from_continuous(Ac, Bc, 0.1, X, U, D)
    return stmpc.DesignSpec(sys, Q=np.eye(4), R=np.eye(2), max_sets=30, facet_budget=500)


def equal(d1: stmpc.Design, d2: stmpc.Design) -> bool:
    return len(d1.family) == len(d2.family) and all(
        np.array_equal(p.A, q.A) and np.array_equal(p.b, q.b) for p, q in zip(d1.family, d2.family)
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--classes", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    if a.classes < 1 or a.workers < 1:
        ap.error("--classes and --workers must be at least 1")
    from dask.distributed import Client, LocalCluster

    specs = [vehicle_class(k) for k in range(a.classes)]
    per_class = []
    t = time.perf_counter()
    local = []
    for s in specs:
        t1 = time.perf_counter()
        local.append(s.build())
        per_class.append(time.perf_counter() - t1)
    t_local = time.perf_counter() - t

    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None,
                      env={"RAYON_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
        client.run(lambda: None)  # the workers are up before the clock starts
        t = time.perf_counter()
        remote = precompute_fleet(specs, client)
        t_dask = time.perf_counter() - t

    same = all(equal(d1, d2) for d1, d2 in zip(local, remote))
    sets = sum(len(d.family) for d in local)
    print(f"classes: {a.classes} coupled 4-D vehicles (facet budget 500), {sets} sets in all; "
          f"one class {min(per_class):.2f}-{max(per_class):.2f} s in this process")
    print(f"in this process: {t_local:.2f} s")
    print(f"on {a.workers} Dask workers: {t_dask:.2f} s")
    print(f"speed-up: {t_local / t_dask:.2f}x")
    print(f"families equal: {same}")
    print(f"cores: {os.cpu_count()}")


if __name__ == "__main__":
    main()
