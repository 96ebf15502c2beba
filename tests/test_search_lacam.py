"""The PIBT/LaCAM quick planner (dmapf.search.lacam): its plans keep the validator's rules.

Stage 0 (MAPF) plans are turned into a dmapf Plan and validated directly, on generated grids with
every at-goal rule, following conflicts or not, and agents confined to tunnels. After a change
(agents waiting outside, Revise-and-Augment's path lines, tunnels), the planner is checked through
the fast session with cooperative A* and the displacing planner switched off, so that every
stage's first window is this planner's plan: that window must hold a plan (``hint_misses`` stays
0) and the run's plan must be valid.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dmapf.asp.fast import FastSession
from dmapf.asp.fast.attempts import walker
from dmapf.asp.fast.graphs import StageAgent, lower_bound
from dmapf.model import Agent, AtGoal, Grid, Instance, Plan, Settings, Traversal
from dmapf.search import displace, lacam, prioritized
from dmapf.search.prioritized import Node
from dmapf.validate import validate
from test_properties import METHODS, instances
from walkers import confined_agents, draw_tunnels, run_every_method


def _grid(rows: list[str]) -> Grid:
    blocked = {(x, y) for y, row in enumerate(rows) for x, c in enumerate(row) if c == "@"}
    return Grid(len(rows[0]), len(rows), frozenset(blocked))


def _as_plan(agents: list[StageAgent], paths: dict[int, list[Node]]) -> Plan:
    """The planner's nodes from time 0 as traversals (stage 0: every agent on the grid)."""
    return Plan.of(
        Traversal(sa.agent.id, 0, tuple(sa.graph.vertex[n] for n in paths[sa.agent.id])) for sa in agents
    )


def _plan(
    inst: Instance, agents: list[StageAgent], limit: int, target: int | None = None, latest: bool = False
) -> Plan | None:
    s = inst.settings
    paths = lacam.plan(
        [walker(sa) for sa in agents],
        0,
        limit,
        stay=s.at_goal is AtGoal.STAY,
        following=s.following_conflicts,
        target=target,
        latest=latest,
    )
    return None if paths is None else _as_plan(agents, paths)


def test_agents_step_aside_in_a_corridor_with_one_bay() -> None:
    """Two agents swap ends of a corridor; one must wait in the bay for the other to pass:
    the least makespan is 4 (distance 2, plus the steps into the bay and back out)."""
    grid = _grid(["...", "@.@"])
    inst = Instance(grid, (Agent(1, (0, 0), (2, 0)), Agent(2, (2, 0), (0, 0))))
    agents = confined_agents(inst, {})
    plan = _plan(inst, agents, 10)
    assert plan is not None and validate(inst, plan).ok
    assert plan.horizon == 4
    assert _plan(inst, agents, 3) is None  # no plan arrives by time 3


@settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(instances(), st.booleans(), st.booleans(), st.data())
def test_stage_zero_plans_are_valid(inst: Instance, confine: bool, latest: bool, data: st.DataObject) -> None:
    """Whatever the rules and the order of priority, a plan it returns is valid, arrives by the
    limit, keeps each agent in its tunnel, and is the same for the same call."""
    inst = Instance(inst.grid, inst.agents, (), inst.settings)
    tunnels = draw_tunnels(inst, data) if confine else {}
    agents = confined_agents(inst, tunnels)
    lb, why = lower_bound(0, agents)
    assume(why is None)
    limit = lb + data.draw(st.integers(0, 6))
    plan = _plan(inst, agents, limit, latest=latest)
    if plan is None:
        return
    report = validate(inst, plan)
    assert report.ok, report.violations
    assert lb <= plan.horizon <= limit
    for r in plan:
        assert not tunnels or set(r.path) <= tunnels[r.agent]
    assert _plan(inst, agents, limit, latest=latest) == plan


def test_one_waits_at_a_junction() -> None:
    """Two agents cross at the centre of a plus: one waits a step (makespan 3, lower bound 2)."""
    grid = _grid(["@.@", "...", "@.@"])
    inst = Instance(grid, (Agent(1, (0, 1), (2, 1)), Agent(2, (1, 0), (1, 2))), (), Settings())
    agents = confined_agents(inst, {})
    plan = _plan(inst, agents, 6, target=lower_bound(0, agents)[0])
    assert plan is not None and validate(inst, plan).ok
    assert plan.horizon == 3


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(instances())
def test_every_stage_can_start_from_its_plan(inst: Instance) -> None:
    """With cooperative A*, the displacing planner and the subsets switched off, every stage's
    first window is this planner's plan (at its horizon) where it runs (not after a change with
    agents held to their paths or tunnels): it always holds a plan, and every run ends with a
    valid plan."""
    used = 0
    plan_of = lacam.plan

    def counted(*args: object, **kwargs: object) -> dict[int, list[Node]] | None:
        nonlocal used
        out = plan_of(*args, **kwargs)  # type: ignore[arg-type]
        used += out is not None
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(prioritized, "plan", lambda *args, **kwargs: None)
        mp.setattr(displace, "plan", lambda *args, **kwargs: None)
        mp.setattr(FastSession, "_on_subsets", lambda *_: (None, None))  # no plan from subsets either
        mp.setattr(lacam, "plan", counted)
        run_every_method(inst, METHODS)
    assert used > 0
