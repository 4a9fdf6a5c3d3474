"""The traffic manager from Python: the decision is verified (independently here: the
next regions, as Polytopes, pairwise do not intersect)."""

import numpy as np
import pytest

import stmpc
from stmpc import Polytope
from stmpc.tm import Report, decide


def square(cx, cy, r=0.5):
    return Polytope.from_box([cx - r, cy - r], [cx + r, cy + r])


def test_two_requesters_into_one_place_one_is_stopped():
    reports = [
        Report(0, current=square(0, 0), requested=square(1, 0)),
        Report(1, current=square(2.2, 0), requested=square(1.2, 0)),
    ]
    d = decide(reports)
    assert d.go.count(True) == 1 and d.edges == [(0, 1)]
    assert len(d.stopped_by_selection) + len(d.stopped_by_verification) == 1


def test_random_scenes_are_always_safe():
    rng = np.random.default_rng(11)
    for trial in range(40):
        k = 8
        centres = np.stack([np.arange(k) * 3.0, rng.uniform(-0.2, 0.2, k)], axis=1)
        reports = []
        for i, c in enumerate(centres):
            req = square(*(c + rng.uniform(-2.5, 2.5, 2)), r=0.6) if rng.random() < 0.7 else None
            reports.append(Report(i, current=square(*c, r=0.6), requested=req, waited=int(rng.integers(3))))
        for method in ("exact", "greedy"):
            d = decide(reports, d_min=0.0, method=method)
            nxt = [r.requested if g else r.current for r, g in zip(reports, d.go)]
            for i in range(k):
                assert not d.go[i] or reports[i].requested is not None
                for j in range(i + 1, k):
                    assert (nxt[i] & nxt[j]).is_empty(), f"trial {trial} {method}: {i} and {j} collide"


def test_exact_stops_no_more_than_greedy():
    rng = np.random.default_rng(12)
    for _ in range(20):
        reports = [
            Report(i, current=square(3.0 * i, 0), requested=square(3.0 * i + rng.uniform(-3, 3), rng.uniform(-0.5, 0.5)))
            for i in range(6)
        ]
        assert decide(reports, method="exact").go.count(False) <= decide(reports, method="greedy").go.count(False)


def test_the_longest_waiting_goes_first_under_the_fair_rule():
    # o waited 9 steps; a and b could go together instead of o (the fewest stops)
    reports = [
        Report(0, current=square(0, 10), requested=square(0, 0, r=1.5), waited=9),
        Report(1, current=square(-5, -10), requested=square(-1.2, 0)),
        Report(2, current=square(5, -10), requested=square(1.2, 0)),
    ]
    assert decide(reports, rule="seed").go == [False, True, True]
    assert decide(reports).go == [True, False, False]
    assert decide(reports, rule="fair", method="greedy").go == [True, False, False]


def test_bad_input():
    with pytest.raises(ValueError, match="rule: unknown rule"):
        decide([Report(0, current=square(0, 0))], rule="fifo")
    with pytest.raises(ValueError, match="method: unknown rule"):
        decide([Report(0, current=square(0, 0))], method="random")
    with pytest.raises(stmpc.StmpcError, match="d_min"):
        decide([Report(0, current=square(0, 0))], d_min=-1.0)
    with pytest.raises(ValueError, match=r"reports\[0\].current: position coordinates"):
        decide([Report(0, current=Polytope.from_box([0], [1]))])
