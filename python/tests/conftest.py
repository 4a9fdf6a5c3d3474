"""Shared systems for the tests: the thesis's grid generator (section 3.3 of the thesis) and
a small double integrator."""

import warnings

import numpy as np
import pytest

import stmpc


def grid_system(scale=0.1):
    ws = 2 * np.pi * 60
    m = 2 * 500 / ws
    dm = -np.log(0.997) / 0.2
    X = stmpc.Polytope.from_box([-200, -60], [200, 60])
    U = stmpc.Polytope.from_box([-6], [6])
    D = stmpc.Polytope.from_box([-0.5 * scale, -0.6 * scale], [0.5 * scale, 0.6 * scale])
    return stmpc.System.from_continuous([[0, 1], [0, -dm]], [[0], [1 / m]], 0.2, X, U, D)


def grid_spec(**kw):
    """The README's grid design (engine/examples/design.rs)."""
    args = dict(
        Q=np.eye(2),
        R=np.eye(1),
        require=stmpc.Polytope.from_box([-200, -0.8], [200, 0.8]),
        N=219,
        terminal="mrpi",
    )
    args.update(kw)
    return stmpc.DesignSpec(grid_system(), **args)


def double_integrator(d=0.01):
    X = stmpc.Polytope.from_box([-10, -5], [10, 5])
    U = stmpc.Polytope.from_box([-1], [1])
    D = stmpc.Polytope.from_box([-d, -d], [d, d])
    return stmpc.System([[1, 0.1], [0, 1]], [[0.005], [0.1]], X, U, D, Ts=0.1)


@pytest.fixture(scope="session")
def grid():
    return grid_spec().build()


@pytest.fixture(scope="session")
def di():
    return stmpc.design(double_integrator(), N=25)


def refused(f, *args, **kw):
    """The message, prefixed by the exception's type, of the Exception `f(*args, **kw)`
    raises (ValueError, TypeError, OverflowError, stmpc.StmpcError, …; a BaseException
    such as pyo3's PanicException fails the test); warnings are errors meanwhile (no
    NumPy ComplexWarning)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            f(*args, **kw)
        except Exception as e:  # noqa: BLE001 — any Exception is a refusal
            return f"{type(e).__name__}: {e}"
    pytest.fail(f"{f.__name__}{args} {kw}: accepted")
