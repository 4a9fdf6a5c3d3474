"""Fleet precomputation on a Dask cluster (``pip install stmpc[distributed]``).

>>> from dask.distributed import Client, LocalCluster          # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))  # doctest: +SKIP
>>> designs = precompute_fleet(specs, client)                  # doctest: +SKIP

Each vehicle is given by its ``DesignSpec``. Vehicles of one class have equal specs and
so equal content hashes (``DesignSpec.hash``, the key the ``stmpc serve`` service uses
too): each distinct class is one Dask task, keyed by its hash, so a class is designed
once however many vehicles share it, and a second call on the same client finds the
result in the cluster's memory while the futures live. Specs travel to the workers as
JSON and designs come back in the compact ``.npz`` format (both through pickle).
"""

from __future__ import annotations

from typing import Dict, Hashable, List, Mapping, Sequence, Union

from ._stmpc import Design, DesignSpec


def _build(spec: DesignSpec) -> Design:
    return spec.build()


def precompute_fleet(
    vehicles: Union[Sequence[DesignSpec], Mapping[Hashable, DesignSpec]],
    client,
) -> Union[List[Design], Dict[Hashable, Design]]:
    """Designs every distinct class of ``vehicles`` on ``client`` (a
    ``dask.distributed.Client``), one task per class.

    ``vehicles`` is a sequence of specs (one per vehicle) or a mapping vehicle id → spec;
    the result has the same form with each vehicle's ``Design``. Vehicles of one class
    share one ``Design`` object. A design that fails raises its ``StmpcError`` here.
    """
    if isinstance(vehicles, Mapping):
        keys = list(vehicles.keys())
        specs = list(vehicles.values())
    else:
        keys = None
        specs = list(vehicles)
    for i, s in enumerate(specs):
        if not isinstance(s, DesignSpec):
            raise TypeError(
                f"vehicles[{keys[i] if keys else i}]: expected a stmpc.DesignSpec, got {type(s).__name__}"
            )
    hashes = [s.hash for s in specs]
    unique: Dict[str, DesignSpec] = {}
    for h, s in zip(hashes, specs):
        unique.setdefault(h, s)
    futures = [
        client.submit(_build, s, key=f"stmpc-design-{h}", pure=True) for h, s in unique.items()
    ]
    built = dict(zip(unique.keys(), client.gather(futures)))
    designs = [built[h] for h in hashes]
    if keys is None:
        return designs
    return dict(zip(keys, designs))


def classes_of(
    vehicles: Union[Sequence[DesignSpec], Mapping[Hashable, DesignSpec]],
) -> Dict[str, int]:
    """How many vehicles each distinct class (by content hash) has."""
    specs = vehicles.values() if isinstance(vehicles, Mapping) else vehicles
    counts: Dict[str, int] = {}
    for s in specs:
        counts[s.hash] = counts.get(s.hash, 0) + 1
    return counts
