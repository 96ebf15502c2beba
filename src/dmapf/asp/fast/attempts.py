"""Which windows a stage grounds, in which order: the attempt policy and the horizon search.

A stage searches the least horizon (makespan) with a plan, from its lower bound up
(:class:`HorizonSearch`). At each horizon it grounds one or more *attempts*, each a window of
the full program: per agent a bound on its delay, and optionally corridors (old agents near
their previous paths) or spans (every agent near a prioritized plan). An attempt only removes
cells, so a plan it finds is a plan of the method; the last attempt at a horizon cuts nothing,
so only it can prove that the horizon has no plan.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from dmapf.asp import limits as calibration
from dmapf.asp.fast.graphs import OUT, Stage, StageAgent, vertex_id
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.model import AgentId, AtGoal, Grid, Objective, Plan, Settings, Vertex
from dmapf.search import displace, lacam, prioritized
from dmapf.search.prioritized import Node

log = logging.getLogger(__name__)

# The first delay bound tried at a horizon (makespan objective): most plans that exist at a
# horizon have one in which every agent arrives at most this many steps after its distance.
FIRST_DELAY = 2
# The uniform delay bounds tried before the full window, as multiples of FIRST_DELAY: two small
# attempts, then the proof (more small ones cost more groundings than they save).
DELAY_STEPS = (1, 2)
# Width of the corridor around old agents' previous paths tried first after a change: they
# usually keep to their old plans, give or take a side step.
NARROW = 2
# A window that cuts little is not worth its grounding: when an attempt's window has more than
# this share of the full window's units, the full window (which can also prove) is grounded
# instead. Grounding grows as the units to the power 1.75 (asp.limits), so such an attempt costs
# a third of the full one or more, and it usually fails when the narrower ones before it did
# (g2-instance4's join with TC_W0: 54k and 74k units unsat before the full 88k).
WORTH_SHARE = 0.5
# How many horizons above the distance bound the subsets may rule out before the quick planners
# run (each costs a few tiny groundings; the search's own subset attempts go on past them).
RAISE_STEPS = 8
# The hint's window: each agent on its prioritized path's nodes, at most this many steps before
# or after that plan's visits (0 for an old agent that keeps its previous plan): room for clingo
# to find a plan of its own while the prioritized plan is surely inside.
HINT_SLACK = 1
# How far above the lower bound the prioritized plan may end: at least HINT_REACH steps, or a
# HINT_REACH_DIVISOR-th of the stage's remaining length; beyond that the plain attempts are cheaper.
HINT_REACH = 8
HINT_REACH_DIVISOR = 4
# Under a deadline the prioritized plan is also the stage's answer if the search cannot finish,
# so it may spend more: this many A* expansions per agent (the default budget does not cover one
# pass of a couple of hundred agents on a 32x32 map), but at most this share of the time left.
ANYTIME_EXPANSIONS_PER_AGENT = 20_000
PLANNING_SHARE = 0.8
# Otherwise each quick planner may cost a share of what it can save: the grounding of the
# stage's full window at its lower bound (what the driver grounds when no quick plan reaches it,
# after narrower windows, and then solves; estimated as asp.limits does, without its margin),
# and at least a floor. Their work is counted, not timed, so that a stage is planned the same
# way on any machine and load: A* expansions and PIBT moves per second of that estimate, as
# measured on the development machine (about 400k expansions and 200k moves a second).
# Cooperative A* gets a whole share and a floor of half a second: it gives most hints, and finds
# them early (up to 0.4 s on experiment 1's stages) where it finds them at all. PIBT/LaCAM a
# quarter: on the D-MAPF stages of experiments 1 and 2 it rarely finds a plan where A* found
# none, and it uses its whole budget when it finds none (3 s of room-i1-input5's 5.6 s with
# TG_W0); the large MAPF stages it was made for have full windows of millions of units, so it
# keeps its whole budget there.
EXPANSIONS_PER_SECOND = 400_000
# Where subsets may decide the bound (asp/fast/subsets.py), cooperative A* is paused after this
# many expansions (half a second) while it misses the bound: most stages it reaches the bound on
# reach it within them, and the subsets, when it does not, often find the plan at the bound
# they raise
FIRST_EXPANSIONS = 200_000
MOVES_PER_SECOND = 200_000
ASTAR_SHARE, ASTAR_FLOOR_SECONDS = 1.0, 0.5
LACAM_SHARE, LACAM_FLOOR_SECONDS = 0.25, 0.05


@dataclass
class Hint:
    """What a prioritized plan tells the search: a horizon with a plan inside these spans.

    ``delays``: how late each agent arrives in that plan; ``spans``: each agent's nodes with
    the times around its visits, (node, first time, last time); ``paths``: the plan itself, each
    agent's nodes from the stage's time on."""

    horizon: int
    delays: dict[AgentId, int]
    spans: dict[AgentId, list[tuple[Node, int, int]]]
    paths: dict[AgentId, list[Node]]


@dataclass
class Attempt:
    """One attempt's window: each agent's delay bound, and (optionally) the corridors that keep
    old agents near their previous paths, or the spans that keep agents near a prioritized plan."""

    delays: dict[AgentId, int]
    narrow: dict[AgentId, frozenset[Vertex]] = field(default_factory=dict)
    spans: dict[AgentId, list[tuple[Node, int, int]]] = field(default_factory=dict)
    # only the agents of ``delays`` take part (the others are left out): a plan of theirs is no
    # plan of the stage, but if they have none at the horizon, the stage has none (a relaxation)
    subset: bool = False

    def cuts_nothing(self, full: int) -> bool:
        """Whether this is the full window for the delay bound ``full``: no agent left out, no
        corridor or span, every delay bound at least ``full``."""
        if self.subset or self.narrow or self.spans:
            return False
        return all(d >= full for d in self.delays.values())


class HorizonSearch:
    """The least horizon in [lb, cap] with a plan, knowing that a plan at h gives one at h+1
    (every agent waits once more, at its goal or gone): galloping up from the lower bound until a
    plan is found, then bisecting between the largest horizon without one and the smallest with."""

    def __init__(self, lb: int, cap: int) -> None:
        self.lo = lb - 1  # the largest horizon known to have no plan
        self.best: int | None = None  # the smallest horizon known to have one
        self.cap = cap
        self.step = 1

    def next(self) -> int | None:
        if self.best is None:
            h = min(self.lo + self.step, self.cap)
            return h if h > self.lo else None
        if self.best - self.lo <= 1:
            return None
        return (self.lo + self.best) // 2

    def record(self, h: int, found: bool) -> None:
        if found:
            self.best = h if self.best is None else min(self.best, h)
        else:
            self.lo = max(self.lo, h)
            if self.best is None:
                self.step *= 2


def first_delay(settings: Settings, max_horizon: int) -> int:
    """The first delay bound tried at a horizon; costs other than the makespan need all plans."""
    if settings.objective is Objective.MAKESPAN:
        return FIRST_DELAY
    return max_horizon


def hint_limit(k: int, lb: int, cap: int) -> int:
    """The latest arrival the prioritized plan of a stage at ``k`` may have (see HINT_REACH)."""
    return min(cap, lb + max(HINT_REACH, (lb - k) // HINT_REACH_DIVISOR))


def grounding_seconds(units: int) -> float:
    """The seconds a grounding of ``units`` takes on the development machine, idle (the
    calibration of :mod:`dmapf.asp.limits` without its margin, its load factor or what a run
    learns: the same for the same stage everywhere)."""
    scale: float = (units / calibration.REFERENCE_UNITS) ** calibration.TIME_EXPONENT
    return calibration.FIXED_SECONDS + calibration.REFERENCE_SECONDS * scale


@dataclass(frozen=True)
class QuickLimits:
    """What a stage's quick planners may spend: A* expansions, PIBT moves (each LaCAM call), and
    the time they must stop by (None: no deadline)."""

    expansions: int
    moves: int
    deadline: float | None = None


def planning_limits(deadline: float | None, agents: int, saves: float | None = None) -> QuickLimits:
    """The quick planners' limits in a stage with ``deadline``, when the full window at the lower
    bound would take about ``saves`` seconds to ground (None: no estimate, the default budgets).

    When that grounding cannot finish before the deadline (``saves`` is None then), the quick
    plan is likely the stage's answer: it gets a larger budget and a share of the time left.
    Otherwise each planner's work is a share of what it may save (ASTAR_SHARE, LACAM_SHARE), at
    least a floor, within the default budgets."""
    if saves is None:
        if deadline is None:
            return QuickLimits(prioritized.EXPANSION_BUDGET, lacam.MOVE_BUDGET)
        now = time.monotonic()
        budget = max(prioritized.EXPANSION_BUDGET, ANYTIME_EXPANSIONS_PER_AGENT * agents)
        return QuickLimits(budget, lacam.MOVE_BUDGET, now + PLANNING_SHARE * max(0.0, deadline - now))
    astar = EXPANSIONS_PER_SECOND * max(ASTAR_FLOOR_SECONDS, ASTAR_SHARE * saves)
    pibt = MOVES_PER_SECOND * max(LACAM_FLOOR_SECONDS, LACAM_SHARE * saves)
    return QuickLimits(
        min(prioritized.EXPANSION_BUDGET, int(astar)), min(lacam.MOVE_BUDGET, int(pibt)), deadline
    )


def full_delay(stage: Stage, h: int) -> int:
    """The delay bound that cuts nothing at horizon ``h``: the full window of ``stage``."""
    return h - stage.time - min(sa.dgoal[sa.graph.begin] for sa in stage.agents.values())


def full_window(stage: Stage, h: int) -> Attempt:
    """The attempt that cuts nothing at horizon ``h``: every agent, the delay bound in full."""
    return Attempt(dict.fromkeys(stage.agents, full_delay(stage, h)))


def attempts(
    h: int,
    full: int,
    stage: Stage,
    first: int,
    hint: Hint | None,
    narrow: Callable[[], dict[AgentId, frozenset[Vertex]]],
) -> list[Attempt]:
    """The attempts at horizon ``h``, the last cutting nothing (delay bound ``full``).

    At the horizon of the prioritized plan (the hint), the cells near that plan's schedule
    form a window that holds a plan. Elsewhere: a horizon that has a plan usually has one
    with small delays, found on a small ground program; and after a change, usually one
    where the old agents stay near their previous paths (``narrow()``: corridors of width NARROW
    around them, none before the first change; asked for only when needed): that is tried
    first. Proving that a horizon has no plan needs the full window, so after two small
    attempts the search goes straight to it.
    """
    ids = list(stage.agents)
    last = Attempt({i: full for i in ids})
    if hint is not None and h == hint.horizon:
        return [Attempt(hint.delays, spans=hint.spans), last]
    tries: list[Attempt] = []
    if first < full and (corridors := narrow()):
        tries.append(Attempt({i: first for i in ids}, corridors))
    uniform = [Attempt({i: d for i in ids}) for m in DELAY_STEPS if (d := m * first) < full]
    tries += uniform[len(tries) :]
    if hint is not None:  # the delays the prioritized plan needed at its (later) horizon
        widest = DELAY_STEPS[-1] * first
        tries.append(Attempt({i: min(full, max(widest, d)) for i, d in hint.delays.items()}))
    return [*tries, last]


def worth_grounding(
    tries: list[Attempt], size: Callable[[Attempt], int], fits: Callable[[int], bool]
) -> Iterator[tuple[Attempt, int]]:
    """The attempts of a horizon (``tries``, the last cutting nothing) to ground, in order, with
    their ``size`` in units (computed as they are reached): all of them when the full window does
    not ``fit`` the budget (the narrower ones may still find a plan); otherwise the full window,
    the hint's spans (a plan is surely inside) and the windows of at most WORTH_SHARE of its
    size."""
    if all(a.spans for a in tries[:-1]):  # nothing to skip: no need to size the full window yet
        yield from ((a, size(a)) for a in tries)
        return
    full = size(tries[-1])
    keep_all = not fits(full)
    for a in tries[:-1]:
        units = size(a)
        if keep_all or a.spans or units <= WORTH_SHARE * full:
            yield a, units
    yield tries[-1], full


def prioritized_hint(
    grid: Grid,
    settings: Settings,
    k: int,
    agents: list[StageAgent],
    lb: int,
    limit: int,
    first: int,
    last_plan: Plan | None,
    limits: QuickLimits,
    raise_bound: Callable[[int], tuple[int, dict[AgentId, list[Node]] | None]] | None = None,
    displacing: bool = True,
) -> Hint | None:
    """A quick plan's horizon (at most ``limit``), per-agent delays and spans, or None (none
    found within ``limits``, see :func:`planning_limits`).

    The prioritized plan (cooperative A*) first; when it has spent FIRST_EXPANSIONS without
    reaching the lower bound ``lb`` (or ended without), ``raise_bound`` raises the bound past the
    horizons that subsets of the agents rule out, and may give the plan at the raised bound
    (asp/fast/subsets.py), which ends the quick planning. While the plan misses the bound (or
    there is none), after a change and if ``displacing``, planned agents step aside for those
    that find no way (:mod:`dmapf.search.displace`: the joins of agents kept to their old paths,
    where cooperative A* mostly finds nothing); its plan, which ends earlier, replaces A*'s.
    While the best plan still misses the bound, and no agent is held to its path or tunnel,
    PIBT with LaCAM's search (:mod:`dmapf.search.lacam`) looks for one that ends earlier, and,
    if it found one, with its
    other order of priority too (where the first order found nothing in its budget, the second
    mostly finds nothing in its own either; of the stages measured only g2-instance3's join had
    a plan from it, and grounds its window instead); the plan with the earliest last arrival is
    the hint: the lower the hint, the fewer horizons the driver must decide on full windows.
    Only for the makespan objective: the other costs need every plan
    of a horizon."""
    if settings.objective is not Objective.MAKESPAN:
        return None
    started = time.perf_counter()
    walkers = [walker(sa, previous_nodes(grid, sa, k, last_plan)) for sa in agents]
    stay, following = settings.at_goal is AtGoal.STAY, settings.following_conflicts
    # the subsets (asp/fast/subsets.py) are asked once cooperative A* has spent FIRST_EXPANSIONS
    # without reaching the bound: they raise it past the horizons they rule out, and often find
    # the plan at the raised bound, which no quick planner can better (then A* stops)
    decided: dict[AgentId, list[Node]] | None = None
    asked = False

    def ask() -> int | None:
        nonlocal lb, decided, asked
        assert raise_bound is not None
        asked = True
        lb, decided = raise_bound(lb)
        return None if decided is not None else lb

    pause = raise_bound is not None and limits.expansions > FIRST_EXPANSIONS
    found: list[str] = []  # each planner's last arrival and seconds, for the log

    def ends(name: str, out: dict[int, list[Node]] | None, since: float) -> int | None:
        end = None if out is None else max(k + len(p) - 1 for p in out.values())
        found.append(f"{name} {end} in {time.perf_counter() - since:.2f} s")
        return end

    since = time.perf_counter()
    paths = prioritized.plan(
        walkers,
        k,
        limit,
        stay=stay,
        following=following,
        target=lb,
        budget=limits.expansions,
        deadline=limits.deadline,
        pause=(FIRST_EXPANSIONS, ask) if pause else None,
    )
    horizon = ends("cooperative A*", paths, since)
    if raise_bound is not None and not asked and (horizon is None or horizon > lb):
        ask()  # A* ended before its pause: the subsets now
    if decided is not None:
        paths = decided
        horizon = max(k + len(p) - 1 for p in paths.values())
    # after a change (old agents with their previous plans), agents that step aside for those
    # that find no way; at stage 0 it does worse than PIBT/LaCAM on the large maps (room-32-32-4,
    # 200 agents: 120 in 20 s, PIBT/LaCAM 95, lower bound 58)
    after_change = any(w.preferred is not None for w in walkers)
    if displacing and after_change and (horizon is None or horizon > lb):
        since = time.perf_counter()
        moved = displace.plan(
            walkers,
            k,
            limit if horizon is None else horizon - 1,
            stay=stay,
            following=following,
            target=lb,
            budget=limits.expansions,
            deadline=limits.deadline,
        )
        end = ends("displacing", moved, since)
        if end is not None:
            paths, horizon = moved, end
    # PIBT's two orders of priority, as long as the bound is missed; not where agents are held to
    # their paths or tunnels (TC, TG, R&A after a change): PIBT moves every agent greedily towards
    # its goal, and one that cannot step off its path boxes the others in (on the D-MAPF stages of
    # experiments 1 and 2 it found a plan in none of its 26 calls there, 6.1 s in all)
    held = any(w.confined for w in walkers)
    for latest in (False, True):
        if held or (horizon is not None and horizon <= lb):
            break
        since = time.perf_counter()
        # bounded by the same limit, not by the best horizon so far: its search finds a plan
        # first and then shorter ones, and under a tight bound it rarely finds the first
        other = lacam.plan(
            walkers,
            k,
            limit,
            stay=stay,
            following=following,
            target=lb,
            budget=limits.moves,
            latest=latest,
            deadline=limits.deadline,
        )
        end = ends("LaCAM, latest first" if latest else "LaCAM", other, since)
        if end is not None and (horizon is None or end < horizon):
            paths, horizon = other, end
        if end is None:
            break  # the first order found nothing in its budget: the second mostly finds nothing either
    log.debug(
        "quick plans at %d (lower bound %d, limit %d): %s; %.3f s in all (budgets %d expansions, %d moves)",
        k,
        lb,
        limit,
        ", ".join(found),
        time.perf_counter() - started,
        limits.expansions,
        limits.moves,
    )
    if paths is None or horizon is None:
        return None
    delays = {}
    spans = {}
    for sa, w in zip(agents, walkers, strict=True):
        path = paths[w.id]
        delays[w.id] = max(first, len(path) - 1 - sa.dgoal[sa.graph.begin])
        spans[w.id] = spans_of(path, k, 0 if path == w.preferred else HINT_SLACK)
    return Hint(horizon, delays, spans, paths)


def spans_of(path: list[Node], k: int, slack: int) -> list[tuple[Node, int, int]]:
    """A path's nodes from time ``k`` on, each with the times from its first visit to its last,
    widened by ``slack`` steps on either side: (node, first time, last time)."""
    visits: dict[Node, list[int]] = {}
    for t, n in enumerate(path, start=k):
        seen = visits.setdefault(n, [t, t])
        seen[1] = t
    return [(n, t0 - slack, t1 + slack) for n, (t0, t1) in visits.items()]


def walker(sa: StageAgent, preferred: list[Node] | None = None) -> prioritized.Walker:
    """The quick planners' view of stage agent ``sa``: its graph and distances to its goal, and
    the nodes it prefers to keep to (``preferred``, e.g. :func:`previous_nodes`)."""
    g = sa.graph
    confined = g.along_path or g.restriction != ""
    symmetric = g.cells is not None  # the grid's or a tunnel's links, and the way in from outside
    return prioritized.Walker(
        sa.agent.id, g.begin, g.goal, g.links, g.vertex, sa.dgoal, preferred, confined, symmetric
    )


def previous_nodes(grid: Grid, sa: StageAgent, k: int, last_plan: Plan | None) -> list[Node] | None:
    """An old agent's nodes from ``k`` on in the plan before the change (None if it has none)."""
    r = last_plan.by_agent.get(sa.agent.id) if last_plan is not None else None
    if r is None:
        return None
    g = sa.graph
    nodes: list[Node] = []
    index = 0
    for t in range(k, max(k, r.end_time) + 1):
        if t < r.start_time:
            nodes.append(OUT)
            continue
        v = r.path[min(t, r.end_time) - r.start_time]
        node: Node = ("v", vertex_id(grid, v))
        if g.along_path:
            while ("p", index) in g.vertex and g.vertex[("p", index)] != v:
                index += 1
            node = ("p", index)
        if node not in g.vertex:
            return None
        nodes.append(node)
    while len(nodes) > 1 and nodes[-2] == nodes[-1]:
        nodes.pop()  # its waits at the goal after its last arrival (stay mode)
    return nodes


def corridors(grid: Grid, stage: Stage, last_plan: Plan | None) -> dict[AgentId, frozenset[Vertex]]:
    """Old agents on the grid: the vertices within NARROW of their path in the plan before the
    change (computed once per stage)."""
    if stage.corridors is None:
        stage.corridors = {}
        for sa in stage.agents.values():
            r = last_plan.by_agent.get(sa.agent.id) if last_plan is not None else None
            if r is not None and not sa.graph.along_path:
                stage.corridors[sa.agent.id] = tunnel_vertices(grid, r.vertices(), NARROW)
    return stage.corridors
