"""Wrong dimensions, hostile numbers and endless files: every entry point raises a
ValueError or a stmpc.StmpcError (both `Exception`s), never pyo3's PanicException (a
`BaseException` that `except Exception` misses)."""

import os
import sys

import numpy as np
import pytest

import stmpc
from conftest import double_integrator

BOX1 = stmpc.Polytope.from_box([-1], [1])
BOX3 = stmpc.Polytope.from_box([-1, -1, -1], [1, 1, 1])


def refused(f, *args, **kw):
    """`f(*args, **kw)` raises an Exception (ValueError or stmpc.StmpcError); a
    BaseException that is not an Exception (a PanicException) fails the test."""
    try:
        f(*args, **kw)
    except (ValueError, stmpc.StmpcError) as e:
        return str(e)
    except BaseException as e:  # noqa: BLE001 — the point of the test
        kind = type(e).__name__
        pytest.fail(f"{f.__name__}{args}: {kind}, not a ValueError or stmpc.StmpcError: {e}")
    pytest.fail(f"{f.__name__}{args} {kw}: accepted")


def test_the_design_refuses_wrong_dimensions_by_name():
    sys2 = double_integrator()
    design = stmpc.design
    assert "require" in refused(design, sys2, N=3, require=BOX1)
    assert "require" in refused(design, sys2, N=3, require=BOX3)
    assert "x_eq" in refused(design, sys2, N=3, equilibrium=([0.0], [0.0]))
    assert "u_eq" in refused(design, sys2, N=3, equilibrium=([0.0, 0.0], [0.0, 0.0]))
    assert "terminal" in refused(design, sys2, N=3, terminal=BOX3)
    assert "K" in refused(design, sys2, N=3, K=np.zeros((2, 2)))
    assert "Q" in refused(design, sys2, N=3, Q=np.eye(3))
    assert "R" in refused(design, sys2, N=3, R=np.eye(2))
    assert "contains" in refused(design, sys2, N=3, contains=[[0.1]])
    for bad in [0, -1, float("nan"), float("inf"), -float("inf")]:
        assert "time_budget_s" in refused(design, sys2, N=3, time_budget_s=bad)
    for bad in [0, 1, 3]:
        assert "facet_budget" in refused(design, sys2, N=3, facet_budget=bad)
    assert "vertex_budget" in refused(design, sys2, N=3, vertex_budget=10)
    assert "inner" in refused(design, sys2, N=3, facet_budget=8, inner="bogus")


@pytest.mark.parametrize("budget", [1e308, 9.3e18, 2.0**63, sys.float_info.max])
def test_a_time_budget_beyond_the_clock_is_no_deadline(budget):
    d = stmpc.design(double_integrator(), N=3, time_budget_s=budget)
    assert (d.N, d.status) == (3, "reached_n")


def test_the_controller_refuses_wrong_lengths(di):
    c = di.controller
    for x in [[], [0.1], [0.1, 0.0, 0.0], np.zeros((2, 2))]:
        msg = refused(c.step, x)
        assert "state" in msg or "x: expected a vector" in msg, msg
        assert "x" in refused(c.index, x)
    assert "X" in refused(c.step_many, np.zeros((4, 3)))
    s = di.system
    assert "x" in refused(s.step, [0.0], [0.0])
    assert "u" in refused(s.step, [0.0, 0.0], [0.0, 0.0])
    assert "d" in refused(s.step, [0.0, 0.0], [0.0], [0.0])


def test_damaged_npz_bytes_are_errors(di):
    b = di.to_npz()
    for cut in [0, 1, 10, len(b) // 3, len(b) - 1]:
        refused(stmpc.Design.from_npz, b[:cut])
    flipped = bytearray(b)
    flipped[len(b) // 2] ^= 0xFF
    try:
        stmpc.Design.from_npz(bytes(flipped))
    except (ValueError, stmpc.StmpcError):
        pass


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_load_caps_the_bytes_read(tmp_path):
    msg = refused(stmpc.load, "/dev/zero", max_bytes=1_000_000)
    assert "/dev/zero: more than max_bytes = 1000000 bytes" in msg, msg
    sparse = tmp_path / "sparse.json"
    with open(sparse, "wb") as f:
        f.truncate(1 << 40)
    msg = refused(stmpc.load, sparse)
    assert "1099511627776 bytes, above max_bytes" in msg, msg
