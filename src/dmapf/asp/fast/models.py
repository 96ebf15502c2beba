"""Reading a model of the fast encoding back into a :class:`~dmapf.model.Plan`."""

from __future__ import annotations

import clingo

from dmapf.asp.fast.attempts import Hint
from dmapf.asp.fast.graphs import Stage
from dmapf.model import AgentId, Plan, Traversal, Vertex
from dmapf.search.prioritized import Node

Positions = dict[AgentId, dict[int, Vertex | None]]  # agent -> time -> vertex (None: outside)


def decode(stage: Stage, width: int, model: list[clingo.Symbol]) -> Positions:
    """Each agent's vertex at each time of the model's ``at(s,a,A,N,T)`` atoms of ``stage``.

    The atoms are read from their text: one call into clingo per atom, where reading the
    arguments takes four or more."""
    out: Positions = {}
    head = f"at({stage.index},"
    for sym in model:
        text = str(sym)
        if not text.startswith(head):
            continue
        _, _, agent, rest = text.split(",", 3)
        node, _, t = rest[:-1].rpartition(",")
        a = int(agent)
        v: Vertex | None
        if node[0].isdigit():
            i = int(node)
            v = (i % width, i // width)
        elif node[0] == "p":  # p(s,A,I)
            v = stage.agents[a].graph.vertex[("p", int(node[:-1].rsplit(",", 1)[1]))]
        else:  # o(A): waiting outside
            v = None
        out.setdefault(a, {})[int(t)] = v
    return out


def node_positions(stage: Stage, paths: dict[AgentId, list[Node]]) -> Positions:
    """Each agent's nodes from the stage's time on (a quick planner's plan) as positions."""
    k = stage.time
    return {
        a: {k + i: stage.agents[a].graph.vertex.get(n) for i, n in enumerate(path)}
        for a, path in paths.items()
    }


def hint_positions(stage: Stage, hint: Hint, stay: bool) -> Positions:
    """The prioritized plan of ``hint`` as positions: each agent's path from the stage's time on,
    with ``stay`` up to the hint's horizon (an agent waits on its last vertex), as a model of
    that horizon has them."""
    out = node_positions(stage, hint.paths)
    if stay:
        for pos in out.values():
            last = max(pos)
            if pos[last] is not None:
                pos.update(dict.fromkeys(range(last + 1, hint.horizon + 1), pos[last]))
    return out


def merge(prefix: Plan, positions: Positions, k: int) -> Plan:
    """The whole plan: each agent's executed prefix (before k) joined with its new positions."""
    travs: dict[AgentId, Traversal] = {}
    for r in prefix:
        if r.agent not in positions:
            travs[r.agent] = r
    for a, pos in positions.items():
        inside = {t: v for t, v in sorted(pos.items()) if v is not None}
        if not inside:
            continue
        head: tuple[Vertex, ...] = ()
        start = min(inside)
        before = prefix.by_agent.get(a)
        if before is not None and before.start_time < k:
            head = before.truncated(k - 1).path
            start = before.start_time
        travs[a] = Traversal(a, start, head + tuple(inside.values()))
    return Plan.of(travs.values())
