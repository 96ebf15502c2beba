"""Entry cells kept free: the tie-break among a stage's optimal plans (docs/semantics.md, 8).

An instance may name its ``entries``: the cells where agents enter the environment (docks,
doors). Nothing forbids other agents to stand on them, but an agent that does when a new one
enters there makes the join impossible (it is refused, semantics section 9). So when the plan a
stage found puts an agent on an entry that is not its own (its start, its goal, or where it
stands at the stage's time), the stage looks for a plan of the same makespan without that: first
the quick planners of :mod:`dmapf.asp.fast.attempts` on each agent's graph without the others'
entries, within the stage's planning budget (not where the stage's own found no plan that
short); then, if they find none, one clingo attempt on the horizon's full window with the others'
entries forbidden (:func:`banned_facts`, :func:`forbid_program`): on the search's own window when
it is still grounded (``FastSession._entries_attempt``), else on one grounded for it if that fits
the budget. A plan found is as optimal as the
first (its makespan is the one proven least) and replaces it; if none, the first plan stays.
"""

from __future__ import annotations

from collections.abc import Iterable

import clingo

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.graphs import Stage, StageAgent, vertex_id, within
from dmapf.asp.fast.models import hint_positions, merge
from dmapf.asp.fast.program import renamed
from dmapf.model import AgentId, AtGoal, Grid, Plan, Settings, Vertex

# The clingo attempt is made only when its grounding would take at most this many seconds (by
# the calibration of asp/limits.py): a preference is not worth a long grounding.
ENTRIES_MAX_S = 1.0
# The quick planners' work for it: a quarter of what the stage's own quick plan may use.
QUICK_SHARE = 4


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


def narrowed(stage: Stage, entries: frozenset[Vertex]) -> tuple[Stage, frozenset[AgentId]]:
    """``stage`` with each agent that can reach its goal without the others' entries on its graph
    without them, and those agents (the others, e.g. an old agent of Revise-and-Augment whose
    path crosses one, keep their graphs)."""
    agents = {}
    kept_off = set()
    for i, sa in stage.agents.items():
        narrow = without_entries(sa, entries)
        if narrow.graph.begin in narrow.dgoal:
            agents[i] = narrow
            kept_off.add(i)
        else:
            agents[i] = sa
    return Stage(stage.index, stage.time, agents), frozenset(kept_off)


def banned_facts(
    grid: Grid, stage: Stage, attempt: int, entries: frozenset[Vertex], kept_off: frozenset[AgentId]
) -> list[clingo.Symbol]:
    """``banned(s,a,A,V)``: in attempt ``a`` of stage ``s``, agent ``A`` (of ``kept_off``) may not
    be on vertex ``V`` (an entry not its own) after the stage's time."""
    s, a = clingo.Number(stage.index), clingo.Number(attempt)
    return [
        clingo.Function("banned", [s, a, clingo.Number(i), clingo.Number(vertex_id(grid, v))])
        for i in sorted(kept_off)
        for v in sorted(entries - own_cells(stage.agents[i]))
    ]


def forbid_program(attempt: int) -> str:
    """The constraint of attempt ``attempt``: no agent on a banned vertex after the stage's time
    (it reads the attempt's own copy of ``at``, see :mod:`dmapf.asp.fast.program`)."""
    at = renamed("at", attempt)
    return f":- {at}(A,N,T), vx(N,V), banned(s,a,A,V), stagetime(s,K), T > K.\n"


def budget(quick: policy.QuickLimits) -> policy.QuickLimits:
    """The quick planners' limits for keeping entries free: a share (QUICK_SHARE) of the stage's."""
    return policy.QuickLimits(quick.expansions // QUICK_SHARE, quick.moves // QUICK_SHARE, quick.deadline)


def keep_entries_free(
    grid: Grid,
    settings: Settings,
    kept: Stage,
    prefix: Plan,
    makespan: int,
    last_plan: Plan | None,
    limits: policy.QuickLimits,
) -> Plan | None:
    """A plan of ``makespan`` (or less) on ``kept``, the stage :func:`narrowed` to graphs without
    the others' entries, from the quick planners within ``limits``; None if they find none."""
    k = kept.time
    agents = list(kept.agents.values())
    first = policy.first_delay(settings, makespan)
    hint = policy.prioritized_hint(grid, settings, k, agents, makespan, makespan, first, last_plan, limits)
    if hint is None or hint.horizon > makespan:
        return None
    return merge(prefix, hint_positions(kept, hint, settings.at_goal is AtGoal.STAY), k)
