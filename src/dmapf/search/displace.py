"""Planned agents that step aside: a third quick planner, for stages where the others find nothing.

Cooperative A* (:mod:`dmapf.search.prioritized`) plans each agent around the ones before it, and
an agent that finds no way around them is stuck. After a join with old agents kept to their
paths (TC_W0, TG_W0, R&A), that is the rule rather than the exception: the old agents' goals
wall off much of a crowded map once they are reached (on random-32-32-10 with 280 agents, 19 of
the 28 joining agents have no way to their goal that avoids every old agent's goal), so a
joining agent must pass before an old one arrives, and that one must wait on its path to let it
through.

This planner lets it. It plans the agents one after the other as cooperative A* does; an agent
that finds no path around the others is planned once more with the others' cells allowed at a
price (:data:`PENALTY` steps per conflicting step), and the agents its path meets lose their
paths and are planned again after it, now around it: they wait, or go another way where their
graph has one. The agent that displaced another has priority over it from then on, and over every
agent that one displaces in turn (the partial order of Ma et al.'s priority-based search, AAAI
2019, grown greedily: no branch is ever undone), so no two agents displace each other back and
forth, and the work ends. The plan is the same for the same call; like the other quick planners
it only ever sizes a window or answers at a limit, and every plan of it is checked by the
conflict rules it books with.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise

from dmapf.model import Vertex
from dmapf.search.prioritized import CLOCK_EVERY, Node, Walker, expired

# One conflicting step costs as much as this many steps of time: a detour of up to that many
# steps is preferred to displacing an agent.
PENALTY = 8
# The A* expansions of one call (both kinds of search), and the plans made (each agent's first
# and each replanning after a displacement).
EXPANSION_BUDGET = 2_000_000
MAX_PLANS = 2_000
# A search around everyone that has spent this many expansions gives way to one through them.
HARD_EXPANSIONS = 20_000
# Rounds: an agent that finds no way in one is, in the next, planned first and displaced by no
# one. Where a plan came at all (the joins of docs/benchmarks.md), it came within four rounds;
# g5-instance4's join, which has none, spent 2.1 s in ten.
ROUNDS = 4


_NO_ONE: set[int] = set()  # never changed: what most moves meet


@dataclass
class _Table:
    """Who is where and when, with the agents' identities, so that paths can be taken back."""

    stay: bool
    following: bool
    at: dict[tuple[Vertex, int], int] = field(default_factory=dict)
    moves: dict[tuple[Vertex, Vertex, int], int] = field(default_factory=dict)
    hold: dict[Vertex, int] = field(default_factory=dict)  # held for good from this time on
    holder: dict[Vertex, int] = field(default_factory=dict)
    visits: dict[Vertex, dict[int, int]] = field(default_factory=dict)  # each visitor's last time

    def book(self, agent: int, verts: Sequence[Vertex | None], k: int) -> None:
        prev: Vertex | None = None
        for t, v in enumerate(verts, start=k):
            if v is not None:
                self.at[(v, t)] = agent
                seen = self.visits.setdefault(v, {})
                seen[agent] = t
                if prev is not None and prev != v:
                    self.moves[(prev, v, t)] = agent
            prev = v
        if self.stay and verts and verts[-1] is not None:
            self.hold[verts[-1]] = k + len(verts) - 1
            self.holder[verts[-1]] = agent

    def unbook(self, agent: int, verts: Sequence[Vertex | None], k: int) -> None:
        prev: Vertex | None = None
        for t, v in enumerate(verts, start=k):
            if v is not None:
                if self.at.get((v, t)) == agent:
                    del self.at[(v, t)]
                seen = self.visits.get(v, {})
                seen.pop(agent, None)
                if prev is not None and prev != v and self.moves.get((prev, v, t)) == agent:
                    del self.moves[(prev, v, t)]
            prev = v
        if self.stay and verts and verts[-1] is not None and self.holder.get(verts[-1]) == agent:
            del self.hold[verts[-1]]
            del self.holder[verts[-1]]

    def meets(self, u: Vertex | None, v: Vertex | None, t: int) -> set[int]:
        """The agents a move from ``u`` (at ``t - 1``) to ``v`` (at ``t``) conflicts with."""
        if v is None:
            return _NO_ONE
        at = self.at
        here = at.get((v, t))
        held = self.hold.get(v)
        margin = 1 if self.following else 0
        if held is not None and t < held - margin:
            held = None
        before = after = None
        if self.following:
            before, after = at.get((v, t - 1)), at.get((v, t + 1))
        swap = self.moves.get((v, u, t)) if u is not None and u != v else None
        if here is None and held is None and before is None and after is None and swap is None:
            return _NO_ONE  # the usual case, without building a set
        out = {b for b in (here, before, after, swap) if b is not None}
        if held is not None:
            out.add(self.holder[v])
        return out

    def meets_parked(self, v: Vertex, t: int) -> set[int]:
        """Stay mode: the agents on ``v`` at ``t`` or later (an agent stopping there from ``t``)."""
        margin = 1 if self.following else 0
        out = {b for b, last in self.visits.get(v, {}).items() if last + margin >= t}
        if v in self.holder:
            out.add(self.holder[v])
        return out


def plan(
    walkers: Sequence[Walker],
    k: int,
    limit: int,
    *,
    stay: bool,
    following: bool,
    target: int | None = None,
    budget: int = EXPANSION_BUDGET,
    deadline: float | None = None,
) -> dict[int, list[Node]] | None:
    """Each walker's nodes from time ``k`` until it finally reaches its goal, none arriving after
    ``limit``, or None when none was found within ``budget`` expansions or by ``deadline`` (a
    ``time.monotonic()`` value). The same contract as :func:`dmapf.search.prioritized.plan`:
    after a plan whose last arrival ``H`` is above ``target``, the search starts again with the
    limit ``H - 1``; the plan with the earliest last arrival is returned.

    Walkers with a preferred path keep it where it is still free, in order (the old agents'
    plan from before the change is conflict-free among them); then the others, the longest
    first. Each is planned by space-time A* around those planned, and where that finds nothing,
    by :func:`_through`, which displaces the agents it meets (see the module's docstring). An
    agent that is left with no way at all is, in the next of at most :data:`ROUNDS` rounds,
    planned first and displaced by no one."""
    if any(w.begin not in w.dgoal for w in walkers):
        return None
    by_id = {w.id: w for w in walkers}
    best: dict[int, list[Node]] | None = None
    left = budget
    while left > 0 and not expired(deadline):
        pinned: list[int] = []  # agents that got stuck in an earlier round
        for _ in range(ROUNDS):
            paths, stuck, used = _round(walkers, by_id, pinned, k, limit, stay, following, left, deadline)
            left -= used
            if paths is not None or stuck is None or stuck in pinned or left <= 0 or expired(deadline):
                break
            pinned.append(stuck)
        if paths is None:
            break
        best = paths
        end = k + max((len(p) - 1 for p in paths.values()), default=0)
        if target is None or end <= target:
            break
        limit = end - 1
    return best


def _round(
    walkers: Sequence[Walker],
    by_id: dict[int, Walker],
    pinned: Sequence[int],
    k: int,
    limit: int,
    stay: bool,
    following: bool,
    budget: int,
    deadline: float | None,
) -> tuple[dict[int, list[Node]] | None, int | None, int]:
    """One round of :func:`plan`, the ``pinned`` agents first among those to plan and above all
    others: the plan, or None and the agent that found no way (None if the budget, the plans
    or the deadline ran out first); the expansions."""
    table = _Table(stay, following)
    paths: dict[int, list[Node]] = {}
    rest: list[Walker] = []
    for w in walkers:
        if w.preferred is not None and _free(w, list(w.preferred), table, k):
            _take(table, w, list(w.preferred), k, paths)
        else:
            rest.append(w)
    first = {b: i for i, b in enumerate(pinned)}
    rest.sort(key=lambda w: (first.get(w.id, len(first)), w.preferred is None, -w.dgoal[w.begin], w.id))
    todo = deque(rest)
    # whom each agent may not displace: the pinned agents, and those that displaced it
    above: dict[int, set[int]] = {w.id: set() if w.id in first else set(pinned) for w in walkers}
    used = 0
    for _ in range(MAX_PLANS):
        if not todo:
            return paths, None, used
        if used >= budget or expired(deadline):
            break
        w = todo.popleft()
        path, n = _search(
            w, table, k, limit, min(HARD_EXPANSIONS, budget - used), deadline, frozenset(), hard=True
        )
        used += n
        if path is None:
            path, met, n = _through(w, by_id, table, paths, above, k, limit, budget - used, deadline)
            used += n
            if path is None:
                return None, w.id, used
            for b in met:
                above[b].update(above[w.id], {w.id})
            todo.extendleft(
                sorted((by_id[b] for b in met), key=lambda b: (-b.dgoal[b.begin], b.id), reverse=True)
            )
        _take(table, w, path, k, paths)
    return None, None, used


def _through(
    w: Walker,
    by_id: dict[int, Walker],
    table: _Table,
    paths: dict[int, list[Node]],
    above: dict[int, set[int]],
    k: int,
    limit: int,
    budget: int,
    deadline: float | None,
) -> tuple[list[Node] | None, list[int], int]:
    """A path for ``w`` through the agents it may displace, and those it meets, which lose their
    paths (taken out of ``table`` and ``paths``). Each of them must still have a way with ``w``'s
    path booked (through the others, but not through ``w`` or those above it): one that has none
    (an old agent whose path ``w`` would close for good, say) may not be displaced, and ``w``
    searches again. The path (None if none), the agents displaced, and the expansions."""
    fixed = set(above[w.id])
    used = 0
    while used < budget and not expired(deadline):
        path, n = _search(w, table, k, limit, budget - used, deadline, frozenset(fixed), hard=False)
        used += n
        if path is None:
            return None, [], used
        met = sorted(_met(w, path, table, k))
        taken = {b: paths.pop(b) for b in met}
        for b in met:
            table.unbook(b, _verts(by_id[b], taken[b]), k)
        table.book(w.id, _verts(w, path), k)
        stuck = []
        for b in met:
            theirs = frozenset({w.id, *fixed, *above[b]})
            way, n = _search(by_id[b], table, k, limit, budget - used, deadline, theirs, hard=False)
            used += n
            if way is None:
                stuck.append(b)
        table.unbook(w.id, _verts(w, path), k)
        if not stuck:
            return path, met, used
        for b in met:  # undone: ``w`` may not displace those that would be stuck
            _take(table, by_id[b], taken[b], k, paths)
        fixed.update(stuck)
    return None, [], used


def _verts(w: Walker, path: Sequence[Node]) -> list[Vertex | None]:
    return [w.vertex.get(n) for n in path]


def _take(table: _Table, w: Walker, path: list[Node], k: int, paths: dict[int, list[Node]]) -> None:
    table.book(w.id, _verts(w, path), k)
    paths[w.id] = path


def _free(w: Walker, path: list[Node], table: _Table, k: int) -> bool:
    """Is ``path`` a way of ``w``'s graph that meets no one booked?"""
    if not path or path[0] != w.begin or path[-1] != w.goal:
        return False
    steps = pairwise(path)
    return all(n == m or m in w.links.get(n, ()) for n, m in steps) and not _met(w, path, table, k)


def _met(w: Walker, path: list[Node], table: _Table, k: int) -> set[int]:
    """The agents ``path`` meets: at a vertex, in a swap, or (stay mode) on its goal afterwards."""
    out: set[int] = set()
    prev: Node | None = None
    for t, n in enumerate(path, start=k):
        out.update(table.meets(w.vertex.get(prev) if prev is not None else None, w.vertex.get(n), t))
        prev = n
    goal = w.vertex.get(w.goal)
    if table.stay and goal is not None:
        out |= table.meets_parked(goal, k + len(path) - 1)
    out.discard(w.id)
    return out


def _search(
    w: Walker,
    table: _Table,
    k: int,
    limit: int,
    budget: int,
    deadline: float | None,
    fixed: frozenset[int],
    *,
    hard: bool,
) -> tuple[list[Node] | None, int]:
    """Space-time A* from (begin, k) to the goal, arriving by ``limit``. ``hard``: around every
    agent booked; otherwise through them at :data:`PENALTY` a conflicting step, except through
    the ``fixed`` agents (those ``w`` may not displace). The path (None if none within
    ``budget`` expansions) and the expansions."""
    goal_v = w.vertex.get(w.goal)
    begin_cost = _cost(table.meets(None, w.vertex.get(w.begin), k), fixed, hard)
    if begin_cost is None:
        return None, 0
    start = (w.begin, k)
    best: dict[tuple[Node, int], int] = {start: begin_cost}
    parent: dict[tuple[Node, int], tuple[Node, int] | None] = {start: None}
    tie = 0
    # (f, -t, tie, g, node, t, done): done marks a state whose arrival for good was priced
    heap: list[tuple[int, int, int, int, Node, int, bool]] = [
        (begin_cost + w.dgoal[w.begin], -k, 0, begin_cost, w.begin, k, False)
    ]
    expanded = 0
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, _, g, n, t, done = pop(heap)
        if done:
            path: list[Node] = []
            state: tuple[Node, int] | None = (n, t)
            while state is not None:
                path.append(state[0])
                state = parent[state]
            return path[::-1], expanded
        if g > best.get((n, t), g):
            continue
        expanded += 1
        if expanded > budget or (expanded % CLOCK_EVERY == 0 and expired(deadline)):
            return None, expanded
        if n == w.goal:
            stop = (
                0 if not table.stay or goal_v is None else _cost(table.meets_parked(goal_v, t), fixed, hard)
            )
            if stop is not None:
                tie += 1
                push(heap, (g + stop, -t, tie, g + stop, n, t, True))
        if t >= limit:
            continue
        u = w.vertex.get(n)
        t1 = t + 1
        for m, v, dg in w.successors(n):
            if t1 + dg > limit:
                continue
            c = _cost(table.meets(u, v, t1), fixed, hard)
            if c is None:
                continue
            g1 = g + 1 + c
            if g1 >= best.get((m, t1), g1 + 1):
                continue
            best[(m, t1)] = g1
            parent[(m, t1)] = (n, t)
            tie += 1
            push(heap, (g1 + dg, -t1, tie, g1, m, t1, False))
    return None, expanded


def _cost(met: set[int], fixed: frozenset[int], hard: bool) -> int | None:
    """The price of a step meeting ``met``: 0 if no one, None if it may not be taken."""
    if not met:
        return 0
    if hard or not fixed.isdisjoint(met):
        return None
    return PENALTY * len(met)
