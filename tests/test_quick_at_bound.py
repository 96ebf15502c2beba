"""A D-MAPF stage whose quick plan reaches the lower bound answers with it (FastSession._at_the_bound).

The bound proves such a plan optimal, so no window is grounded for it (only the stage's facts):
the stage makes no solve call, says ``optimal: true`` with the bound as its ``lower_bound``,
and its plan is valid. Stage 0 still decides on the quick plan's window, and so does a stage
with ``--changes min``, whose optimisation starts from the search's window.
"""

from __future__ import annotations

import pytest

from dmapf.methods.spec import Changes, MethodName, MethodSpec
from dmapf.model import Agent, Event, Grid, Instance, Settings, check_instance
from dmapf.online import run
from dmapf.status import Status
from dmapf.validate import validate

# two agents crossing an open 5x5 grid; a third joins at time 2 on a row of its own
AGENTS = (Agent(1, (0, 0), (4, 0)), Agent(2, (0, 2), (4, 2)))
JOIN = Event(2, join=(Agent(3, (0, 4), (4, 4), join=2),))


def _instance() -> Instance:
    inst = Instance(Grid(5, 5, frozenset()), AGENTS, (JOIN,), Settings())
    check_instance(inst)
    return inst


METHODS = [MethodSpec(MethodName.REPLAN), MethodSpec(MethodName.REVISE)]


@pytest.mark.parametrize("method", METHODS, ids=MethodSpec.label)
def test_a_quick_plan_at_the_bound_is_the_stages_answer(method: MethodSpec) -> None:
    inst = _instance()
    result = run(inst, method=method, timeout=60, max_horizon=20)
    assert result.status is Status.OK and result.plan is not None
    assert validate(inst, result.plan).ok
    for n, plan in enumerate(result.stage_plans):
        assert validate(Instance(inst.grid, inst.agents, inst.events[:n], inst.settings), plan).ok
    first, join = result.stages
    assert first.solve_calls >= 1 and first.horizons == [4]  # stage 0: the quick plan's window
    assert join.solve_calls == 0 and join.horizons == [] and join.atoms == 0  # no window
    assert join.makespan == join.lower_bound == 6 and join.optimal  # 2 + the joining agent's 4 moves


def test_with_fewest_changes_the_stage_still_grounds_its_window() -> None:
    inst = _instance()
    result = run(inst, method=MethodSpec(MethodName.REPLAN, changes=Changes.MIN), timeout=60, max_horizon=20)
    assert result.status is Status.OK and result.plan is not None
    assert validate(inst, result.plan).ok
    join = result.stages[1]
    assert join.solve_calls >= 1 and join.makespan == 6 and join.optimal
    assert join.changes_optimal and join.plan_changes == 0  # the old agents keep their plans
