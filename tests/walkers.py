"""Small grids and the quick planners' walkers on them, for the tests of dmapf.search: the
walkers of an instance, their paths as a plan, shortest paths, and runs with every method."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

from hypothesis import assume
from hypothesis import strategies as st

from dmapf.asp.fast import FastSession
from dmapf.asp.fast.graphs import Graphs, StageAgent
from dmapf.errors import BadInput
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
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


def draw_tunnels(inst: Instance, data: st.DataObject) -> dict[int, frozenset[Vertex]]:
    """A tunnel for each agent: a shortest path of it and up to six cells drawn anywhere."""
    cells = sorted(inst.grid.cells())
    tunnels = {}
    for a in inst.agents:
        extra = data.draw(st.lists(st.sampled_from(cells), max_size=6))
        tunnels[a.id] = frozenset(shortest_path(inst.grid, a)) | frozenset(extra) - inst.grid.obstacles
    return tunnels


def confined_agents(inst: Instance, tunnels: dict[int, frozenset[Vertex]]) -> list[StageAgent]:
    """The instance's agents at their starts, each kept to its tunnel if it has one (TC_W0's
    graphs), or on the whole grid when there are no tunnels."""
    method = MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0) if tunnels else MethodSpec()
    graphs = Graphs(inst.grid, method)
    obstacles = inst.grid.obstacles
    return [graphs.stage_agent(a, a.start, obstacles, tunnels.get(a.id), None) for a in inst.agents]


def run_online(inst: Instance, method: MethodSpec) -> OnlineRun:
    """The fast session's run of ``inst`` with ``method`` (an event the executed plan cannot
    honour rejects the example; another method's plan may have honoured it). The quick plan
    that sizes each first window must always have left a plan in it (``hint_misses`` is 0)."""
    online = OnlineRun(inst, method=method, timeout=10, max_horizon=24)
    online.start()
    try:
        for n, event in enumerate(inst.events):
            if online.status is not Status.OK:
                break
            online.observe(event, n)
    except BadInput:
        assume(False)
        raise
    assert isinstance(online.session, FastSession) and online.session.hint_misses == 0
    return online


def run_every_method(inst: Instance, methods: Sequence[MethodSpec]) -> list[OnlineRun]:
    """:func:`run_online` with each method; every run that ends with a plan ends with a valid one."""
    runs = []
    for method in methods:
        online = run_online(inst, method)
        result = online.result()
        if online.status is Status.OK:
            assert result.plan is not None
            assert validate(inst, result.plan).ok, method.label()
        runs.append(online)
    return runs
