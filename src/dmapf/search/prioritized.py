"""A prioritized plan that sizes the fast encoding's ground window (never the answer itself).

The fast driver grounds, for each agent, only some of the (node, time) cells it could use. Few
cells keep grounding cheap but may cut every plan away, and a failed attempt costs a grounding
and a proof. Planning the agents one after the other (longest first, each by space-time A*
around the ones before: Silver's cooperative A*) is quick and, on the instances of the paper,
usually reaches the makespan's lower bound. The driver's first window at that plan's horizon is
the cells of each agent's path within a step of this plan's visits; it contains this plan, so
clingo surely finds a plan in it. The plan clingo returns is clingo's; this module only chooses
which cells are grounded, and horizons below the prioritized plan's are still decided by the
full window (:mod:`dmapf.asp.fast`, which uses this module; it imports nothing from there).

After a change, old agents first try their plan from before the change (it is conflict-free
among them), then the new agents are planned around them. In stay mode an agent's arrival is
bounded by the last visit to its goal of the agents before it, no state is searched from which
its goal is closed off for good by their goals (:func:`_pocket`), and an old agent kept to a
tunnel or its remaining path goes before every agent whose goal it cannot avoid
(:func:`must_pass`). Where promotion gets no further and no plan is known, an agent that finds
no path gets a repair (:func:`_repair`): one planned before it near its goal steps back and is
planned again after it.
"""

from __future__ import annotations

import copy
import heapq
import random
import time
from collections.abc import Callable, Container, Iterator, Sequence
from dataclasses import dataclass, field

from dmapf.model import Vertex

# A node of an agent's graph: ("v", vertex id) a grid vertex, ("p", i) the i-th vertex of an old
# agent's remaining path (Revise-and-Augment), ("o", 0) waiting outside the grid.
Node = tuple[str, int]

# The caps of one call of :func:`plan`: A* expansions over all its passes, and passes (a pass
# plans every agent once). They bound a hard stage's planning to about a second, after which the
# driver's plain attempts take over.
EXPANSION_BUDGET = 400_000
MAX_PASSES = 300
# Restarts (promotions) per round: with old agents that try their previous plans first, a few
# before the new agents are let go first; any other round gets more.
OLD_FIRST_RESTARTS = 3
ROUND_RESTARTS = 20
# The shuffled rounds' generator is seeded from the stage's time and size, so that the same
# stage is planned the same way in every run (any odd prime spreads the seeds).
SEED_PRIME = 7919
# How often (in A* expansions) the search looks at the clock when it has a deadline.
CLOCK_EVERY = 1024
# The largest pocket around a goal that A* looks for (see _pocket): a few cells closed by other
# agents' goals; past this size a goal is taken to be open (finding out costs more than it saves).
POCKET = 64
# A repair (see _repair), tried where promotion gets no further while a call has no plan: a
# walker that finds no path has one of at most REPAIR_TRIES walkers planned before it, those
# whose goal is within REPAIR_RADIUS steps of its goal or who pass its goal (nearest first),
# planned again after it; each A* of a repair at most REPAIR_EXPANSIONS. On the TC_W0 joins of
# docs/benchmarks.md, where old agents' goals close a joining agent's goal off, one such repair
# is what a first plan needs.
REPAIR_TRIES = 8
REPAIR_RADIUS = 4
REPAIR_EXPANSIONS = 5_000


@dataclass
class Walker:
    """One agent as the planner sees it: its graph (waits implicit) and where it may go."""

    id: int
    begin: Node
    goal: Node
    links: dict[Node, list[Node]]
    vertex: dict[Node, Vertex]  # nodes absent here (waiting outside) occupy nothing
    dgoal: dict[Node, int]
    preferred: Sequence[Node] | None = None  # nodes from the stage's time on, tried first
    confined: bool = False  # kept to a tunnel or to its remaining path: it cannot go around
    symmetric: bool = False  # its links go both ways, but those from nodes outside the grid
    _successors: dict[Node, list[tuple[Node, Vertex | None, int]]] = field(default_factory=dict, repr=False)
    _predecessors: dict[Node, list[Node]] | None = field(default=None, repr=False)
    _distance_at: dict[Vertex, int] | None = field(default=None, repr=False)

    def distance_at(self, v: Vertex) -> int | None:
        """The distance to the goal from ``v`` (its nearest node there), None if no node of ``v``
        reaches the goal."""
        if self._distance_at is None:
            self._distance_at = {}
            for n, d in self.dgoal.items():
                u = self.vertex.get(n)
                if u is not None and d < self._distance_at.get(u, d + 1):
                    self._distance_at[u] = d
        return self._distance_at.get(v)

    def predecessors(self, n: Node) -> list[Node]:
        """The nodes with a link to ``n``: the links inverted once per walker, or, if they go
        both ways, ``n``'s own and the ways in from outside (a grid of a thousand cells is not
        inverted for each of hundreds of agents)."""
        if self._predecessors is None:
            inverse: dict[Node, list[Node]] = {}
            for a, outs in self.links.items():
                if not self.symmetric or a not in self.vertex:
                    for b in outs:
                        inverse.setdefault(b, []).append(a)
            self._predecessors = inverse
        if self.symmetric and n in self.vertex:
            return [*self.links.get(n, ()), *self._predecessors.get(n, ())]
        return self._predecessors.get(n, [])

    def successors(self, n: Node) -> list[tuple[Node, Vertex | None, int]]:
        """The nodes after ``n`` (itself first: a wait) that reach its goal,
        with their vertex and distance to the goal (computed once per node)."""
        out = self._successors.get(n)
        if out is None:
            out = self._successors[n] = [
                (m, self.vertex.get(m), self.dgoal[m]) for m in (n, *self.links.get(n, ())) if m in self.dgoal
            ]
        return out


@dataclass
class _Reservations:
    stay: bool
    following: bool
    occupied: dict[tuple[Vertex, int], int] = field(default_factory=dict)
    moves: set[tuple[Vertex, Vertex, int]] = field(default_factory=set)
    hold: dict[Vertex, int] = field(default_factory=dict)  # held from this time on (stay mode)
    last: dict[Vertex, int] = field(default_factory=dict)  # the last time anyone is on it

    def free(self, v: Vertex, t: int) -> bool:
        if v in self.hold and t >= self.hold[v] - (1 if self.following else 0):
            return False
        if (v, t) in self.occupied:
            return False
        return not self.following or ((v, t - 1) not in self.occupied and (v, t + 1) not in self.occupied)

    def can_move(self, u: Vertex | None, v: Vertex | None, t: int) -> bool:
        """May an agent be on ``v`` at ``t`` having been on ``u`` at ``t - 1``?"""
        if v is None:
            return True
        if not self.free(v, t):
            return False
        return u is None or u == v or (v, u, t) not in self.moves

    def can_finish(self, v: Vertex, t: int) -> bool:
        """May an agent stop for good on ``v`` from ``t`` on (stay mode)?"""
        margin = 1 if self.following else 0
        return v not in self.hold and self.last.get(v, -1) + margin < t

    def book(self, verts: Sequence[Vertex | None], k: int, agent: int) -> None:
        prev: Vertex | None = None
        for i, v in enumerate(verts):
            t = k + i
            if v is not None:
                self.occupied[(v, t)] = agent
                self.last[v] = max(self.last.get(v, -1), t)
                if prev is not None and prev != v:
                    self.moves.add((prev, v, t))
            prev = v
        if self.stay and verts and verts[-1] is not None:
            self.hold[verts[-1]] = k + len(verts) - 1

    def take(self, w: Walker, path: Sequence[Node], k: int) -> None:
        """Book ``w``'s nodes from time ``k`` on (their vertices; outside the grid, none)."""
        self.book([w.vertex.get(n) for n in path], k, w.id)


def plan(
    walkers: Sequence[Walker],
    k: int,
    limit: int,
    *,
    stay: bool,
    following: bool,
    target: int | None = None,
    budget: int = EXPANSION_BUDGET,
    passes: int = MAX_PASSES,
    deadline: float | None = None,
    pause: tuple[int, Callable[[], int | None]] | None = None,
) -> dict[int, list[Node]] | None:
    """Each walker's nodes from time ``k`` until it finally reaches its goal, or None on failure.

    Walkers with a preferred path go first, then the longest. An agent that finds no path (boxed
    in by the ones before it), or, while the plan's last arrival is after ``target`` (the lower
    bound), the agent arriving last, is promoted: it goes before all but the agents promoted
    before it (before those too if it was promoted already), and planning starts again. After
    three restarts the walkers with a preferred path yield: the others go first, and promotion
    starts afresh; when that cycles, orders shuffled (seeded: the same call plans the same) start
    further rounds. At most ``passes`` passes; the plan with the earliest last arrival is
    returned. An order that promotions give again is, while no plan is known, planned once
    more with repairs (:func:`_repair`). ``limit`` is the latest time any agent may arrive;
    ``budget`` caps the A* expansions of the whole call, so a hard instance costs little before
    the driver falls back to plain attempts; at ``deadline`` (a ``time.monotonic()`` value) the
    best plan so far is returned. ``pause`` = (expansions, ask): once that many expansions are
    spent without reaching ``target``, ``ask()`` gives the target to go on with (a bound raised
    meanwhile), or None to stop with the best plan so far.
    """
    first = _precedence(walkers, stay)
    rounds = _orders(walkers, random.Random(k * SEED_PRIME + len(walkers)))
    best: dict[int, list[Node]] | None = None
    best_end = limit + 1
    left = budget
    # a pass is the same for the same order: each order is planned once, and the walker it got
    # stuck on (or that arrived last) is remembered for when promotions give it again
    stuck_on: dict[tuple[int, ...], Walker] = {}
    repaired: set[tuple[int, ...]] = set()
    for rest, restarts in rounds:
        promoted: list[Walker] = []  # in front of the rest, the first promoted first
        order = _respect(rest, first)
        for _ in range(restarts + 1):
            key = tuple(w.id for w in order)
            stuck = stuck_on.get(key)
            passes -= 1
            # an order that promotions give again cannot get further by promotion: while no
            # plan is known, it is planned once more with repairs (a promotion is cheaper, and
            # a plan known already is to be improved on, not repaired)
            repair = stuck is not None and best is None and key not in repaired
            if stuck is None or repair:
                if repair:
                    repaired.add(key)
                out, stuck, used = _one_pass(order, k, limit, left, stay, following, deadline, repair)
                left -= used
                if out is not None:
                    end = k + max((len(p) - 1 for p in out.values()), default=0)
                    if end < best_end:
                        best, best_end = out, end
                    if target is None or end <= target:
                        return best
                    stuck = max(order, key=lambda w: len(out[w.id]))
                assert stuck is not None
                stuck_on[key] = stuck
            if pause is not None and budget - left >= pause[0]:
                raised = pause[1]()
                pause = None
                if raised is None:
                    return best
                target = raised
                if best is not None and best_end <= target:
                    return best
            if left <= 0 or passes <= 0 or expired(deadline):
                return best
            if order[0] is stuck:
                break  # promotion cycles: the next round
            if stuck in promoted:  # boxed in by one promoted after it: before them all
                promoted.remove(stuck)
                promoted.insert(0, stuck)
            else:
                promoted.append(stuck)
            order = _respect([*promoted, *(w for w in rest if w not in promoted)], first)
    return best


def _low_points(
    root: Node, links: dict[Node, list[Node]], reach: Container[Node]
) -> tuple[dict[Node, int], dict[Node, int], dict[Node, Node | None]]:
    """Hopcroft and Tarjan's depth-first search from ``root`` over the nodes in ``reach``, links
    taken both ways: each node's discovery index, low point and parent in the search tree."""
    disc = {root: 0}
    low = {root: 0}
    parent: dict[Node, Node | None] = {root: None}
    stack = [(root, iter(links.get(root, ())))]
    while stack:
        n, around = stack[-1]
        for m in around:
            if m not in reach:
                continue
            if m not in disc:
                disc[m] = low[m] = len(disc)
                parent[m] = n
                stack.append((m, iter(links.get(m, ()))))
                break
            if m != parent[n] and disc[m] < low[n]:
                low[n] = disc[m]
        else:
            stack.pop()
            if stack:
                up = stack[-1][0]
                if low[n] < low[up]:
                    low[up] = low[n]
    return disc, low, parent


def must_pass(w: Walker) -> set[Vertex]:
    """The vertices every way of ``w`` from its start to its goal passes through (its start and
    goal excepted): the cut vertices between them, over the nodes that reach the goal."""
    if w.begin not in w.dgoal or w.begin == w.goal:
        return set()
    disc, low, parent = _low_points(w.begin, w.links, w.dgoal)
    out: set[Vertex] = set()
    child = w.goal
    while (up := parent.get(child)) is not None:
        # ``up`` cuts its subtree towards the goal off the start unless that subtree has a link
        # above it
        if up != w.begin and low[child] >= disc[up] and (v := w.vertex.get(up)) is not None:
            out.add(v)
        child = up
    return out


def _precedence(walkers: Sequence[Walker], stay: bool) -> dict[int, list[Walker]]:
    """Stay mode: for each walker, the confined ones that must pass its goal on every way they
    have, so that they go before it (once it is planned its goal is held, and they could not
    pass). Walkers on the whole grid are left out: their cut vertices are few, and ordering by
    them made cooperative A* fail more often on room (docs/benchmarks.md)."""
    passers = [w for w in walkers if w.confined]
    if not stay or not passers:
        return {}
    by_goal: dict[Vertex, Walker] = {}
    for w in walkers:
        v = w.vertex.get(w.goal)
        if v is not None:
            by_goal[v] = w
    out: dict[int, list[Walker]] = {}
    for w in passers:  # each on its own small graph: its tunnel or its remaining path
        for v in must_pass(w):
            owner = by_goal.get(v)
            if owner is not None and owner is not w:
                out.setdefault(owner.id, []).append(w)
    return out


def _respect(order: Sequence[Walker], before: dict[int, list[Walker]]) -> list[Walker]:
    """``order`` with each walker after those that must pass its goal (a cycle: as it comes)."""
    if not before:
        return list(order)
    done: set[int] = set()
    out: list[Walker] = []

    def put(w: Walker, visiting: set[int]) -> None:
        if w.id in done or w.id in visiting:
            return
        visiting.add(w.id)
        for p in before.get(w.id, ()):
            put(p, visiting)
        done.add(w.id)
        out.append(w)

    for w in order:
        put(w, set())
    return out


def extend(
    fixed: Sequence[Walker],
    others: Sequence[Walker],
    k: int,
    limit: int,
    *,
    stay: bool,
    following: bool,
    budget: int = EXPANSION_BUDGET,
    deadline: float | None = None,
    tries: int = 3,
    partial: dict[int, list[Node]] | None = None,
) -> tuple[dict[int, list[Node]] | None, list[int]]:
    """A plan that keeps the ``fixed`` walkers on their preferred nodes exactly, the ``others``
    planned around them by space-time A* (longest first): every walker's nodes and no one stuck;
    or None and the walkers that found no way: a fixed one whose nodes are not free, or the
    others that found no path around those before them (a pass goes on without them, so that
    all of them are known; when the ``budget`` or the ``deadline`` runs out, the walkers not
    tried yet are not among them). Those stuck go first among the others in the next pass, at most
    ``tries`` passes; when they were first already, they are stuck for the fixed walkers' sake.
    ``partial``, if given, receives the last pass's paths (all but the stuck walkers')."""
    res = _Reservations(stay, following)
    out: dict[int, list[Node]] = {}
    for w in fixed:
        path = _follow(w, res, k)
        if path is None:
            return None, [w.id]
        res.take(w, path, k)
        out[w.id] = path
    order = sorted(others, key=lambda w: (-w.dgoal.get(w.begin, 0), w.id))
    stuck: list[Walker] = []
    for _ in range(tries):
        ours = copy.deepcopy(res)
        mine = dict(out)
        stuck = []
        for w in order:
            if budget <= 0 or expired(deadline):
                break  # the walkers not tried are not known to be stuck
            path, used = _astar(w, ours, k, limit, budget, deadline)
            budget -= used
            if path is None:
                stuck.append(w)
                continue
            ours.take(w, path, k)
            mine[w.id] = path
        else:  # every walker tried
            if not stuck:
                return mine, []
        if partial is not None:
            partial.clear()
            partial.update(mine)
        ids = [w.id for w in stuck]
        if [w.id for w in order[: len(stuck)]] == ids or budget <= 0 or expired(deadline):
            break
        order = [*stuck, *(w for w in order if w.id not in ids)]
    return None, [w.id for w in stuck]


def _orders(walkers: Sequence[Walker], rng: random.Random) -> Iterator[tuple[list[Walker], int]]:
    """The rounds of :func:`plan`: a first order and how many restarts it gets."""

    def longest_first(w: Walker) -> tuple[int, int]:
        return -w.dgoal.get(w.begin, 0), w.id

    old_first = sorted(walkers, key=lambda w: (w.preferred is None, *longest_first(w)))
    if not any(w.preferred is not None for w in walkers):
        yield old_first, ROUND_RESTARTS
    else:
        yield old_first, OLD_FIRST_RESTARTS
        yield sorted(walkers, key=lambda w: (w.preferred is not None, *longest_first(w))), ROUND_RESTARTS
    while True:
        shuffled = list(walkers)
        rng.shuffle(shuffled)
        yield shuffled, ROUND_RESTARTS


def _one_pass(
    order: Sequence[Walker],
    k: int,
    limit: int,
    budget: int,
    stay: bool,
    following: bool,
    deadline: float | None = None,
    repair: bool = False,
) -> tuple[dict[int, list[Node]] | None, Walker | None, int]:
    """Plan the walkers in ``order``: their paths, or the walker that found none (with ``repair``,
    none even after :func:`_repair`); A* expansions."""
    res = _Reservations(stay, following)
    out: dict[int, list[Node]] = {}
    done: list[Walker] = []
    used = 0
    for w in order:
        path = _follow(w, res, k) if w.preferred is not None else None
        if path is None:
            path, n = _astar(w, res, k, limit, budget - used, deadline)
            used += n
            if path is None and repair:
                fixed, n = _repair(w, done, out, k, limit, budget - used, deadline, stay, following)
                used += n
                if fixed is not None:  # the reservations of all, w's path among them
                    res, out[w.id] = fixed
                    done.append(w)
                    continue
            if path is None:
                return None, w, used
        res.take(w, path, k)
        out[w.id] = path
        done.append(w)
    return out, None, used


def _booked(
    walkers: Sequence[Walker],
    paths: dict[int, list[Node]],
    k: int,
    stay: bool,
    following: bool,
    skip: int | None = None,
) -> _Reservations:
    """The reservations of the walkers' paths, but ``skip``'s."""
    res = _Reservations(stay, following)
    for w in walkers:
        if w.id != skip:
            res.take(w, paths[w.id], k)
    return res


def _repair(
    w: Walker,
    done: Sequence[Walker],
    paths: dict[int, list[Node]],
    k: int,
    limit: int,
    budget: int,
    deadline: float | None,
    stay: bool,
    following: bool,
) -> tuple[tuple[_Reservations, list[Node]] | None, int]:
    """A path for ``w``, which found none around the walkers ``done`` before it, after one of them
    steps back: planned without it, ``w`` finds a path, and then it finds one around all (it
    waits for ``w`` to pass, say, instead of closing ``w``'s goal off). The first that does is
    replanned in ``paths``. Tried: the walkers nearest ``w``'s goal (see REPAIR_TRIES). The
    reservations of all, ``w``'s path among them, and that path, or None when none does; and
    the A* expansions."""
    goal = w.vertex.get(w.goal)
    near: list[tuple[int, int, Walker]] = []
    for b in done:
        path = paths[b.id]
        d = None if goal is None or goal not in {b.vertex.get(n) for n in path} else 0
        if d is None and (end := b.vertex.get(path[-1])) is not None:
            d = w.distance_at(end)
        if d is not None and d <= REPAIR_RADIUS:
            near.append((d, b.id, b))
    near.sort(key=lambda x: x[:2])
    used = 0
    for _, _, b in near[:REPAIR_TRIES]:
        if used >= budget or expired(deadline):
            break
        without = _booked(done, paths, k, stay, following, skip=b.id)
        mine, n = _astar(w, without, k, limit, min(REPAIR_EXPANSIONS, budget - used), deadline)
        used += n
        if mine is None:
            continue
        without.take(w, mine, k)
        theirs, n = _astar(b, without, k, limit, min(REPAIR_EXPANSIONS, budget - used), deadline)
        used += n
        if theirs is not None:
            without.take(b, theirs, k)
            paths[b.id] = theirs
            return (without, mine), used
    return None, used


def _follow(w: Walker, res: _Reservations, k: int) -> list[Node] | None:
    """The walker's preferred nodes, if they are moves of its graph that are still free."""
    nodes = list(w.preferred or ())
    if not nodes or nodes[0] != w.begin or nodes[-1] != w.goal:
        return None
    prev: Node | None = None
    for i, n in enumerate(nodes):
        if prev is not None and n != prev and n not in w.links.get(prev, ()):
            return None
        v = w.vertex.get(n)
        if not res.can_move(w.vertex.get(prev) if prev is not None else None, v, k + i):
            return None
        prev = n
    goal = w.vertex.get(w.goal)
    if res.stay and goal is not None and not res.can_finish(goal, k + len(nodes) - 1):
        return None
    return nodes


def _astar(
    w: Walker, res: _Reservations, k: int, limit: int, budget: int, deadline: float | None = None
) -> tuple[list[Node] | None, int]:
    """Space-time A* from (begin, k) to the goal, the distance to the goal as heuristic; None when
    it finds no path within ``budget`` expansions or by ``deadline``. In stay mode the arrival is
    bounded below by the goal's last visitor, and a goal in a pocket is not searched for from
    outside the pocket once it is closed (:func:`_pocket`)."""
    goal_v = w.vertex.get(w.goal)
    if w.begin not in w.dgoal or not res.can_move(None, w.vertex.get(w.begin), k):
        return None, 0  # cannot reach its goal, or the ones before it need its start (following)
    # In stay mode no arrival for good before the goal's last visitor has left (can_finish):
    # a lower bound on the arrival as tight as the distance, and a goal held for good is none.
    earliest = k
    if res.stay and goal_v is not None:
        if goal_v in res.hold:
            return None, 0
        earliest = res.last.get(goal_v, -1) + 1 + (1 if res.following else 0)
        if earliest > limit:
            return None, 0
    # a goal in a pocket (_pocket): no state outside it once it is closed (never, by default)
    inside: Container[Node] = frozenset()
    sealed = limit + 1
    if res.hold and goal_v is not None:  # stay mode, with goals held already: else no pocket
        pocket = _pocket(w, res.hold)
        if pocket is not None:
            inside, sealed = pocket
            if k >= sealed and w.begin not in inside:
                return None, 0
    successors, can_move = w.successors, res.can_move
    start = (w.begin, k)
    parent: dict[tuple[Node, int], tuple[Node, int] | None] = {start: None}
    tie = 0
    heap: list[tuple[int, int, int, Node, int]] = [(max(k + w.dgoal[w.begin], earliest), -k, tie, w.begin, k)]
    expanded = 0
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, _, n, t = pop(heap)
        expanded += 1
        if expanded > budget:
            return None, expanded
        if expanded % CLOCK_EVERY == 0 and expired(deadline):
            return None, expanded
        if n == w.goal and (not res.stay or goal_v is None or res.can_finish(goal_v, t)):
            path: list[Node] = []
            state: tuple[Node, int] | None = (n, t)
            while state is not None:
                path.append(state[0])
                state = parent[state]
            return path[::-1], expanded
        if t >= limit:
            continue
        u = w.vertex.get(n)
        t1 = t + 1
        for m, v, dg in successors(n):
            f = t1 + dg
            if f > limit or (m, t1) in parent:
                continue
            if f < earliest:
                f = earliest
            if t1 >= sealed and m not in inside:
                continue  # every way from m to the goal is held for good by now
            if not can_move(u, v, t1):
                continue
            parent[(m, t1)] = (n, t)
            tie += 1
            push(heap, (f, -t1, tie, m, t1))
    return None, expanded


def _pocket(w: Walker, hold: dict[Vertex, int]) -> tuple[set[Node], int] | None:
    """Stay mode: the nodes of ``w``'s graph that reach its goal without crossing a vertex held
    for good (``hold``), and the time from which every way into them is held; None when they are
    more than POCKET (the goal is not in a pocket that agents at their goals close)."""
    inside = {w.goal}
    sealed = -1
    todo = [w.goal]
    while todo:
        n = todo.pop()
        for m in w.predecessors(n):
            if m in inside:
                continue
            v = w.vertex.get(m)
            if v is not None and v in hold:
                sealed = max(sealed, hold[v])
                continue
            inside.add(m)
            if len(inside) > POCKET:
                return None
            todo.append(m)
    return inside, sealed


def expired(deadline: float | None) -> bool:
    return deadline is not None and time.monotonic() >= deadline
