"""Closed-loop runs of a design on its linear model (for plots and quick checks)."""

from __future__ import annotations

from typing import NamedTuple, Union

import numpy as np


class Trajectory(NamedTuple):
    """A closed-loop run: ``x`` has ``steps + 1`` rows, the others ``steps``."""

    x: np.ndarray
    """States, shape ``(steps + 1, n)``."""
    u: np.ndarray
    """Inputs, shape ``(steps, m)``."""
    index: np.ndarray
    """The set index l(t) of each state (int64)."""
    mode: list
    """The mode of each step (``stmpc.MODES``)."""
    d: np.ndarray
    """The disturbances applied, shape ``(steps, n)``."""


def _disturbances(D, n: int, steps: int, kind, rng: np.random.Generator) -> np.ndarray:
    if isinstance(kind, np.ndarray) or isinstance(kind, (list, tuple)):
        d = np.asarray(kind, dtype=float)
        if d.shape != (steps, n):
            raise ValueError(f"disturbance: expected shape ({steps}, {n}), got {d.shape}")
        return d
    if kind == "zero":
        return np.zeros((steps, n))
    verts = D.vertices()
    if kind == "vertex":
        return verts[rng.integers(len(verts), size=steps)]
    if kind == "random":
        # a random convex combination of D's vertices: uniform over the vertices'
        # simplex weights, so every point of D can occur
        w = rng.dirichlet(np.ones(len(verts)), size=steps)
        return w @ verts
    raise ValueError(
        f"disturbance: unknown kind {kind!r} (expected 'zero', 'random', 'vertex' or an array)"
    )


def simulate(
    design,
    x0,
    steps: int,
    disturbance: Union[str, np.ndarray] = "random",
    seed: int = 0,
) -> Trajectory:
    """Runs ``design``'s controller on its model ``x⁺ = A x + B u + d`` from ``x0``.

    ``disturbance`` is ``"zero"``, ``"random"`` (points of D), ``"vertex"`` (vertices of
    D, the worst case for set growth) or an array of shape ``(steps, n)``. The guarantee
    says: the index never increases, strictly decreases until it reaches 0, and every
    state stays in X.
    """
    sys = design.system
    rng = np.random.default_rng(seed)
    ds = _disturbances(sys.D, sys.n, steps, disturbance, rng)
    ctrl = design.controller
    xs = np.empty((steps + 1, sys.n))
    us = np.empty((steps, sys.m))
    idx = np.empty(steps + 1, dtype=np.int64)
    modes = []
    xs[0] = np.asarray(x0, dtype=float)
    for t in range(steps):
        l, u, mode = ctrl.step(xs[t])
        idx[t], us[t] = l, u
        modes.append(mode)
        xs[t + 1] = sys.step(xs[t], u, ds[t])
    idx[steps] = ctrl.index(xs[steps]) if ctrl.index(xs[steps]) is not None else -1
    return Trajectory(xs, us, idx, modes, ds)
