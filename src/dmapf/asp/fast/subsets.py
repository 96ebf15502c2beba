"""Horizons decided on a subset of the agents: independence detection in the horizon search.

Leaving agents out of an attempt is a relaxation: if the agents kept have no plan at horizon h,
the team has none (a proof, on a window a fraction of the full one's size). If they have one,
the others are planned around it by space-time A* (:func:`dmapf.search.prioritized.extend`, the
subset's agents kept exactly on its plan): when that succeeds, the whole team has a plan at h,
found without the full window. When it does not, the agents that found no way around join the
subset (Standley's independence detection, the merge driven by who is stuck), with the agents of
the next slack class (SUBSET_SLACKS; the ones stuck alone when that subset would be too large),
and the larger subset is decided again; at most
GROWTH_ROUNDS times, and while a subset's window has at most SUBSET_SHARE of the full window's
units (grounding grows as the units to the power 1.75, asp/limits.py: such an attempt costs a
tenth of the full one's grounding at most) and all of them together at most ROUNDS_SHARE times
that. The last subset then gets one more attempt of the same size at most (:func:`around`): its
agents on their full windows, every other agent near its path around the subset's plan.

The first subset: the agents with at most 1, 3, 6 or 10 steps to spare at h, the first class
with at least two and fewer than all (each has few cells, since a cell needs dstart + dgoal <=
h - k, and a bottleneck that makes h too short usually shows among them).

The loop itself lives in the session (``FastSession._on_subsets``), which grounds the attempts.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass

from dmapf.asp.fast.attempts import EXPANSIONS_PER_SECOND, Attempt, previous_nodes, spans_of, walker
from dmapf.asp.fast.graphs import Stage
from dmapf.model import AgentId, Grid, Plan
from dmapf.search import displace, prioritized
from dmapf.search.prioritized import Node

# The slack classes: the agents with at most this many steps to spare at the horizon
SUBSET_SLACKS = (1, 3, 6, 10)
# At most this many subsets a horizon, each larger than the one before
GROWTH_ROUNDS = 6
# A subset's window may have at most this share of the full window's units, or at most
# SUBSET_FLOOR units whatever the share (a grounding of a few milliseconds); but never more than
# SUBSET_CAP (a grounding of about two seconds: on the large maps the full windows have millions
# of units); and all the subsets of a horizon together at most ROUNDS_SHARE times that
SUBSET_SHARE = 0.25
SUBSET_FLOOR = 2_000
SUBSET_CAP = 60_000
ROUNDS_SHARE = 3.0
# The A* expansions of planning the others around a subset's plan kept as it is (about 0.1 s),
# and then of cooperative A* with the subset's agents first on that plan (promotions may put the
# others before them): a share of what the next subset's grounding costs, at least PLAN_FLOOR,
# at most PLAN_EXPANSIONS (a quarter of a second)
EXTEND_EXPANSIONS = 30_000
# ... at least this many for each agent planned around the subset (the 30,000 were set on 40
# agents; 200 agents on a 32x32 map used them up before half of them had a path)
EXTEND_EXPANSIONS_PER_AGENT = 750
PLAN_EXPANSIONS = 100_000
PLAN_FLOOR = 20_000
# In the last subset's window with the others around it (:func:`around`, of the same size at
# most): how many steps before and after its visits each of the others may be on a node of its path
SPAN_SLACK = 1


def allowed_units(full_units: int) -> float:
    """The largest subset window at a horizon whose full window has ``full_units``."""
    return min(max(SUBSET_SHARE * full_units, SUBSET_FLOOR), SUBSET_CAP)


def slack(stage: Stage, h: int, agent: AgentId) -> int:
    """The steps agent ``agent`` has to spare at horizon ``h``."""
    sa = stage.agents[agent]
    return h - stage.time - sa.dgoal[sa.graph.begin]


def first_members(stage: Stage, h: int) -> frozenset[AgentId] | None:
    """The first subset at ``h``: the agents of the first slack class that has at least two and
    fewer than all; None if there is none."""
    for m in SUBSET_SLACKS:
        members = frozenset(i for i in stage.agents if slack(stage, h, i) <= m)
        if 1 < len(members) < len(stage.agents):
            return members
    return None


def grown(
    stage: Stage,
    h: int,
    members: frozenset[AgentId],
    stuck: Collection[AgentId],
    size: Callable[[frozenset[AgentId]], int],
    room: float,
) -> tuple[frozenset[AgentId], int]:
    """The next subset and its window's ``size`` in units: ``members``, the agents ``stuck``
    around their plan, and the agents of the next slack class above the tightest one not yet
    taken; when that has more than ``room`` units, ``members`` and the ones stuck alone (the
    smaller step of independence detection's merge, which may still fit)."""
    out = set(members) | set(stuck)
    outside = [slack(stage, h, i) for i in stage.agents if i not in out]
    if outside:
        least = min(outside)
        m = next((m for m in SUBSET_SLACKS if m >= least), least)
        out |= {i for i in stage.agents if slack(stage, h, i) <= m}
    larger = frozenset(out)
    units = size(larger)
    if units > room and stuck:
        larger = members | frozenset(stuck)
        units = size(larger)
    return larger, units


def window(stage: Stage, h: int, members: frozenset[AgentId], full: int) -> Attempt:
    """The subset's attempt: its agents on their full windows (delay bound ``full``), the others out."""
    return Attempt({i: full for i in stage.agents if i in members}, subset=True)


@dataclass(frozen=True)
class SubsetPlan:
    """A plan of the agents of ``members`` only (``plan``, from the stage's time on) at horizon
    ``h``, and the rules the others are planned around it by (``stay``: at-goal stay; following
    conflicts; a ``time.monotonic()`` deadline)."""

    grid: Grid
    stage: Stage
    members: Collection[AgentId]
    plan: Plan
    h: int
    stay: bool
    following: bool
    deadline: float | None = None

    def walkers(
        self, before: Plan | None = None
    ) -> tuple[list[prioritized.Walker], list[prioritized.Walker]]:
        """The quick planners' walkers: the members' preferring their plans, and the others'
        (preferring their plans in ``before``, if given)."""
        k, agents = self.stage.time, self.stage.agents
        fixed = [
            walker(sa, previous_nodes(self.grid, sa, k, self.plan))
            for i, sa in agents.items()
            if i in self.members
        ]
        others = [
            walker(sa, previous_nodes(self.grid, sa, k, before))
            for i, sa in agents.items()
            if i not in self.members
        ]
        return fixed, others

    def extended(
        self, budget: int | None = None, partial: dict[AgentId, list[Node]] | None = None
    ) -> tuple[dict[AgentId, list[Node]] | None, set[AgentId]]:
        """The members kept on their plans exactly, the others planned around them
        (:func:`dmapf.search.prioritized.extend`), every arrival by ``h``, within ``budget`` A*
        expansions (default: EXTEND_EXPANSIONS, or EXTEND_EXPANSIONS_PER_AGENT for each of the
        others if more): each agent's nodes from the stage's time on; or None and the ones stuck
        (``partial`` receives the paths of the others). The fewest changes' subsets
        (asp/fast/changes.py) are completed so too."""
        fixed, others = self.walkers()
        if budget is None:
            budget = max(EXTEND_EXPANSIONS, EXTEND_EXPANSIONS_PER_AGENT * len(others))
        paths, stuck = prioritized.extend(
            fixed,
            others,
            self.stage.time,
            self.h,
            stay=self.stay,
            following=self.following,
            budget=budget,
            deadline=self.deadline,
            partial=partial,
        )
        return paths, set(stuck)

    def cooperative(self, budget: int) -> dict[AgentId, list[Node]] | None:
        """Cooperative A* (:func:`dmapf.search.prioritized.plan`) at ``h``, the members first on
        their plans: promotions may put the others before them, so that they move."""
        return self._planned(prioritized.plan, self.walkers(), budget)

    def displaced(self, budget: int, before: Plan | None = None) -> dict[AgentId, list[Node]] | None:
        """Planned agents that step aside (:func:`dmapf.search.displace.plan`) at ``h``, the
        members first on their plans and the others on their plans in ``before`` (the plan
        before the stage's change, if given) where they are still free: an agent with no way
        around those before it goes through them, and those it meets are planned again after it."""
        return self._planned(displace.plan, self.walkers(before), budget)

    def _planned(
        self,
        planner: Callable[..., dict[AgentId, list[Node]] | None],
        walkers: tuple[list[prioritized.Walker], list[prioritized.Walker]],
        budget: int,
    ) -> dict[AgentId, list[Node]] | None:
        """``planner`` (one of the quick planners' ``plan``) on the members, then the others, at ``h``."""
        fixed, others = walkers
        return planner(
            [*fixed, *others],
            self.stage.time,
            self.h,
            stay=self.stay,
            following=self.following,
            target=self.h,
            budget=budget,
            deadline=self.deadline,
        )


def cooperative_budget(saves: float) -> int:
    """The A* expansions of :meth:`SubsetPlan.cooperative` when it may save a grounding of
    ``saves`` seconds."""
    return min(PLAN_EXPANSIONS, max(PLAN_FLOOR, int(EXPANSIONS_PER_SECOND * saves)))


def around(
    stage: Stage, members: Collection[AgentId], partial: dict[AgentId, list[Node]], full: int
) -> Attempt:
    """The window in which the subset's agents (``members``) keep their full windows and every
    other agent keeps to its path planned around the subset's plan (``partial``), at most
    SPAN_SLACK steps before or after its visits: clingo may then move the subset's agents so
    that the others get through. A plan of the stage, when it has one."""
    spans = {i: spans_of(path, stage.time, SPAN_SLACK) for i, path in partial.items() if i not in members}
    return Attempt(dict.fromkeys(stage.agents, full), spans=spans)


def node_paths(grid: Grid, stage: Stage, plan: Plan) -> dict[AgentId, list[Node]] | None:
    """Every stage agent's nodes from the stage's time on in ``plan`` (None if one has none)."""
    out = {}
    for i, sa in stage.agents.items():
        nodes = previous_nodes(grid, sa, stage.time, plan)
        if nodes is None:
            return None
        out[i] = nodes
    return out
