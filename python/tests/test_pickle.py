"""Every public object pickles, and the copy behaves as the original."""

import pickle

import numpy as np
import pytest

import stmpc
from conftest import double_integrator


def copy(x):
    return pickle.loads(pickle.dumps(x))


def test_polytope_and_system():
    p = stmpc.Polytope.from_vertices([[0, 0], [2, 0], [0, 1], [1, 1.5]])
    assert copy(p) == p and np.array_equal(copy(p).A, p.A)
    s = double_integrator()
    t = copy(s)
    assert np.array_equal(t.A, s.A) and np.array_equal(t.B, s.B) and t.Ts == s.Ts
    assert t.X == s.X and t.U == s.U and t.D == s.D
    assert np.array_equal(t.step([1, 2], [0.5]), s.step([1, 2], [0.5]))


def test_spec_and_design(di):
    spec = stmpc.DesignSpec(double_integrator(), N=5, R=2.0)
    assert copy(spec).hash == spec.hash
    d = copy(di)
    assert d.hash == di.hash and d.N == di.N and np.array_equal(d.K, di.K)
    assert all(a == b for a, b in zip(d.family, di.family))


def states(design, k=200, seed=3):
    lo, hi = design.family[-1].bounding_box()
    x = np.random.default_rng(seed).uniform(lo, hi, size=(k, len(lo)))
    return x[design.family[-1].contains(x)]


@pytest.mark.parametrize("outside", ["error", "saturate"])
def test_controller(di, outside):
    c = di.controller.with_outside(outside)
    c2 = copy(c)
    assert c2.outside == outside and c2.N == c.N and np.array_equal(c2.K, c.K)
    xs = states(di)
    assert len(xs) > 50
    i1, u1, m1 = c.step_many(xs)
    i2, u2, m2 = c2.step_many(xs)
    assert np.array_equal(i1, i2) and np.array_equal(m1, m2)
    assert np.allclose(u1, u2, rtol=0, atol=1e-12)
    far = [9.9, 4.9]
    if outside == "saturate":
        assert c2.step(far)[2] == "outside" == c.step(far)[2]
    else:
        for ctrl in (c, c2):
            with pytest.raises(stmpc.OutsideDomainError):
                ctrl.step(far)


def test_certificate(di):
    cert = stmpc.certify(di)
    c2 = copy(cert)
    assert c2 == cert and bool(c2) and c2.certified
    assert c2.to_dict() == cert.to_dict() and c2.failures == cert.failures
    assert stmpc.Certificate.from_json(cert.to_json()) == cert
    assert not (c2 == 1)
    with pytest.raises(ValueError, match="certificate"):
        stmpc.Certificate.from_json('{"certified": "yes"}')


def test_a_damaged_controller_state_is_an_error(di):
    f, (state, outside) = di.controller.__reduce__()
    with pytest.raises((ValueError, stmpc.StmpcError)):
        f(state[: len(state) // 2], outside)
    with pytest.raises(ValueError, match="policy"):
        f(state, "bogus")
