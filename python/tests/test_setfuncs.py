"""The set computations as functions (pre, robust_pre, reach, mrpi, max_rpi) against
LP feasibility (scipy's linprog), scipy's ConvexHull and the invariance they promise."""

import itertools

import numpy as np
import pytest

import stmpc
from conftest import double_integrator, refused

optimize = pytest.importorskip("scipy.optimize")
spatial = pytest.importorskip("scipy.spatial")

SYS = double_integrator()
A, B = SYS.A, SYS.B
S = stmpc.Polytope.from_box([-1, -0.5], [1, 0.5])
RNG = np.random.default_rng(2)


def reaches(x, target):
    """∃u ∈ U: A x + B u ∈ target, by linprog (U = [−1, 1])."""
    r = optimize.linprog(
        [0.0], A_ub=target.A @ B, b_ub=target.b - target.A @ (A @ x), bounds=[(-1, 1)]
    )
    return r.status == 0


def check_against_lp(ours, target, k=300):
    xs = RNG.uniform([-3, -2], [3, 2], size=(k, 2))
    clear = np.abs((xs @ ours.A.T - ours.b).max(axis=1)) > 1e-6
    inside_x = SYS.X.contains(xs)
    for x, c, ix in zip(xs, clear, inside_x):
        if c:
            assert bool(ours.contains(x)) == (ix and reaches(x, target)), x


def test_pre_is_lp_feasibility():
    check_against_lp(stmpc.pre(S, SYS), S)


def test_robust_pre_is_pre_of_the_pontryagin_difference():
    r = stmpc.robust_pre(S, SYS)
    check_against_lp(r, S - SYS.D)
    assert r == stmpc.pre(S - SYS.D, SYS)
    for method in ["planar", "lifted", "minkowski"]:
        assert stmpc.robust_pre(S, SYS, method=method) == r, method


def test_reach_is_the_hull_of_the_vertex_sums():
    r = stmpc.reach(S, SYS)
    sums = np.array([A @ v + B @ u + d for v, u, d in itertools.product(
        S.vertices(), SYS.U.vertices(), SYS.D.vertices())])
    hull = spatial.ConvexHull(sums)
    assert abs(r.volume() - hull.volume) <= 1e-9 * hull.volume
    for d in RNG.normal(size=(40, 2)):
        assert abs(r.support(d) - (sums @ d).max()) <= 1e-9 * (1 + abs((sums @ d).max()))


def test_reach_of_a_flat_input_map_is_flat():
    X = stmpc.Polytope.from_box([-10, -10], [10, 10])
    zero = stmpc.Polytope.from_box([-1e-300] * 2, [1e-300] * 2)
    sys = stmpc.System(np.zeros((2, 2)), [[1.0], [1.0]], X, stmpc.Polytope.from_box([-1], [1]), zero)
    seg = stmpc.reach(stmpc.Polytope.from_box([-1, -1], [1, 1]), sys)
    assert seg.contains([0.5, 0.5]) and not seg.contains([0.5, 0.4])


def invariant(f, ak, d):
    """A_K F ⊕ D ⊆ F, at the vertices."""
    return all(f.contains(ak @ v + w) for v in f.vertices() for w in d.vertices())


def test_mrpi_is_invariant_and_is_the_designs():
    des = stmpc.design(SYS, terminal="mrpi", N=1)
    f = stmpc.mrpi(SYS, des.K)
    ak = A + B @ des.K
    assert invariant(f, ak, SYS.D) and f >= SYS.D
    assert f == des.terminal
    for tight in [stmpc.mrpi(SYS, des.K, alpha_target=0.01), stmpc.mrpi(SYS, des.K, epsilon=1e-3)]:
        assert invariant(tight, ak, SYS.D) and tight >= SYS.D


def test_max_rpi_is_invariant_admissible_and_is_the_designs():
    des = stmpc.design(SYS, terminal="max_rpi", N=1)
    o = stmpc.max_rpi(SYS, des.K)
    ak = A + B @ des.K
    assert invariant(o, ak, SYS.D) and SYS.X >= o
    assert all(SYS.U.contains(des.K @ v) for v in o.vertices())
    assert o == des.terminal
    small = stmpc.max_rpi(SYS, des.K, region=S)
    assert S >= small and o >= small and invariant(small, ak, SYS.D)


def test_bad_arguments_are_refused_by_name():
    k = stmpc.design(SYS, N=1).K
    box3 = stmpc.Polytope.from_box([-1] * 3, [1] * 3)
    for f in (stmpc.pre, stmpc.robust_pre, stmpc.reach):
        assert "S" in refused(f, box3, SYS)
        assert "S" in refused(f, "S", SYS)
        assert "system" in refused(f, S, object())
    assert "method" in refused(stmpc.robust_pre, S, SYS, method="bogus")
    assert "StmpcError" in refused(stmpc.robust_pre, stmpc.Polytope.from_box([-0.005] * 2, [0.005] * 2), SYS)
    assert "unbounded" in refused(stmpc.reach, stmpc.Polytope([[1.0, 0.0]], [1.0]), SYS)
    for f in (stmpc.mrpi, stmpc.max_rpi):
        assert "K" in refused(f, SYS, np.zeros((2, 2)))
        assert "K" in refused(f, SYS, [[float("nan"), 0.0]])
        assert "K" in refused(f, SYS, [[1j, 0.0]])
        assert "system" in refused(f, object(), k)
        try:  # a huge gain: an error or a (thin) set, never a panic
            f(SYS, [[1e308, 1e308]])
        except Exception:  # noqa: BLE001
            pass
    refused(stmpc.mrpi, SYS, np.zeros((1, 2)) + [[1.0, 5.0]])  # unstable closed loop
    for bad in [0.0, -1.0, 1.0, float("nan"), float("inf"), -float("inf"), 1e308]:
        assert "alpha" in refused(stmpc.mrpi, SYS, k, alpha_target=bad), bad
    for bad in [0.0, -1.0, float("nan"), float("inf"), -float("inf")]:
        assert "epsilon" in refused(stmpc.mrpi, SYS, k, epsilon=bad), bad
    for bad in [0, -1, 2**70, float("nan"), "3"]:
        refused(stmpc.mrpi, SYS, k, s_max=bad)
    for bad in [0, -1, 2**70, float("nan")]:
        refused(stmpc.max_rpi, SYS, k, max_iter=bad)
    assert "region" in refused(stmpc.max_rpi, SYS, k, region=box3)


def test_the_family_is_the_designs_and_the_recursion_of_robust_pre():
    import pickle

    des = stmpc.design(SYS, N=8)
    fam = stmpc.controllable_family(SYS, des.terminal, N=8)
    assert fam.N == 8 and fam.status == des.status and fam.nested
    assert all(a == b for a, b in zip(fam.sets, des.family))
    assert all(a == b for a, b in zip(fam.targets, des.targets))
    for lo, hi in zip(fam.sets[:3], fam.sets[1:4]):
        assert hi == stmpc.robust_pre(lo, SYS)
    again = pickle.loads(pickle.dumps(fam))
    assert again.N == fam.N and all(a == b for a, b in zip(again.sets, fam.sets))
    assert "Family(n=2, N=8" in repr(again)
    seen = []
    stopped = stmpc.controllable_family(
        SYS, des.terminal, N=8, progress=lambda i, f, s: seen.append(i) or i < 3)
    assert stopped.status == "interrupted" and stopped.N == 3 and seen[-1] == 3
    # with a margin δ, the sets are those of the design with the same margin (and D + δ)
    des_m = stmpc.design(SYS, N=3, disturbance_margin=0.002)
    fam_m = stmpc.controllable_family(SYS, des_m.terminal, N=3, disturbance_margin=0.002)
    assert fam_m.N == 3 and all(a == b for a, b in zip(fam_m.sets, des_m.family))
    plain = stmpc.controllable_family(SYS, des_m.terminal, N=3)
    assert fam_m.sets[3] <= plain.sets[3] and not plain.sets[3] <= fam_m.sets[3]


def test_the_family_refuses_bad_arguments_by_name():
    t0 = stmpc.design(SYS, N=1).terminal
    cf = stmpc.controllable_family
    assert "T0" in refused(cf, SYS, stmpc.Polytope.from_box([-1] * 3, [1] * 3), N=2)
    assert "T0" in refused(cf, SYS, "T0", N=2)
    assert "system" in refused(cf, object(), t0, N=2)
    for bad in [0, -1, float("nan"), float("inf"), -float("inf")]:
        assert "time_budget_s" in refused(cf, SYS, t0, N=2, time_budget_s=bad)
    for bad in [0, -1, 2**70, float("nan"), "2"]:
        refused(cf, SYS, t0, N=bad)
    assert "N" in refused(cf, SYS, t0, N=2, max_sets=2)
    assert "method" in refused(cf, SYS, t0, N=2, method="bogus")
    assert "bogus" in refused(cf, SYS, t0, N=2, bogus=1)
    for bad in [-1.0, float("nan"), float("inf"), 1e308]:
        assert "disturbance_margin" in refused(cf, SYS, t0, N=2, disturbance_margin=bad)
    with pytest.raises(ZeroDivisionError):
        cf(SYS, t0, N=3, progress=lambda i, f, s: 1 / 0)
