"""Entry cells kept free: the tie-break among a stage's optimal plans (docs/semantics.md, 8).

An instance may name its ``entries``: the cells where agents enter the environment (docks,
doors). Nothing forbids other agents to stand on them, but an agent that does when a new one
enters there makes the join impossible (it is refused, semantics section 9). So when the plan a
stage found puts an agent on an entry that is not its own (its start, its goal, or where it
stands at the stage's time), the stage looks for a plan of the same makespan without that: the
quick planners of :mod:`dmapf.asp.fast.attempts` on each agent's graph without the others'
entries, bounded by the stage's own time. If they find one, it is as optimal as the first
(its makespan is the one proven least) and replaces it; if not, the first plan stays.
"""

from __future__ import annotations

from collections.abc import Iterable

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.graphs import Stage, StageAgent, within
from dmapf.asp.fast.models import hint_positions, merge
from dmapf.model import Grid, Plan, Settings, Vertex


def own_cells(sa: StageAgent) -> frozenset[Vertex]:
    """The entries an agent may use: its start, its goal and where it stands now."""
    g = sa.graph
    mine = {sa.agent.start, sa.agent.goal}
    if (v := g.vertex.get(g.begin)) is not None:
        mine.add(v)
    return frozenset(mine)


def on_others_entries(plan: Plan, k: int, entries: frozenset[Vertex], agents: Iterable[StageAgent]) -> bool:
    """Whether some agent of the stage stands, after ``k``, on an entry that is not its own."""
    for sa in agents:
        r = plan.by_agent.get(sa.agent.id)
        if r is None:
            continue
        others = entries - own_cells(sa)
        if others and any(v in others for v in r.path[max(0, k + 1 - r.start_time) :]):
            return True
    return False


def without_entries(sa: StageAgent, entries: frozenset[Vertex]) -> StageAgent:
    """``sa`` on its graph without the entries that are not its own (distances recomputed)."""
    banned = entries - own_cells(sa)
    return within(sa, lambda v: v not in banned)


def keep_entries_free(
    grid: Grid,
    settings: Settings,
    stage: Stage,
    entries: frozenset[Vertex],
    prefix: Plan,
    plan: Plan,
    makespan: int,
    last_plan: Plan | None,
    limits: policy.QuickLimits,
) -> tuple[Plan, Stage] | None:
    """A plan of ``makespan`` (or less) in which no agent stands on another's entry after the
    stage's time, and the stage it was planned on; None when ``plan`` already keeps them free,
    or when the quick planners find none within ``limits``."""
    k = stage.time
    if not entries or not on_others_entries(plan, k, entries, stage.agents.values()):
        return None
    agents = [without_entries(sa, entries) for sa in stage.agents.values()]
    if any(sa.graph.begin not in sa.dgoal for sa in agents):
        return None  # an agent cannot reach its goal without crossing an entry
    first = policy.first_delay(settings, makespan)
    hint = policy.prioritized_hint(grid, settings, k, agents, makespan, makespan, first, last_plan, limits)
    if hint is None or hint.horizon > makespan:
        return None
    kept = Stage(stage.index, k, {sa.agent.id: sa for sa in agents})
    return merge(prefix, hint_positions(kept, hint), k), kept
