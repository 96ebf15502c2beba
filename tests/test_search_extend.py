"""Planning around fixed agents (dmapf.search.prioritized.extend), which completes the plan of a
subset in the fewest-changes proof (asp/fast/changes.py): the fixed agents keep their nodes
exactly, the others find their way around them or are named as stuck; every plan is validated.
"""

from __future__ import annotations

from dmapf.asp.fast.attempts import walker
from dmapf.asp.fast.graphs import StageAgent
from dmapf.model import Agent, Instance
from dmapf.search import prioritized
from dmapf.search.prioritized import Node
from dmapf.validate import validate
from walkers import grid_of, plan_of, stage_agents


def _nodes(sa: StageAgent, cells: list[tuple[int, int]]) -> list[Node]:
    where = {v: n for n, v in sa.graph.vertex.items()}
    return [where[c] for c in cells]


# a corridor of five cells with a bay under its middle
CORRIDOR = [".....", "@@.@@"]


def test_the_others_step_aside_and_the_fixed_agent_keeps_its_nodes() -> None:
    """Agent 1 waits two steps, then walks the corridor left to right; agent 2, coming the other
    way, must wait in the bay until it has passed."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 0), (0, 0))))
    one, two = stage_agents(inst)
    fixed = _nodes(one, [(0, 0), (0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)])
    paths, stuck = prioritized.extend([walker(one, fixed)], [walker(two)], 0, 10, stay=True, following=False)
    assert stuck == [] and paths is not None
    assert paths[1] == fixed
    assert validate(inst, plan_of([one, two], paths)).ok


def test_an_agent_with_no_way_around_is_named_stuck() -> None:
    """Without the bay agent 2 can never let agent 1 pass: it is named, and no plan is returned."""
    inst = Instance(grid_of(["....."]), (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 0), (0, 0))))
    one, two = stage_agents(inst)
    fixed = _nodes(one, [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)])
    paths, stuck = prioritized.extend([walker(one, fixed)], [walker(two)], 0, 10, stay=True, following=False)
    assert paths is None and stuck == [2]


def test_a_fixed_agent_whose_nodes_are_taken_is_named() -> None:
    """Two fixed agents whose nodes meet at the same cell at the same time: the second is named."""
    inst = Instance(grid_of(CORRIDOR), (Agent(1, (0, 0), (2, 0)), Agent(2, (4, 0), (2, 0))))
    one, two = stage_agents(inst)
    a = _nodes(one, [(0, 0), (1, 0), (2, 0)])
    b = _nodes(two, [(4, 0), (3, 0), (2, 0)])
    paths, stuck = prioritized.extend([walker(one, a), walker(two, b)], [], 0, 10, stay=True, following=False)
    assert paths is None and stuck == [2]


def test_the_paths_found_beside_the_stuck_ones_are_handed_back() -> None:
    """Agent 2 cannot let agent 1 pass in a bare corridor; agent 3, on a row of its own, can go:
    with ``partial`` the paths of the last pass come back, agent 3's among them, agent 2's not."""
    inst = Instance(
        grid_of([".....", "@@@@@", "....."]),
        (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 0), (0, 0)), Agent(3, (0, 2), (4, 2))),
    )
    one, two, three = stage_agents(inst)
    fixed = _nodes(one, [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)])
    partial: dict[int, list[Node]] = {}
    paths, stuck = prioritized.extend(
        [walker(one, fixed)], [walker(two), walker(three)], 0, 10, stay=True, following=False, partial=partial
    )
    assert paths is None and stuck == [2]
    assert set(partial) == {1, 3} and partial[1] == fixed
    assert validate(Instance(inst.grid, (inst.agents[0], inst.agents[2])), plan_of([one, three], partial)).ok


def test_the_agents_left_untried_by_the_budget_are_not_named_stuck() -> None:
    """Three free rows, an agent on each: with a budget of one expansion, only the first one
    planned is tried (A* stops at once: it is named), the others are not tried and not named;
    with enough budget, everyone has a path."""
    inst = Instance(
        grid_of([".....", "@@@@@", ".....", "@@@@@", "....."]),
        (Agent(1, (0, 0), (4, 0)), Agent(2, (0, 2), (4, 2)), Agent(3, (0, 4), (4, 4))),
    )
    one, two, three = stage_agents(inst)
    fixed = _nodes(one, [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)])
    others = [walker(two), walker(three)]
    paths, stuck = prioritized.extend(
        [walker(one, fixed)], others, 0, 10, stay=True, following=False, budget=1
    )
    assert paths is None and len(stuck) <= 1
    paths, stuck = prioritized.extend([walker(one, fixed)], others, 0, 10, stay=True, following=False)
    assert stuck == [] and paths is not None
    assert validate(inst, plan_of([one, two, three], paths)).ok
