"""Agents that cannot leave their goals (asp/fast/graphs.py ``pinned``, FastSession._around_pinned).

With Revise-and-Augment an old agent on its goal whose remaining path is that goal can never
move again (``at_goal: stay``): its vertex is taken at every time of the stage, so the fast
session takes it out of the other agents' graphs. The plans are the same; the distances are
longer (the lower bound is the makespan here, not the grid distance) and a goal walled in by
such agents is found unreachable before any window is grounded. The paper encoding, which knows
nothing of it, gives the same answers; Replan-All, where the agent may step aside, does better.
"""

from __future__ import annotations

import logging

import pytest

from dmapf.asp.fast.graphs import Graphs, pinned, walled_in
from dmapf.methods.spec import MethodName, MethodSpec
from dmapf.model import Agent, AgentId, Event, Instance, Settings, Vertex, check_instance
from dmapf.online import run
from dmapf.status import Status
from dmapf.validate import validate
from walkers import grid_of

REVISE = MethodSpec(MethodName.REVISE)
REPLAN = MethodSpec(MethodName.REPLAN)
HOME = Agent(1, (2, 0), (2, 0))  # on its goal from the start
JOINER = Agent(2, (0, 0), (4, 0), join=1)  # joins at time 1, and must pass the goal of agent 1


def _instance(rows: list[str]) -> Instance:
    inst = Instance(grid_of(rows), (HOME,), (Event(1, join=(JOINER,)),), Settings())
    check_instance(inst)
    return inst


def test_an_agent_whose_remaining_path_is_its_goal_is_pinned_there() -> None:
    inst = _instance([".....", "....."])
    graphs = Graphs(inst.grid, REVISE)
    blocked = inst.grid.obstacles
    home = graphs.stage_agent(HOME, (2, 0), blocked, None, ((2, 0),))
    assert pinned(home) == (2, 0)
    on_its_way = graphs.stage_agent(HOME, (1, 0), blocked, None, ((1, 0), (2, 0)))
    assert pinned(on_its_way) is None
    assert pinned(graphs.stage_agent(JOINER, (0, 0), blocked, None, None)) is None  # the whole grid


@pytest.mark.parametrize("encoding", ["fast", "paper"])
def test_the_others_go_around_a_pinned_agent(encoding: str, caplog: pytest.LogCaptureFixture) -> None:
    inst = _instance([".....", "....."])
    with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
        result = run(inst, method=REVISE, encoding=encoding, timeout=60, max_horizon=20)
    assert result.status is Status.OK, result.message
    assert result.plan is not None and validate(inst, result.plan).ok
    join = result.stages[1]
    # around agent 1 through the second row: 6 moves from time 1, not the 4 of the first row
    assert join.makespan == 7 and join.optimal and join.lower_bound == 7
    assert result.plan[2].path[-1] == (4, 0) and (2, 0) not in result.plan[2].path
    if encoding == "fast":  # the bound was 7 from the start: no horizon below it was tried
        messages = [r.getMessage() for r in caplog.records]
        tried = [m for m in messages if "stage 1, attempt" in m]
        assert all("at horizon 7" in m for m in tried), tried
        assert tried or "stage 1: the quick plan reaches the bound 7, no window grounded" in messages


def test_a_goal_walled_in_by_a_pinned_agent_is_unreachable_at_once() -> None:
    inst = _instance([".....", "@@.@@"])  # a one-cell bay under agent 1's goal
    result = run(inst, method=REVISE, timeout=60, max_horizon=20)
    assert result.status is Status.UNSAT
    assert "agent 2 cannot reach its goal" in result.message
    assert "past agent 1, which cannot leave its goal" in result.message
    assert result.stages[1].ground_s == 0  # decided before any window of the stage
    paper = run(inst, method=REVISE, encoding="paper", timeout=60, max_horizon=20)
    assert paper.status is Status.UNSAT  # the same answer, at every horizon up to the cap
    replan = run(inst, method=REPLAN, timeout=60, max_horizon=20)  # agent 1 steps into the bay
    assert replan.status is Status.OK and replan.plan is not None
    assert validate(inst, replan.plan).ok
    assert replan.stages[1].makespan == 5


def test_the_message_names_the_pinned_agents_in_the_way() -> None:
    """A joining agent in the middle of a 7x7 grid, walled in by sixteen pinned agents around the
    3x3 square it is in: the twelve beside that square are in its way (the four corners are not),
    and the message names five of them."""
    grid = grid_of(["......."] * 7)
    ring = [(x, y) for x in range(1, 6) for y in range(1, 6) if max(abs(x - 3), abs(y - 3)) == 2]
    pins: dict[Vertex, AgentId] = {v: 10 + i for i, v in enumerate(sorted(ring))}
    joiner = Agent(1, (3, 3), (0, 0), join=1)
    sa = Graphs(grid, REVISE).stage_agent(joiner, (3, 3), frozenset(pins), None, None)
    assert sa.dgoal.get(sa.graph.begin) is None
    corners = {pins[v] for v in [(1, 1), (1, 5), (5, 1), (5, 5)]}
    beside = sorted(set(pins.values()) - corners)
    named = ", ".join(map(str, beside[:5]))
    assert (
        walled_in(grid, sa, (3, 3), pins)
        == f" past agents {named} and 7 more, which cannot leave their goals"
    )


def test_the_graphs_of_earlier_pinned_agents_are_forgotten() -> None:
    """Each stage's pinned agents give the others graphs of their own; a later stage keeps only
    those of its own blocked vertices, so that a long run's caches do not grow stage by stage."""
    inst = _instance([".....", "....."])
    graphs = Graphs(inst.grid, REVISE)
    blocked = inst.grid.obstacles
    for held in (blocked | {(2, 0)}, blocked | {(3, 0)}, blocked):
        graphs.stage_agent(JOINER, (0, 0), held, None, None)
    graphs.keep_only(blocked)
    assert {cells[1] for cells in graphs._graph_cache} == {blocked}
    assert {key[0][1] for key in graphs._dgoal_cache} == {blocked}
