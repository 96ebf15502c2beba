"""The facts the fast session gives ``encodings/fast.lp``, as clingo symbols.

Every fact is built here, from the model objects, with ``clingo.Function`` and ``clingo.Number``,
and added through the backend (:func:`dmapf.asp.control.add_facts`): no program text is pasted
or parsed. Three kinds, by the program part that reads them:

- the run's (``base``): the grid's vertices and links, and the settings;
- a stage's (``stage(s)``): its time, the agents, their goals, entries, paths and tunnels;
  and, added with each attempt for the nodes it may use first, each node's distances ``dd``;
- an attempt's (``step(s,a,h)``): its delay bounds, corridors and spans, under the attempt's own
  predicate names (:mod:`dmapf.asp.fast.program`), which say the stage and the attempt.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from functools import cache

import clingo
from clingo import Function, Symbol

from dmapf.asp.fast.attempts import Attempt, full_delay
from dmapf.asp.fast.graphs import OUT, Stage, StageAgent, vertex_id
from dmapf.asp.fast.program import renamed
from dmapf.costs import cost_l, cost_p
from dmapf.model import AgentId, AtGoal, Grid, Objective, Plan, Settings
from dmapf.search.prioritized import Node


@cache
def number(i: int) -> Symbol:
    """``clingo.Number(i)``, made once per value: building a symbol is a call into clingo, and the
    same vertex ids, agent ids and times recur in thousands of facts (it halves the time to build them)."""
    return clingo.Number(i)


def node_symbol(s: int, a: AgentId, n: Node) -> Symbol:
    """The term of node ``n`` of agent ``a`` in stage ``s``: a vertex id, ``p(s,A,I)`` or ``o(A)``."""
    kind, i = n
    if kind == "v":
        return number(i)
    if kind == "p":
        return Function("p", [number(s), number(a), number(i)])
    return Function("o", [number(a)])


def base_facts(grid: Grid, settings: Settings) -> Iterator[Symbol]:
    """``vx(V,V)`` for every vertex, ``link(U,V)`` for every grid edge, and the settings' flags."""
    for v in grid.cells():
        i = number(vertex_id(grid, v))
        yield Function("vx", [i, i])
        for u in grid.neighbours(v):
            yield Function("link", [i, number(vertex_id(grid, u))])
    yield Function("stay" if settings.at_goal is AtGoal.STAY else "vanish")
    if settings.objective is Objective.SOC:
        yield Function("soc")
    elif settings.objective is Objective.SOP:
        yield Function("sop")
    if settings.following_conflicts:
        yield Function("following")


def stage_facts(
    grid: Grid, settings: Settings, s: int, k: int, agents: list[StageAgent], prefix: Plan
) -> Iterator[Symbol]:
    """The facts of stage ``s`` at time ``k``: what ``stage(s)`` and every attempt read."""
    S = number(s)
    yield Function("stagetime", [S, number(k)])
    bound = settings.bound
    if bound is not None and settings.objective is not Objective.MAKESPAN:
        yield Function("bound", [S, number(bound - fixed_cost(settings, k, agents, prefix))])
    vanish = settings.at_goal is AtGoal.VANISH
    for sa in agents:
        a = sa.agent.id
        A = number(a)
        g = sa.graph
        goal = node_symbol(s, a, g.goal)
        yield Function("agent", [S, A])
        yield Function("dist", [S, A, number(sa.dgoal[g.begin])])
        yield Function("goal", [S, A, goal])
        if g.begin == OUT:
            yield Function("waitjoin", [S, A])
            # where it enters: its start vertex, or the first node of its remaining path (revise)
            for n in g.links[OUT]:
                yield Function("start", [S, A, node_symbol(s, a, n)])
        if vanish:
            yield Function("vanishgoal", [S, A, goal])
        for n, v in g.vertex.items():
            if n[0] == "p":
                yield Function("pathnode", [S, A, number(n[1]), number(vertex_id(grid, v))])
        if sa.home_since is not None and sa.home_since < k:
            yield Function("home", [S, A, number(sa.home_since)])


def fixed_cost(settings: Settings, k: int, agents: Iterable[StageAgent], prefix: Plan) -> int:
    """The part of the objective's cost that the prefix before ``k`` already fixed."""
    in_stage = {sa.agent.id: sa for sa in agents}
    objective = settings.objective
    fixed = 0
    for r in prefix:
        if objective is Objective.SOP:
            fixed += cost_p(r.truncated(k))
        elif r.agent not in in_stage:
            fixed += cost_l(r)  # left, or vanished at its goal
        elif r.start_time <= k:
            sa = in_stage[r.agent]
            if settings.at_goal is AtGoal.STAY:
                home = sa.home_since if sa.home_since is not None else k
                fixed += min(home, k) - r.start_time
            else:
                fixed += k - r.start_time
    if objective is Objective.SOC and settings.at_goal is AtGoal.VANISH:
        # an agent entering from outside counts its entry time, which reach - x does not
        fixed -= sum(1 for sa in in_stage.values() if sa.graph.begin == OUT)
    return fixed


def window_nodes(sa: StageAgent, attempt: Attempt) -> Iterator[Node]:
    """The nodes agent ``sa`` may use in ``attempt``: dstart + dgoal <= dist + its delay bound,
    inside its corridor if it has one; or the nodes of its spans."""
    i = sa.agent.id
    if i in attempt.spans:
        yield from (n for n, _, _ in attempt.spans[i])
        return
    slack = sa.dgoal[sa.graph.begin] + attempt.delays[i]
    keep = attempt.narrow.get(i)
    vertex = sa.graph.vertex
    for n, ds in sa.dstart.items():
        inside = keep is None or n not in vertex or vertex[n] in keep
        if inside and ds + sa.dgoal.get(n, slack + 1) <= slack:
            yield n


def window_size(stage: Stage, attempt: Attempt, h: int) -> int:
    """The size of ``attempt``'s window at horizon ``h`` in units (:mod:`dmapf.asp.limits`): each
    agent's cells, as the step program creates them, times the moves out of each (its wait too).
    A full window's size is computed once per stage and horizon (``stage.full_units``): the
    search, the ladder and the budget all ask for it."""
    full = len(attempt.delays) == len(stage.agents) and attempt.cuts_nothing(full_delay(stage, h))
    if full and h in stage.full_units:
        return stage.full_units[h]
    k = stage.time
    units = 0
    for i, bound in attempt.delays.items():
        sa = stage.agents[i]
        links = sa.graph.links
        dist = sa.dgoal[sa.graph.begin]
        end = min(k + dist + bound, h)
        cells = h - (k + dist) + 1  # stay: the goal's cells from the earliest arrival on
        units += max(cells, 0) * (1 + len(links.get(sa.graph.goal, ())))
        if i in attempt.spans:
            for n, t0, t1 in attempt.spans[i]:
                times = min(t1, h - sa.dgoal[n]) - max(t0, k + sa.dstart[n]) + 1
                units += max(times, 0) * (1 + len(links.get(n, ())))
            continue
        for n in window_nodes(sa, attempt):
            times = end - sa.dgoal[n] - (k + sa.dstart[n]) + 1
            units += max(times, 0) * (1 + len(links.get(n, ())))
    if full:
        stage.full_units[h] = units
    return units


def distance_facts(stage: Stage, attempt: Attempt) -> list[Symbol]:
    """``dd(s,A,N,dstart,dgoal)`` for the nodes ``attempt`` may use that no earlier attempt of the
    stage sent (recorded in ``stage.dd_sent``)."""
    S = number(stage.index)
    out = []
    for i in attempt.delays:
        sa = stage.agents[i]
        sent = stage.dd_sent.setdefault(i, set())
        A = number(i)
        for n in window_nodes(sa, attempt):
            if n not in sent:
                sent.add(n)
                node = node_symbol(stage.index, i, n)
                out.append(Function("dd", [S, A, node, number(sa.dstart[n]), number(sa.dgoal[n])]))
    return out


def attempt_facts(grid: Grid, stage: Stage, n: int, attempt: Attempt) -> list[Symbol]:
    """The facts of attempt ``n`` (its delay bounds, corridors, spans), under its own names (which
    say the stage and the attempt, so the facts do not)."""
    s = stage.index
    delay, narrowed, keep, span = (renamed(p, n) for p in ("delay", "narrowed", "keep", "span"))
    out = [Function(delay, [number(i), number(d)]) for i, d in attempt.delays.items()]
    for i, vs in attempt.narrow.items():
        A = number(i)
        out.append(Function(narrowed, [A]))
        out.extend(Function(keep, [A, number(vertex_id(grid, v))]) for v in vs)
        if OUT in stage.agents[i].graph.links:
            out.append(Function(keep, [A, node_symbol(s, i, OUT)]))
    for i, spans in attempt.spans.items():
        A = number(i)
        out.extend(Function(span, [A, node_symbol(s, i, m), number(t0), number(t1)]) for m, t0, t1 in spans)
    return out
