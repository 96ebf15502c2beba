"""Fewest changes (``--changes min``, SPEC section 3): the solver's minimum against a brute force.

The brute force enumerates, in Python and independently of clingo, every plan of a tiny grid's
stage after an event at the least makespan (each agent's walks from its time-k vertex, combined
without vertex or swapping conflicts) and takes the lexicographic least (changed paths, changed
plans, changed positions) as :func:`dmapf.metrics.quality` counts them.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from typing import Any

import pytest

from dmapf.methods.spec import Changes, MethodName, MethodSpec, TunnelImpl
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.metrics import quality
from dmapf.model import (
    Agent,
    AgentId,
    AtGoal,
    AtStart,
    Event,
    Grid,
    Instance,
    Objective,
    Plan,
    Settings,
    Traversal,
    Vertex,
)
from dmapf.online import OnlineRun, RunResult
from dmapf.validate import validate

Key = tuple[int, int, int]


def _walks(grid: Grid, start: Vertex, goal: Vertex, steps: int, allowed: frozenset[Vertex] | None) -> list:
    """Every walk of ``steps`` moves or waits from ``start`` that ends on ``goal``."""
    blocked = grid.obstacles
    dist = {goal: 0}
    frontier = [goal]
    while frontier:  # distances to the goal, to prune walks that cannot make it in time
        nxt = []
        for v in frontier:
            for u in grid.neighbours(v):
                if u not in dist and u not in blocked and (allowed is None or u in allowed):
                    dist[u] = dist[v] + 1
                    nxt.append(u)
        frontier = nxt
    out: list[tuple[Vertex, ...]] = []

    def extend(walk: tuple[Vertex, ...]) -> None:
        left = steps - (len(walk) - 1)
        if left == 0:
            out.append(walk)
            return
        v = walk[-1]
        for u in (v, *grid.neighbours(v)):
            if u in dist and dist[u] <= left - 1:
                extend((*walk, u))

    if start in dist and dist[start] <= steps:
        extend((start,))
    return out


def _cost(before: Plan, a: AgentId, prefix: Traversal, walk: tuple[Vertex, ...], k: int) -> Key:
    """The quality measures of agent ``a`` following ``walk`` from ``k`` (one old agent)."""
    after = Plan.of([Traversal(a, prefix.start_time, prefix.path[:-1] + walk)])
    q = quality(Grid(1, 1), before, after, [a], stay=True, widths=())
    return (q.path_changes, q.plan_changes, q.changed_positions)


def _conflict(p: tuple[Vertex, ...], q: tuple[Vertex, ...]) -> bool:
    if any(u == v for u, v in zip(p, q, strict=True)):
        return True
    return any(p[t] == q[t + 1] and p[t + 1] == q[t] for t in range(len(p) - 1))


def brute_force(
    grid: Grid, before: Plan, k: int, agents: list[Agent], old: frozenset[AgentId], allowed: dict
) -> tuple[int, Key]:
    """The least horizon of the stage after an event at ``k`` and the least changes there."""
    h = k
    while True:
        h += 1
        options = []
        for a in agents:
            r = before.by_agent.get(a.id)
            pos = before.position(a.id, k, stay=True) if r is not None else a.start
            assert pos is not None
            walks = _walks(grid, pos, a.goal, h - k, allowed.get(a.id))
            prefix = r.truncated(k) if r is not None else Traversal(a.id, k, (pos,))
            prefix = Traversal(a.id, prefix.start_time, prefix.path + (pos,) * (k - prefix.end_time))
            costs = [_cost(before, a.id, prefix, w, k) if a.id in old else (0, 0, 0) for w in walks]
            options.append(sorted(zip(costs, walks, strict=True)))
        least = _least(options)
        if least is not None:
            return h, least


Options = list[list[tuple[Key, tuple[Vertex, ...]]]]


def _least(options: Options) -> Key | None:
    """The least total cost of one walk per agent without conflicts (branch and bound), or None."""
    best: list[Key] = []

    def search(i: int, chosen: list[tuple[Vertex, ...]], total: Key) -> None:
        if i == len(options):
            best[:] = [total]
            return
        for cost, walk in options[i]:
            new = (total[0] + cost[0], total[1] + cost[1], total[2] + cost[2])
            if best and new >= best[0]:
                break  # the options are sorted: every later one costs at least as much
            if not any(_conflict(walk, other) for other in chosen):
                search(i + 1, [*chosen, walk], new)

    search(0, [], (0, 0, 0))
    return best[0] if best else None


def _case(seed: int) -> tuple[Instance, Event]:
    """A 4x4 grid with two obstacles, three agents and one joining at time 1 on a free vertex."""
    rng = random.Random(seed)
    cells = [(x, y) for x in range(4) for y in range(4)]
    rng.shuffle(cells)
    grid = Grid(4, 4, frozenset(cells[:2]))
    free = cells[2:]
    agents = tuple(Agent(i + 1, free[2 * i], free[2 * i + 1]) for i in range(3))
    return Instance(grid, agents), Event(1, join=(Agent(9, free[6], free[7]),))


def _run(instance: Instance, event: Event, method: MethodSpec) -> tuple[OnlineRun, RunResult] | None:
    online = OnlineRun(instance, method=method)
    online.start()
    plan = online.plan
    assert plan is not None
    if any(plan.position(i, 1, stay=True) == event.join[0].start for i in plan.by_agent):
        return None  # the joining agent's start is taken at time 1: the event would be refused
    online.observe(event)
    result = online.result()
    assert result.plan is not None, result.message
    assert validate(Instance(instance.grid, instance.agents, (event,), instance.settings), result.plan).ok
    return online, result


def _key(online: OnlineRun, result: RunResult, stay: bool = True) -> Key:
    before, after = result.stage_plans[0], result.stage_plans[1]
    old = frozenset(r.agent for r in before if stay or r.end_time >= 1)
    q = quality(online.instance.grid, before, after, old, stay=stay, widths=())
    return (q.path_changes, q.plan_changes, q.changed_positions)


METHODS = [
    MethodSpec(MethodName.REPLAN),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 1),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 1),
]


def _cases() -> Iterator[tuple[int, MethodSpec]]:
    for seed in range(8):
        for m in METHODS:
            yield seed, m


# The routes of the changes optimisation (asp/fast/changes.py, fewest_changes), each of which
# must reach the same minimum: all of them (the search's ground window reused when it was the
# full one, else the window of the plans that keep every path), without the reuse, and without
# either (the changes window only).
ROUTES = ("all", "no reuse", "changes window")


def _route(monkeypatch: pytest.MonkeyPatch, route: str) -> None:
    import dmapf.asp.fast.changes as changes
    from dmapf.asp.fast.session import FastSession

    if route != "all":
        monkeypatch.setattr(FastSession, "_reuse", lambda self, stage, h: None)
    if route == "changes window":
        monkeypatch.setattr(changes, "kept_paths_window", lambda stage, before, full: None)


def _routed_cases() -> Iterator[tuple[int, MethodSpec, str]]:
    """Every case by all routes; the first four seeds with Replan-All by each other route."""
    for seed, m in _cases():
        yield seed, m, ROUTES[0]
    for route in ROUTES[1:]:
        for seed in range(4):
            yield seed, METHODS[0], route


@pytest.mark.parametrize(("seed", "method", "route"), list(_routed_cases()))
def test_min_equals_the_brute_force_minimum_over_all_optimal_plans(
    seed: int, method: MethodSpec, route: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    _route(monkeypatch, route)
    instance, event = _case(seed)
    from dataclasses import replace

    any_run = _run(instance, event, method)
    if any_run is None:
        pytest.skip("the joining agent's start is occupied at time 1 in this case")
    min_run = _run(instance, event, replace(method, changes=Changes.MIN))
    assert min_run is not None
    online, result = min_run
    before = result.stage_plans[0]
    old = frozenset(before.by_agent)
    allowed = {}
    if method.name is MethodName.TUNNELS:
        allowed = {a: tunnel_vertices(instance.grid, before[a].vertices(), method.width) for a in old}
    agents = [*instance.agents, event.join[0]]
    h, least = brute_force(instance.grid, before, 1, agents, old, allowed)
    rec = result.stages[1]
    assert rec.makespan == h == any_run[1].stages[1].makespan  # min keeps the optimal makespan
    assert _key(online, result) == least
    assert rec.changes_optimal is True  # a tiny grid: the full window, proven
    assert _key(online, result) <= _key(*any_run)  # min never changes more than any
    assert any_run[1].stages[1].changes_optimal is None


def test_a_slack_never_raises_the_changes_and_stays_within_it() -> None:
    from dataclasses import replace

    for seed in range(8):
        instance, event = _case(seed)
        base = _run(instance, event, MethodSpec(changes=Changes.MIN))
        if base is None:
            continue
        slack = _run(instance, event, replace(MethodSpec(changes=Changes.MIN), makespan_slack=2))
        assert slack is not None
        m0, m2 = base[1].stages[1].makespan, slack[1].stages[1].makespan
        assert m0 is not None and m2 is not None and m0 <= m2 <= m0 + 2
        assert _key(*slack)[:2] <= _key(*base)[:2]
        assert slack[1].stages[1].changes_optimal is True


def test_every_method_runs_with_min_on_the_shipped_example() -> None:
    """Every method and both tunnel implementations: min solves what any solves, at its makespans."""
    from dataclasses import replace

    from dmapf.demo import example_instance
    from dmapf.online import run

    instance, _ = example_instance()
    for method in (
        MethodSpec(MethodName.REPLAN),
        MethodSpec(MethodName.REVISE),
        MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 2),
        MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0),
    ):
        loose = run(instance, method=method)
        result = run(instance, method=replace(method, changes=Changes.MIN))
        assert result.status is loose.status, (method, result.message)
        assert [s.makespan for s in result.stages] == [s.makespan for s in loose.stages]
        assert result.stages[0].changes_optimal is None
        if result.plan is not None:
            assert validate(instance, result.plan).ok
            assert all(s.changes_optimal is not None for s in result.stages[1:])


@pytest.mark.parametrize(
    "settings",
    [
        Settings(at_goal=AtGoal.VANISH),
        Settings(at_start=AtStart.WAIT),
        Settings(objective=Objective.SOC),
        Settings(objective=Objective.SOP, following_conflicts=True),
    ],
)
def test_min_under_other_settings_keeps_the_objective_and_never_changes_more(settings: Settings) -> None:
    """Waiting outside, vanishing, soc and sop: min keeps the makespan and cost and its changes
    are no more than any's (the solver's measures and metrics.quality agree: proven here)."""
    from dataclasses import replace

    for seed in range(6):
        instance, event = _case(seed)
        instance = replace(instance, settings=settings)
        stay = settings.at_goal is AtGoal.STAY
        loose = _run(instance, event, MethodSpec())
        if loose is None:
            continue
        tight = _run(instance, event, MethodSpec(changes=Changes.MIN))
        assert tight is not None
        a, b = loose[1].stages[1], tight[1].stages[1]
        assert a.makespan == b.makespan
        if settings.objective is Objective.SOC:
            assert a.soc == b.soc
        if settings.objective is Objective.SOP:
            assert a.sop == b.sop
        assert _key(*tight, stay=stay) <= _key(*loose, stay=stay)
        assert b.changes_optimal is True


def test_a_kept_plan_that_changes_nothing_is_the_proven_minimum_without_an_attempt() -> None:
    """Old agents along the top row, a new one joining along the bottom row: the kept plan (every
    old agent on its old plan, the new one around them) changes nothing, so no changes attempt
    is solved, and it is proven."""
    from dataclasses import replace

    grid = Grid(5, 3)
    instance = Instance(grid, (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 1), (0, 1))))
    event = Event(1, join=(Agent(9, (0, 2), (4, 2)),))
    loose = _run(instance, event, MethodSpec())
    tight = _run(instance, event, replace(MethodSpec(), changes=Changes.MIN))
    assert loose is not None and tight is not None
    a, b = loose[1].stages[1], tight[1].stages[1]
    assert _key(*tight) == (0, 0, 0)
    assert b.changes_optimal is True and b.makespan == a.makespan
    # `any` takes the quick plan at the bound as it is; `min` solves the search's window once,
    # on which the kept plan is proven, and no changes attempt after it
    assert a.solve_calls == 0 and b.solve_calls == 1


def test_crossing_names_the_old_agents_in_the_way() -> None:
    """Vertex and swapping conflicts with the other positions, and with following conflicts the
    steps just before and after."""
    from dmapf.asp.fast.changes import crossing

    plan = Plan.of([Traversal(1, 0, ((0, 0), (1, 0), (2, 0))), Traversal(2, 0, ((0, 1), (0, 1), (0, 1)))])
    same_cell = {9: {1: (1, 0)}}
    swap = {9: {0: (1, 0), 1: (0, 0)}}
    after = {9: {2: (1, 1), 3: (1, 0)}}  # on (1, 0) two steps after agent 1 left it
    just_after = {9: {1: (1, 1), 2: (1, 0)}}
    assert crossing(plan, {1, 2}, same_cell, 0, 3, True, False) == {1}
    assert crossing(plan, {1, 2}, swap, 0, 3, True, False) == {1}
    assert crossing(plan, {1, 2}, after, 0, 3, True, True) == set()
    assert crossing(plan, {1, 2}, just_after, 0, 3, True, False) == set()
    assert crossing(plan, {1, 2}, just_after, 0, 3, True, True) == {1}
    stays = {9: {0: (1, 1), 1: (0, 1)}}  # reaches agent 2's vertex and stays there (stay mode)
    assert crossing(plan, {1, 2}, stays, 0, 3, True, False) == {2}


def test_with_no_budget_the_best_plan_known_is_kept_unproven(monkeypatch: pytest.MonkeyPatch) -> None:
    """A changes attempt with no time left is not started: the stage answers with the best plan
    known (the kept plan or the plan found), at the same makespan, no worse than `any`'s, and
    changes_optimal false. Here the least makespan needs the old agent to step off its goal, so
    no kept plan changes nothing."""
    from dataclasses import replace

    import dmapf.asp.fast.changes as changes

    monkeypatch.setattr(changes, "BUDGET_FLOOR", 0.0)
    monkeypatch.setattr(changes, "BUDGET_FACTOR", 0.0)
    instance = Instance(Grid(3, 2), (Agent(1, (0, 0), (1, 0)),))
    event = Event(1, join=(Agent(9, (2, 0), (0, 0)),))
    loose = _run(instance, event, MethodSpec())
    tight = _run(instance, event, replace(MethodSpec(), changes=Changes.MIN))
    assert loose is not None and tight is not None
    a, b = loose[1].stages[1], tight[1].stages[1]
    assert a.makespan == b.makespan == 3
    assert b.changes_optimal is False
    assert (0, 0, 0) < _key(*tight) <= _key(*loose)


def test_the_narrow_window_keeps_the_makespan_and_never_changes_more(monkeypatch: pytest.MonkeyPatch) -> None:
    """With every full window counted too large (as on experiment 2's maps) and neither the
    search's window nor the window of the kept paths at hand, the attempt grounds the window
    near the best known plan and the plan before (new agents in a corridor around theirs): its
    plans are valid, at the optimal makespan, and change no more than `any`'s."""
    from dataclasses import replace

    import dmapf.asp.fast.changes as changes

    monkeypatch.setattr(changes, "FULL_WINDOW_CELLS", 0)
    _route(monkeypatch, "changes window")
    checked = 0
    for seed in range(8):
        instance, event = _case(seed)
        loose = _run(instance, event, MethodSpec())  # _run validates every plan
        if loose is None:
            continue
        tight = _run(instance, event, replace(MethodSpec(), changes=Changes.MIN))
        assert tight is not None
        a, b = loose[1].stages[1], tight[1].stages[1]
        assert a.makespan == b.makespan
        assert _key(*tight) <= _key(*loose)
        assert b.changes_optimal is not None
        if b.changes_optimal:  # proven only by changing nothing
            assert _key(*tight) == (0, 0, 0)
        checked += 1
    assert checked


def test_the_search_window_is_reused_and_the_kept_paths_window_proves(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """On the brute-force cases with the kept plan off (it proves most of them by changing
    nothing), the changes optimisation adds to the search's ground window when that was the full
    one (no second grounding of the step part), and otherwise the window of the plans that keep
    every path proves its minimum when it has a plan, often already on the old agents and a few
    new ones (the others planned around that subset's plan): each route is taken on some case
    (the reuse also of an attempt switched off while a lower horizon was decided), and every
    result is the brute force's minimum, proven."""
    from dataclasses import replace

    import dmapf.asp.fast.attempts as policy
    import dmapf.asp.fast.changes as changes
    from dmapf.asp.fast.session import FastSession
    from dmapf.search import prioritized

    taken: dict[str, int] = {"reuse": 0, "kept paths": 0, "switched off": 0, "subsets": 0}
    reuse, window, extend = FastSession._reuse, changes.kept_paths_window, prioritized.extend

    def spy_reuse(self: FastSession, stage: object, h: int) -> object:
        live = self._found is not None and self._found[1] == h
        found = reuse(self, stage, h)  # type: ignore[arg-type]
        taken["reuse"] += found is not None
        # the plan's attempt was switched off while a lower horizon was decided, then on again
        taken["switched off"] += found is not None and not live
        return found

    def spy_window(stage: object, before: object, full: int) -> object:
        found = window(stage, before, full)  # type: ignore[arg-type]
        taken["kept paths"] += found is not None
        return found

    def spy_extend(*args: Any, **kwargs: Any) -> Any:
        found = extend(*args, **kwargs)
        taken["subsets"] += found[0] is not None  # a subset's plan extended: the proof
        return found

    monkeypatch.setattr(FastSession, "_reuse", spy_reuse)
    monkeypatch.setattr(changes, "kept_paths_window", spy_window)
    monkeypatch.setattr(prioritized, "extend", spy_extend)
    monkeypatch.setattr(changes, "kept_plan", lambda *args: [])
    # the search's windows are full ones (no prioritized hint, no narrower first window), so
    # that the window of its plan is there to reuse; then without the reuse
    monkeypatch.setattr(policy, "prioritized_hint", lambda *_, **__: None)
    monkeypatch.setattr(policy, "first_delay", lambda *args: 10**6)
    for without_reuse in (False, True):
        if without_reuse:
            monkeypatch.setattr(FastSession, "_reuse", lambda self, stage, h: None)
        for seed in (*range(8), 16, 37):  # 16, 37: a lower horizon decided after the plan
            instance, event = _case(seed)
            loose = _run(instance, event, MethodSpec())
            if loose is None:
                continue
            tight = _run(instance, event, replace(MethodSpec(), changes=Changes.MIN))
            assert tight is not None
            before = tight[1].stage_plans[0]
            agents = [*instance.agents, event.join[0]]
            _, least = brute_force(instance.grid, before, 1, agents, frozenset(before.by_agent), {})
            assert tight[1].stages[1].changes_optimal is True
            assert _key(*tight) == least
    assert taken["reuse"] and taken["kept paths"] and taken["switched off"], taken
