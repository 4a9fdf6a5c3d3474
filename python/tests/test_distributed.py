"""Fleet precomputation on a real multi-process Dask cluster: one task per distinct
class, results equal to local designs."""

import numpy as np
import pytest

import stmpc
from conftest import double_integrator
from stmpc.distributed import classes_of, precompute_fleet

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def test_fleet_of_40_vehicles_in_4_classes(client):
    classes = [stmpc.DesignSpec(double_integrator(d), N=12) for d in (0.005, 0.01, 0.015, 0.02)]
    vehicles = {f"v{i}": classes[i % 4] for i in range(40)}
    assert sorted(classes_of(vehicles).values()) == [10, 10, 10, 10]
    out = precompute_fleet(vehicles, client)
    assert set(out) == set(vehicles)
    assert len({id(d) for d in out.values()}) == 4  # one design per class
    for i, spec in enumerate(classes):
        local = spec.build()
        remote = out[f"v{i}"]
        assert remote.hash == local.hash and remote.N == local.N
        for P, Q in zip(remote.family, local.family):
            np.testing.assert_array_equal(P.A, Q.A)
            np.testing.assert_array_equal(P.b, Q.b)
    # a list in, a list out; the cluster ran the classes, not the vehicles
    as_list = precompute_fleet([classes[0]] * 5 + [classes[1]], client)
    assert len(as_list) == 6 and as_list[0] is as_list[4]


def test_a_failing_class_raises_its_error(client):
    bad = stmpc.DesignSpec(double_integrator(4.0), N=5)  # D larger than what U can reject
    with pytest.raises(stmpc.StmpcError):
        precompute_fleet([bad], client)
    with pytest.raises(TypeError, match=r"vehicles\[0\]: expected a stmpc.DesignSpec"):
        precompute_fleet(["not a spec"], client)
