"""1,000 vehicles of 50 classes designed on a local Dask cluster (two worker processes),
one task per distinct class, against the same classes designed in this process.

    python python/examples/fleet_dask.py [--workers 2] [--vehicles 1000] [--classes 50]
"""

import argparse
import time

import numpy as np
from dask.distributed import Client, LocalCluster

import stmpc
from stmpc.distributed import classes_of, precompute_fleet


def vehicle_class(k: int, classes: int) -> stmpc.DesignSpec:
    """Class k: a double integrator (position, speed; T_s = 0.1 s) whose disturbance
    bound and input limit vary with k."""
    d = 0.004 + 0.012 * k / max(classes - 1, 1)
    u = 1.0 + 0.5 * (k % 5)
    X = stmpc.Polytope.from_box([-10, -5], [10, 5])
    U = stmpc.Polytope.from_box([-u], [u])
    D = stmpc.Polytope.from_box([-d, -d], [d, d])
    sys = stmpc.System([[1, 0.1], [0, 1]], [[0.005], [0.1]], X, U, D, Ts=0.1)
    return stmpc.DesignSpec(sys, Q=np.eye(2), R=np.eye(1), N=60)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--classes", type=int, default=50)
    a = ap.parse_args()
    classes = [vehicle_class(k, a.classes) for k in range(a.classes)]
    rng = np.random.default_rng(0)
    fleet = {f"vehicle-{i:04d}": classes[rng.integers(a.classes)] for i in range(a.vehicles)}
    print(f"{len(fleet)} vehicles, {len(classes_of(fleet))} distinct classes")

    t = time.perf_counter()
    local = {s.hash: s.build() for s in classes}
    t_local = time.perf_counter() - t

    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        t = time.perf_counter()
        designs = precompute_fleet(fleet, client)
        t_dask = time.perf_counter() - t
        t = time.perf_counter()
        precompute_fleet(fleet, client)  # the futures are gone: computed again
        t_again = time.perf_counter() - t

    same = all(
        all(np.array_equal(P.b, Q.b) for P, Q in zip(d.family, local[spec.hash].family))
        for d, spec in ((designs[v], fleet[v]) for v in fleet)
    )
    sets = sum(len(d.family) for d in {id(d): d for d in designs.values()}.values())
    print(f"in this process: {t_local:.2f} s for {len(classes)} classes ({sets} sets)")
    print(f"on {a.workers} Dask workers: {t_dask:.2f} s end to end (again: {t_again:.2f} s)")
    print(f"every vehicle's family equals its class's local design: {same}")


if __name__ == "__main__":
    main()
