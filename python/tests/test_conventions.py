"""python-control and scipy conventions: StateSpace models in, the dlqr sign of K out,
scalar 1 × 1 weights, complex input refused by name, real signatures for help() and
inspect, and type stubs that say what the module has."""

import ast
import inspect
import math
import pathlib

import numpy as np
import pytest

import stmpc
from conftest import double_integrator, refused

X = stmpc.Polytope.from_box([-10, -5], [10, 5])
U = stmpc.Polytope.from_box([-1], [1])
D = stmpc.Polytope.from_box([-0.01, -0.01], [0.01, 0.01])
A = np.array([[1.0, 0.1], [0.0, 1.0]])
B = np.array([[0.005], [0.1]])
AC = np.array([[0.0, 1.0], [0.0, -0.5]])
BC = np.array([[0.0], [2.0]])


class StateSpace:
    """A duck-typed stand-in for control.StateSpace (A, B, C, D, dt)."""

    def __init__(self, A, B, dt):
        self.A, self.B, self.dt = np.asarray(A), np.asarray(B), dt
        self.C, self.D = np.eye(len(A)), np.zeros((len(A), np.shape(B)[1]))


def test_a_discrete_statespace_is_the_system():
    s = stmpc.System.from_statespace(StateSpace(A, B, 0.1), X, U, D)
    assert np.array_equal(s.A, A) and np.array_equal(s.B, B) and s.Ts == 0.1
    s = stmpc.System.from_statespace(StateSpace(A, B, True), X, U, D)
    assert s.Ts is None
    assert stmpc.System.from_statespace(StateSpace(A, B, True), X, U, D, Ts=0.2).Ts == 0.2
    assert stmpc.System.from_statespace(StateSpace(A, B, 0.1), X, U, D, Ts=0.1).Ts == 0.1


def test_a_continuous_statespace_is_sampled_with_a_zero_order_hold():
    s = stmpc.System.from_statespace(StateSpace(AC, BC, 0), X, U, D, Ts=0.1)
    ref = stmpc.System.from_continuous(AC, BC, 0.1, X, U, D)
    assert np.array_equal(s.A, ref.A) and np.array_equal(s.B, ref.B) and s.Ts == 0.1
    # the exact ZOH of this system: A_d = expm(Ac Ts), B_d = ∫ expm(Ac τ) dτ Bc
    a = math.exp(-0.05)
    assert np.allclose(s.A, [[1, (1 - a) / 0.5], [0, a]], rtol=0, atol=1e-14)
    b1 = 2 * (0.1 / 0.5 - (1 - a) / 0.25)
    assert np.allclose(s.B, [[b1], [2 * (1 - a) / 0.5]], rtol=0, atol=1e-14)


def test_bad_timebases_are_refused_by_name():
    ss = StateSpace
    assert "Ts" in refused(stmpc.System.from_statespace, ss(AC, BC, 0), X, U, D)
    assert "Ts" in refused(stmpc.System.from_statespace, ss(A, B, 0.1), X, U, D, Ts=0.2)
    assert "sys.dt" in refused(stmpc.System.from_statespace, ss(A, B, None), X, U, D)
    assert "sys.dt" in refused(stmpc.System.from_statespace, ss(A, B, False), X, U, D)
    for dt in [-0.1, float("nan"), float("inf"), -float("inf"), "0.1", 1j]:
        assert "sys.dt" in refused(stmpc.System.from_statespace, ss(A, B, dt), X, U, D), dt
    for ts in [0, -1, float("nan"), float("inf"), -float("inf")]:
        assert "Ts" in refused(stmpc.System.from_statespace, ss(A, B, True), X, U, D, Ts=ts)
    refused(stmpc.System.from_statespace, ss(A, B, True), X, U, D, Ts="0.1")
    # a sampling time too large for the zero-order hold is an error, not a panic
    refused(stmpc.System.from_statespace, ss(AC + 1, BC, 0), X, U, D, Ts=1e308)
    assert "sys" in refused(stmpc.System.from_statespace, object(), X, U, D)
    assert "sys.A" in refused(stmpc.System.from_statespace, ss(A[:1], B, 0.1), X, U, D)
    assert "sys.B" in refused(stmpc.System.from_statespace, ss(A, B[:1], 0.1), X, U, D)
    assert "sys.A" in refused(stmpc.System.from_statespace, ss(A * 1j, B, 0.1), X, U, D)


def test_design_points_a_statespace_to_from_statespace():
    msg = refused(stmpc.design, StateSpace(A, B, 0.1), N=3)
    assert "system" in msg and "from_statespace" in msg, msg
    assert "from_statespace" not in refused(stmpc.design, object(), N=3)


def test_python_control_models_are_accepted():
    control = pytest.importorskip("control")
    sd = control.ss(A, B, np.eye(2), np.zeros((2, 1)), 0.1)
    s = stmpc.System.from_statespace(sd, X, U, D)
    assert np.array_equal(s.A, A) and s.Ts == 0.1
    sc = control.ss(AC, BC, np.eye(2), np.zeros((2, 1)))
    s = stmpc.System.from_statespace(sc, X, U, D, Ts=0.1)
    ref = control.c2d(sc, 0.1, method="zoh")
    assert np.allclose(s.A, ref.A, atol=1e-13) and np.allclose(s.B, ref.B, atol=1e-13)
    d = stmpc.design(s, Q=np.eye(2), R=1.0, N=3)
    k, _, _ = control.dlqr(ref, np.eye(2), 1.0)
    assert np.allclose(d.K_lqr, k, rtol=1e-8, atol=1e-10)


def dlqr(a, b, q, r):
    """scipy's discrete LQR gain (u = −K x)."""
    from scipy.linalg import solve_discrete_are

    p = solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


def test_k_lqr_is_the_scipy_gain_and_k_its_negative():
    pytest.importorskip("scipy")
    q, r = np.diag([2.0, 0.5]), np.array([[0.3]])
    d = stmpc.design(double_integrator(), Q=q, R=r, N=3)
    ref = dlqr(A, B, q, r)
    assert np.allclose(d.K_lqr, ref, rtol=1e-9, atol=1e-12), (d.K_lqr, ref)
    assert np.array_equal(d.K, -d.K_lqr)
    assert np.array_equal(d.controller.K_lqr, d.K_lqr)
    # a python-control gain goes in as K_lqr, an stmpc one as K
    by_lqr = stmpc.design(double_integrator(), K_lqr=ref, N=3)
    assert np.allclose(by_lqr.K, -ref, rtol=0, atol=1e-15)
    assert np.array_equal(stmpc.design(double_integrator(), K=-ref, N=3).K, by_lqr.K)
    sys2 = double_integrator()
    assert "K_lqr" in refused(stmpc.design, sys2, K=-ref, K_lqr=ref, N=3)
    assert "K" in refused(stmpc.design, sys2, K_lqr=ref, Q=q, N=3)
    assert "K_lqr" in refused(stmpc.design, sys2, K_lqr=np.zeros((2, 2)), N=3)
    for bad in [float("nan"), float("inf"), 1j, "k"]:
        assert "K_lqr" in refused(stmpc.design, sys2, K_lqr=[[bad, 0.0]], N=3)
    # the closed loop of the convention: x⁺ = (A − B K_lqr) x is stable
    assert max(abs(np.linalg.eigvals(A - B @ d.K_lqr))) < 1


def test_scalar_weights_are_1x1():
    sys2 = double_integrator()
    a = stmpc.design(sys2, Q=np.eye(2), R=1.0, N=3)
    b = stmpc.design(sys2, Q=np.eye(2), R=[[1.0]], N=3)
    assert np.array_equal(a.K, b.K)
    assert np.array_equal(stmpc.design(sys2, R=np.float64(2.0), N=3).K,
                          stmpc.design(sys2, R=[[2.0]], N=3).K)
    assert "Q" in refused(stmpc.design, sys2, Q=1.0, N=3)
    for bad in [0.0, -1.0]:
        refused(stmpc.design, sys2, R=bad, N=3)
    for bad in [float("nan"), float("inf"), -float("inf")]:
        assert "R" in refused(stmpc.design, sys2, R=bad, N=3)
    assert "R" in refused(stmpc.design, sys2, R="1.0", N=3)
    refused(stmpc.design, sys2, R=1e308, N=3)


def test_complex_input_is_refused_by_name_without_a_numpy_warning(di):
    z = np.array([[1.0 + 0j, 0.1], [0.0, 1.0]])
    assert "A" in refused(stmpc.System, z, B, X, U, D)
    assert "B" in refused(stmpc.System, A, B.astype(complex), X, U, D)
    assert "A" in refused(stmpc.Polytope, [[1j, 0.0]], [1.0])
    assert "b" in refused(stmpc.Polytope, [[1.0, 0.0]], [1 + 0j])
    assert "lo" in refused(stmpc.Polytope.from_box, [-1j], [1.0])
    assert "R" in refused(stmpc.design, double_integrator(), R=1j, N=3)
    assert "Q" in refused(stmpc.design, double_integrator(), Q=np.eye(2) * (1 + 0j), N=3)
    c = di.controller
    assert "x" in refused(c.step, np.array([0.1, 0.0], dtype=complex))
    assert "x" in refused(c.step, [0.1 + 0j, 0.0])
    assert "X" in refused(c.step_many, np.zeros((3, 2), dtype=complex))
    assert "x" in refused(X.contains, np.zeros((3, 2), dtype=complex))
    assert "x" in refused(X.contains, [1j, 0.0])
    assert "d" in refused(X.support, [1j, 0.0])


def test_scalars_and_lists_still_read_as_before(di):
    c = di.controller
    i1, u1, _ = c.step([0.5, 0.0])
    i2, u2, _ = c.step(np.array([0.5, 0.0], dtype=np.float32))
    assert i1 == i2 and np.allclose(u1, u2)
    one = stmpc.Polytope.from_box(-1.0, 2.0)
    assert one.dim == 1 and one.contains(0.5) and not one.contains(2.5)


def test_signatures_are_real():
    sig = inspect.signature(stmpc.design)
    names = list(sig.parameters)
    assert names[:3] == ["system", "progress", "time_budget_s"], names
    for k in ["Q", "R", "K", "terminal", "N", "require", "disturbance_margin", "family"]:
        assert k in names, k
    assert sig.parameters["family"].kind is inspect.Parameter.VAR_KEYWORD
    assert "Q" in inspect.signature(stmpc.DesignSpec).parameters
    assert list(inspect.signature(stmpc.System.from_statespace).parameters) == [
        "sys", "X", "U", "D", "Ts"]
    assert "Q=None" in stmpc.design.__text_signature__


STUB = pathlib.Path(stmpc.__file__).parent / "_stmpc.pyi"


def stub_defs():
    """(class or None, def) for every function and method of the stub."""
    tree = ast.parse(STUB.read_text())
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            yield None, node
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    yield node.name, item


def stub_params(fn):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    names += [a.vararg.arg] if a.vararg else []
    names += [a.kwarg.arg] if a.kwarg else []
    return [n for n in names if n != "self"]


def test_the_stubs_name_what_the_module_has():
    mod = stmpc._stmpc
    checked = 0
    for cls, fn in stub_defs():
        owner = getattr(mod, cls) if cls else mod
        is_property = any(getattr(d, "id", None) == "property" for d in fn.decorator_list)
        if fn.name == "__init__":
            runtime = owner
        else:
            assert hasattr(owner, fn.name), f"{cls}.{fn.name} is in the stub only"
            runtime = getattr(owner, fn.name)
        if is_property or (fn.name.startswith("__") and fn.name != "__init__"):
            continue
        try:
            sig = inspect.signature(runtime)
        except (ValueError, TypeError):
            pytest.fail(f"{cls}.{fn.name}: no runtime signature")
        params = [p for p in sig.parameters if p not in ("self", "$self")]
        assert params == stub_params(fn), f"{cls}.{fn.name}: {params} vs {stub_params(fn)}"
        checked += 1
    assert checked > 40, checked
