"""Horizons decided on a subset of the agents (asp/fast/subsets.py).

Leaving agents out of an attempt is a relaxation: if the agents kept have no plan at a horizon,
the team has none. So a subset's unsat proves the horizon impossible; a subset's plan is a plan
of the stage when the others can be planned around it. The checks: a swap in a corridor with a
one-cell pocket, where the two agents that must swap are the bottleneck and a third agent
elsewhere has time to spare; the makespan is the paper encoding's, proven, and the subsets
decided the horizons below it and found the plan at it. On small random instances with
cooperative A* paused after its first pass (so that the subsets decide where it misses the
bound), the makespan is the least one of an exhaustive search, proven. (On seeded random
instances, tests/test_fast_encoding.py compares the fast encoding's makespans with the paper's.)
"""

from __future__ import annotations

import logging

import pytest
from hypothesis import HealthCheck, given, settings

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast import subsets
from dmapf.asp.fast.graphs import Graphs, Stage
from dmapf.errors import BadInput
from dmapf.io.movingai import grid_from_rows
from dmapf.methods.spec import MethodName, MethodSpec
from dmapf.model import Agent, Instance, Plan, Traversal
from dmapf.online import OnlineRun
from dmapf.status import Status
from dmapf.validate import validate
from test_limits import least_makespan, small_instances
from walkers import grid_of, plan_of

REPLAN = MethodSpec(MethodName.REPLAN)
ROWS = [".....", "@@.@@", "@@@@@", "....."]
AGENTS = (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 0), (0, 0)), Agent(3, (0, 3), (2, 3)))


def _instance() -> Instance:
    return Instance(grid_from_rows(ROWS, 5, lambda y, m: BadInput(m)), AGENTS)


def _stage(inst: Instance) -> Stage:
    graphs = Graphs(inst.grid, REPLAN)
    return Stage(
        0, 0, {a.id: graphs.stage_agent(a, a.start, inst.grid.obstacles, None, None) for a in inst.agents}
    )


def test_the_subsets_keep_the_agents_with_little_time_to_spare() -> None:
    stage = _stage(_instance())  # distances 4, 4 and 2
    assert subsets.first_members(stage, 4) == {1, 2}  # no step to spare at 4; agent 3 has 2
    attempt = subsets.window(stage, 4, frozenset({1, 2}), 3)
    assert attempt.subset and attempt.delays == {1: 3, 2: 3}
    assert subsets.first_members(stage, 12) is None  # all within 10 steps to spare: no subset but all
    # the ones stuck join, with the next slack class above the tightest agent left out; when
    # that is too large, the ones stuck alone
    assert subsets.grown(stage, 4, frozenset({1}), {2}, len, 3) == ({1, 2, 3}, 3)
    assert subsets.grown(stage, 9, frozenset({1, 2}), set(), len, 3) == ({1, 2, 3}, 3)
    assert subsets.grown(stage, 4, frozenset({1}), {2}, len, 2) == ({1, 2}, 2)
    assert subsets.grown(stage, 9, frozenset({1, 2}), set(), len, 2) == ({1, 2, 3}, 3)  # none stuck


def test_the_others_keep_to_their_paths_around_the_subset() -> None:
    stage = _stage(_instance())
    graph = stage.agents[3].graph
    where = {v: n for n, v in graph.vertex.items()}
    path = [where[c] for c in [(0, 3), (1, 3), (1, 3), (2, 3)]]
    attempt = subsets.around(stage, {1, 2}, {3: path}, 5)
    assert attempt.delays == {1: 5, 2: 5, 3: 5} and set(attempt.spans) == {3}
    assert attempt.spans[3] == [(path[0], -1, 1), (path[1], 0, 3), (path[3], 2, 4)]


def test_a_swap_in_a_corridor_is_decided_on_the_two_agents_that_swap(
    caplog: pytest.LogCaptureFixture,
) -> None:
    inst = _instance()
    makespans: dict[str, int | None] = {}
    for encoding in ("fast", "paper"):
        with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
            session = OnlineRun(inst, method=REPLAN, encoding=encoding)
            record = session.start()
        assert record.status is Status.OK and session.plan is not None
        assert validate(inst, session.plan).ok
        makespans[encoding] = record.makespan
        if encoding == "fast":
            assert record.optimal and record.lower_bound == record.makespan
            assert "(2 of 3 agents)" in caplog.text  # the horizons below were decided on the subset
    fast = makespans["fast"]
    assert fast is not None and fast == makespans["paper"] and fast > 4  # above the distance bound, 4


def test_the_subsets_find_the_plan_when_the_quick_planner_does_not(
    caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With cooperative A* paused after its first pass, the horizons below the swap's makespan are ruled
    out on the two agents that swap, and at the makespan the third is planned around their plan:
    the stage's plan, proven optimal, without a window of all three."""
    monkeypatch.setattr(policy, "FIRST_EXPANSIONS", 0)
    inst = _instance()
    with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
        session = OnlineRun(inst, method=REPLAN)
        record = session.start()
    assert record.status is Status.OK and session.plan is not None
    assert validate(inst, session.plan).ok
    assert record.optimal and record.makespan == least_makespan(inst)
    assert "on 2 of 3 agents: the others planned around their plan" in caplog.text


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_instances())
def test_what_the_subsets_decide_is_the_least_makespan(inst: Instance) -> None:
    """Small instances, cooperative A* paused after its first pass so that the subsets decide
    where it misses the bound: the plan is valid, and its makespan the least one of the
    exhaustive search, proven."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(policy, "FIRST_EXPANSIONS", 0)
        session = OnlineRun(inst, method=REPLAN, max_horizon=30)
        record = session.start()
    best = least_makespan(inst)
    assert (record.status is Status.OK) == (best is not None)
    if best is not None:
        assert session.plan is not None and validate(inst, session.plan).ok
        assert record.optimal and record.makespan == best


def test_where_the_others_find_no_way_around_the_subset_its_agents_step_aside() -> None:
    """A subset's plan puts agent 2 on its goal in the corridor's middle at time 1, for good, and
    agent 1 must cross that cell: planned around the plan kept as it is, agent 1 is stuck. With
    the planned agents stepping aside, agent 2 waits in the bay until agent 1 has passed: a plan
    of the whole stage at the horizon, valid."""
    grid = grid_of([".....", "@@.@@"])
    inst = Instance(grid, (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    stage = _stage(inst)
    theirs = Plan.of([Traversal(2, 0, ((2, 1), (2, 0)))])
    ours = subsets.SubsetPlan(grid, stage, {2}, theirs, 5, stay=True, following=False)
    paths, stuck = ours.extended()
    assert paths is None and stuck == {1}
    paths = ours.displaced(10_000)
    assert paths is not None and len(paths[2]) > 2  # agent 2 arrives after agent 1 has passed
    plan = plan_of(list(stage.agents.values()), paths)
    assert plan.horizon <= 5 and validate(inst, plan).ok
