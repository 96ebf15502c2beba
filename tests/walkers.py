"""Small grids and the quick planners' walkers on them, for the tests of dmapf.search.prioritized."""

from __future__ import annotations

from dmapf.asp.fast.graphs import Graphs, StageAgent
from dmapf.methods.spec import MethodSpec
from dmapf.model import Grid, Instance, Plan, Traversal
from dmapf.search.prioritized import Node


def grid_of(rows: list[str]) -> Grid:
    """A grid drawn as text rows, ``@`` an obstacle."""
    blocked = {(x, y) for y, row in enumerate(rows) for x, c in enumerate(row) if c == "@"}
    return Grid(len(rows[0]), len(rows), frozenset(blocked))


def stage_agents(inst: Instance) -> list[StageAgent]:
    """The instance's agents at their starts, on the whole grid."""
    graphs = Graphs(inst.grid, MethodSpec())
    return [graphs.stage_agent(a, a.start, inst.grid.obstacles, None, None) for a in inst.agents]


def plan_of(agents: list[StageAgent], paths: dict[int, list[Node]]) -> Plan:
    """The plan of the walkers' node paths, all from time 0."""
    return Plan.of(
        Traversal(sa.agent.id, 0, tuple(sa.graph.vertex[n] for n in paths[sa.agent.id])) for sa in agents
    )
