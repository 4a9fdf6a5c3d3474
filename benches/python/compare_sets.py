"""The grid family through stmpc, through pypoman (+ scipy's ConvexHull) and through
polytope (tulip-control), side by side on the same system (issue 15).

Each library computes Tˡ = Pre(Tˡ⁻¹ ⊖ D) ∩ X from stmpc's T⁰ (the same terminal set for
all), its own way: pypoman projects the lifted set {(x, u) : A x + B u ∈ T̃, u ∈ U} onto
x with Bretl's polygon projection (LPs) and scipy's ConvexHull gives the halfspaces;
polytope projects the lifted set with its own routine and reduces. Every set is
compared with stmpc's by support functions in 256 directions (relative to the set's
scale). Optional dependencies, installed beside the package:

    pip install scipy polytope cvxopt "pycddlib<3" && pip install --no-deps pypoman
    python benches/python/compare_sets.py [--sets 40] [--polytope-sets 3]

(polytope takes about half a minute per set here, so it gets fewer sets by default.)
"""

import argparse
import pathlib
import sys
import time

import numpy as np

import stmpc

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from conftest import grid_spec  # noqa: E402

DIRS = np.stack([np.cos(t := np.linspace(0, 2 * np.pi, 256, endpoint=False)), np.sin(t)], axis=1)


def support(A, b, V):
    return (V @ DIRS.T).max(axis=0)


def erode_box(A, b, r):
    """T ⊖ D for the box D = [−r, r]: bᵢ − |aᵢ|·r (exact)."""
    return A, b - np.abs(A) @ r


def lifted(A, b, Ad, Bd, ulo, uhi):
    """{(x, u) : A (Ad x + Bd u) ≤ b, ulo ≤ u ≤ uhi}."""
    m = Bd.shape[1]
    top = np.hstack([A @ Ad, A @ Bd])
    n = Ad.shape[0]
    box = np.vstack([np.hstack([np.zeros((m, n)), np.eye(m)]), np.hstack([np.zeros((m, n)), -np.eye(m)])])
    return np.vstack([top, box]), np.concatenate([b, uhi, -ulo])


def hull_h(V):
    from scipy.spatial import ConvexHull

    h = ConvexHull(V)
    A, b = h.equations[:, :-1], -h.equations[:, -1]
    return A, b, V[h.vertices]


def family_pypoman(T0, Ad, Bd, X, ulo, uhi, r, N):
    import pypoman

    A, b = T0.A, T0.b
    out = []
    for _ in range(N):
        At, bt = erode_box(A, b, r)
        L, c = lifted(At, bt, Ad, Bd, ulo, uhi)
        E = np.zeros((0, L.shape[1]))
        proj = (np.hstack([np.eye(2), np.zeros((2, L.shape[1] - 2))]), np.zeros(2))
        V = np.array(pypoman.project_polytope(proj, (L, c), (E, np.zeros(0)), method="bretl"))
        A1, b1, _ = hull_h(V)
        # ∩ X: the hull of the intersection's vertices (scipy's halfspace intersection)
        from scipy.spatial import HalfspaceIntersection

        Hs = np.vstack([np.hstack([A1, -b1[:, None]]), np.hstack([X.A, -X.b[:, None]])])
        inner = V.mean(axis=0) * 0.0
        hi = HalfspaceIntersection(Hs, inner)
        A, b, Vx = hull_h(hi.intersections)
        out.append(Vx)
    return out


def family_polytope(T0, Ad, Bd, X, ulo, uhi, r, N):
    import polytope as pc

    P = pc.Polytope(T0.A, T0.b)
    Xp = pc.Polytope(X.A, X.b)
    out = []
    for _ in range(N):
        At, bt = erode_box(P.A, P.b, r)
        L, c = lifted(At, bt, Ad, Bd, ulo, uhi)
        pre = pc.projection(pc.Polytope(L, c), [1, 2])
        P = pc.reduce(pre.intersect(Xp))
        out.append(pc.extreme(P))
    return out


def compare(name, fn, ref, args, N):
    try:
        t = time.perf_counter()
        fam = fn(*args, N)
        dt = time.perf_counter() - t
    except Exception as e:  # report, do not hide: the script compares libraries
        print(f"{name}: failed: {type(e).__name__}: {e}")
        return
    worst, equal = 0.0, 0
    for l, V in enumerate(fam, start=1):
        Vr = ref[l].vertices()
        scale = np.abs(Vr).max()
        gap = np.abs(support(None, None, V) - support(None, None, Vr)).max() / scale
        worst = max(worst, gap)
        equal += gap <= 1e-6
    nv = [len(V) for V in fam]
    nr = [len(ref[l].vertices()) for l in range(1, N + 1)]
    print(f"{name}: {N} sets in {dt:.3f} s; {equal}/{N} equal to stmpc's (support gap ≤ 1e-6 of the scale), "
          f"worst relative gap {worst:.2e}; vertices of the last set {nv[-1]} (stmpc {nr[-1]})")
    return dt


def stmpc_time(N, repeat=5):
    spec = grid_spec(N=N)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        d = spec.build()
        times.append(time.perf_counter() - t)
    return d, float(np.median(times))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=40, help="sets for pypoman")
    ap.add_argument("--polytope-sets", type=int, default=3, help="sets for polytope")
    a = ap.parse_args()
    for name, fn, N in (("pypoman + scipy", family_pypoman, a.sets),
                        ("polytope (tulip)", family_polytope, a.polytope_sets)):
        d, t_stmpc = stmpc_time(N)
        sysm = d.system
        print(f"stmpc: {N} sets in {1e3 * t_stmpc:.1f} ms (median of 5 whole designs: checks, LQR, T⁰, family, controller)")
        args = (d.terminal, sysm.A, sysm.B, sysm.X, np.array([-6.0]), np.array([6.0]), np.array([0.05, 0.06]))
        dt = compare(name, fn, d.family, args, N)
        if dt:
            print(f"  {name} / stmpc time: {dt / t_stmpc:.0f}×")


if __name__ == "__main__":
    main()
