"""The plotting helpers draw what they are given (checked on the artists, and the PNG is
written)."""

import numpy as np
import pytest

import stmpc

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stmpc import plot  # noqa: E402


def test_family_trajectory_and_nd_views(tmp_path, grid):
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    plot.plot_family(grid, ax=ax[0], every=20, labels=["δ [deg]", "ω [deg/s]"])
    tr = stmpc.simulate(grid, [150.0, 0.0], 120, disturbance="vertex")
    plot.plot_trajectory(tr, ax=ax[0])
    # the drawn T⁰ polygon has T⁰'s vertices
    t0 = [p for p in ax[0].patches if p.get_label() == "T⁰"][0]
    assert len(t0.get_xy()) - 1 == len(grid.terminal.vertices())
    cube = stmpc.Polytope.from_box([-1, -2, -3], [1, 2, 3])
    plot.plot_set(cube, ax=ax[1], dims=(0, 2))
    plot.plot_set(cube, ax=ax[1], dims=(0, 1), slice_at=[0, 0, 2.5], edgecolor="C3")
    xy = ax[1].patches[0].get_xy()
    assert np.isclose(xy[:, 1].max(), 3) and np.isclose(xy[:, 0].max(), 1)
    fig.savefig(tmp_path / "family.png", dpi=80)
    assert (tmp_path / "family.png").stat().st_size > 10_000
    plt.close(fig)


def test_section_is_the_slice():
    cube = stmpc.Polytope.from_box([-1, -2, -3], [1, 2, 3])
    s = plot.section(cube, (0, 1), [0, 0, 2.9])
    assert s.dim == 2 and np.isclose(s.volume(), 8.0)
    with pytest.raises(ValueError, match="at: expected length 3"):
        plot.section(cube, (0, 1), [0, 0])
