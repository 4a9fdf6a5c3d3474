"""The set operations against scipy (ConvexHull, linprog) and exact references, with
degenerate and lower-dimensional inputs and hostile arguments."""


import numpy as np
import pytest

import stmpc
from conftest import refused

spatial = pytest.importorskip("scipy.spatial")
optimize = pytest.importorskip("scipy.optimize")

RNG = np.random.default_rng(33)


def random_polytope(n, k, rng=RNG):
    v = rng.normal(size=(k, n))
    return stmpc.Polytope.from_vertices(v), v


def directions(k, n, rng=RNG):
    d = rng.normal(size=(k, n))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def assert_supports(p, points, n_dirs=60, tol=1e-8):
    """h_P(d) = max_j d·v_j in many directions (points: a V-description of the same set)."""
    for d in directions(n_dirs, points.shape[1]):
        ours, ref = p.support(d), (points @ d).max()
        assert abs(ours - ref) <= tol * max(1, abs(ref)), (d, ours, ref)


HOSTILE = [float("nan"), float("inf"), -float("inf")]


@pytest.mark.parametrize("n,k", [(3, 2), (4, 2), (4, 3), (5, 3), (2, 1), (3, 1)])
def test_images_under_wide_maps_match_scipy(n, k):
    p, v = random_polytope(n, 3 * n)
    m = RNG.normal(size=(k, n))
    t = RNG.normal(size=k)
    img = p.image(m, t)
    pts = v @ m.T + t
    assert img.dim == k
    assert_supports(img, pts)
    if k >= 2:
        hull = spatial.ConvexHull(pts)
        assert abs(img.volume() - hull.volume) <= 1e-8 * hull.volume
    assert (m @ p).dim == k


@pytest.mark.parametrize("n", [2, 3, 4])
def test_an_invertible_image_is_exact(n):
    p, v = random_polytope(n, 3 * n)
    m = RNG.normal(size=(n, n)) + 3 * np.eye(n)
    assert_supports(m @ p, v @ m.T)


def test_singular_and_tall_maps_give_flat_images():
    sq = stmpc.Polytope.from_box([-1, -1], [1, 1])
    seg = sq.image([[1, 1], [2, 2]])
    assert seg.contains([2, 4]) and seg.contains([0, 0]) and seg.contains([-2, -4])
    assert not seg.contains([1, 1.5]) and not seg.contains([2.1, 4.2])
    assert "flat" in refused(seg.volume)
    emb = sq.image([[1, 0], [0, 1], [1, 1]])
    assert emb.contains([1, -1, 0]) and not emb.contains([1, -1, 0.1])
    assert_supports(emb, sq.vertices() @ np.array([[1, 0], [0, 1], [1, 1]]).T)
    zero = sq.image([[0, 0]], [3.0])
    assert zero.dim == 1 and zero.contains([3.0]) and not zero.contains([3.01])


def test_image_refuses_bad_maps_by_name():
    sq = stmpc.Polytope.from_box([-1, -1], [1, 1])
    assert "M" in refused(sq.image, np.eye(3))
    assert "M" in refused(sq.image, np.zeros((0, 2)))
    assert "t" in refused(sq.image, np.eye(2), [0.0])
    for bad in HOSTILE:
        assert "M" in refused(sq.image, [[bad, 0.0]])
        assert "t" in refused(sq.image, [[1.0, 0.0]], [bad])
    assert "M" in refused(sq.image, [[1j, 0.0]])
    assert "M" in refused(sq.image, "M")
    refused(sq.image, [[1e308, 1e308], [1e308, -1e308], [1.0, 2.0]])
    big = sq.image([[1e300, 0.0]])
    assert big.contains([1e300])
    unbounded = stmpc.Polytope([[1.0, 0.0]], [1.0])
    assert "unbounded" in refused(unbounded.image, [[1.0, 0.0]])


def test_preimages_are_exact_by_membership():
    p, _ = random_polytope(2, 8)
    m = RNG.normal(size=(2, 3))
    t = RNG.normal(size=2)
    q = p.preimage(m, t)
    assert q.dim == 3 and not q.is_bounded()
    xs = RNG.normal(size=(2000, 3)) * 2
    ys = xs @ m.T + t
    inside_p = p.contains(ys)
    margin = (ys @ p.A.T - p.b).max(axis=1)
    clear = np.abs(margin) > 1e-7
    assert np.array_equal(q.contains(xs)[clear], inside_p[clear])
    sq = stmpc.Polytope.from_box([-1, -1], [1, 1])
    assert sq.preimage(2 * np.eye(2)) == stmpc.Polytope.from_box([-0.5, -0.5], [0.5, 0.5])
    assert "M" in refused(sq.preimage, np.eye(3))
    assert "t" in refused(sq.preimage, np.eye(2), [1.0])
    for bad in HOSTILE:
        assert "M" in refused(sq.preimage, [[bad, 0], [0, 1]])


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_hull_of_a_union_matches_scipy(n):
    p, v = random_polytope(n, 2 * n + 2)
    q, w = random_polytope(n, 2 * n + 2)
    w = w + 2.0
    q = q.translated(np.full(n, 2.0))
    h = stmpc.Polytope.convex_hull([p, q])
    pts = np.vstack([v, w])
    ref = spatial.ConvexHull(pts)
    assert_supports(h, pts)
    assert abs(h.volume() - ref.volume) <= 1e-8 * ref.volume
    assert h >= p and h >= q
    assert stmpc.Polytope.convex_hull([p]) == p


def test_hulls_of_lower_dimensional_point_sets():
    tri = np.array([[0, 0, 1.0], [1, 0, 1], [0, 1, 1]])
    t = stmpc.Polytope.from_points(tri)
    w = RNG.dirichlet(np.ones(3), size=200)
    assert t.contains(w @ tri).all()
    assert not t.contains([0.2, 0.2, 1.001]) and not t.contains([0.6, 0.6, 1.0])
    assert_supports(t, tri)
    assert "flat" in refused(t.volume)
    seg = stmpc.Polytope.from_points([[0, 0, 0, 0], [1, 2, 3, 4]])
    assert seg.contains([0.5, 1, 1.5, 2]) and not seg.contains([0.5, 1, 1.5, 2.01])
    pt = stmpc.Polytope.from_points([[1.0, 2.0]])
    assert pt.contains([1, 2]) and not pt.contains([1, 2.01])
    full = stmpc.Polytope.from_points(RNG.normal(size=(10, 3)))
    assert full.volume() > 0
    assert "V" in refused(stmpc.Polytope.from_points, [[float("nan"), 0.0]])
    assert "V" in refused(stmpc.Polytope.from_points, [[1j, 0.0]])
    refused(stmpc.Polytope.from_points, np.zeros((0, 2)))


def test_the_hull_of_a_union_refuses_bad_lists():
    sq = stmpc.Polytope.from_box([-1, -1], [1, 1])
    refused(stmpc.Polytope.convex_hull, [])
    assert "sets[1]" in refused(stmpc.Polytope.convex_hull, [sq, stmpc.Polytope.from_box([0], [1])])
    assert "sets[1]" in refused(stmpc.Polytope.convex_hull, [sq, "P"])
    refused(stmpc.Polytope.convex_hull, sq)
    assert "unbounded" in refused(stmpc.Polytope.convex_hull, [stmpc.Polytope([[1.0, 0.0]], [1.0])])


def linprog_support(a, b, d):
    r = optimize.linprog(-d, A_ub=a, b_ub=b, bounds=[(None, None)] * len(d))
    assert r.status == 0
    return -r.fun


@pytest.mark.parametrize("n,fixed", [(3, [1]), (4, [0, 2]), (5, [4]), (3, [0, 1])])
def test_slices_match_linprog(n, fixed):
    p, _ = random_polytope(n, 4 * n)
    c, _ = p.chebyshev_ball()
    vals = c[fixed] + 0.1
    s = p.slice(fixed, vals)
    free = [j for j in range(n) if j not in fixed]
    a, b = p.A[:, free], p.b - p.A[:, fixed] @ vals
    assert s.dim == len(free)
    for d in directions(30, len(free)):
        ref = linprog_support(a, b, d)
        assert abs(s.support(d) - ref) <= 1e-7 * max(1, abs(ref))


def test_slices_outside_are_empty_and_bad_coordinates_refused():
    cube = stmpc.Polytope.from_box([-1] * 3, [1] * 3)
    assert cube.slice([2], [5.0]).is_empty()
    assert cube.slice([0, 1], [1.0, 1.0]) == stmpc.Polytope.from_box([-1], [1])
    assert "StmpcError" in refused(cube.slice, [3], [0.0])
    assert "StmpcError" in refused(cube.slice, [0, 0], [0.0, 0.0])
    assert "StmpcError" in refused(cube.slice, [0, 1, 2], [0.0, 0.0, 0.0])
    assert "values" in refused(cube.slice, [0], [0.0, 1.0])
    for bad in HOSTILE:
        assert "values" in refused(cube.slice, [0], [bad])
    refused(cube.slice, [-1], [0.0])
    refused(cube.slice, [2**70], [0.0])
    assert cube.slice([0], [1e308]).is_empty()


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_interval_hull_is_the_vertex_box(n):
    p, v = random_polytope(n, 3 * n)
    box = p.interval_hull()
    lo, hi = v.min(axis=0), v.max(axis=0)
    assert box == stmpc.Polytope.from_box(lo, hi)
    assert "unbounded" in refused(stmpc.Polytope([[1.0] + [0.0] * (n - 1)], [1.0]).interval_hull)


@pytest.mark.parametrize("n,k", [(2, 3), (3, 4), (3, 6), (4, 5)])
def test_zonotopes_match_the_hull_of_their_corners(n, k):
    c = RNG.normal(size=n)
    g = RNG.normal(size=(k, n))
    z = stmpc.Polytope.from_zonotope(c, g)
    signs = np.array(np.meshgrid(*[[-1, 1]] * k)).reshape(k, -1).T
    corners = c + signs @ g
    ref = spatial.ConvexHull(corners)
    assert_supports(z, corners)
    assert abs(z.volume() - ref.volume) <= 1e-8 * ref.volume


def test_zonotopes_refuse_bad_generators():
    assert "generators" in refused(stmpc.Polytope.from_zonotope, [0, 0], [[1, 0, 0]])
    assert "flat" in refused(stmpc.Polytope.from_zonotope, [0, 0], [[1, 0], [2, 0]])
    for bad in HOSTILE:
        assert "center" in refused(stmpc.Polytope.from_zonotope, [bad, 0], [[1, 0], [0, 1]])
        assert "generators" in refused(stmpc.Polytope.from_zonotope, [0, 0], [[bad, 0], [0, 1]])
    assert "center" in refused(stmpc.Polytope.from_zonotope, [1j, 0], [[1, 0], [0, 1]])


TRIANGLE = stmpc.Polytope.from_vertices([[0, 0], [1, 0], [0, 1]])


@pytest.mark.parametrize("method,spread", [("rejection", 0.015), ("hit_and_run", 0.03)])
def test_samples_are_uniform(method, spread):
    x = TRIANGLE.sample(20_000, seed=5, method=method)
    assert x.shape == (20_000, 2) and TRIANGLE.contains(x).all()
    # P(x + y ≤ ½) = ¼ and the centroid is (⅓, ⅓) for the uniform law
    assert abs((x.sum(axis=1) <= 0.5).mean() - 0.25) < spread
    assert np.allclose(x.mean(axis=0), [1 / 3, 1 / 3], atol=spread)
    assert np.array_equal(x, TRIANGLE.sample(20_000, seed=5, method=method))
    assert not np.array_equal(x[:10], TRIANGLE.sample(10, seed=6, method=method))


def test_samples_in_higher_dimension_fill_the_set():
    p, v = random_polytope(4, 12)
    x = p.sample(4000, seed=1, method="hit_and_run")
    assert p.contains(x).all()
    # the sample's box approaches the set's
    lo, hi = p.bounding_box()
    assert ((x.max(axis=0) - x.min(axis=0)) > 0.7 * (hi - lo)).all()


def test_sample_refuses_bad_arguments():
    assert TRIANGLE.sample(0).shape == (0, 2)
    assert "method" in refused(TRIANGLE.sample, 3, method="mcmc")
    assert "thin" in refused(TRIANGLE.sample, 3, method="hit_and_run", thin=0)
    for bad in [-1, 2**70, float("nan"), 1e308, "3", None]:
        refused(TRIANGLE.sample, bad)
    for bad in [-1, 2**70, float("nan")]:
        refused(TRIANGLE.sample, 3, seed=bad)
    assert "cap" in refused(TRIANGLE.sample, 10**8)
    assert "cap" in refused(TRIANGLE.sample, 10, method="hit_and_run", burn_in=2**63)
    assert "cap" in refused(TRIANGLE.sample, 10, method="hit_and_run", thin=2**62)
    assert "cap" in refused(TRIANGLE.sample, 10, max_draws=0)
    skinny = stmpc.Polytope([[1, -1], [-1, 1], [1, 0], [-1, 0]], [1e-7, 1e-7, 1, 1])
    assert "hit-and-run" in refused(skinny.sample, 10, max_draws=1000)
    flat = stmpc.Polytope.from_points([[0, 0], [1, 1]])
    assert "flat" in refused(flat.sample, 3)
    empty = stmpc.Polytope.from_box([-1, -1], [1, 1]).slice([1], [5.0])
    assert "empty" in refused(empty.sample, 1)
