"""Polytope: constructors, NumPy in and out, and the set operations checked against
independent references (sampled membership, closed forms, support-function identities)."""

import pickle

import numpy as np
import pytest

import stmpc
from stmpc import Polytope

rng = np.random.default_rng(7)


def random_polytope(n, k=12):
    """The hull of k random points (a full-dimensional random polytope)."""
    return Polytope.from_vertices(rng.normal(size=(k, n)))


def test_box_arrays_are_float64_and_unit_rows():
    P = Polytope.from_box([-1, -2], [3, 4])
    assert P.A.dtype == np.float64 and P.b.dtype == np.float64
    assert P.A.shape == (4, 2) and P.dim == 2 and P.n_rows == 4
    np.testing.assert_allclose(np.linalg.norm(P.A, axis=1), 1.0)
    V = P.vertices()
    assert sorted(map(tuple, V)) == [(-1, -2), (-1, 4), (3, -2), (3, 4)]
    assert P.volume() == pytest.approx(24.0)
    lo, hi = P.bounding_box()
    np.testing.assert_allclose(lo, [-1, -2])
    np.testing.assert_allclose(hi, [3, 4])


def test_halfspaces_are_scaled_rowwise():
    P = Polytope([[2, 0], [0, 3], [-1, -1]], [2, 3, 1])
    np.testing.assert_allclose(P.A[0], [1, 0])
    assert P.b[0] == pytest.approx(1.0) and P.b[1] == pytest.approx(1.0)


def test_contains_point_and_batch():
    P = Polytope.from_box([0, 0, 0], [1, 1, 1])
    assert P.contains([0.5, 0.5, 0.5]) is True
    assert [0.5, 0.5, 2.0] not in P
    pts = rng.uniform(-0.5, 1.5, size=(1000, 3))
    got = P.contains(pts)
    assert got.dtype == np.bool_ and got.shape == (1000,)
    np.testing.assert_array_equal(got, np.all((pts >= 0) & (pts <= 1), axis=1))


def test_vertices_match_support_in_random_directions():
    for n in (2, 3, 4):
        P = random_polytope(n)
        V = P.vertices()
        for d in rng.normal(size=(20, n)):
            assert P.support(d) == pytest.approx(np.max(V @ d), rel=1e-9, abs=1e-9)
            x = P.support_point(d)
            assert x @ d == pytest.approx(P.support(d), rel=1e-9, abs=1e-9)


def test_minkowski_sum_support_is_additive():
    for n in (2, 3):
        P, Q = random_polytope(n), random_polytope(n, 8)
        S = P + Q
        for d in rng.normal(size=(30, n)):
            assert S.support(d) == pytest.approx(P.support(d) + Q.support(d), rel=1e-8, abs=1e-8)


def test_pontryagin_difference_is_the_largest_erosion():
    P = random_polytope(3, 20)
    Q = 0.05 * Polytope.from_box([-1, -1, -1], [1, 1, 1])
    E = P - Q
    # (P ⊖ Q) ⊕ Q ⊆ P, and P ⊖ Q = {x : aᵢ·x ≤ bᵢ − h_Q(aᵢ)} row by row
    assert P.contains_set(E + Q)
    expected = P.b - np.array([Q.support(a) for a in P.A])
    pts = rng.uniform(*P.bounding_box(), size=(3000, 3))
    inside = np.all(pts @ P.A.T <= expected + 1e-9, axis=1)
    np.testing.assert_array_equal(E.contains(pts), inside)


def test_linear_map_intersection_projection_scaling():
    P = Polytope.from_box([-1, -1], [1, 1])
    M = np.array([[2.0, 1.0], [0.0, 1.0]])
    image = M @ P
    assert isinstance(image, Polytope)
    np.testing.assert_allclose(sorted(map(tuple, image.vertices())),
                               sorted(map(tuple, P.vertices() @ M.T)), atol=1e-12)
    assert image.volume() == pytest.approx(abs(np.linalg.det(M)) * 4)
    I = P & Polytope.from_box([0, 0], [3, 3])
    assert I.minimized().n_rows == 4 and I.volume() == pytest.approx(1.0)
    cube = Polytope.from_box([0, 1, 2], [1, 3, 5])
    pr = cube.project([2, 0])
    lo, hi = pr.bounding_box()
    np.testing.assert_allclose(lo, [2, 0])
    np.testing.assert_allclose(hi, [5, 1])
    assert (3 * P).volume() == pytest.approx(36.0)


def test_comparisons_and_emptiness():
    P = Polytope.from_box([-1, -1], [1, 1])
    Q = Polytope.from_box([-0.5, -0.5], [0.5, 0.5])
    assert Q <= P and P >= Q and not (P <= Q)
    assert P == Polytope.from_vertices(P.vertices()) and P != Q
    assert P.margin(Q) == pytest.approx(-0.5)
    assert (P & Polytope.from_box([2, 2], [3, 3])).is_empty()
    c, r = P.chebyshev_ball()
    np.testing.assert_allclose(c, [0, 0], atol=1e-9)
    assert r == pytest.approx(1.0)


def test_pickle_round_trip():
    P = random_polytope(3)
    Q = pickle.loads(pickle.dumps(P))
    np.testing.assert_array_equal(P.A, Q.A)
    np.testing.assert_array_equal(P.b, Q.b)


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="b: length 1 but A has 2 rows"):
        Polytope([[1, 0], [0, 1]], [1])
    with pytest.raises(ValueError, match=r"A: entry \[0, 1\] is NaN"):
        Polytope([[1, np.nan]], [1])
    with pytest.raises(ValueError, match="hi: length 1"):
        Polytope.from_box([0, 0], [1])
    with pytest.raises(stmpc.StmpcError):
        Polytope.from_box([1, 0], [0, 1])  # inverted bounds
    P = Polytope.from_box([0, 0], [1, 1])
    with pytest.raises(ValueError, match="x: expected length 2"):
        P.contains([1, 2, 3])
    with pytest.raises(ValueError, match="dims: coordinate 5 out of range"):
        P.project([5])
    with pytest.raises(ValueError, match="P \\+ Q: dimensions differ"):
        P + Polytope.from_box([0], [1])
    with pytest.raises(ValueError, match="M: expected shape"):
        np.ones((3, 3)) @ P
    with pytest.raises(stmpc.StmpcError, match="(?i)flat|span"):
        Polytope.from_vertices([[0, 0], [1, 1], [2, 2]])


def test_help_has_docstrings():
    assert "Minkowski" in Polytope.__doc__
    assert Polytope.vertices.__doc__ and stmpc.design.__doc__ and stmpc.certify.__doc__
