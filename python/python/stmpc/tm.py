"""The fleet's traffic manager (chapter 4 of the thesis), with regions as ``Polytope``s.

>>> from stmpc import Polytope
>>> from stmpc.tm import Report, decide
>>> sq = lambda x: Polytope.from_box([x - 0.5, -0.5], [x + 0.5, 0.5])
>>> both_into_one_place = [Report(0, current=sq(0), requested=sq(1)),
...                        Report(1, current=sq(2.2), requested=sq(1.2))]
>>> decide(both_into_one_place).go.count(True)   # one of them goes
1

Each vehicle reports its region if it keeps its waypoint (``current``) and, if it asks
to switch, its region at the new waypoint (``requested``). ``decide`` stops the fewest
requesters needed to make a collision impossible (exactly, per conflict component up to
``cap`` requesters; the thesis's greedy rule P1–P3 with ``method="greedy"``), then
verifies the decision: the next regions of all vehicles are pairwise farther apart than
``d_min``, and a requester is stopped as long as they are not. Regions of more than two
dimensions are projected onto the coordinates ``pos``.

``rule="fair"`` (the default) first decides the requesters that have ``waited`` two steps
or more, longest waiting first: each goes unless its request meets another vehicle's
current region or the request of one decided before it. This bounds how long a vehicle
waits (docs/engine.md, "Bounded waiting"). ``rule="seed"`` is the thesis's rule, the
selection alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

from ._stmpc import Polytope, tm_decide


@dataclass
class Report:
    """What one vehicle tells the traffic manager."""

    id: int
    current: Polytope
    requested: Optional[Polytope] = None
    waited: int = 0
    """Consecutive steps this vehicle has been stopped (older requests win ties)."""


@dataclass
class Decision:
    """The traffic manager's decision for one step."""

    go: List[bool]
    """``go[k]`` for report ``k`` (``False`` for vehicles that did not request)."""
    stopped_by_selection: List[int]
    stopped_by_verification: List[int]
    """Requesters the verification had to stop in addition (report indices)."""
    edges: List[Tuple[int, int]] = field(default_factory=list)
    """The conflict graph (report indices)."""
    greedy_components: int = 0


def decide(
    reports: Sequence[Report],
    d_min: float = 0.0,
    method: str = "exact",
    cap: int = 16,
    pos: Tuple[int, int] = (0, 1),
    rule: str = "fair",
) -> Decision:
    """One traffic-manager step (module docs)."""
    reports = list(reports)
    out = tm_decide(
        [r.id for r in reports],
        [r.current for r in reports],
        [r.requested for r in reports],
        [int(r.waited) for r in reports],
        d_min=float(d_min),
        method=method,
        cap=int(cap),
        pos=tuple(pos),
        rule=rule,
    )
    return Decision(**out)
