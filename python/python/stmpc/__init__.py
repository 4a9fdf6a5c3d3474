"""stmpc: set-theoretic robust model predictive control, from Python.

Exact polytopes (``Polytope``), constrained LTI systems (``System``), the off-line design
of an ST-MPC controller (``design``: LQR terminal law, robust invariant terminal set T⁰,
the family of robust one-step controllable sets Tˡ), its independent certificate
(``certify``) and the on-line law (``Design.controller.step``). The engine is Rust; this
package wraps it (arrays are NumPy ``float64``, long computations release the GIL).

>>> import numpy as np, stmpc
>>> X = stmpc.Polytope.from_box([-10, -5], [10, 5])
>>> U = stmpc.Polytope.from_box([-1], [1])
>>> D = stmpc.Polytope.from_box([-0.01, -0.01], [0.01, 0.01])
>>> sys = stmpc.System([[1, 0.1], [0, 1]], [[0.005], [0.1]], X, U, D)
>>> d = stmpc.design(sys, Q=np.eye(2), R=[[1.0]])   # until the family converges
>>> d
Design(n=2, N=124, status="converged", T0 rows=168)
>>> index, u, mode = d.controller.step([2.0, 0.0])
>>> index, mode, bool(u[0] < 0)
(29, 'qp', True)

Submodules: ``stmpc.tm`` (the fleet's traffic manager), ``stmpc.plot`` (matplotlib
helpers, ``pip install stmpc[plot]``), ``stmpc.distributed`` (fleet precomputation on a
Dask cluster, ``pip install stmpc[distributed]``).
"""

from ._stmpc import (
    MODES,
    Certificate,
    Controller,
    Design,
    DesignSpec,
    Family,
    Interrupted,
    OutsideDomainError,
    Polytope,
    StmpcError,
    System,
    __version__,
    certify,
    controllable_family,
    design,
    load,
    max_rpi,
    mrpi,
    pre,
    reach,
    robust_pre,
)
from ._sim import simulate

__all__ = [
    "MODES",
    "Certificate",
    "Controller",
    "Design",
    "DesignSpec",
    "Family",
    "Interrupted",
    "OutsideDomainError",
    "Polytope",
    "StmpcError",
    "System",
    "__version__",
    "certify",
    "controllable_family",
    "design",
    "load",
    "max_rpi",
    "mrpi",
    "pre",
    "reach",
    "robust_pre",
    "simulate",
]
