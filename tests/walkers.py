"""Small grids and the quick planners' walkers on them, for the tests of dmapf.search: the
walkers of an instance, their paths as a plan, shortest paths, and runs with every method."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

from hypothesis import assume

from dmapf.asp.fast import FastSession
from dmapf.asp.fast.graphs import Graphs, StageAgent
from dmapf.errors import BadInput
from dmapf.methods.spec import MethodSpec
from dmapf.model import Agent, Grid, Instance, Plan, Traversal, Vertex
from dmapf.online import OnlineRun
from dmapf.search.prioritized import Node
from dmapf.status import Status
from dmapf.validate import validate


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


def shortest_path(grid: Grid, a: Agent) -> list[Vertex]:
    """One shortest path of ``a`` from its start to its goal (breadth first)."""
    parent: dict[Vertex, Vertex | None] = {a.start: None}
    todo = deque([a.start])
    while todo:
        u = todo.popleft()
        for v in grid.neighbours(u):
            if v not in parent and v not in grid.obstacles:
                parent[v] = u
                todo.append(v)
    path: list[Vertex] = []
    at: Vertex | None = a.goal
    while at is not None:
        path.append(at)
        at = parent[at]
    return path[::-1]


def run_every_method(inst: Instance, methods: Sequence[MethodSpec]) -> list[OnlineRun]:
    """The fast session's run of ``inst`` with each method (an event it cannot honour rejects
    the example): every first window held a plan (``hint_misses`` is 0), and every run that ends
    with a plan ends with a valid one."""
    runs = []
    for method in methods:
        online = OnlineRun(inst, method=method, timeout=10, max_horizon=24)
        online.start()
        try:
            for n, event in enumerate(inst.events):
                if online.status is not Status.OK:
                    break
                online.observe(event, n)
        except BadInput:
            assume(False)
        assert isinstance(online.session, FastSession) and online.session.hint_misses == 0
        result = online.result()
        if online.status is Status.OK:
            assert result.plan is not None
            assert validate(inst, result.plan).ok, method.label()
        runs.append(online)
    return runs
