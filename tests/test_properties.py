"""Property-based tests (Hypothesis): every method's plan on generated instances is valid.

Instances: a 4x4 to 6x6 grid with a few obstacles, 2-4 agents with distinct starts and goals
connected through the free cells, and 0-2 events (joins, leaves, obstacles added or removed) at
increasing times; stay or vanish at goals, appear or wait at starts, following conflicts or not.
Instances :func:`dmapf.model.check_instance` rejects, and runs whose events the
online loop refuses (BadInput: an obstacle or a joiner on an occupied vertex), are filtered out.
"""

from __future__ import annotations

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dmapf.errors import BadInput
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.model import Agent, AtGoal, AtStart, Event, Grid, Instance, Settings, Vertex, check_instance
from dmapf.online import RunResult
from dmapf.status import Status
from dmapf.validate import validate
from walkers import run_online

REPLAN = MethodSpec(MethodName.REPLAN)
METHODS = [
    REPLAN,
    MethodSpec(MethodName.REVISE),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 0),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 1),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 12),
]


def _component(g: Grid, v: Vertex, blocked: frozenset[Vertex]) -> set[Vertex]:
    seen = {v}
    todo = [v]
    while todo:
        u = todo.pop()
        for n in g.neighbours(u):
            if n not in blocked and n not in seen:
                seen.add(n)
                todo.append(n)
    return seen


@st.composite
def instances(draw: st.DrawFn) -> Instance:
    w = draw(st.integers(4, 6))
    h = draw(st.integers(4, 6))
    cells = [(x, y) for y in range(h) for x in range(w)]
    blocked = frozenset(draw(st.lists(st.sampled_from(cells), max_size=4, unique=True)))
    free = [v for v in cells if v not in blocked]
    grid = Grid(w, h, blocked)
    n = draw(st.integers(2, 4))
    ends = draw(st.lists(st.sampled_from(free), min_size=2 * n + 4, max_size=2 * n + 4, unique=True))
    agents = tuple(Agent(i + 1, ends[2 * i], ends[2 * i + 1]) for i in range(n))
    for a in agents:
        assume(a.goal in _component(grid, a.start, blocked))
    spare = ends[2 * n :]
    events: list[Event] = []
    t = -1
    next_id = n + 1
    present = [a.id for a in agents]
    now_blocked = set(blocked)
    for _ in range(draw(st.integers(0, 2))):
        t = draw(st.integers(t + 1, t + 3))
        kind = draw(st.sampled_from(["join", "leave", "add", "remove"]))
        if kind == "join" and len(spare) >= 2:
            a = Agent(next_id, spare.pop(), spare.pop(), join=t)
            next_id += 1
            present.append(a.id)
            events.append(Event(t, join=(a,)))
        elif kind == "leave" and len(present) > 1:
            i = draw(st.sampled_from(present))
            present.remove(i)
            events.append(Event(t, leave=(i,)))
        elif kind == "add":
            v = draw(st.sampled_from(cells))
            assume(v not in now_blocked)
            now_blocked.add(v)
            events.append(Event(t, add_obstacles=(v,)))
        elif kind == "remove" and now_blocked:
            v = draw(st.sampled_from(sorted(now_blocked)))
            now_blocked.discard(v)
            events.append(Event(t, remove_obstacles=(v,)))
    settings = Settings(
        at_goal=draw(st.sampled_from(AtGoal)),
        at_start=draw(st.sampled_from(AtStart)),
        following_conflicts=draw(st.booleans()),
    )
    inst = Instance(grid, agents, tuple(events), settings)
    try:
        check_instance(inst)
    except BadInput:
        assume(False)
    return inst


def assert_inside_first_tunnels(result: RunResult) -> None:
    """Width 0: every old agent stays on the vertices of the path it had when it became old.

    A tunnel is computed once (docs/semantics.md, section 10), so after a second change an agent may come back
    to a vertex of its first tunnel that its previous plan skipped (a shortcut inside the
    tunnel's induced subgraph): a path change against the previous plan, but not a tunnel exit.
    """
    tunnels: dict[int, set[Vertex]] = {}
    for n in range(1, len(result.stage_plans)):
        before, after = result.stage_plans[n - 1], result.stage_plans[n]
        for r in before:
            tunnels.setdefault(r.agent, set(r.path))
            if r.agent in after:
                assert set(after[r.agent].path) <= tunnels[r.agent], (n, r.agent)


def _run(inst: Instance, method: MethodSpec) -> RunResult:
    return run_online(inst, method).result()


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(instances())
def test_every_method_gives_valid_plans(inst: Instance) -> None:
    results = {m: _run(inst, m) for m in METHODS}
    for m, result in results.items():
        assert result.status is not Status.TIMEOUT or result.plan is None
        if result.status is Status.OK:
            assert result.plan is not None
            report = validate(inst, result.plan)
            assert report.ok, (m.label(), report.violations)
        if m.name is MethodName.REVISE:
            assert all(rec.path_changes == 0 for rec in result.stages[1:] if rec.status == "ok")
        if m.name is MethodName.TUNNELS and m.width == 0:
            # the first change: no old agent visits a vertex off its path
            assert all(rec.path_changes == 0 for rec in result.stages[1:2] if rec.status == "ok")
            assert_inside_first_tunnels(result)
    replan = results[REPLAN]
    # stage 0 is one MAPF solve; the first change has the same prefix for every method, where
    # Replan-All, optimal for that prefix, is never beaten (with one event: the final makespan)
    for m, result in results.items():
        assert [r.makespan for r in result.stages[:1]] == [r.makespan for r in replan.stages[:1]]
        if len(result.stages) > 1 and len(replan.stages) > 1:
            mine, best = result.stages[1], replan.stages[1]
            if mine.status == "ok":
                assert best.status == "ok", (m.label(), best.message)
                assert best.makespan is not None and mine.makespan is not None
                assert best.makespan <= mine.makespan, m.label()
    if len(inst.events) <= 1 and all(r.status is Status.OK for r in results.values()):
        assert replan.costs is not None
        for result in results.values():
            assert result.costs is not None
            assert replan.costs.makespan <= result.costs.makespan


@settings(max_examples=100, deadline=None)
@given(
    st.integers(1, 7),
    st.integers(1, 7),
    st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=6),
    st.integers(0, 9),
    st.sampled_from(["manhattan", "graph"]),
)
def test_tunnel_vertices_are_the_cells_within_the_width(
    width: int, height: int, raw: list[tuple[int, int]], w: int, metric: str
) -> None:
    """Manhattan: every in-grid cell within ``w`` of a path vertex; graph: the same on a grid
    without walls (breadth-first distance there is the Manhattan distance)."""
    grid = Grid(width, height)
    path = [(x % width, y % height) for x, y in raw]
    expected = {
        (x, y)
        for x in range(width)
        for y in range(height)
        if min(abs(x - px) + abs(y - py) for px, py in path) <= w
    }
    assert tunnel_vertices(grid, path, w, metric) == expected
