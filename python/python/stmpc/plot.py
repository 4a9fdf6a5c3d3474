"""matplotlib helpers (``pip install stmpc[plot]``): sets, families, slices and
projections of n-D sets, closed-loop trajectories.

Every function takes an optional ``ax`` (a new figure's axes by default) and returns it.
Sets of more than two dimensions are drawn as their projection onto ``dims`` (exact:
``Polytope.project``) or, with ``slice_at=x``, as the slice through the point ``x``.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

from ._stmpc import Polytope


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def section(P: Polytope, dims: Tuple[int, int], at) -> Polytope:
    """The slice of ``P`` through the point ``at`` (``Polytope.slice``): the coordinates
    not in ``dims`` are fixed to ``at``'s, the result lives in the plane of ``dims`` (in
    that order)."""
    at = np.asarray(at, dtype=float)
    if at.shape != (P.dim,):
        raise ValueError(f"at: expected length {P.dim}, got shape {at.shape}")
    others = [i for i in range(P.dim) if i not in dims]
    S = P.slice(others, at[others])
    return S if list(dims) == sorted(dims) else np.array([[0.0, 1.0], [1.0, 0.0]]) @ S


def planar(P: Polytope, dims: Tuple[int, int] = (0, 1), slice_at=None) -> Polytope:
    """``P`` as a 2-D set: itself, its projection onto ``dims`` or its slice."""
    if P.dim == 2 and tuple(dims) == (0, 1):
        return P
    if slice_at is not None:
        return section(P, dims, slice_at)
    return P.project(list(dims))


def _ordered(V: np.ndarray) -> np.ndarray:
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def plot_set(
    P: Polytope,
    ax=None,
    dims: Tuple[int, int] = (0, 1),
    slice_at=None,
    labels: Optional[Sequence[str]] = None,
    **style,
):
    """Draws one set (filled polygon; ``style`` goes to ``matplotlib.patches.Polygon``)."""
    from matplotlib.patches import Polygon as _Polygon

    ax = _axes(ax)
    Q = planar(P, dims, slice_at)
    V = _ordered(Q.vertices())
    style.setdefault("facecolor", "none")
    style.setdefault("edgecolor", "C0")
    ax.add_patch(_Polygon(V, closed=True, **style))
    ax.update_datalim(V)
    ax.autoscale_view()
    _label(ax, dims, labels)
    return ax


def plot_family(
    family,
    ax=None,
    dims: Tuple[int, int] = (0, 1),
    slice_at=None,
    every: int = 1,
    cmap: str = "viridis",
    labels: Optional[Sequence[str]] = None,
):
    """Draws a family (a ``Design`` or a list of sets), ``T⁰`` on top in red, every
    ``every``-th other set coloured by its index, with a colour bar for the index."""
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    sets = list(getattr(family, "family", family))
    ax = _axes(ax)
    norm = Normalize(0, max(len(sets) - 1, 1))
    colours = plt.get_cmap(cmap)
    for l in range(len(sets) - 1, 0, -1):
        if l % every == 0 or l == len(sets) - 1:
            plot_set(sets[l], ax, dims, slice_at, edgecolor=colours(norm(l)), linewidth=0.8)
    plot_set(sets[0], ax, dims, slice_at, edgecolor="red", facecolor=(1, 0, 0, 0.25),
             linewidth=1.5, label="T⁰", zorder=5)
    sm = ScalarMappable(norm=norm, cmap=colours)
    ax.figure.colorbar(sm, ax=ax, label="set index l")
    ax.legend(loc="upper right")
    _label(ax, dims, labels)
    return ax


def plot_trajectory(
    traj,
    ax=None,
    dims: Tuple[int, int] = (0, 1),
    labels: Optional[Sequence[str]] = None,
    **style,
):
    """Draws a closed-loop trajectory (a ``stmpc.simulate`` result or an array of states
    of shape ``(steps + 1, n)``) in the plane of ``dims``, with its start marked."""
    x = np.asarray(getattr(traj, "x", traj), dtype=float)
    ax = _axes(ax)
    style.setdefault("color", "k")
    style.setdefault("linewidth", 1.0)
    ax.plot(x[:, dims[0]], x[:, dims[1]], **style)
    ax.plot(x[0, dims[0]], x[0, dims[1]], "o", color=style["color"], markersize=4)
    _label(ax, dims, labels)
    return ax


def _label(ax, dims, labels):
    names = labels if labels is not None else [f"x[{dims[0]}]", f"x[{dims[1]}]"]
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
