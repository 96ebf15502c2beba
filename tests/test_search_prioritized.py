"""Cooperative A* (dmapf.search.prioritized) in stay mode: the goal's last visitor bounds the
arrival, a goal in a pocket closed by other goals is not searched for past the closing, agents
that must pass another's goal go before it, an agent boxed in by one planned before it is
repaired where promotion gets no further, and a stage whose quick plans find nothing within
their reach looks for one up to the horizon cap. Every plan is validated.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any
from unittest.mock import patch

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.attempts import walker
from dmapf.asp.fast.graphs import Graphs, StageAgent
from dmapf.asp.fast.session import FastSession
from dmapf.methods.spec import MethodSpec
from dmapf.model import Agent, AtGoal, Grid, Instance, Plan, Traversal, Vertex, check_instance
from dmapf.online import run
from dmapf.search import prioritized
from dmapf.status import Status
from dmapf.validate import validate
from test_properties import instances
from walkers import grid_of, plan_of, stage_agents

# a corridor of five cells with a bay under its middle
CORRIDOR = [".....", "@@.@@"]


def test_the_cells_every_way_passes() -> None:
    """In the corridor every inner cell must be passed (the bay is no way around); on an open
    grid of two rows none must."""
    one = stage_agents(Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (4, 0)),)))[0]
    assert prioritized.must_pass(walker(one)) == {(1, 0), (2, 0), (3, 0)}
    open_ = stage_agents(Instance(grid_of([".....", "....."]), (Agent(1, (0, 0), (4, 0)),)))[0]
    assert prioritized.must_pass(walker(open_)) == set()


def _brute_must_pass(sa: StageAgent) -> set[tuple[int, int]]:
    """The cells without which the start cannot reach the goal, one search each."""
    g = sa.graph
    out = set()
    for cut in g.vertex:
        if cut in (g.begin, g.goal):
            continue
        seen, todo = {g.begin, cut}, [g.begin]
        while todo:
            for m in g.links.get(todo.pop(), ()):
                if m not in seen:
                    seen.add(m)
                    todo.append(m)
        if g.goal not in seen:
            out.add(g.vertex[cut])
    return out


def _small_grid(data: st.DataObject, width: int, height: int) -> tuple[Grid, Vertex, Vertex, list[Vertex]]:
    """A grid of at most ``width`` x ``height`` cells with random obstacles, a start and a goal
    apart on it, and its free cells."""
    w, h = data.draw(st.integers(2, width)), data.draw(st.integers(1, height))
    cells = [(x, y) for y in range(h) for x in range(w)]
    blocked = frozenset(data.draw(st.sets(st.sampled_from(cells), max_size=len(cells) - 2)))
    free = [c for c in cells if c not in blocked]
    start = data.draw(st.sampled_from(free))
    goal = data.draw(st.sampled_from([c for c in free if c != start]))
    return Grid(w, h, blocked), start, goal, free


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_the_cut_vertices_are_the_cells_without_which_there_is_no_way(data: st.DataObject) -> None:
    """Hypothesis: on small grids with random obstacles, the depth-first search's cut vertices
    are exactly the cells whose removal leaves the goal out of reach."""
    grid, start, goal, _ = _small_grid(data, 6, 5)
    inst = Instance(grid, (Agent(1, start, goal),))
    sa = stage_agents(inst)[0]
    expected = (
        _brute_must_pass(sa)
        if goal in {sa.graph.vertex[n] for n in sa.dgoal} and sa.graph.begin in sa.dgoal
        else set()
    )
    assert prioritized.must_pass(walker(sa)) == expected


def test_a_goal_held_for_good_is_refused_without_a_search() -> None:
    """Stay mode: once an agent stops on a cell for good nobody else may finish there."""
    inst = Instance(grid_of(["....."]), (Agent(1, (0, 0), (2, 0)), Agent(2, (4, 0), (2, 0))))
    _, two = stage_agents(inst)
    res = prioritized._Reservations(stay=True, following=False)
    res.book([(0, 0), (1, 0), (2, 0)], 0, 1)
    path, expanded = prioritized._astar(walker(two), res, 0, 50, 10_000)
    assert path is None and expanded == 0


def test_the_arrival_waits_for_the_goals_last_visitor() -> None:
    """Agent 2's goal is the corridor's middle; agent 1 crosses it at time 5. Agent 2 waits in
    the bay and stops on its goal at 6, the earliest it may, and the plan is valid."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    _, two = stage_agents(inst)
    res = prioritized._Reservations(stay=True, following=False)
    cells = [(0, 0), (0, 0), (0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]
    res.book(cells, 0, 1)
    path, _ = prioritized._astar(walker(two), res, 0, 50, 10_000)
    assert path is not None and len(path) - 1 == 6
    plan = Plan.of([Traversal(1, 0, tuple(cells)), Traversal(2, 0, tuple(two.graph.vertex[n] for n in path))])
    assert validate(inst, plan).ok


def test_an_agent_that_must_pass_a_goal_goes_before_its_owner() -> None:
    """Agent 2 sits in the bay with its goal in the corridor's middle, agent 1 (confined, as an
    old agent in a tunnel is) must cross that cell. Planned first, agent 2 would hold it for
    good and box agent 1 in; with the precedence agent 1 goes first and the first pass has a
    plan, which the validator accepts."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    one, two = stage_agents(inst)
    w1, w2 = replace(walker(one), confined=True), walker(two)  # agent 1 kept to the corridor
    before = prioritized._precedence([w1, w2], stay=True)
    assert before == {2: [w1]}
    assert prioritized._precedence([w1, w2], stay=False) == {}
    assert prioritized._precedence([walker(one), w2], stay=True) == {}  # on the whole grid: none
    out, stuck, _ = prioritized._one_pass([w2, w1], 0, 20, 10_000, True, False)
    assert out is None and stuck is w1  # agent 2 first: agent 1 can never pass
    order = prioritized._respect([w2, w1], before)
    assert order == [w1, w2]
    out, stuck, _ = prioritized._one_pass(order, 0, 20, 10_000, True, False)
    assert out is not None and stuck is None
    assert validate(inst, plan_of([one, two], out)).ok


def test_a_stage_with_no_quick_plan_in_reach_looks_up_to_the_cap(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the quick plan's reach cut to the lower bound, two agents crossing a bottleneck
    (lower bound 4, makespan 5) have no quick plan within it; the stage asks again up to the
    horizon cap, gets one, and the search still proves the makespan (the subsets left out: they
    would find the plan at 5 at once)."""
    rows = ["...@.", "@.@@.", "...@."]
    agents = (Agent(1, (0, 0), (2, 2)), Agent(2, (2, 0), (0, 2)), Agent(3, (4, 0), (4, 1)))
    inst = Instance(grid_of(rows), agents)
    check_instance(inst)
    limits: list[int] = []
    found: list[int | None] = []
    hint_of = policy.prioritized_hint

    def spy(*args: Any, **kwargs: Any) -> policy.Hint | None:
        limits.append(args[5])
        hint = hint_of(*args, **kwargs)
        found.append(None if hint is None else hint.horizon)
        return hint

    monkeypatch.setattr(policy, "hint_limit", lambda k, lb, cap: lb)
    monkeypatch.setattr(policy, "prioritized_hint", spy)
    monkeypatch.setattr(FastSession, "_on_subsets", lambda *_: (None, None))  # they would find 5
    result = run(inst, max_horizon=30)
    assert limits == [4, 30] and found[0] is None and found[1] is not None and found[1] >= 5
    assert result.status is Status.OK and result.plan is not None, result.message
    assert validate(inst, result.plan).ok
    assert [(r.makespan, r.optimal) for r in result.stages] == [(5, True)]


def test_when_the_bounds_full_window_is_out_of_reach_the_quick_plan_may_end_anywhere(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A stage whose full window at the lower bound could not be grounded in time answers with
    its quick plan, so the planners aim at any horizon up to the cap from the start; the answer
    is still decided and valid (the window of the quick plan, then the search)."""

    rows = ["...@.", "@.@@.", "...@."]
    agents = (Agent(1, (0, 0), (2, 2)), Agent(2, (2, 0), (0, 2)), Agent(3, (4, 0), (4, 1)))
    inst = Instance(grid_of(rows), agents)
    limits: list[int] = []
    hint_of = policy.prioritized_hint

    def spy(*args: Any, **kwargs: Any) -> policy.Hint | None:
        limits.append(args[5])
        return hint_of(*args, **kwargs)

    monkeypatch.setattr(FastSession, "_full_window_seconds", lambda self, stage, lb, deadline: None)
    monkeypatch.setattr(policy, "prioritized_hint", spy)
    result = run(inst, max_horizon=30)
    assert limits == [30]
    assert result.status is Status.OK and result.plan is not None, result.message
    assert validate(inst, result.plan).ok
    assert [(r.makespan, r.optimal) for r in result.stages] == [(5, True)]


def test_a_goal_in_a_pocket_is_not_searched_for_after_the_pocket_closes() -> None:
    """Agent 2's goal is the bay, whose one way in is agent 1's goal, held from time 2. Agent 2
    starts three steps away and cannot be in the bay by then: A* stops at the closing instead of
    searching every cell up to its limit (as it does without the pocket). Starting a step
    nearer, agent 2 gets in first; the plan is valid."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (2, 0)), Agent(2, (4, 0), (2, 1))))
    _, two = stage_agents(inst)
    res = prioritized._Reservations(stay=True, following=False)
    cells = [(0, 0), (1, 0), (2, 0)]
    res.book(cells, 0, 1)
    assert prioritized._pocket(walker(two), res.hold) == ({two.graph.goal}, 2)
    path, expanded = prioritized._astar(walker(two), res, 0, 200, 100_000)
    assert path is None and expanded < 30
    with patch.object(prioritized, "_pocket", lambda w, hold: None):  # no pocket ever
        path, unpruned = prioritized._astar(walker(two), res, 0, 200, 100_000)
    assert path is None and unpruned > 10 * expanded
    near = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (2, 0)), Agent(2, (3, 0), (2, 1))))
    _, two = stage_agents(near)
    path, _ = prioritized._astar(walker(two), res, 0, 200, 100_000)
    assert path is not None and len(path) - 1 == 2
    plan = Plan.of([Traversal(1, 0, tuple(cells)), Traversal(2, 0, tuple(two.graph.vertex[n] for n in path))])
    assert validate(near, plan).ok


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_the_pocket_cuts_no_path(data: st.DataObject) -> None:
    """Hypothesis: on small grids, around other agents' random walks that end on their goals,
    A* finds a path of the same length with the pocket as without (it only drops states from
    which the goal is out of reach for good)."""
    grid, start, goal, free = _small_grid(data, 5, 4)
    blocked = grid.obstacles
    sa = stage_agents(Instance(grid, (Agent(1, start, goal),)))[0]
    res = prioritized._Reservations(stay=True, following=data.draw(st.booleans()))
    for other in range(2, 2 + data.draw(st.integers(0, 3))):
        walk = [data.draw(st.sampled_from(free))]
        for _ in range(data.draw(st.integers(0, 6))):
            x, y = walk[-1]
            around = [c for c in ((x, y), (x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)) if c in free]
            walk.append(data.draw(st.sampled_from(around)))
        res.book(walk, 0, other)
    one = walker(sa)
    assert one.symmetric
    inverse = replace(one, symmetric=False)  # the links inverted in full
    assert all(sorted(one.predecessors(n)) == sorted(inverse.predecessors(n)) for n in one.links)
    outside = walker(Graphs(grid, MethodSpec()).stage_agent(sa.agent, None, blocked, None, None))
    assert outside.symmetric and outside.begin not in outside.vertex  # waiting outside
    inverse = replace(outside, symmetric=False)
    assert all(sorted(outside.predecessors(n)) == sorted(inverse.predecessors(n)) for n in outside.links)
    pruned, _ = prioritized._astar(one, res, 0, 12, 100_000)
    with patch.object(prioritized, "_pocket", lambda w, hold: None):
        plain, _ = prioritized._astar(walker(sa), res, 0, 12, 100_000)
    assert (pruned is None) == (plain is None)
    if pruned is not None and plain is not None:
        assert len(pruned) == len(plain)


def test_each_order_is_planned_once() -> None:
    """Two agents that must swap in a corridor have no plan: promotion gives the same two orders
    again and again, and each is planned once (the walker it got stuck on is remembered); the
    call still ends, after its passes."""
    inst = Instance(grid_of(["..."]), (Agent(1, (0, 0), (2, 0)), Agent(2, (2, 0), (0, 0))))
    walkers = [walker(sa) for sa in stage_agents(inst)]
    orders: list[tuple[tuple[int, ...], bool]] = []
    one_pass = prioritized._one_pass

    def spy(order: list[prioritized.Walker], *args: Any) -> Any:
        orders.append((tuple(w.id for w in order), args[-1]))
        return one_pass(order, *args)

    with patch.object(prioritized, "_one_pass", spy):
        assert prioritized.plan(walkers, 0, 20, stay=True, following=False) is None
    # each once as it is, and once more with repairs when promotion gives it again
    assert sorted(orders) == [((1, 2), False), ((1, 2), True), ((2, 1), False), ((2, 1), True)]


def test_a_walker_boxed_in_by_one_before_it_is_repaired() -> None:
    """Planned first, agent 2 takes the corridor's middle for good and boxes agent 1 in. With a
    repair, agent 2 steps back: planned again after agent 1, it waits in the bay until agent 1
    has passed. The pass has a plan, which the validator accepts."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    one, two = stage_agents(inst)
    w1, w2 = walker(one), walker(two)
    out, stuck, _ = prioritized._one_pass([w2, w1], 0, 20, 10_000, True, False)
    assert out is None and stuck is w1
    out, stuck, _ = prioritized._one_pass([w2, w1], 0, 20, 10_000, True, False, repair=True)
    assert out is not None and stuck is None
    assert len(out[2]) > 2  # agent 2 waits for agent 1 now
    assert validate(inst, plan_of([one, two], out)).ok


def test_where_promotion_gets_no_further_a_repair_finds_the_plan() -> None:
    """Three agents on a small grid (found by a random search): every order that promotions and
    shuffled rounds give leaves one agent without a path, and no plan is found without repairs.
    An order given again is planned with repairs, and the plan it gives is valid."""
    inst = Instance(
        grid_of(["...", "..@", "@.@"]),
        (Agent(1, (0, 1), (0, 0)), Agent(2, (1, 2), (1, 0)), Agent(3, (2, 0), (1, 1))),
    )
    agents = stage_agents(inst)
    with patch.object(prioritized, "_repair", lambda *args: (None, 0)):
        assert prioritized.plan([walker(sa) for sa in agents], 0, 12, stay=True, following=False) is None
    out = prioritized.plan([walker(sa) for sa in agents], 0, 12, stay=True, following=False)
    assert out is not None
    assert validate(inst, plan_of(agents, out)).ok


@settings(max_examples=100, deadline=None, derandomize=True, database=None)
@given(instances(), st.data())
def test_a_repaired_pass_is_a_plan(inst: Instance, data: st.DataObject) -> None:
    """Whatever the order and the rules at the goal, a pass with repairs gives a valid plan or
    none; where the pass without repairs had one, it is the same (a repair only steps in for a
    walker that found no path)."""
    inst = Instance(inst.grid, inst.agents, (), inst.settings)
    agents = stage_agents(inst)
    order = data.draw(st.permutations([walker(sa) for sa in agents]))
    stay, following = inst.settings.at_goal is AtGoal.STAY, inst.settings.following_conflicts
    plain, _, _ = prioritized._one_pass(order, 0, 20, 100_000, stay, following)
    repaired, _, _ = prioritized._one_pass(order, 0, 20, 100_000, stay, following, repair=True)
    if plain is not None:
        assert repaired == plain
    if repaired is not None:
        report = validate(inst, plan_of(agents, repaired))
        assert report.ok, report.violations


def test_a_paused_search_asks_once_and_stops_or_goes_on_as_told() -> None:
    """Two agents cross a 3x3 grid: no plan reaches the target 0, so the search goes on pass after
    pass. Paused after its first pass (0 expansions), it asks once: told to stop, it returns what
    that pass found (as a search of one pass does); told a target every plan meets, it returns
    its first plan (as a search with that target does)."""
    inst = Instance(grid_of(["...", "...", "..."]), (Agent(1, (0, 0), (2, 2)), Agent(2, (2, 0), (0, 2))))
    agents = stage_agents(inst)
    ws = [walker(sa) for sa in agents]
    asked: list[str] = []

    def told(answer: int | None) -> Any:
        def ask() -> int | None:
            asked.append(str(answer))
            return answer

        return ask

    common: dict[str, Any] = {"stay": True, "following": False}
    passes: list[int] = []
    one_pass = prioritized._one_pass

    def counted(*args: Any) -> Any:
        passes.append(1)
        return one_pass(*args)

    with patch.object(prioritized, "_one_pass", counted):
        stopped = prioritized.plan(ws, 0, 20, target=0, pause=(0, told(None)), **common)
    assert len(passes) == 1  # stopped when told to
    assert stopped == prioritized.plan(ws, 0, 20, target=0, passes=1, **common)
    raised = prioritized.plan(ws, 0, 20, target=0, pause=(0, told(100)), **common)
    assert raised is not None and raised == prioritized.plan(ws, 0, 20, target=100, **common)
    assert asked == ["None", "100"]
    assert stopped is not None and validate(inst, plan_of(agents, stopped)).ok
    assert validate(inst, plan_of(agents, raised)).ok
