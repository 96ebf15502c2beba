"""Each agent's graph in a stage, and its breadth-first distances.

An agent moves on its own graph: the grid without the obstacles present at the stage's time,
its tunnel (``tunnels``), or the line of its remaining path (``revise``), plus a node outside
the grid while it waits to enter (``at_start: wait``). TC and TG share the tunnel's graph here:
they have the same plans, and cells outside the tunnel forbidden by constraints (the paper's TC)
would only cost grounding; the paper encoding (:mod:`dmapf.asp.paper`) keeps its two
formulations. The distances from its
position and to its goal prune the cells the encoding grounds (``dd`` facts, see
:mod:`dmapf.asp.fast.facts`); they are computed once per agent and stage, and the grid graphs
and goal distances shared by many agents once per run.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from dmapf.methods.spec import MethodName, MethodSpec
from dmapf.model import Agent, AgentId, Grid, Traversal, Vertex
from dmapf.search.prioritized import Node

OUT: Node = ("o", 0)  # the node of an agent waiting outside the grid
# The key of a shared grid graph: the tunnel it is confined to (None: the grid), the blocked vertices.
Cells = tuple[frozenset[Vertex] | None, frozenset[Vertex]]
Links = dict[Node, list[Node]]


def vertex_id(grid: Grid, v: Vertex) -> int:
    """The integer that names vertex ``v`` in the encoding: ``y * width + x``."""
    return v[1] * grid.width + v[0]


@dataclass
class AgentGraph:
    """One agent's graph in one stage: its nodes, links (waits implicit), start and goal nodes."""

    begin: Node
    goal: Node
    vertex: dict[Node, Vertex]
    links: Links
    restriction: str = ""  # what confines the agent, for messages
    along_path: bool = False  # Revise-and-Augment: the nodes are indices into its remaining path
    # on the grid: the key of the shared, symmetric graph whose links its own extend by the way
    # in from outside
    cells: Cells | None = None

    def bfs(self, source: Node, reverse: bool = False) -> dict[Node, int]:
        """The number of moves from ``source`` to each node it reaches (to ``source`` if ``reverse``)."""
        graph = self.links
        if reverse:
            rev: Links = {n: [] for n in graph}
            for m, outs in graph.items():
                for n in outs:
                    rev.setdefault(n, []).append(m)
            graph = rev
        dist = {source: 0}
        queue = deque([source])
        while queue:
            m = queue.popleft()
            d = dist[m] + 1
            for n in graph.get(m, ()):
                if n not in dist:
                    dist[n] = d
                    queue.append(n)
        return dist


@dataclass
class StageAgent:
    """An agent of a stage: its graph and each node's distance from its position and to its goal."""

    agent: Agent
    graph: AgentGraph
    dstart: dict[Node, int]
    dgoal: dict[Node, int]
    home_since: int | None = None  # on its goal continuously since this time (< stage time)


@dataclass
class Stage:
    """One stage of the run as the fast session keeps it while it searches its horizons."""

    index: int
    time: int
    agents: dict[AgentId, StageAgent] = field(default_factory=dict)
    dd_sent: dict[AgentId, set[Node]] = field(default_factory=dict)  # nodes whose dd facts were added
    corridors: dict[AgentId, frozenset[Vertex]] | None = None  # see attempts.corridors, once per stage
    subsets_tried: set[int] = field(default_factory=set)  # horizons tried on subsets (asp/fast/subsets.py)
    full_units: dict[int, int] = field(default_factory=dict)  # facts.window_size of full windows


class Graphs:
    """Builds the agents' graphs of one run's stages, sharing what agents have in common."""

    def __init__(self, grid: Grid, method: MethodSpec) -> None:
        self.grid = grid
        self.method = method
        self._graph_cache: dict[Cells, tuple[dict[Node, Vertex], Links]] = {}
        self._dgoal_cache: dict[tuple[Cells, Node], dict[Node, int]] = {}

    def keep_only(self, blocked: frozenset[Vertex]) -> None:
        """Forget the graphs and distances computed with other blocked vertices than ``blocked``
        (those of earlier stages: other obstacles, other pinned agents), so that a long run's
        caches hold what its present stage may ask for."""
        for cells in [cells for cells in self._graph_cache if cells[1] != blocked]:
            del self._graph_cache[cells]
        for key in [key for key in self._dgoal_cache if key[0][1] != blocked]:
            del self._dgoal_cache[key]

    def vid(self, v: Vertex) -> int:
        return vertex_id(self.grid, v)

    def stage_agent(
        self,
        a: Agent,
        pos: Vertex | None,
        blocked: frozenset[Vertex],
        tunnel: frozenset[Vertex] | None,
        path: tuple[Vertex, ...] | None,
        home: int | None = None,
    ) -> StageAgent:
        """Agent ``a`` at ``pos`` (None: outside), confined to ``tunnel`` or ``path`` if given."""
        if path is not None and self.method.name is MethodName.REVISE:
            graph = _path_graph(path, pos, blocked)
        else:
            graph = self._cells_graph(a, pos, blocked, tunnel)
        return StageAgent(a, graph, graph.bfs(graph.begin), self._dgoal(graph), home_since=home)

    def _dgoal(self, g: AgentGraph) -> dict[Node, int]:
        """Each node's distance to the goal. On the grid (or a tunnel) the links go both ways, so
        the distances are those from the goal, computed once per goal and graph; the way in from
        outside adds one step."""
        if g.cells is None:
            return g.bfs(g.goal, reverse=True)
        key = (g.cells, g.goal)
        dist = self._dgoal_cache.get(key)
        if dist is None:
            dist = self._dgoal_cache[key] = g.bfs(g.goal)
        if OUT not in g.links:
            return dist
        dist = dict(dist)
        entries = [dist[n] for n in g.links[OUT] if n in dist]
        if entries:
            dist[OUT] = 1 + min(entries)
        return dist

    def _cells_graph(
        self, a: Agent, pos: Vertex | None, blocked: frozenset[Vertex], tunnel: frozenset[Vertex] | None
    ) -> AgentGraph:
        """The grid's graph, or its tunnel's (TC and TG alike: see the module's docs)."""
        cells = (tunnel, blocked)
        vertex, shared = self._shared_graph(cells)  # never mutated
        links = dict(shared)  # a copy: the outside node is added below
        start = ("v", self.vid(a.start))
        if pos is None:
            begin = OUT
            links[OUT] = [start] if start in vertex else []
        else:
            begin = ("v", self.vid(pos))
        inside = " inside its tunnel" if tunnel is not None else ""
        return AgentGraph(begin, ("v", self.vid(a.goal)), vertex, links, inside, cells=cells)

    def _grid_graph(self, cells: Iterable[Vertex]) -> tuple[dict[Node, Vertex], Links]:
        """The nodes of ``cells`` and the grid links between them."""
        vertex = {("v", self.vid(v)): v for v in cells}
        links = {
            n: [m for u in self.grid.neighbours(v) if (m := ("v", self.vid(u))) in vertex]
            for n, v in vertex.items()
        }
        return vertex, links

    def _shared_graph(self, cells: Cells) -> tuple[dict[Node, Vertex], Links]:
        """The graph of a tunnel (the grid if None) without the blocked vertices, computed once."""
        graph = self._graph_cache.get(cells)
        if graph is None:
            allowed, blocked = cells
            within = self.grid.cells() if allowed is None else allowed
            graph = self._graph_cache[cells] = self._grid_graph(v for v in within if v not in blocked)
        return graph


def pinned(sa: StageAgent) -> Vertex | None:
    """The vertex ``sa`` is on at every time of its stage, if its graph is that vertex alone: an
    agent on its goal whose tunnel of width 0, or remaining path, is its goal (with ``at_goal:
    stay``). No other agent can use it; :meth:`FastSession.solve_change` takes it out of theirs."""
    g = sa.graph
    if len(g.vertex) == 1 and g.begin == g.goal and g.begin in g.vertex:
        return g.vertex[g.begin]
    return None


WALL_NAMES = 5  # the pinned agents a message names, at most


def walled_in(grid: Grid, sa: StageAgent, pos: Vertex | None, pins: dict[Vertex, AgentId]) -> str:
    """Why ``sa`` (at ``pos``, None: outside) cannot reach its goal when agents are pinned
    (``pins``: their vertices): the pinned agents between the cells it can reach and those from
    which its goal can be reached (or else all those next to the cells it can reach)."""
    g = sa.graph

    def touching(cells: set[Vertex]) -> set[AgentId]:
        return {pins[u] for v in cells for u in (v, *grid.neighbours(v)) if u in pins}

    here = touching({g.vertex[n] for n in sa.dstart if n in g.vertex} | {pos or sa.agent.start})
    there = touching({g.vertex[n] for n in sa.dgoal if n in g.vertex} | {sa.agent.goal})
    wall = sorted(here & there or here)
    if not wall:
        return ""
    named = ", ".join(map(str, wall[:WALL_NAMES]))
    if len(wall) > WALL_NAMES:
        named += f" and {len(wall) - WALL_NAMES} more"
    if len(wall) == 1:
        return f" past agent {named}, which cannot leave its goal"
    return f" past agents {named}, which cannot leave their goals"


def within(sa: StageAgent, allowed: Callable[[Vertex], bool]) -> StageAgent:
    """``sa`` on the part of its graph whose vertices are ``allowed`` (the node outside the grid
    stays), its distances recomputed: a narrower graph for a quick planner's try."""
    g = sa.graph
    vertex = {n: v for n, v in g.vertex.items() if allowed(v)}

    def kept(n: Node) -> bool:
        return n in vertex or n not in g.vertex  # a vertex allowed, or the node outside

    links = {n: [m for m in outs if kept(m)] for n, outs in g.links.items() if kept(n)}
    graph = AgentGraph(g.begin, g.goal, vertex, links, g.restriction, g.along_path)
    return StageAgent(sa.agent, graph, graph.bfs(g.begin), graph.bfs(g.goal, reverse=True), sa.home_since)


def _path_graph(path: tuple[Vertex, ...], pos: Vertex | None, blocked: frozenset[Vertex]) -> AgentGraph:
    """Revise-and-Augment: the line of the remaining path, each index a node."""
    vertex = {("p", i): v for i, v in enumerate(path) if v not in blocked}
    links: Links = {n: [] for n in vertex}
    for i in range(len(path) - 1):
        if ("p", i) in vertex and ("p", i + 1) in vertex:
            links[("p", i)].append(("p", i + 1))
    begin: Node = ("p", 0)
    if pos is None:
        links[OUT] = [("p", 0)]
        begin = OUT
    goal: Node = ("p", len(path) - 1)
    return AgentGraph(begin, goal, vertex, links, restriction=" along its path", along_path=True)


def lower_bound(k: int, agents: Iterable[StageAgent]) -> tuple[int, str | None]:
    """The least makespan a stage at ``k`` can have (its agents' largest distance), or -1 and why
    an agent cannot reach its goal at all."""
    lb = k
    for sa in agents:
        d = sa.dgoal.get(sa.graph.begin)
        if d is None:
            return -1, (
                f"agent {sa.agent.id} cannot reach its goal {list(sa.agent.goal)}{sa.graph.restriction} "
                f"(from time {k}, with the obstacles present then)"
            )
        lb = max(lb, k + d)
    return lb, None


def home_since(r: Traversal, goal: Vertex, k: int) -> int:
    """Since when ``r`` has been on ``goal`` without a break, as seen at time ``k``."""
    t = k
    while t - 1 >= r.start_time and r.at(t - 1) == goal:
        t -= 1
    return t
