"""PIBT steps searched LaCAM-style: a second quick planner for the fast encoding's first window.

Cooperative A* (:mod:`dmapf.search.prioritized`) plans agents one after the other, so an agent
planned early never steps aside for one planned later; on crowded maps its last arrival then
misses the stage's lower bound and the driver must decide the horizons below on full windows.
This planner moves all agents together, one time step at a time:

- PIBT (Okumura et al., AIJ 2022) makes a step: the agents in order of priority (the longest on
  its way first, then the farthest from its goal at the start) each take the free node nearest
  its goal, and an agent whose wanted vertex is held by another pushes that one on (priority
  inheritance), which must move or the first tries its next node; every step is checked
  against the conflict rules before it is kept;
- LaCAM (Okumura, AAAI 2023) searches the configurations (every agent's node) depth first, a
  PIBT step at a time; a configuration whose step failed or led nowhere is left through a
  constraint (one more agent told where to go), so the search is complete on its bounded depth.

The search is bounded by the makespan: a configuration at time ``t`` whose farthest agent cannot
arrive by the bound is not kept. After a plan with last arrival ``H`` above the target, the search
starts again (another seeded order of ties) with the bound ``H - 1``, and a search that finds
nothing in its share of the budget makes way for one with other ties (PIBT's plans vary much
with them); the plan returned is the one with the earliest last arrival found.

It plans on :class:`~dmapf.search.prioritized.Walker`: each agent's own graph (the grid, its tunnel,
or the line of its remaining path), a node outside the grid occupying
nothing (waiting to enter), agents that stay on or vanish at their goals, following conflicts.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

from dmapf.model import Vertex
from dmapf.search.prioritized import Node, Walker, expired

# The budget of one call of :func:`plan`: agent moves decided (a PIBT step of n agents decides n),
# about the work of the prioritized planner's A* expansions.
MOVE_BUDGET = 300_000
# How often (in configurations) a search looks at the clock when it has a deadline: a step moves
# every agent, so this is far less often than the A* planner's count of expansions.
CLOCK_EVERY = 32
# The searches that find nothing before a call gives up; each may use this share of the budget
# (one that finds a plan early leaves the rest of its share to the next).
SEARCHES = 6
# The seeds of the restarted searches come from the stage's time and size, as in prioritized.
SEED_PRIME = 7919

# An agent's place in a configuration: its node, or None once it has vanished at its goal.
Place = Node | None
Config = tuple[Place, ...]
UNDECIDED: Node = ("?", -1)  # in a step being made: an agent whose next place is not chosen yet


@dataclass
class _Constraint:
    """LaCAM's low-level node: the first ``len(who)`` agents of the order told where to go."""

    who: tuple[int, ...] = ()
    where: tuple[Place, ...] = ()


@dataclass
class _High:
    """LaCAM's high-level node: a configuration at time offset ``depth``, how it was reached."""

    config: Config
    parent: _High | None
    depth: int
    order: list[int]
    away: tuple[int, ...]  # for each agent, the steps since it was last on its goal
    tree: deque[_Constraint] = field(default_factory=lambda: deque([_Constraint()]))


class _Stepper:
    """The PIBT step from one configuration to the next, with the team's fixed data."""

    def __init__(self, walkers: Sequence[Walker], stay: bool, following: bool, rng: random.Random) -> None:
        self.walkers = walkers
        self.stay = stay
        self.following = following
        self.rng = rng
        self.goal_vertex = [w.vertex.get(w.goal) for w in walkers]
        self.moves = 0

    def vertex(self, i: int, p: Place) -> Vertex | None:
        return None if p is None else self.walkers[i].vertex.get(p)

    def options(self, i: int, p: Place, depth: int, now: dict[Vertex, int] | None = None) -> list[Place]:
        """Where agent ``i`` at ``p`` may be a step later, its best guess first: the node of its
        preferred path, then nearest its goal, then a vertex no other agent is on (in ``now``),
        ties in a seeded random order."""
        if p is None:
            return [None]
        w = self.walkers[i]
        if not self.stay and p == w.goal:
            return [None]  # vanishes on arrival
        goal_v = self.goal_vertex[i]
        pref = w.preferred
        nxt = pref[depth + 1] if pref is not None and depth + 1 < len(pref) and pref[depth] == p else None
        rnd = self.rng.random
        # vanish: a node of its goal vertex other than its goal would end its path early
        busy = now or {}
        succ = [
            (m != nxt, dg, busy.get(v, i) != i if v is not None else False, rnd(), m)
            for m, v, dg in w.successors(p)
            if self.stay or v != goal_v or m == w.goal
        ]
        succ.sort(key=lambda s: s[:4])
        return [s[4] for s in succ]

    def step(self, config: Config, order: Sequence[int], c: _Constraint, depth: int) -> Config | None:
        """The configuration after ``config``: the constrained agents where ``c`` says, the others
        by PIBT in ``order``; None when that step breaks a rule."""
        n = len(config)
        now: dict[Vertex, int] = {}
        for i, p in enumerate(config):
            v = self.vertex(i, p)
            if v is not None:
                now[v] = i
        nxt: list[Place] = [UNDECIDED] * n
        taken: dict[Vertex, int] = {}
        for i, p in zip(c.who, c.where, strict=True):
            nxt[i] = p
            v = self.vertex(i, p)
            if v is not None:
                if v in taken:
                    return None
                taken[v] = i
        if not self.stay:  # arrived agents vanish: decided
            for i, p in enumerate(config):
                if p is not None and p == self.walkers[i].goal:
                    nxt[i] = None
        options = self.options

        def pibt(i: int) -> bool:
            u = self.vertex(i, config[i])
            for m in options(i, config[i], depth, now):
                v = self.vertex(i, m)
                if v is None:
                    nxt[i] = m
                    return True
                if v in taken:
                    continue
                j = now.get(v)
                if j is not None and j != i:
                    after = nxt[j]
                    if after is not UNDECIDED and u is not None and self.vertex(j, after) == u:
                        continue  # a swap with an agent that has decided
                    if self.following and u is not None and after is not None:
                        continue  # it leaves v as we enter (or stays on it): following conflict
                nxt[i] = m
                taken[v] = i
                if j is not None and j != i and nxt[j] is UNDECIDED and not pibt(j):
                    if taken.get(v) == i:  # else j stays on v (it could not move)
                        del taken[v]
                    nxt[i] = UNDECIDED
                    continue
                return True
            # nowhere to go: stay (broken steps are rejected by the check below)
            nxt[i] = config[i]
            if u is not None:
                taken[u] = i  # over the claim of the agent that pushed it, which tries elsewhere
            return False

        for i in order:
            if nxt[i] is UNDECIDED:
                pibt(i)
        self.moves += n
        return tuple(nxt) if self.legal(config, nxt) else None

    def legal(self, before: Config, after: Sequence[Place]) -> bool:
        """Does the step from ``before`` to ``after`` keep to every rule (the validator's)?"""
        at: dict[Vertex, int] = {}
        for i, (p, q) in enumerate(zip(before, after, strict=True)):
            w = self.walkers[i]
            if p is None:
                if q is not None:
                    return False
            elif q is None or (not self.stay and p == w.goal):
                if q is not None or self.stay or p != w.goal:
                    return False  # vanishing: exactly on arrival
            elif q != p and q not in w.links.get(p, ()):
                return False
            v = self.vertex(i, q)
            if v is not None:
                if v in at:
                    return False
                at[v] = i
        was: dict[Vertex, int] = {}
        for j, r in enumerate(before):
            if (v := self.vertex(j, r)) is not None:
                was[v] = j
        for i, (p, q) in enumerate(zip(before, after, strict=True)):
            u, v = self.vertex(i, p), self.vertex(i, q)
            if u is None or v is None or u == v:
                continue
            other = was.get(v)
            if other is not None and other != i:
                w2 = self.vertex(other, after[other])
                if w2 == u or (self.following and w2 is not None):
                    return False  # swap, or entering what another leaves
        return True


def plan(
    walkers: Sequence[Walker],
    k: int,
    limit: int,
    *,
    stay: bool,
    following: bool,
    target: int | None = None,
    budget: int = MOVE_BUDGET,
    latest: bool = False,
    deadline: float | None = None,
) -> dict[int, list[Node]] | None:
    """Each walker's nodes from time ``k`` until it finally reaches its goal, or None on failure.

    The same contract as :func:`dmapf.search.prioritized.plan`: no agent arrives after ``limit``;
    the search stops once the last arrival is at most ``target`` (the lower bound) or ``budget``
    agent moves were decided, and returns the plan with the earliest last arrival found. The
    plan keeps to the rules of a stage (vertex, swapping and, if ``following``, following
    conflicts; ``stay`` at or vanish on reaching the goal; tunnels; waiting outside) and is
    the same for the same call. ``latest`` chooses the other order of priority (see _search).
    At ``deadline`` (a ``time.monotonic()`` value) it stops and returns the best plan so far.
    """
    if not walkers:
        return {}
    if any(w.begin not in w.dgoal for w in walkers):
        return None
    rng = random.Random(k * SEED_PRIME + len(walkers))
    stepper = _Stepper(walkers, stay, following, rng)
    best: list[Config] | None = None
    bound = limit - k
    least = max(w.dgoal[w.begin] for w in walkers)  # no plan is shorter
    failures = 0
    while stepper.moves < budget and bound >= least and failures < SEARCHES and not expired(deadline):
        # each search gets a share of the budget: PIBT's plans vary much with its ties, and a
        # search stuck below its bound is better left for one with other ties
        found = _search(stepper, bound, min(budget, stepper.moves + budget // SEARCHES), latest, deadline)
        if found is None:
            failures += 1
        else:
            best = found
            bound = len(found) - 2  # the next search looks for a plan a step shorter
            if target is not None and k + len(found) - 1 <= target:
                break
    return None if best is None else _paths(walkers, best, stay)


def _search(
    stepper: _Stepper, bound: int, budget: int, latest: bool, deadline: float | None = None
) -> list[Config] | None:
    """LaCAM's depth-first search for configurations that reach every goal within ``bound``
    steps: the configurations from the start to the goals, or None when the budget ran out or
    no plan was found in the bounded space."""
    walkers = stepper.walkers
    start: Config = tuple(w.begin for w in walkers)
    done = stepper.stay

    def remaining(config: Config) -> int:
        return max((walkers[i].dgoal[p] for i, p in enumerate(config) if p is not None), default=0)

    def finished(config: Config) -> bool:
        if done:
            return all(p == w.goal for p, w in zip(config, walkers, strict=True))
        return all(p is None or p == w.goal for p, w in zip(config, walkers, strict=True))

    def away_of(config: Config, before: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(
            0 if p is None or p == w.goal else a + 1 for p, w, a in zip(config, walkers, before, strict=True)
        )

    # PIBT's priorities, kept stable so that no two agents take turns pushing each other back
    # (a priority that grows when an agent is pushed, such as its distance left, makes them
    # oscillate): the longest on its way since it was last on its goal first; among those on
    # their way since the stage began, the farthest from its goal at the start (it bounds the
    # makespan); then an order drawn once per search. With ``latest``: the latest expected
    # arrival first (time away plus distance left, ties drawn at each step), which can make
    # agents oscillate but finds plans on some stages that the stable order does not.
    first = [w.dgoal[w.begin] for w in walkers]
    ties = [] if latest else [stepper.rng.random() for _ in walkers]

    def order_of(config: Config, away: tuple[int, ...]) -> list[int]:
        if latest:
            rnd = stepper.rng.random
            left = [walkers[i].dgoal[p] if p is not None else -1 for i, p in enumerate(config)]
            return [r[-1] for r in sorted((-(away[i] + left[i]), rnd(), i) for i in range(len(walkers)))]
        return sorted(range(len(walkers)), key=lambda i: (-away[i], -first[i], ties[i]))

    if remaining(start) > bound:
        return None
    away0 = away_of(start, (0,) * len(walkers))
    root = _High(start, None, 0, order_of(start, away0), away0)
    stack = [root]
    seen: dict[Config, _High] = {start: root}
    steps = 0
    while stack and stepper.moves < budget:
        steps += 1
        if steps % CLOCK_EVERY == 0 and expired(deadline):
            return None
        node = stack[-1]
        if finished(node.config):
            out: list[Config] = []
            at: _High | None = node
            while at is not None:
                out.append(at.config)
                at = at.parent
            return out[::-1]
        if not node.tree or node.depth >= bound:
            stack.pop()
            continue
        c = node.tree.popleft()
        if len(c.who) < len(walkers):  # the constraints one agent deeper, to come back to
            i = node.order[len(c.who)]
            options = stepper.options(i, node.config[i], node.depth)
            stepper.rng.shuffle(options)
            node.tree.extend(_Constraint((*c.who, i), (*c.where, m)) for m in options)
        config = stepper.step(node.config, node.order, c, node.depth)
        if config is None or config in seen:
            continue  # revisiting a configuration leads nowhere new within the same bound
        depth = node.depth + 1
        if depth + remaining(config) > bound:
            continue
        away = away_of(config, node.away)
        child = _High(config, node, depth, order_of(config, away), away)
        seen[config] = child
        stack.append(child)
    return None


def _paths(walkers: Sequence[Walker], configs: list[Config], stay: bool) -> dict[int, list[Node]]:
    """Each walker's nodes from the first configuration until it finally reaches its goal."""
    out: dict[int, list[Node]] = {}
    for i, w in enumerate(walkers):
        nodes = [p for c in configs if (p := c[i]) is not None]
        if stay:
            while len(nodes) > 1 and nodes[-1] == nodes[-2] == w.goal:
                nodes.pop()
        out[w.id] = nodes
    return out
