"""design, certify, save/load, pickling, progress and interruption; the controller's
guarantees in closed loop under vertex disturbances."""

import json
import os
import pathlib
import pickle
import subprocess
import _thread
import threading
import time
import zipfile

import numpy as np
import pytest

import stmpc
from conftest import double_integrator, grid_spec

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_grid_design_matches_the_rust_example(grid):
    # `cargo run --release -p stmpc-engine --example design` prints
    # "N = 198, T⁰ with 128 facets, …; x = (150, 0) → l = 88, u = [-6.0]"
    assert grid.N == 198 and grid.status == "converged" and grid.method == "planar"
    assert grid.terminal.n_rows == 128 and len(grid.family) == 199 and len(grid.targets) == 198
    index, u, mode = grid.controller.step([150.0, 0.0])
    assert (index, mode) == (88, "qp")
    np.testing.assert_allclose(u, [-6.0])
    assert grid.K.shape == (1, 2) and grid.report["checks"][0]["check"] == "T⁰ ⊆ Ξ"


def test_certified_and_nested(di, grid):
    cert = stmpc.certify(di)
    assert cert and cert.certified and cert.failures == [] and cert.vertices_checked > 100
    d = cert.to_dict()
    assert d["certified"] is True and d["nesting_margin"] <= d["tolerance"]
    fam = grid.family
    for l in range(1, len(fam), 17):
        assert fam[l - 1] <= fam[l]


def test_certify_uses_its_own_tolerance_and_says_what_the_family_covers(di):
    cert = stmpc.certify(di)
    assert cert.eps == 1e-9 and cert.family_eps == 1e-9
    assert "requested max_sets" in cert.covers, cert.covers
    loose = stmpc.certify(di, eps=1e-6)
    assert loose.certified and loose.eps == 1e-6 and loose.to_dict()["tolerance"] > cert.to_dict()["tolerance"]
    for bad in (0.0, -1e-9, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="eps"):
            stmpc.certify(di, eps=bad)


def test_closed_loop_guarantees_under_vertex_disturbances(grid):
    sysm = grid.system
    X, U = sysm.X, sysm.U
    rng = np.random.default_rng(3)
    V = grid.family[-1].vertices()
    starts = [V[i] * 0.999 for i in rng.choice(len(V), 12, replace=False)]
    for k, x0 in enumerate(starts):
        tr = stmpc.simulate(grid, x0, grid.N + 5, disturbance="vertex", seed=k)
        idx = tr.index
        reached = np.flatnonzero(idx == 0)
        assert reached.size and reached[0] <= grid.N, f"start {k}: T⁰ not reached within N"
        for t in range(len(idx) - 1):
            if idx[t] > 0:
                assert idx[t + 1] < idx[t], f"start {k}, step {t}: {idx[t]} → {idx[t + 1]}"
            else:
                assert idx[t + 1] == 0, f"start {k}: left T⁰ at step {t}"
        assert X.contains(tr.x).all() and U.contains(tr.u).all()


def test_step_many_equals_step(grid):
    rng = np.random.default_rng(5)
    lo, hi = grid.family[-1].bounding_box()
    pts = rng.uniform(lo, hi, size=(4000, 2))
    pts = pts[grid.family[-1].contains(pts)]
    idx, U, modes = grid.controller.step_many(pts)
    assert idx.dtype == np.int64 and U.shape == (len(pts), 1) and modes.dtype == np.uint8
    for i in range(0, len(pts), 97):
        l, u, mode = grid.controller.step(pts[i])
        assert (l, mode) == (idx[i], stmpc.MODES[modes[i]])
        np.testing.assert_array_equal(u, U[i])


def test_step_many_releases_the_gil(grid):
    rng = np.random.default_rng(6)
    pts = rng.uniform([-5, -0.2], [5, 0.2], size=(1_500_000, 2))
    t = threading.Thread(target=grid.controller.step_many, args=(pts,))
    ticks = 0
    t.start()
    while t.is_alive():
        ticks += 1
    t.join()
    # with the GIL held the main thread could not run until step_many returned
    assert ticks > 1000


def test_outside_domain_and_bad_input(grid, di):
    with pytest.raises(stmpc.OutsideDomainError, match="outside"):
        grid.controller.step([199.0, 59.0])
    l, u, mode = grid.controller.with_outside("saturate").step([199.0, 59.0])
    assert mode == "outside" and abs(u[0]) <= 6 and l == grid.N + 1
    with pytest.raises(ValueError, match=r"X\[1\]"):
        grid.controller.step_many(np.array([[0.0, 0.0], [199.0, 59.0]]))
    with pytest.raises(stmpc.StmpcError, match="state"):
        grid.controller.step([1.0])
    sys = double_integrator()
    with pytest.raises(ValueError, match=r"Q: expected shape \(2, 2\), got \(3, 3\)"):
        stmpc.design(sys, Q=np.eye(3))
    with pytest.raises(ValueError, match='terminal: unknown kind "rpi"'):
        stmpc.design(sys, terminal="rpi")
    with pytest.raises(ValueError, match="method: unknown Pre path"):
        stmpc.DesignSpec(sys, method="fm")
    with pytest.raises(ValueError, match="K: give either K or the weights"):
        stmpc.DesignSpec(sys, K=[[0.1, 0.1]], Q=np.eye(2))
    with pytest.raises(ValueError, match="max_sets"):
        stmpc.DesignSpec(sys, N=0)
    with pytest.raises(ValueError, match="system: expected a stmpc.System"):
        stmpc.design("grid")


def test_save_and_load_json_and_npz(tmp_path, di):
    for name in ("d.json", "d.npz"):
        di.save(tmp_path / name)
        back = stmpc.load(tmp_path / name)
        assert back.N == di.N and back.hash == di.hash and back.status == di.status
        for P, Q in zip(back.family, di.family):
            np.testing.assert_array_equal(P.A, Q.A)
            np.testing.assert_array_equal(P.b, Q.b)
        np.testing.assert_array_equal(back.controller.step([0.2, 0.0])[1], di.controller.step([0.2, 0.0])[1])
    with pytest.raises(ValueError, match='format: unknown format "csv"'):
        di.save(tmp_path / "d.csv")
    (tmp_path / "bad.json").write_text('{"engine_version": 1}')
    with pytest.raises(stmpc.StmpcError):
        stmpc.load(tmp_path / "bad.json")
    with pytest.raises(OSError, match="missing.json"):
        stmpc.load(tmp_path / "missing.json")


def test_npz_reads_with_plain_numpy(tmp_path, di):
    """The compact format needs no custom code: numpy.load gives the stacked sets."""
    di.save(tmp_path / "d.npz")
    with np.load(tmp_path / "d.npz") as z:
        names = set(z.files)
        assert {"sets_A", "sets_b", "sets_offsets", "metadata"} <= names, names
        A, b, off = z["sets_A"], z["sets_b"], z["sets_offsets"]
    assert len(off) == len(di.family) + 1
    for l, P in enumerate(di.family):
        np.testing.assert_array_equal(A[off[l]:off[l + 1]], P.A)
        np.testing.assert_array_equal(b[off[l]:off[l + 1]], P.b)


def stmpc_binary():
    exe = ROOT / "target" / "release" / "stmpc"
    if not exe.exists():
        if os.environ.get("STMPC_REQUIRE_BIN"):
            pytest.fail(f"{exe} not built (cargo build --release -p stmpc-apps)")
        pytest.skip("the stmpc binary is not built")
    return exe


def test_cli_npz_loads_in_python(tmp_path):
    """`stmpc family --format npz` writes what `stmpc.load` and numpy read."""
    subprocess.run([str(stmpc_binary()), "family", "--scenario", str(ROOT / "apps/scenarios/grid.toml"),
                    "--format", "npz", "--out", str(tmp_path)], check=True, capture_output=True, timeout=300)
    out = tmp_path / "family.npz"
    assert zipfile.is_zipfile(out)
    d = stmpc.load(out)
    assert d.N > 10 and d.status == "converged"
    with np.load(out) as z:
        off = z["sets_offsets"]
        assert len(off) == d.N + 2 and off[-1] == z["sets_A"].shape[0]
        for l in (0, d.N // 2, d.N):
            np.testing.assert_array_equal(z["sets_A"][off[l]:off[l + 1]], d.family[l].A)
            np.testing.assert_array_equal(z["sets_b"][off[l]:off[l + 1]], d.family[l].b)


def test_pickle_specs_and_designs(di):
    spec = stmpc.DesignSpec(double_integrator(), N=25)
    again = pickle.loads(pickle.dumps(spec))
    assert again.hash == spec.hash and len(spec.hash) == 64
    assert stmpc.DesignSpec(double_integrator(), N=26).hash != spec.hash
    assert stmpc.DesignSpec(double_integrator(0.06), N=25).hash != spec.hash
    back = pickle.loads(pickle.dumps(di))
    assert back.hash == di.hash and back.N == di.N
    sysm = pickle.loads(pickle.dumps(double_integrator()))
    np.testing.assert_array_equal(sysm.A, double_integrator().A)


def test_progress_callback_and_stop():
    seen = []

    def progress(index, facets, seconds):
        seen.append((index, facets, seconds))
        return index < 7

    d = grid_spec().build(progress=progress)
    assert [s[0] for s in seen] == list(range(1, 8))
    assert d.status == "interrupted" and d.N == 7 and all(f > 0 for _, f, _ in seen)
    with pytest.raises(ZeroDivisionError):
        grid_spec().build(progress=lambda i, f, s: 1 / 0)


def test_a_time_budget_stops_the_family_and_keeps_its_sets():
    # the callback outlasts the budget at T^3, so the check before T^4 stops the run
    def slow(index, facets, seconds):
        if index == 3:
            time.sleep(0.3)

    d = grid_spec().build(progress=slow, time_budget_s=0.2)
    assert d.status == "budget" and d.N == 3, d.status_detail
    detail = d.status_detail
    assert detail["which"]["kind"] == "time" and detail["index"] == 4, detail
    assert detail["which"]["limit_s"] == 0.2 and detail["which"]["elapsed_s"] >= 0.3
    assert stmpc.certify(d).certified
    full = grid_spec().build()
    assert full.N > 3
    np.testing.assert_array_equal(d.family[3].A, full.family[3].A)
    d = stmpc.design(double_integrator(), N=40, progress=slow, time_budget_s=0.2)
    assert d.status == "budget" and d.N == 3
    for bad in [0.0, -1.0, float("nan"), float("inf")]:
        with pytest.raises(ValueError, match="time_budget_s"):
            grid_spec().build(time_budget_s=bad)


def test_ctrl_c_raises_interrupted_with_the_sets_so_far():
    # Ctrl-C while the callback runs: Python raises KeyboardInterrupt in it. (Sending the
    # signal with `_thread.interrupt_main()` and leaving it to the engine's next signal
    # check passed locally every time but failed once in CI, "DID NOT RAISE"; the cause
    # is not understood, so this test does not depend on when the signal is handled.)
    def progress(index, facets, seconds):
        if index == 4:
            raise KeyboardInterrupt

    with pytest.raises(stmpc.Interrupted) as e:
        grid_spec().build(progress=progress)
    assert isinstance(e.value, KeyboardInterrupt)
    assert e.value.design.N == 4 and e.value.design.status == "interrupted"


def vehicle4_coupled():
    """The 4-D coupled vehicle of apps/scenarios/vehicle4_coupled.toml."""
    Ac = [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, -0.1, 0.2], [0, 0, -0.2, -0.1]]
    Bc = [[0, 0], [0, 0], [1, 0], [0, 1]]
    X = stmpc.Polytope.from_box([-20, -20, -5, -5], [20, 20, 5, 5])
    U = stmpc.Polytope.from_box([-2, -2], [2, 2])
    D = stmpc.Polytope.from_box([-0.005, -0.005, -0.01, -0.01], [0.005, 0.005, 0.01, 0.01])
    return stmpc.System.from_continuous(Ac, Bc, 0.1, X, U, D)


def test_ctrl_c_and_the_time_budget_reach_the_terminal_set():
    # the mRPI set of the coupled vehicle takes minutes (10⁵ candidate facets minimised
    # by LPs); Ctrl-C was raised only when the set was done, and the time budget bounded
    # the family alone. The budget of 20 s is the test's own bound: a missed Ctrl-C fails
    # with the budget's error instead of hanging.
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            stmpc.design(vehicle4_coupled(), terminal="mrpi", N=5, time_budget_s=20.0)
    finally:
        timer.cancel()
    with pytest.raises(stmpc.StmpcError, match="terminal set: stopped: the time budget family.time_budget_s = 0.3 s"):
        stmpc.design(vehicle4_coupled(), terminal="mrpi", N=5, time_budget_s=0.3)


def test_a_facet_budget_gives_certified_inner_sets_and_the_guarantees_hold():
    # the double integrator's sets grow to 20+ edges; under a budget of 8 each larger
    # set is a certified inner approximation with at most 8
    d = stmpc.design(double_integrator(), N=15, facet_budget=8)
    assert d.N == 15 and d.inner, d.status_detail
    first = d.inner[0]["index"]
    assert all(r["facets"] <= 8 and 0.5 < r["shrink"] <= 1.0 for r in d.inner)
    assert all(P.n_rows <= 8 for P in d.family[first:])
    assert 0.0 < first and all(0.0 < r["volume_ratio"] <= 1.0 for r in d.inner)
    cert = stmpc.certify(d)
    assert cert.certified, cert.failures
    assert isinstance(d.nested, bool)
    with pytest.raises(ValueError, match="inner"):
        stmpc.design(double_integrator(), N=3, facet_budget=8, inner="outer")
    with pytest.raises(ValueError, match="facet_budget"):
        stmpc.design(double_integrator(), N=3, facet_budget=3)
    with pytest.raises(ValueError, match=r"vertex_budget: 10 needs (family\.)?facet_budget"):
        stmpc.design(double_integrator(), N=3, vertex_budget=10)
    with pytest.raises(ValueError, match="vertex_budget.*n \\+ 1"):
        stmpc.design(double_integrator(), N=3, facet_budget=8, vertex_budget=2)
    # a tighter vertex budget approximates no later, and the spec records it
    tight = stmpc.DesignSpec(double_integrator(), N=15, facet_budget=8, vertex_budget=6)
    assert tight.hash != stmpc.DesignSpec(double_integrator(), N=15, facet_budget=8).hash
    t = tight.build()
    assert t.inner and t.inner[0]["index"] <= first, (t.inner[0], first)
    assert all(r["vertices"] <= 8 for r in t.inner) and stmpc.certify(t).certified
    rng = np.random.default_rng(5)
    for k, l in enumerate([d.N, d.N // 2, first]):
        V = d.family[l].vertices()
        x0 = V[rng.integers(len(V))] * 0.999
        tr = stmpc.simulate(d, x0, d.N + 5, disturbance="vertex", seed=k)
        idx = tr.index
        assert idx[0] <= l
        for t in range(len(idx) - 1):
            if idx[t] > 0:
                assert idx[t + 1] < idx[t], f"start {k}, step {t}: {idx[t]} → {idx[t + 1]}"
            else:
                assert idx[t + 1] == 0


def test_certify_methods_agree_and_a_bad_method_is_refused(di):
    fast, ref = stmpc.certify(di), stmpc.certify(di, method="lp")
    assert (fast.method, ref.method) == ("fast", "lp") and fast.seconds > 0
    assert fast.certified and ref.certified and fast.vertices_checked == ref.vertices_checked
    f, r = fast.to_dict(), ref.to_dict()
    for key in ("pre_margin", "nesting_margin", "robust_margin", "state_margin", "invariance_margin"):
        assert abs(f[key] - r[key]) <= f["tolerance"], key
    for bad in ("exactly", "", "FAST", "x" * 10**6):
        with pytest.raises(ValueError, match="method"):
            stmpc.certify(di, method=bad)
    with pytest.raises(TypeError):
        stmpc.certify(di, method=3)


def test_the_certificate_is_kept_with_the_design_and_written_into_its_file(tmp_path):
    d = grid_spec(N=12).build()
    assert d.certificate is None
    assert "certificate" not in json.loads(d.to_json())
    cert = stmpc.certify(d)
    assert d.certificate is not None and d.certificate.to_dict() == cert.to_dict()
    path = tmp_path / "family.json"
    d.save(path)
    recorded = json.loads(path.read_text())["certificate"]
    assert recorded["certified"] is True and recorded["method"] == "fast"
    assert recorded["eps"] == 1e-9
    loaded = stmpc.load(path)
    assert loaded.certificate.certified and loaded.hash == d.hash
    assert stmpc.Design.from_npz(d.to_npz()).certificate.to_dict() == cert.to_dict()
    # a record, not a proof: a moved set with the record left in place fails certify
    doc = json.loads(path.read_text())
    doc["family"]["sets"][6]["b"][0] += 0.5
    doc["certificate"]["certified"] = True
    bad = stmpc.Design.from_json(json.dumps(doc))
    assert bad.certificate.certified and not stmpc.certify(bad).certified


def test_a_design_with_a_disturbance_margin_certifies_exactly():
    spec = grid_spec(N=30, disturbance_margin=1e-6)
    assert spec.hash != grid_spec(N=30).hash
    d = spec.build()
    cert = stmpc.certify(d, exact=True)
    assert cert.certified and cert.method == "exact", cert.failures
    margins = {m["check"]: m for m in cert.to_dict()["exact_margins"]}
    for check in ("robust", "pre", "invariance"):
        assert margins[check]["upper"] < -1e-8, margins[check]
    assert margins["state_constraint"]["upper"] <= 0.0
    assert stmpc.certify(d, method="exact").certified
    for bad in (-1e-9, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="disturbance_margin"):
            grid_spec(N=3, disturbance_margin=bad)
    with pytest.raises(TypeError):
        grid_spec(N=3, disturbance_margin="0.1")


# Each keyword of the engine's family settings (the Rust test `settings_reach` has the
# same table for TOML, the stored record and the service), a value other than its
# default with what it needs beside it, the path of that value in the stored settings
# and the value as stored; the spec of the keywords beside it alone stores another.
FAMILY_CASES = {
    "max_sets": ({"max_sets": 7}, "max_sets", 7),
    "contains_points": ({"contains": [[0.5, 0.25]]}, "contains_points", [[0.5, 0.25]]),
    "facet_cap": ({"facet_cap": 77}, "facet_cap", 77),
    "facet_budget": ({"facet_budget": 40}, "facet_budget", 40),
    "vertex_budget": ({"facet_budget": 40, "vertex_budget": 90}, "vertex_budget", 90),
    # with a budget the record writes "free" and leaves "nested" out (what older records
    # without the key were computed with)
    "inner": ({"facet_budget": 40, "inner": "nested"}, "inner", None),
    "volume_samples": ({"volume_samples": 1234}, "volume_samples", 1234),
    "method": ({"method": "lifted"}, "method", "lifted"),
    "disturbance_margin": ({"disturbance_margin": 0.001}, "disturbance_margin", 0.001),
    "numerics": ({"threads": 3}, "numerics.threads", 3),
    "numerics.lp": ({"numerics": {"lp": "Clarabel"}}, "numerics.lp", "Clarabel"),
    "numerics.tol": ({"numerics": {"tol": {"eps": 1e-8}}}, "numerics.tol.eps", 1e-8),
    "numerics.tol.pivot": ({"numerics": {"tol": {"pivot": 1e-12}}}, "numerics.tol.pivot", 1e-12),
    "numerics.tol.optimality": (
        {"numerics": {"tol": {"optimality": 1e-11}}},
        "numerics.tol.optimality",
        1e-11,
    ),
    "numerics.tol.angle": ({"numerics": {"tol": {"angle": 1e-11}}}, "numerics.tol.angle", 1e-11),
}


def _probe_keys(sys):
    # serde lists the keys the settings accept when it meets an unknown one
    with pytest.raises(ValueError, match="unknown field `__probe__`") as e:
        stmpc.DesignSpec(sys, __probe__=0)
    return set(str(e.value).split("`")[3::2])


def _stored(spec, path):
    v = json.loads(spec.to_json())["settings"]["family"]
    for k in path.split("."):
        v = v.get(k) if isinstance(v, dict) else None
    return v


def test_every_family_setting_is_a_keyword_and_reaches_the_spec():
    sys = double_integrator()
    keys = _probe_keys(sys)
    # time_budget_s is a run limit: a keyword of build() and design(), refused here
    assert "time_budget_s" in keys
    covered = {k.split(".")[0] for k in FAMILY_CASES} | {"time_budget_s"}
    assert keys == covered, f"keywords without a case here: {keys - covered}"
    with pytest.raises(ValueError, match="time_budget_s: a run limit"):
        stmpc.DesignSpec(sys, time_budget_s=3.0)
    for name, (kw, path, value) in FAMILY_CASES.items():
        beside = {k: v for k, v in kw.items() if k != list(kw)[-1]}
        assert _stored(stmpc.DesignSpec(sys, **beside), path) != value, name
        spec = stmpc.DesignSpec(sys, **kw)
        assert _stored(spec, path) == value, name
        back = stmpc.DesignSpec.from_json(spec.to_json())
        assert back.hash == spec.hash and _stored(back, path) == value, name
    with pytest.raises(ValueError, match=r"numerics\.tol\.eps"):
        stmpc.DesignSpec(sys, numerics={"tol": {"eps": 2.0}})
    # resources bounded up front: a pool of 2⁴⁰ threads, 10⁸ samples per volume
    with pytest.raises(ValueError, match=r"threads: .*1 \.\.= 1024"):
        stmpc.DesignSpec(sys, threads=2**40)
    with pytest.raises(ValueError, match=r"volume_samples: 100000000 must lie in 1 \.\.= 10"):
        stmpc.DesignSpec(sys, volume_samples=10**8)
    with pytest.raises(ValueError, match="give N or max_sets, not both"):
        stmpc.DesignSpec(sys, N=3, max_sets=3)
