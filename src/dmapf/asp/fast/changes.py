"""Fewest changes (``--changes min``, SPEC section 3) on the fast encoding.

After the horizon search of a stage after an event has found the optimal horizon ``h*``, with the
makespan objective a kept plan comes first (:func:`kept_plan`: the old agents on their plans
before the event, the new ones planned around them, no grounding): when it changes nothing it is
the minimum, proven; else it is the plan to beat if it is better than the search's. Then an
attempt at ``h = h* + slack`` (``--makespan-slack``; 0 by default) adds a copy of the
``changes(s,a,h)`` part of ``encodings/fast.lp`` under an attempt's names: the search's own
last attempt when it grounded the full window at ``h*`` (no second grounding), or else a new
one, grounding the window of the plans that keep every old path (:func:`kept_paths_window`)
and, when that has none, a window near the best known plan (the full one when it is small:
:func:`changes_window`), each beside its step copy. That part counts, against the plan being
executed before the event, the old agents with a changed path, those with a changed plan and
the differing (agent, time) positions after ``k``, exactly as :func:`dmapf.metrics.quality`
measures them, and minimises them lexicographically *below* the objective's own cost (soc or
sop, priority 0): the plan stays optimal for the objective. With a slack the horizon may
exceed ``h*``; then the changes come first, the makespan above ``h*`` next (one unit per step,
so that a higher makespan is only taken when it lowers the changed paths or plans), the cost
after it, the positions last.

The plan before the event, per kind of agent (docs/design.md, "Fewest changes"):

- an agent waiting outside (``at_start: wait``) has as plan its planned entry and path: while
  outside it is absent, so entering at another time changes its plan (not its path);
- an agent that vanished at its goal before the event, or vanishes exactly at ``k``, and an agent
  that leaves at ``k`` are not in the stage: they are no old agents and count in no measure.

Before the whole window of the kept paths, its old agents and a few of the new ones are decided
(``on_subsets`` in :func:`fewest_changes`: the others left out, a relaxation); when the others can
be planned around that subset's optimal plan (:func:`dmapf.search.prioritized.extend`), the whole
plan has the subset's measures, which no plan of the stage can better.

The minimum is proven (``changes_optimal``) when the kept plan or the attempt changed nothing at
``h*`` (nothing is lower), or when clingo's optimisation finished before the deadline on the full
window (no plan of the method at that horizon is left out), on the window of the kept paths
when that has a plan (the least changes keep every path then), or on a subset of it whose plan
the others could be planned around. They share one time limit, half
of what the stage took so far (BUDGET_FACTOR); at it the best plan known answers, unproven.
With Replan-All the window of the kept paths has a time of its own (KEPT_PATHS_MAX_S): nothing
else keeps its old agents on their paths.
"""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass
from functools import cache

import clingo
from clingo import Function, Symbol

from dmapf.asp import control as ctlx
from dmapf.asp.fast import program, subsets
from dmapf.asp.fast.attempts import Attempt, full_delay, previous_nodes, walker
from dmapf.asp.fast.facts import number, window_size
from dmapf.asp.fast.graphs import Stage, vertex_id, within
from dmapf.asp.fast.models import Positions, decode, merge, node_positions
from dmapf.asp.session import SolveStats
from dmapf.costs import plan_costs
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.metrics import quality
from dmapf.model import AgentId, AtGoal, Grid, Objective, Plan, Settings, Vertex
from dmapf.search import prioritized
from dmapf.status import Status

log = logging.getLogger(__name__)

CHANGES_HEADER = "#program changes(s,a,h)."
CHANGES_FACTS = ("old", "onpath", "was", "gone", "tail", "prio", "late", "most")  # changes_facts
CHANGES_RULES = ("inside", "same", "moved", "offpath", "replanned", "busy")  # the part's heads
_NAMES = re.compile(r"\b(" + "|".join((*program.ATTEMPT_PREDICATES, *CHANGES_FACTS, *CHANGES_RULES)) + r")\(")

# The priorities of the measures (the objective's cost, soc or sop, is at priority 0). Without a
# slack the horizon is the optimal one and the changes come after the cost; with a slack the
# changed paths and plans come first, then the makespan (then the cost), the positions last.
PRIORITIES = {"path": -1, "plan": -2, "position": -3}
SLACK_PRIORITIES = {"path": 3, "plan": 2, "makespan": 1, "position": -1}

# The largest window (in cells) grounded in full for the changes attempt, so that its minimum is
# proven: larger full windows take long to ground (random-32-32-10, i1-input5: 40 agents, 58,722
# cells, about 40 s).
FULL_WINDOW_CELLS = 5_000
# Otherwise each agent may arrive this many steps later than in the best known plan or the plan
# before the event (Table 2 sample, room, Replan: 7 changed plans with 2, 5 with 4; with 6 the
# budget ran out).
CHANGES_MARGIN = 4
# and each new agent keeps within this many steps of its path in that plan (random-32-32-20,
# i1-input2, Replan: the attempt grounds in 1.2 s instead of 2.1 s and finds the same 1 changed
# plan; room, i1-input1: 10 changed plans in 22 s, against 9 in 27 s on the wider window)
NEW_CORRIDOR = 2

# The window of the kept paths holds the plans that keep every old path, when there are any.
# With Replan-All, whose changed paths nothing else bounds (tunnels keep old agents near their
# paths by themselves), that window is not held to the budget below: where the kept plan misses
# them, those plans take about what the tunnels of width 0 take to find them (a Replan-All stage
# of half a second on room-32-32-4 beside a window of 120k units: 7 s of grounding, 7 s of
# solving). Its grounding is started if estimated at most KEPT_PATHS_MAX_S, within the run's
# limit, and its optimisation may then run KEPT_PATHS_SOLVE_FACTOR times as long as the grounding
# took (at least the budget's time). Four: on experiment 1's g5 Instance4 (9 of 10 new agents
# stuck around the subset's plan, below), the window of 179k units grounds in 12-14 s and the
# core-guided optimisation finds its first plan (0 / 3 changed paths / plans) after 27-36 s of
# solving; with twice the grounding it found none, and the stage kept the 22 / 22 of its search.
KEPT_PATHS_MAX_S = 20.0
KEPT_PATHS_SOLVE_FACTOR = 4.0

# The changes attempt's own time limit: BUDGET_FACTOR times what the stage took to find its
# optimal makespan (the whole of `--changes any`'s work), at least BUDGET_FLOOR seconds, never
# past the run's deadline. Half, since Replan-All's window of the kept paths has its own time
# (above): on experiment 2 the slow stages are the tunnels' of width 0 on room, 10-60 s, whose
# optimisation, on the search's own window (reused), improves little in its second half
# (room-i1-input7, TC_W0: 0 / 7 changed paths / plans after 12 s and after 20 s). It covers
# the kept plan (below) and the attempt's grounding and solving: a grounding the budget cannot
# afford is not started. At the limit the best plan known
# is kept (the kept plan, the attempt's best model or the plan found), the minimum unproven.
# On experiment 2's sample a floor of 2 s lets random-32-32-20's quick stages find 1 changed
# plan where 1 s leaves the kept plan's 5; on room's quick stages the attempt's grounding is
# then refused at once, and 3 s only starts one that finds nothing better.
BUDGET_FACTOR = 0.5
BUDGET_FLOOR = 2.0
# The A* expansions of each try of the kept plan (the prioritized planner's default is 400,000:
# about a second on experiment 2's maps, half the budget's floor; with 100,000 a first try that
# fails on room took 0.6-0.8 s, with 30,000 0.1-0.2 s, and the ten random-map stages of i1
# proved the same five minima).
KEPT_EXPANSIONS = 30_000
# The width of the tunnels around the old paths of a try of the kept plan (kept_plan)
KEPT_TUNNEL = 2

# The subsets of the window of the kept paths decided first (on_subsets in fewest_changes): at
# most this many, each with the new agents stuck in the one before, while their units add up to
# at most this share of the whole window's (random-32-32-10, i1-input4, Replan-All: 0 / 1
# changed paths / plans, proven, in 3.8 s instead of 13.8 s on the whole window; on room-32-32-4
# the subsets often grow one agent at a time until the share is spent, and then the whole
# window decides).
SUBSET_ROUNDS = 5
SUBSET_SHARE = 0.5

# ground and solve one attempt, with extra parts added to the control (the session's _attempt_at),
# if it fits the time left until the deadline; then solve until that deadline or, when given,
# the deadline computed from the seconds the grounding took
SolveAttempt = Callable[
    [
        int,
        Attempt,
        float | None,
        SolveStats,
        Callable[[int], list[ctlx.Part]],
        Callable[[float], float | None] | None,
    ],
    tuple[Status, list[Symbol]],
]
# add extra parts to the search's last attempt, still grounded, and solve it again
Reuse = Callable[[float | None, SolveStats, Callable[[int], list[ctlx.Part]]], tuple[Status, list[Symbol]]]


@cache
def changes_program() -> str:
    """The text of the ``changes(s,a,h)`` part, without its ``#program`` line."""
    text = program.encoding_text()
    return text.split(CHANGES_HEADER)[1].split(program.STEP_HEADER)[0]


def changes_copy(attempt: int) -> str:
    """The changes part under attempt ``attempt``'s names: it reads that attempt's plan."""
    return _NAMES.sub(lambda m: program.renamed(m.group(1), attempt) + "(", changes_program())


@dataclass(frozen=True)
class Before:
    """What a stage after an event compares with: the plan being executed and the old agents."""

    plan: Plan
    old: frozenset[AgentId]

    def present(self, stage: Stage) -> set[AgentId]:
        """The old agents of ``stage`` that have a plan before the event."""
        return {a for a in stage.agents if a in self.old and a in self.plan.by_agent}


@dataclass(frozen=True)
class Fewest:
    """The plan with the fewest changes found; its makespan; ``proven``: the minimum is proven."""

    plan: Plan
    makespan: int
    proven: bool


def makespan_of(stage: Stage, positions: Positions) -> int:
    """The makespan of a stage's plan: the stage's time, or the latest time after which some agent
    is never again off its goal (absent counts as off before it enters, and as gone after it
    vanished at its goal)."""
    latest = stage.time
    for a, pos in positions.items():
        goal = stage.agents[a].agent.goal
        inside = sorted(t for t, v in pos.items() if v is not None)
        off = [t for t in inside if pos[t] != goal]
        if off:
            latest = max(latest, off[-1] + 1)
        elif inside and inside[0] > stage.time:
            latest = max(latest, inside[0])  # entered from outside straight onto its goal
    return latest


def changes_facts(
    grid: Grid,
    settings: Settings,
    stage: Stage,
    n: int,
    before: Before,
    h: int,
    optimal: int,
    most: int | None = None,
) -> Iterator[Symbol]:
    """The facts of the changes part for attempt ``n`` at horizon ``h`` (``optimal``: h*);
    ``most``: at most this many changed paths (the first measure; makespan objective only)."""
    stay = settings.at_goal is AtGoal.STAY
    k = stage.time

    def name(p: str) -> str:
        return program.renamed(p, n)

    if most is not None:
        yield Function(name("most"), [Function("path"), number(most)])
    for measure, p in (PRIORITIES if h == optimal else SLACK_PRIORITIES).items():
        yield Function(name("prio"), [Function(measure), number(p)])
    if h > optimal:
        yield Function(name("late"), [number(optimal)])
    for a in sorted(before.old & set(stage.agents)):
        r = before.plan.by_agent.get(a)
        if r is None:
            continue
        A = number(a)
        yield Function(name("old"), [A])
        for v in set(r.vertices()):
            yield Function(name("onpath"), [A, number(vertex_id(grid, v))])
        for t in range(k + 1, h + 1):
            was = before.plan.position(a, t, stay)
            if was is None:
                yield Function(name("gone"), [A, number(t)])
            else:
                yield Function(name("was"), [A, number(t), number(vertex_id(grid, was))])
        # after h every plan of the attempt has the agent at its goal (stay) or gone (vanish)
        after: Vertex | None = stage.agents[a].agent.goal if stay else None
        if any(before.plan.position(a, t, stay) != after for t in range(h + 1, before.plan.horizon + 1)):
            yield Function(name("tail"), [A])


def window_cells(stage: Stage, h: int, attempt: Attempt) -> int:
    """How many cells (agent, node, time) the window of ``attempt`` at horizon ``h`` has: what its
    grounding costs, nearly in proportion."""
    k = stage.time
    total = 0
    for i, d in attempt.delays.items():
        sa = stage.agents[i]
        dist = sa.dgoal[sa.graph.begin]
        end = min(h, k + dist + d)
        for n, ds in sa.dstart.items():
            dg = sa.dgoal.get(n)
            if dg is not None and ds + dg <= dist + d:
                total += max(0, end - dg - (k + ds) + 1)
    return total


def arrival(plan: Plan, a: AgentId, goal: Vertex, k: int, stay: bool) -> int:
    """When agent ``a`` reaches ``goal`` for the last time in ``plan`` (k at the earliest)."""
    r = plan.by_agent.get(a)
    if r is None:
        return k
    if not stay:
        return max(k, r.end_time)
    t = max(k, r.end_time)
    while t - 1 >= max(k, r.start_time) and r.at(t - 1) == goal:
        t -= 1
    return t


def changes_window(
    grid: Grid, stage: Stage, h: int, full: int, known: Plan, before: Before, stay: bool
) -> Attempt:
    """The window the changes attempt grounds: the full one (delay bound ``full``) when it has at
    most FULL_WINDOW_CELLS cells. Else each agent's delay bound is the largest it has in the best
    known plan ``known`` and the plan before the event, plus CHANGES_MARGIN; an old agent on the
    grid keeps to the vertices of those two plans (its old path, retimed, or the detour found),
    and a new one to the vertices within NEW_CORRIDOR of its path in ``known`` (the changes are
    the old agents', so the new ones need only room to step aside)."""
    everything = Attempt({i: full for i in stage.agents})
    if window_cells(stage, h, everything) <= FULL_WINDOW_CELLS:
        return everything
    delays = {}
    narrow: dict[AgentId, frozenset[Vertex]] = {}
    for i, sa in stage.agents.items():
        dist = sa.dgoal[sa.graph.begin]
        plans = [known] if i not in before.old else [known, before.plan]
        late = max(arrival(p, i, sa.agent.goal, stage.time, stay) - stage.time - dist for p in plans)
        delays[i] = min(full, max(0, late) + CHANGES_MARGIN)
        if i in before.old and not sa.graph.along_path:
            narrow[i] = frozenset(v for p in plans if (r := p.by_agent.get(i)) for v in r.path)
        elif i not in before.old and (r := known.by_agent.get(i)) is not None:
            narrow[i] = tunnel_vertices(grid, r.vertices(), NEW_CORRIDOR)
    return Attempt(delays, narrow)


def kept_plan(
    grid: Grid, settings: Settings, stage: Stage, before: Before, optimal: int, deadline: float | None
) -> list[Positions]:
    """Plans of the stage with makespan at most ``optimal`` in which the old agents keep their
    remaining plans where they can, as positions (none found in the planner's budget: none).

    Prioritized planning (:func:`dmapf.search.prioritized.plan`): each old agent prefers its
    nodes from k on in the plan before the event (as the session's hint does) and goes first;
    the new agents are planned around them by space-time A*, and one that finds no way is
    promoted before them. First every old agent is confined to its old path (retimed at most:
    no changed path); that plan, if found, is the only one. Else two tries, each plan found is
    returned (the caller keeps the better): free the old agents that block a new agent (one
    that finds no way among the confined old agents alone frees those whose old plan crosses its
    own shortest way, planned as if no one else were there); and confine every old agent to the
    tunnel of width KEPT_TUNNEL around its old path (room-32-32-4, i2-input1: where no plan
    keeps every path, the tunnels of width 2 change 14 paths and Replan-All 17). When neither
    finds one, all of them free. Each agent's graph is the method's, so the plan is one of the
    method. Each try has KEPT_EXPANSIONS A* expansions (the ones of single new agents a tenth
    of that)."""
    k = stage.time
    stay, following = settings.at_goal is AtGoal.STAY, settings.following_conflicts
    old = before.present(stage)

    def walkers(free: Collection[AgentId], width: int = 0) -> list[prioritized.Walker]:
        out = []
        for i, sa in stage.agents.items():
            preferred = None
            if i in old:
                preferred = previous_nodes(grid, sa, k, before.plan)
                if i not in free:  # confined near its old path's cells (on them: retimed at most)
                    path = before.plan.by_agent[i].path
                    cells = frozenset(path) if width == 0 else tunnel_vertices(grid, path, width)
                    narrow = within(sa, cells.__contains__)
                    if narrow.graph.begin in narrow.dgoal:  # else its path must change anyway
                        sa = narrow
            out.append(walker(sa, preferred))
        return out

    def attempt(ws: list[prioritized.Walker], budget: int = KEPT_EXPANSIONS) -> Positions | None:
        paths = prioritized.plan(
            ws, k, optimal, stay=stay, following=following, target=optimal, budget=budget, deadline=deadline
        )
        return None if paths is None else node_positions(stage, paths)

    confined = walkers(())
    kept = attempt(confined)
    if kept is not None:
        return [kept]
    found: list[Positions] = []
    if not prioritized.expired(deadline):
        fixed = [w for w in confined if w.id in old]
        free: set[AgentId] = set()
        for w in confined:
            if w.id in old or attempt([*fixed, w], KEPT_EXPANSIONS // 10) is not None:
                continue
            alone = attempt([w], KEPT_EXPANSIONS // 10)
            if alone is not None:
                free |= crossing(before.plan, old, alone, k, optimal, stay, following)
        if free and (kept := attempt(walkers(free))) is not None:
            found.append(kept)
    if not prioritized.expired(deadline) and (kept := attempt(walkers((), KEPT_TUNNEL))) is not None:
        found.append(kept)
    if not found and not prioritized.expired(deadline) and (kept := attempt(walkers(old))) is not None:
        found.append(kept)
    return found


def crossing(
    plan: Plan, old: set[AgentId], others: Positions, k: int, h: int, stay: bool, following: bool
) -> set[AgentId]:
    """The agents of ``old`` whose positions in ``plan`` from ``k`` to ``h`` conflict with the
    positions ``others`` (vertex and swapping conflicts; following ones with ``following``)."""

    def at(pos: dict[int, Vertex | None], t: int) -> Vertex | None:
        if t in pos:
            return pos[t]
        return pos[max(pos)] if stay and pos and max(pos) < t else None

    cells: set[tuple[Vertex, int]] = set()
    moves: set[tuple[Vertex, Vertex, int]] = set()
    for pos in others.values():
        for t in range(k, h + 1):
            v, u = at(pos, t), at(pos, t - 1)
            if v is not None:
                cells.add((v, t))
                if u is not None and u != v:
                    moves.add((u, v, t))
    near = (-1, 0, 1) if following else (0,)
    out = set()
    for a in old:
        for t in range(k, h + 1):
            v, u = plan.position(a, t, stay), plan.position(a, t - 1, stay)
            if v is None:
                continue
            if any((v, t + d) in cells for d in near) or (u is not None and (v, u, t) in moves):
                out.add(a)
                break
    return out


def fewest_changes(
    solve_attempt: SolveAttempt,
    control: clingo.Control,
    grid: Grid,
    settings: Settings,
    stage: Stage,
    before: Before,
    prefix: Plan,
    found: Plan,
    optimal: int,
    cap: int,
    slack: int,
    deadline: float | None,
    stats: SolveStats,
    spent: float = 0.0,
    reuse: Reuse | None = None,
    unbounded: bool = False,
) -> Fewest | None:
    """The plan of stage ``stage`` that changes the fewest old agents (see the module), at most
    ``slack`` steps above the optimal horizon ``optimal``, or None: then the caller keeps
    ``found``, the plan of its horizon search.

    Makespan objective: first the kept plan (:func:`kept_plan`). When it changes nothing, it is
    the minimum, proven, and no attempt is grounded; else the better of it and ``found`` is the
    plan to beat, and its changed paths bound the attempt's (the ``most`` fact).

    Then, without a slack, ``reuse`` (when the search's last attempt, the one that found
    ``found``, grounded the full window at ``optimal``) adds the changes part to that ground
    window and optimises there: no window is grounded again, and a finished optimisation is the
    proven minimum. Else, when the changed paths come first (the makespan objective, or a
    slack), the window of the plans that change no path (:func:`kept_paths_window`); when it
    has none, the changes window (:func:`changes_window`).

    A plan is returned when its minimum is proven, or else the best known in the order the
    attempts minimise: an attempt's (from a smaller window, or cut short by the deadline or the
    budget: see BUDGET_FACTOR; ``spent`` is what the stage took so far, in seconds), or the
    kept plan when that is better than both. ``unbounded``: the method bounds no old agent's
    path (Replan-All), and the window of the kept paths gets its own time (KEPT_PATHS_MAX_S)."""
    limit = deadline  # the run's own
    deadline = ctlx.within(deadline, max(BUDGET_FLOOR, BUDGET_FACTOR * spent))
    h = min(optimal + slack, cap)
    full = full_delay(stage, h)  # a delay bound this large cuts nothing
    stay, following = settings.at_goal is AtGoal.STAY, settings.following_conflicts
    late = h > optimal

    def key(plan: Plan, makespan: int) -> tuple[int, ...]:
        return order(grid, settings, stage, before, plan, makespan, late)

    best: Fewest | None = None  # the kept plan, when it is better than the plan found
    best_key = key(found, optimal)
    most = None
    if settings.objective is Objective.MAKESPAN:
        for kept in kept_plan(grid, settings, stage, before, optimal, deadline):
            plan = merge(prefix, kept, stage.time)
            makespan = makespan_of(stage, kept)
            mine = key(plan, makespan)
            if not any(order(grid, settings, stage, before, plan, makespan, False)):
                return Fewest(plan, makespan, True)  # nothing changed, at h*: nothing is lower
            if mine < best_key:
                best, best_key = Fewest(plan, makespan, False), mine
        # the changed paths come first (cost is 0: makespan objective), with or without a slack
        most = best_key[0] if late else best_key[1]

    solve_conf = control.configuration.solve
    assert isinstance(solve_conf, clingo.Configuration)
    solver_conf = control.configuration.solver
    assert isinstance(solver_conf, clingo.Configuration)

    answered = [Status.OK]  # how the last attempt of minimise ended

    def minimise(window: Attempt | None, most: int | None, own_time: bool = False) -> Fewest | None:
        """Ground ``window`` at ``h`` (None: add to the search's ground window) with the changes
        part (at most ``most`` changed paths) and optimise; the best plan found (``proven``: the
        optimisation finished), or None (no plan, or none before the deadline). ``own_time``:
        the window's time is its own (KEPT_PATHS_MAX_S), not the budget's."""
        until = [deadline]  # the deadline the solve had

        def solve_until(grounded: float) -> float | None:
            own = ctlx.within(limit, KEPT_PATHS_SOLVE_FACTOR * grounded)
            until[0] = own if deadline is None else max(deadline, own)
            return until[0]

        start_by = deadline
        if own_time:
            start_by = time.monotonic() + KEPT_PATHS_MAX_S
            start_by = start_by if limit is None else min(limit, start_by)

        def extra(n: int) -> list[ctlx.Part]:
            made = list(changes_facts(grid, settings, stage, n, before, h, optimal, most))
            ctlx.add_facts(control, made, stats)
            name = f"changes{n}"
            control.add(name, ["s", "a", "h"], changes_copy(n))
            return [(name, [clingo.Number(stage.index), clingo.Number(n), clingo.Number(h)])]

        models, strategy = solve_conf.models, solver_conf.opt_strategy
        solve_conf.models = "0"  # optimise: enumerate better plans up to the optimum
        # core-guided optimisation: the least changes are usually near zero, where its lower
        # bounds meet the optimum quickly (random-32-32-10, 40 agents: 1.7 s, against no proof
        # in 50 s with the default branch-and-bound)
        solver_conf.opt_strategy = "usc"
        try:
            if window is None:
                assert reuse is not None
                status, symbols = reuse(deadline, stats, extra)
            else:
                status, symbols = solve_attempt(
                    h, window, start_by, stats, extra, solve_until if own_time else None
                )
        finally:
            solve_conf.models, solver_conf.opt_strategy = models, strategy
        answered[0] = status
        if status is not Status.OK:
            return None
        positions = decode(stage, grid.width, symbols)
        plan = merge(prefix, positions, stage.time)
        return Fewest(plan, makespan_of(stage, positions), not ctlx.expired(until[0]))

    def better(fewest: Fewest) -> Fewest | None:
        """``fewest`` unless it is unproven and worse than the best known (a plan of a smaller
        window, or of an interrupted optimisation, may be worse, for the cost or the changes)."""
        if fewest.proven or key(fewest.plan, fewest.makespan) <= best_key:
            return fewest
        return best

    def on_subsets(keeping: Attempt) -> tuple[Fewest | None, bool]:
        """The fewest changes among the plans that change no path, decided on the old agents and
        some of the new ones (the others left out: a relaxation, whose minimum is at most the
        stage's). First no new agent; while the others cannot be planned around the subset's
        optimal plan, the ones stuck join, at most SUBSET_ROUNDS times and while the subsets'
        units add up to at most a SUBSET_SHARE of the window's. When they can, the whole plan has
        the subset's measures: the minimum, proven. Returns that plan, or None and whether no
        plan keeps every path (the subset has none, so the stage has none)."""
        old = before.present(stage)
        new = [a for a in stage.agents if a not in old]
        members = set(old)
        allowed = SUBSET_SHARE * window_size(stage, keeping, h)
        for _ in range(SUBSET_ROUNDS):
            narrow = {i: cells for i, cells in keeping.narrow.items() if i in members}
            window = Attempt({i: full for i in members}, narrow, subset=True)
            allowed -= window_size(stage, window, h)
            if allowed < 0 or len(members) == len(stage.agents):
                break
            fewest = minimise(window, 0, unbounded)
            log.debug(
                "stage %d, fewest changes on %d of %d new agents: %s%s",
                stage.index,
                len(members - old),
                len(new),
                answered[0].value,
                "" if fewest is None else f", proven {fewest.proven}",
            )
            if fewest is None:
                return None, answered[0] is Status.UNSAT
            if not fewest.proven:
                break
            plan, stuck = extended(fewest.plan, members)
            if plan is not None:
                makespan = makespan_of(stage, plan)
                whole = merge(prefix, plan, stage.time)
                if key(whole, makespan) == key(fewest.plan, fewest.makespan):
                    return Fewest(whole, makespan, True), False
                break
            log.debug(
                "stage %d, fewest changes: %d new agents stuck around the subset's plan",
                stage.index,
                len(stuck),
            )
            members |= stuck
        return None, False

    def extended(subset: Plan, members: set[AgentId]) -> tuple[Positions | None, set[AgentId]]:
        """The agents of ``members`` on their plans in ``subset``, the others planned around them
        (:func:`dmapf.search.prioritized.extend`) as positions; or None and the ones stuck."""
        ours = subsets.SubsetPlan(grid, stage, members, subset, h, stay, following, limit)
        paths, stuck = ours.extended(KEPT_EXPANSIONS)
        return (None, stuck) if paths is None else (node_positions(stage, paths), set())

    if reuse is not None and not late:
        fewest = minimise(None, most)
        if fewest is not None:
            return better(fewest)  # the full window: its finished optimisation is the minimum
        if ctlx.expired(deadline):
            return best
    if late or settings.objective is Objective.MAKESPAN:
        # The changed paths come first: the plans that change no path, if there are any, hold
        # the minimum, and their window (every delay bound in full) holds them all.
        keeping = kept_paths_window(stage, before, full)
        if keeping is not None and settings.objective is Objective.MAKESPAN:
            # first on a few of the new agents: often a proof, else the proof that no plan
            # keeps every path, at a fraction of the grounding
            fewest, none = on_subsets(keeping)
            if fewest is not None:
                return fewest
            if none:
                keeping = None
            elif ctlx.expired(deadline if not unbounded else limit):
                return best
        if keeping is not None:
            fewest = minimise(keeping, 0, unbounded)
            if fewest is not None:
                return better(fewest)
            if ctlx.expired(deadline):
                return best  # cut short: no time is left for another attempt
            # no plan keeps every path (at least one changes, which the attempt below finds), or
            # the window was too large to start: the smaller one below may fit
    window = changes_window(grid, stage, h, full, best.plan if best else found, before, stay)
    complete = window.cuts_nothing(full)
    fewest = minimise(window, most)
    if fewest is None:
        return best
    # proven: the optimisation finished on the full window; or it found no change at all at the
    # optimal makespan, which no window can better
    unchanged = settings.objective is Objective.MAKESPAN and not late
    unchanged = unchanged and not any(key(fewest.plan, fewest.makespan))
    return better(Fewest(fewest.plan, fewest.makespan, fewest.proven and (complete or unchanged)))


def kept_paths_window(stage: Stage, before: Before, full: int) -> Attempt | None:
    """The full window (every delay bound ``full``) in which each old agent keeps to the vertices
    of its plan before the event: exactly the plans that change no path (a path changes when it
    visits a vertex the old one did not, :func:`dmapf.metrics.quality`); None when some old agent
    cannot reach its goal on those vertices (its path must change)."""
    narrow: dict[AgentId, frozenset[Vertex]] = {}
    for i, sa in stage.agents.items():
        r = before.plan.by_agent.get(i)
        if i not in before.old or r is None or sa.graph.along_path:
            continue  # a new agent, or one held to its path already (Revise-and-Augment)
        cells = frozenset(r.vertices())
        if sa.graph.begin not in within(sa, cells.__contains__).dgoal:
            return None
        narrow[i] = cells
    return Attempt({i: full for i in stage.agents}, narrow)


def order(
    grid: Grid, settings: Settings, stage: Stage, before: Before, plan: Plan, makespan: int, slack: bool
) -> tuple[int, ...]:
    """The measures the changes attempt minimises, most important first: without a slack the
    objective's cost, the changed paths, plans and positions; with one the changed paths and plans,
    the makespan, the cost, the positions (the order of PRIORITIES and SLACK_PRIORITIES)."""
    stay = settings.at_goal is AtGoal.STAY
    q = quality(grid, before.plan, plan, before.old & set(stage.agents), stay, widths=())
    cost = 0
    if settings.objective is not Objective.MAKESPAN:
        mine = Plan.of(r for r in plan if r.agent in stage.agents)
        costs = plan_costs(mine, {i: sa.agent.goal for i, sa in stage.agents.items()}, set())
        cost = costs.soc if settings.objective is Objective.SOC else costs.sop
    if slack:
        return (q.path_changes, q.plan_changes, makespan, cost, q.changed_positions)
    return (cost, q.path_changes, q.plan_changes, q.changed_positions)
