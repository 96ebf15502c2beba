"""The problem model of D-MAPF (paper sections 2-3): pure, typed, immutable, no solver.

Vertices are ``(x, y)`` with ``x`` the column and ``y`` the row, ``(0, 0)`` top-left, as in
MovingAI files. The graph is the 4-connected grid; a cell is *blocked* when an obstacle is on it.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from functools import cached_property

from dmapf.errors import BadInput

Vertex = tuple[int, int]
AgentId = int

MOVES: tuple[Vertex, ...] = ((1, 0), (-1, 0), (0, 1), (0, -1))


def fmt_vertex(v: Vertex) -> str:
    return f"[{v[0]}, {v[1]}]"


def manhattan(u: Vertex, v: Vertex) -> int:
    return abs(u[0] - v[0]) + abs(u[1] - v[1])


@dataclass(frozen=True)
class Grid:
    """A ``width`` x ``height`` 4-connected grid with the cells blocked at time 0."""

    width: int
    height: int
    obstacles: frozenset[Vertex] = frozenset()

    def in_bounds(self, v: Vertex) -> bool:
        return 0 <= v[0] < self.width and 0 <= v[1] < self.height

    def cells(self) -> Iterator[Vertex]:
        for y in range(self.height):
            for x in range(self.width):
                yield (x, y)

    def neighbours(self, v: Vertex) -> Iterator[Vertex]:
        """The in-bounds 4-neighbours of ``v`` (whether blocked or not)."""
        for dx, dy in MOVES:
            u = (v[0] + dx, v[1] + dy)
            if self.in_bounds(u):
                yield u

    def free_cells(self, blocked: frozenset[Vertex] | None = None) -> list[Vertex]:
        b = self.obstacles if blocked is None else blocked
        return [v for v in self.cells() if v not in b]

    def rows(self, blocked: frozenset[Vertex] | None = None) -> list[str]:
        """The grid as MovingAI rows: ``.`` free, ``@`` blocked."""
        b = self.obstacles if blocked is None else blocked
        return ["".join("@" if (x, y) in b else "." for x in range(self.width)) for y in range(self.height)]


@dataclass(frozen=True)
class Agent:
    """An agent: positive ``id``, ``start`` (init) and ``goal`` vertices, and its ``join`` time."""

    id: AgentId
    start: Vertex
    goal: Vertex
    join: int = 0


@dataclass(frozen=True)
class Event:
    """A change at ``time`` k: agents joining and leaving, obstacles added and removed."""

    time: int
    join: tuple[Agent, ...] = ()
    leave: tuple[AgentId, ...] = ()
    add_obstacles: tuple[Vertex, ...] = ()
    remove_obstacles: tuple[Vertex, ...] = ()

    def is_empty(self) -> bool:
        return not (self.join or self.leave or self.add_obstacles or self.remove_obstacles)

    def describe(self) -> str:
        return f"event at time {self.time}"


class AtGoal(StrEnum):
    STAY = "stay"
    VANISH = "vanish"


class AtStart(StrEnum):
    APPEAR = "appear"
    WAIT = "wait"


class Objective(StrEnum):
    MAKESPAN = "makespan"
    SOC = "soc"
    SOP = "sop"


@dataclass(frozen=True)
class Settings:
    at_goal: AtGoal = AtGoal.STAY
    at_start: AtStart = AtStart.APPEAR
    following_conflicts: bool = False
    objective: Objective = Objective.MAKESPAN
    bound: int | None = None


@dataclass(frozen=True)
class Instance:
    """A D-MAPF instance: the MAPF instance <A, G, O, cost, tau> and a sequence of events.

    ``map_path`` records the MovingAI map the grid came from (as written in the instance file),
    so that writing the instance back keeps the reference.
    """

    grid: Grid
    agents: tuple[Agent, ...]
    events: tuple[Event, ...] = ()
    settings: Settings = Settings()
    map_path: str | None = None
    # the cells where agents enter the environment (docks, doors): no rule, a preference of the
    # planner, which keeps them free of other agents when an optimal plan allows (semantics.md, 8)
    entries: frozenset[Vertex] = frozenset()

    @cached_property
    def timeline(self) -> Timeline:
        return Timeline(self)

    def all_agents(self) -> dict[AgentId, Agent]:
        """Every agent that is ever present, by id (initial agents first, then joiners in order)."""
        out = {a.id: a for a in self.agents}
        for e in self.events:
            for a in e.join:
                out[a.id] = a
        return out

    def without_events(self) -> Instance:
        return replace(self, events=())


@dataclass(frozen=True)
class Timeline:
    """The state implied by an instance's events over time (paper section 3).

    ``leave_time[a]`` is the time ``k`` of the event in which ``a`` leaves (it occupies nothing
    from ``k`` on). ``blocked_at(t)`` is O^C_t; ``present_ids_at(t)`` is the set of agents that
    have joined by ``t`` and not left (for ``wait`` joiners, those admitted, whether inside yet or not).
    """

    instance: Instance
    join_time: Mapping[AgentId, int] = field(init=False)
    leave_time: Mapping[AgentId, int] = field(init=False)
    _obstacle_changes: tuple[tuple[int, frozenset[Vertex]], ...] = field(init=False)

    def __post_init__(self) -> None:
        inst = self.instance
        join = {a.id: a.join for a in inst.agents}
        leave: dict[AgentId, int] = {}
        blocked = set(inst.grid.obstacles)
        changes: list[tuple[int, frozenset[Vertex]]] = [(0, frozenset(blocked))]
        for e in inst.events:
            for a in e.join:
                join[a.id] = e.time
            for i in e.leave:
                leave[i] = e.time
            if e.add_obstacles or e.remove_obstacles:
                blocked -= set(e.remove_obstacles)
                blocked |= set(e.add_obstacles)
                if changes[-1][0] == e.time:
                    changes[-1] = (e.time, frozenset(blocked))
                else:
                    changes.append((e.time, frozenset(blocked)))
        object.__setattr__(self, "join_time", join)
        object.__setattr__(self, "leave_time", leave)
        object.__setattr__(self, "_obstacle_changes", tuple(changes))

    def blocked_at(self, t: int) -> frozenset[Vertex]:
        current = self._obstacle_changes[0][1]
        for time, blocked in self._obstacle_changes:
            if time <= t:
                current = blocked
            else:
                break
        return current

    def obstacle_change_times(self) -> list[int]:
        return [t for t, _ in self._obstacle_changes]

    def present_ids_at(self, t: int) -> set[AgentId]:
        return {
            a
            for a, j in self.join_time.items()
            if j <= t and (a not in self.leave_time or t < self.leave_time[a])
        }

    def is_present(self, agent: AgentId, t: int) -> bool:
        j = self.join_time.get(agent)
        if j is None or t < j:
            return False
        k = self.leave_time.get(agent)
        return k is None or t < k


@dataclass(frozen=True)
class Traversal:
    """A traversal r = <x, y, f>: ``path[j]`` is the agent's vertex at ``start_time + j``."""

    agent: AgentId
    start_time: int
    path: tuple[Vertex, ...]

    @property
    def end_time(self) -> int:
        return self.start_time + len(self.path) - 1

    def at(self, t: int) -> Vertex | None:
        """The vertex at time ``t``, or None outside ``start_time..end_time``."""
        j = t - self.start_time
        if 0 <= j < len(self.path):
            return self.path[j]
        return None

    def vertices(self) -> list[Vertex]:
        """The path P visited by the traversal: its vertices in order, waits removed."""
        out: list[Vertex] = []
        for v in self.path:
            if not out or out[-1] != v:
                out.append(v)
        return out

    def truncated(self, last_time: int) -> Traversal:
        """The part of this traversal up to and including ``last_time``."""
        return replace(self, path=self.path[: max(0, last_time - self.start_time + 1)])


@dataclass(frozen=True)
class Plan:
    """A collection of traversals, one per agent (the plan file of docs/semantics.md, section 11)."""

    traversals: tuple[Traversal, ...]

    @cached_property
    def by_agent(self) -> dict[AgentId, Traversal]:
        return {r.agent: r for r in self.traversals}

    def __getitem__(self, agent: AgentId) -> Traversal:
        return self.by_agent[agent]

    def __contains__(self, agent: object) -> bool:
        return agent in self.by_agent

    def __iter__(self) -> Iterator[Traversal]:
        return iter(self.traversals)

    def __len__(self) -> int:
        return len(self.traversals)

    @property
    def horizon(self) -> int:
        """The largest time any agent is present (0 for an empty plan)."""
        return max((r.end_time for r in self.traversals), default=0)

    def position(self, agent: AgentId, t: int, stay: bool = False) -> Vertex | None:
        """Where ``agent`` is at ``t``; with ``stay``, a finished traversal keeps its last vertex."""
        r = self.by_agent.get(agent)
        if r is None or t < r.start_time:
            return None
        v = r.at(t)
        if v is None and stay and r.path:
            return r.path[-1]
        return v

    @staticmethod
    def of(traversals: Iterable[Traversal]) -> Plan:
        return Plan(tuple(sorted(traversals, key=lambda r: r.agent)))


def check_instance(inst: Instance) -> None:
    """Raise :class:`BadInput` on the first broken rule of the instance and its events.

    Checks the instance's own sanity (ids unique and positive, starts and goals on free vertices
    inside the map, no two agents sharing a start, in ``stay`` mode no two agents whose presence
    overlaps sharing a goal) and the validity of the event sequence, paper section 3 (i)-(iii).
    The message names the event, the agent or vertex and the rule broken; ``place`` is a field
    path such as ``events[1].join[0].start``.
    """
    grid = inst.grid

    def check_vertex(v: Vertex, place: str) -> None:
        if not grid.in_bounds(v):
            raise BadInput(
                f"vertex {fmt_vertex(v)} is outside the {grid.width}x{grid.height} map", place=place
            )

    def check_agent(a: Agent, place: str, blocked: frozenset[Vertex]) -> None:
        if a.id <= 0:
            raise BadInput(f"agent id {a.id} is not a positive integer", place=f"{place}.id")
        check_vertex(a.start, f"{place}.start")
        check_vertex(a.goal, f"{place}.goal")
        if a.start in blocked:
            raise BadInput(
                f"agent {a.id} starts on {fmt_vertex(a.start)}, which is blocked by an obstacle",
                place=f"{place}.start",
            )
        if a.goal in grid.obstacles and not any(a.goal in e.remove_obstacles for e in inst.events):
            raise BadInput(
                f"agent {a.id} has its goal {fmt_vertex(a.goal)} on an obstacle", place=f"{place}.goal"
            )

    for v in sorted(grid.obstacles):
        check_vertex(v, "grid.obstacles")
    for v in sorted(inst.entries):
        check_vertex(v, "entries")
        if v in grid.obstacles:
            raise BadInput(f"entry {fmt_vertex(v)} is blocked by an obstacle", place="entries")
    if not inst.agents and not inst.events:
        raise BadInput("the instance has no agents", place="agents")
    seen: dict[AgentId, str] = {}
    present: set[AgentId] = set()
    starts: dict[Vertex, AgentId] = {}
    for i, a in enumerate(inst.agents):
        place = f"agents[{i}]"
        if a.join != 0:
            raise BadInput(f"agent {a.id} of the initial instance must join at time 0", place=place)
        check_agent(a, place, grid.obstacles)
        if a.id in seen:
            raise BadInput(f"agent id {a.id} is used twice (also at {seen[a.id]})", place=f"{place}.id")
        if a.start in starts:
            raise BadInput(
                f"agents {starts[a.start]} and {a.id} share the start {fmt_vertex(a.start)}",
                place=f"{place}.start",
            )
        seen[a.id] = place
        starts[a.start] = a.id
        present.add(a.id)

    blocked = set(grid.obstacles)
    last_time: int | None = None
    for n, e in enumerate(inst.events):
        where = f"events[{n}]"
        what = f"the event at time {e.time}"
        if e.time < 0:
            raise BadInput(f"{what} has a negative time", place=f"{where}.time")
        if last_time is not None and e.time <= last_time:
            raise BadInput(
                f"{what} does not come after the event at time {last_time}: "
                "event times must be strictly increasing",
                place=f"{where}.time",
            )
        last_time = e.time
        if e.is_empty():
            raise BadInput(f"{what} changes nothing", place=where)
        for j, i in enumerate(e.leave):
            if i not in present:
                why = "has already left" if i in seen else "is not in the environment"
                raise BadInput(
                    f"{what}: agent {i} cannot leave: it {why} at time {max(e.time - 1, 0)}",
                    place=f"{where}.leave[{j}]",
                )
        if len(set(e.leave)) != len(e.leave):
            raise BadInput(f"{what}: an agent leaves twice", place=f"{where}.leave")
        for j, v in enumerate(e.remove_obstacles):
            check_vertex(v, f"{where}.remove_obstacles[{j}]")
            if v not in blocked:
                raise BadInput(
                    f"{what}: cannot remove an obstacle from {fmt_vertex(v)}: it is not blocked "
                    f"at time {max(e.time - 1, 0)}",
                    place=f"{where}.remove_obstacles[{j}]",
                )
        after_removal = blocked - set(e.remove_obstacles)
        for j, v in enumerate(e.add_obstacles):
            check_vertex(v, f"{where}.add_obstacles[{j}]")
            if v in after_removal:
                raise BadInput(
                    f"{what}: cannot add an obstacle on {fmt_vertex(v)}: it is already blocked",
                    place=f"{where}.add_obstacles[{j}]",
                )
        if len(set(e.add_obstacles)) != len(e.add_obstacles):
            raise BadInput(f"{what}: an obstacle is added twice", place=f"{where}.add_obstacles")
        blocked = after_removal | set(e.add_obstacles)
        present -= set(e.leave)
        for j, a in enumerate(e.join):
            place = f"{where}.join[{j}]"
            if a.id in seen:
                raise BadInput(
                    f"{what}: agent {a.id} cannot join: the id is already used (at {seen[a.id]})",
                    place=f"{place}.id",
                )
            if a.join != e.time:
                raise BadInput(f"{what}: agent {a.id} has join time {a.join}", place=place)
            check_agent(a, place, frozenset(blocked))
            seen[a.id] = place
            present.add(a.id)

    if inst.settings.at_goal is AtGoal.STAY:
        _check_shared_goals(inst)
    if inst.settings.bound is not None and inst.settings.bound < 0:
        raise BadInput("the bound must be a non-negative integer", place="settings.bound")


def _check_shared_goals(inst: Instance) -> None:
    """In stay mode two agents whose presence overlaps can never both end on one goal."""
    tl = inst.timeline
    agents = inst.all_agents()
    by_goal: dict[Vertex, list[AgentId]] = {}
    for agent in agents.values():
        by_goal.setdefault(agent.goal, []).append(agent.id)
    for goal, ids in by_goal.items():
        for i, a in enumerate(ids):
            for b in ids[i + 1 :]:
                ja, jb = tl.join_time[a], tl.join_time[b]
                la, lb = tl.leave_time.get(a), tl.leave_time.get(b)
                overlap = (la is None or jb < la) and (lb is None or ja < lb)
                if overlap:
                    raise BadInput(
                        f"agents {a} and {b} share the goal {fmt_vertex(goal)}, which is impossible "
                        "with at_goal: stay (both would have to stay on it)",
                        place="agents",
                    )
