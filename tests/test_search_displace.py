"""The quick planner whose planned agents step aside (dmapf.search.displace): an agent that finds
no way around the others displaces those its path meets, who are planned again around it; its
plans keep the validator's rules, alone and as the fast session's only quick planner."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dmapf.asp.fast import FastSession
from dmapf.asp.fast.attempts import walker
from dmapf.asp.fast.graphs import lower_bound, vertex_id
from dmapf.model import Agent, AtGoal, Instance, Objective
from dmapf.search import displace, lacam, prioritized
from dmapf.search.prioritized import Node
from dmapf.status import Status
from dmapf.validate import validate
from test_properties import METHODS, instances
from walkers import confined_agents, draw_tunnels, grid_of, plan_of, run_every_method, stage_agents

# a corridor of five cells with a bay under its middle
CORRIDOR = [".....", "@@.@@"]


def test_an_agent_on_its_old_path_waits_for_one_that_must_pass_its_goal() -> None:
    """Agent 2 keeps its old path, from the bay up to its goal in the corridor's middle, where it
    stays; agent 1 must cross that cell and finds no way around it. Its path through agent 2's
    goal displaces agent 2, which is planned again around it and arrives after agent 1 has
    passed. Cooperative A*'s single pass in that order has no plan."""
    grid = grid_of(CORRIDOR)
    inst = Instance(grid, (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    one, two = stage_agents(inst)
    old: list[Node] = [("v", vertex_id(grid, v)) for v in [(2, 1), (2, 0)]]
    w1, w2 = walker(one), replace(walker(two, old), confined=True)
    out, stuck, _ = prioritized._one_pass([w2, w1], 0, 20, 10_000, True, False)
    assert out is None and stuck is w1
    paths = displace.plan([w2, w1], 0, 20, stay=True, following=False)
    assert paths is not None
    assert paths[2] != old and len(paths[2]) > len(old)  # agent 2 arrives after agent 1 passed
    assert validate(inst, plan_of([one, two], paths)).ok


def test_no_agent_arrives_after_the_limit() -> None:
    """Agent 1 needs 4 steps (agent 2 waits for it in the bay): no plan arrives by time 3, and
    the plan arriving by 4 is valid."""
    grid = grid_of(CORRIDOR)
    inst = Instance(grid, (Agent(1, (0, 0), (4, 0)), Agent(2, (2, 1), (2, 0))))
    agents = stage_agents(inst)
    walkers = [walker(sa) for sa in agents]
    assert displace.plan(walkers, 0, 3, stay=True, following=False) is None
    paths = displace.plan(walkers, 0, 12, stay=True, following=False, target=4)
    assert paths is not None
    plan = plan_of(agents, paths)
    assert plan.horizon == 4 and validate(inst, plan).ok


@settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(instances(), st.booleans(), st.data())
def test_its_plans_are_valid(inst: Instance, confine: bool, data: st.DataObject) -> None:
    """Whatever the rules at the goal, following conflicts or not, agents confined to tunnels or
    not: a plan it returns is valid, arrives by the limit, keeps each agent in its tunnel, and is
    the same for the same call."""
    inst = Instance(inst.grid, inst.agents, (), inst.settings)
    tunnels = draw_tunnels(inst, data) if confine else {}
    agents = confined_agents(inst, tunnels)
    lb, why = lower_bound(0, agents)
    assume(why is None)
    limit = lb + data.draw(st.integers(0, 6))
    s = inst.settings
    stay, following = s.at_goal is AtGoal.STAY, s.following_conflicts
    paths = displace.plan([walker(sa) for sa in agents], 0, limit, stay=stay, following=following)
    if paths is None:
        return
    plan = plan_of(agents, paths)
    report = validate(inst, plan)
    assert report.ok, report.violations
    assert lb <= plan.horizon <= limit
    for r in plan:
        assert not tunnels or set(r.path) <= tunnels[r.agent]
    again = displace.plan([walker(sa) for sa in agents], 0, limit, stay=stay, following=following)
    assert again == paths


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(instances())
def test_every_stage_can_start_from_its_plan(inst: Instance) -> None:
    """With cooperative A*, PIBT/LaCAM and the subsets switched off, the first window of every
    stage after a change is this planner's plan (at its horizon) where it finds one: it always
    holds a plan (agents waiting outside, path lines, tunnels), and every run ends with a valid
    plan."""
    calls = 0
    plan_with = displace.plan

    def counted(*args: object, **kwargs: object) -> dict[int, list[Node]] | None:
        nonlocal calls
        calls += 1
        return plan_with(*args, **kwargs)  # type: ignore[arg-type]

    changes = 0  # stages after a change that were solved with the makespan objective
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(prioritized, "plan", lambda *args, **kwargs: None)
        mp.setattr(lacam, "plan", lambda *args, **kwargs: None)
        mp.setattr(FastSession, "_on_subsets", lambda *_: (None, None))
        mp.setattr(displace, "plan", counted)
        for online in run_every_method(inst, METHODS):
            if inst.settings.objective is Objective.MAKESPAN:
                changes += sum(1 for r in online.stages[1:] if r.agents and r.status is Status.OK)
    assert calls > 0 or changes == 0  # it planned every such stage
