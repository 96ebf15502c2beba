"""Late departures: the tie-break among a stage's optimal plans (docs/semantics.md, section 8).

A stage's plan is one of many optimal ones, and the executed prefix fixes whichever was chosen
(section 8). An agent that sets off at once and then waits on the way, or takes a detour to fill
the time it has, arrives no sooner than one that stays where it stands and sets off later, but in
the first steps it occupies cells it does not need yet: often the free cells next to the start
area, where new agents join and other agents pass.

:func:`depart_late` re-plans each agent whose plan is new in the stage, alone, against the
others' plans as they are: it is on its goal at the time it arrived there before (and does the
same after it), makes no more moves than before, and makes each move as late as it can: it
waits whenever waiting still lets it be there in time, so it leaves its start as late as
possible. No agent arrives later and none makes more moves, so no cost grows: the makespan, the
soc and the sop of a plan proven optimal keep their values (a lower one would contradict the
proof); where the objective is the makespan, the soc and sop reported may only go down. It is
deterministic: agents in order of id, passes until no agent changes (at most MAX_PASSES).

The search is on bit sets of cells, one per time: which cells still lead to the goal in time,
from the arrival backwards (ignoring swaps, which the forward pass checks move by move); if the
forward pass is stuck on one, or needs more moves than before, the agent keeps its path and only
moves its waits to the front, as far as the others allow (:func:`_latest`).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass

from dmapf.costs import reach
from dmapf.model import AgentId, AtGoal, Grid, Plan, Settings, Traversal, Vertex, manhattan

# A fixpoint is usually reached after one or two passes; a bound keeps the time predictable.
MAX_PASSES = 8


@dataclass(frozen=True)
class Mover:
    """An agent of the stage: its goal and the cells it may use (its method's graph)."""

    goal: Vertex
    cells: Collection[Vertex]


class _Occupancy:
    """Who is where at each time from ``k`` on, for the agents of a stage (stay: an agent whose
    traversal has ended stands on its last vertex until the plan's horizon)."""

    def __init__(self, traversals: Iterable[Traversal], k: int, horizon: int, stay: bool, width: int) -> None:
        self.k, self.horizon, self.stay, self.width = k, horizon, stay, width
        self.cell: dict[tuple[Vertex, int], AgentId] = {}
        self.where: dict[AgentId, dict[int, Vertex]] = {}
        self.bits: dict[int, int] = {}  # time -> the occupied cells, bit y * width + x
        for r in traversals:
            self.add(r)

    def _times(self, r: Traversal) -> Iterable[tuple[int, Vertex]]:
        last = self.horizon if self.stay else r.end_time
        for t in range(max(self.k, r.start_time), last + 1):
            yield t, r.path[min(t, r.end_time) - r.start_time]

    def add(self, r: Traversal) -> None:
        spots = self.where.setdefault(r.agent, {})
        for t, v in self._times(r):
            self.cell[(v, t)] = r.agent
            spots[t] = v
            self.bits[t] = self.bits.get(t, 0) | 1 << (v[1] * self.width + v[0])

    def remove(self, r: Traversal) -> None:
        for t, v in self.where.pop(r.agent, {}).items():
            del self.cell[(v, t)]
            self.bits[t] &= ~(1 << (v[1] * self.width + v[0]))

    def taken(self, t: int) -> int:
        """The cells occupied at ``t``, as bits."""
        return self.bits.get(t, 0)

    def free(self, v: Vertex, t: int) -> bool:
        return (v, t) not in self.cell

    def move_ok(self, u: Vertex, v: Vertex, t: int, following: bool) -> bool:
        """Whether moving from ``u`` (at t) to ``v`` (at t+1) swaps with no one and, with following
        conflicts, enters no vertex left at t by an agent present at t+1 and leaves ``u`` to no
        agent entering it at t+1 (a vertex conflict at t+1 is checked by :meth:`free`)."""
        b = self.cell.get((v, t))
        if b is not None and self.where[b].get(t + 1) == u:
            return False  # swapping conflict
        if not following:
            return True
        if b is not None and (t + 1) in self.where[b]:
            return False  # following b into v
        return (u, t + 1) not in self.cell  # nobody follows into u


class _Cells:
    """Bit sets of a grid's cells (bit ``y * width + x``) and their neighbourhoods."""

    def __init__(self, grid: Grid) -> None:
        w, h = grid.width, grid.height
        self.width, self.height = w, h
        self.all = (1 << (w * h)) - 1
        first = sum(1 << (y * w) for y in range(h))
        self.not_first = self.all & ~first  # no cell of column 0
        self.not_last = self.all & ~(first << (w - 1))  # no cell of the last column

    def bit(self, v: Vertex) -> int:
        """The bit of ``v``; none (0) off the grid."""
        x, y = v
        return 1 << (y * self.width + x) if 0 <= x < self.width and 0 <= y < self.height else 0

    def of(self, cells: Iterable[Vertex]) -> int:
        """The bit set of ``cells`` (all on the grid)."""
        w = self.width
        return sum({1 << (y * w + x) for x, y in cells})

    def around(self, s: int) -> int:
        """The cells of ``s`` and their four neighbours."""
        w = self.width
        return (s | (s << 1) & self.not_first | (s >> 1) & self.not_last | s << w | s >> w) & self.all


def _moves(path: Iterable[Vertex]) -> int:
    out, last = 0, None
    for v in path:
        out += last is not None and v != last
        last = v
    return out


def _lazy(
    r: Traversal,
    goal: Vertex,
    allowed: Callable[[], int],
    k: int,
    occ: _Occupancy,
    cells: _Cells,
    stay: bool,
    following: bool,
) -> Traversal | None:
    """Traversal ``r`` re-planned to move as late as it can (see the module): from its vertex at
    max(k, its start) to ``goal``, there by the time it arrived before (vanish: exactly then, not
    before), on the cells of ``allowed()``, with no more moves and no conflict with ``occ``. None
    when the forward pass is stuck on a swap or needs more moves; ``r`` itself when it has no time
    to spare."""
    t0 = max(k, r.start_time)
    arrive = reach(r, goal)
    if arrive is None or arrive <= t0:
        return r
    i0, i1 = t0 - r.start_time, arrive - r.start_time
    p0 = r.path[i0]
    span = arrive - t0
    if span <= manhattan(p0, goal):
        return r  # it must move at every step: it cannot leave later
    # ok[i]: the cells at time t0 + i from which the goal is reached by the arrival time
    g = cells.bit(goal)
    ok = [0] * (span + 1)
    ok[span] = g
    mine = allowed()
    for i in range(span - 1, -1, -1):
        here = mine & ~occ.taken(t0 + i) & cells.around(ok[i + 1])
        if not stay:  # on its goal before, it would vanish earlier
            here &= ~g
        ok[i] = here
    if not ok[0] & cells.bit(p0):
        return None
    pos, out = p0, [p0]
    for i in range(span):
        t, nxt = t0 + i, ok[i + 1]
        if not nxt & cells.bit(pos):  # cannot wait: move, towards the goal first
            steps = [
                v
                for v in sorted(_neighbours(pos), key=lambda v: (manhattan(v, goal), v))
                if nxt & cells.bit(v) and occ.move_ok(pos, v, t, following)
            ]
            if not steps:
                return None
            pos = steps[0]
        out.append(pos)
    if _moves(out) > _moves(r.path[i0 : i1 + 1]):
        return None
    return Traversal(r.agent, r.start_time, (*r.path[:i0], *out, *r.path[i1 + 1 :]))


def _neighbours(v: Vertex) -> list[Vertex]:
    """The four neighbours of ``v`` (off-grid ones are never in a bit set of cells)."""
    x, y = v
    return [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]


def _latest(r: Traversal, goal: Vertex, k: int, occ: _Occupancy, following: bool) -> Traversal:
    """Traversal ``r`` retimed to leave each vertex as late as possible: same vertices in the same
    order from max(k, its start) to its arrival, the same arrival, no conflict with ``occ``."""
    t0 = max(k, r.start_time)
    arrive = reach(r, goal)
    if arrive is None or arrive <= t0:
        return r
    i0, i1 = t0 - r.start_time, arrive - r.start_time
    path: list[Vertex] = []
    for v in r.path[i0 : i1 + 1]:
        if not path or path[-1] != v:
            path.append(v)
    m = len(path) - 1
    if arrive - t0 == m:
        return r  # no wait to move
    # ok[t - t0]: the indices j from which path[j] at time t leads to path[m] exactly at the arrival
    ok: list[set[int]] = [set() for _ in range(arrive - t0 + 1)]
    ok[-1].add(m)
    for t in range(arrive - 1, t0 - 1, -1):
        later = ok[t + 1 - t0]
        for j in range(max(0, m - (arrive - t)), min(m - 1, t - t0) + 1):
            if not occ.free(path[j], t):
                continue
            if j in later or (j + 1 in later and occ.move_ok(path[j], path[j + 1], t, following)):
                ok[t - t0].add(j)
    if 0 not in ok[0]:
        return r  # the current schedule conflicts with the others: never expected, keep it
    j, schedule = 0, [path[0]]
    for t in range(t0, arrive):
        if j not in ok[t + 1 - t0]:
            j += 1  # waiting longer would miss the arrival: move on
        schedule.append(path[j])
    return Traversal(r.agent, r.start_time, (*r.path[:i0], *schedule, *r.path[i1 + 1 :]))


def depart_late(
    grid: Grid, plan: Plan, k: int, agents: Mapping[AgentId, Mover], settings: Settings, previous: Plan | None
) -> Plan:
    """``plan`` of the stage at ``k`` with its new agents re-planned to depart late (see the module).

    ``agents``: every agent of the stage (those present from ``k`` on; the others' traversals end
    before ``k`` and are left as they are); ``previous``: the plan executed before the stage (None
    at stage 0). The new agents are those it has no plan for: the old agents keep the plan the
    method chose (with ``--changes min``, the one with the fewest changes). The times before
    ``k``, each agent's arrival and costs are unchanged (its moves never grow); if ``plan`` is
    valid, so is the answer."""
    movable = [a for a in agents if previous is None or a not in previous]
    stay = settings.at_goal is AtGoal.STAY
    return retimed(grid, plan, k, agents, movable, stay=stay, following=settings.following_conflicts)


def retimed(
    grid: Grid,
    plan: Plan,
    k: int,
    agents: Mapping[AgentId, Mover],
    movable: Iterable[AgentId],
    *,
    stay: bool,
    following: bool,
) -> Plan:
    """``plan`` with each agent of ``movable`` (among ``agents``) re-planned by :func:`_lazy` (or,
    where it finds nothing, retimed by :func:`_latest`), in order of id, pass after pass until
    none changes (at most MAX_PASSES)."""
    order = sorted(a for a in movable if a in plan and a in agents)
    if not order:
        return plan
    byid = dict(plan.by_agent)
    cells = _Cells(grid)
    masks: dict[AgentId, int] = {}

    def allowed(a: AgentId) -> Callable[[], int]:
        def mask() -> int:  # only for agents with time to spare, once
            if a not in masks:
                masks[a] = cells.of(agents[a].cells)
            return masks[a]

        return mask

    occ = _Occupancy((byid[a] for a in agents if a in byid), k, plan.horizon, stay, grid.width)
    for _ in range(MAX_PASSES):
        moved = False
        for a in order:
            r, goal = byid[a], agents[a].goal
            occ.remove(r)
            new = _lazy(r, goal, allowed(a), k, occ, cells, stay, following) or _latest(
                r, goal, k, occ, following
            )
            occ.add(new)
            if new != r:
                byid[a], moved = new, True
        if not moved:
            break
    return Plan.of(byid.values())
