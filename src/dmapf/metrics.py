"""Quality measures of a D-MAPF stage (paper section 7, Table 2).

For the old agents of a change at time ``k``, comparing the plan before the change with the plan
after it: *plan changes* (a vertex or a visiting time differs), *path changes* (a vertex not on
the previous path is visited), the differing (agent, time) positions, and for each tunnel width
the agents that left their tunnel (the divergence: how many distinct vertices outside it each
visited).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from dmapf.methods.spec import TunnelMetric
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.model import AgentId, Grid, Plan, Traversal, Vertex


@dataclass(frozen=True)
class Quality:
    plan_changes: int
    path_changes: int
    changed_plans: tuple[AgentId, ...] = ()
    changed_paths: tuple[AgentId, ...] = ()
    # width -> {agent: number of distinct vertices visited outside its tunnel of that width}
    diverted: dict[int, dict[AgentId, int]] = field(default_factory=dict)
    changed_positions: int = 0  # (agent, time) positions of old agents that differ (SPEC section 3)

    def diverted_json(self) -> dict[str, dict[str, int]]:
        return {str(w): {str(a): n for a, n in d.items()} for w, d in self.diverted.items()}


def quality(
    grid: Grid,
    before: Plan,
    after: Plan,
    old_agents: Iterable[AgentId],
    stay: bool,
    widths: Iterable[int] = (0, 2, 5),
    metric: TunnelMetric = TunnelMetric.MANHATTAN,
) -> Quality:
    olds = sorted(a for a in old_agents if a in before and a in after)
    horizon = max(before.horizon, after.horizon)
    changed_plans = []
    changed_paths = []
    diverted: dict[int, dict[AgentId, int]] = {w: {} for w in widths}
    positions = 0
    for a in olds:
        r0, r1 = before[a], after[a]
        differ = _differing_positions(r0, r1, horizon, stay)
        positions += differ
        if differ:
            changed_plans.append(a)
        old_path = r0.vertices()
        old_set = set(old_path)
        new_set = set(r1.path)
        if new_set - old_set:
            changed_paths.append(a)
        # Each tunnel holds the in-grid vertices of the old path: only an agent that visited some
        # other vertex can have left one, so only such an agent's tunnels are built (most old
        # agents keep their path: building three tunnels for each was most of a stage's stats).
        if any(v not in old_set or not grid.in_bounds(v) for v in new_set):
            for w in widths:
                outside = new_set - tunnel_vertices(grid, old_path, w, metric)
                if outside:
                    diverted[w][a] = len(outside)
    return Quality(
        len(changed_plans),
        len(changed_paths),
        tuple(changed_plans),
        tuple(changed_paths),
        diverted,
        positions,
    )


def _differing_positions(r0: Traversal, r1: Traversal, horizon: int, stay: bool) -> int:
    """At how many times from the earlier start to ``horizon`` the two traversals of one agent
    put it at different vertices (or present in one and absent in the other): what
    :meth:`Plan.position` gives, compared time by time, without a lookup per time."""
    if r0.start_time == r1.start_time and r0.path == r1.path:
        return 0
    lo = min(r0.start_time, r1.start_time)
    return sum(
        p != q
        for p, q in zip(_positions(r0, lo, horizon, stay), _positions(r1, lo, horizon, stay), strict=True)
    )


def _positions(r: Traversal, lo: int, hi: int, stay: bool) -> list[Vertex | None]:
    """``r``'s vertex at each time ``lo..hi`` (``lo`` at most its start, ``hi`` at least its end),
    as :meth:`Plan.position` gives it."""
    if not r.path:
        return [None] * (hi - lo + 1)
    after = r.path[-1] if stay else None
    return [None] * (r.start_time - lo) + list(r.path) + [after] * (hi - r.end_time)
