"""The quality measures (:func:`dmapf.metrics.quality`) against their definitions taken literally.

The reference below compares the two plans time by time through :meth:`Plan.position` and builds
every tunnel of every old agent with :func:`tunnel_vertices`; ``quality`` skips what cannot count
(equal traversals, the tunnels of an agent that visited no new vertex) and must give exactly the
same numbers, for random plans (off-grid vertices included) and for the stages of a real run.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import pairwise

from hypothesis import given, settings
from hypothesis import strategies as st

from dmapf.methods.spec import TunnelMetric
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.metrics import Quality, quality
from dmapf.model import Agent, AgentId, Event, Grid, Instance, Plan, Traversal
from dmapf.online import OnlineRun
from dmapf.validate import validate

WIDTHS = (0, 1, 2, 5)


def reference(
    grid: Grid,
    before: Plan,
    after: Plan,
    old_agents: Iterable[AgentId],
    stay: bool,
    widths: Iterable[int],
    metric: TunnelMetric,
) -> Quality:
    olds = sorted(a for a in old_agents if a in before and a in after)
    horizon = max(before.horizon, after.horizon)
    changed_plans, changed_paths, positions = [], [], 0
    diverted: dict[int, dict[AgentId, int]] = {w: {} for w in widths}
    for a in olds:
        r0, r1 = before[a], after[a]
        differ = sum(
            before.position(a, t, stay) != after.position(a, t, stay)
            for t in range(min(r0.start_time, r1.start_time), horizon + 1)
        )
        positions += differ
        if differ:
            changed_plans.append(a)
        old_path = r0.vertices()
        if set(r1.path) - set(old_path):
            changed_paths.append(a)
        for w in widths:
            outside = set(r1.path) - tunnel_vertices(grid, old_path, w, metric)
            if outside:
                diverted[w][a] = len(outside)
    return Quality(
        len(changed_plans),
        len(changed_paths),
        tuple(changed_plans),
        tuple(changed_paths),
        diverted,
        positions,
    )


# Vertices one cell beyond the 4 x 3 grid too: quality must not assume a plan stays on the grid.
_vertex = st.tuples(st.integers(-1, 4), st.integers(-1, 3))
_traversal = st.tuples(st.integers(0, 3), st.lists(_vertex, min_size=0, max_size=7))


def _plan(parts: list[tuple[int, list[tuple[int, int]]]]) -> Plan:
    return Plan.of(Traversal(a + 1, start, tuple(path)) for a, (start, path) in enumerate(parts))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(_traversal, _traversal, st.booleans()), min_size=1, max_size=4),
    st.frozensets(st.tuples(st.integers(0, 3), st.integers(0, 2)), max_size=4),
    st.booleans(),
    st.sampled_from(list(TunnelMetric)),
)
def test_quality_is_its_definition_on_random_plans(
    agents: list[tuple[tuple[int, list[tuple[int, int]]], tuple[int, list[tuple[int, int]]], bool]],
    walls: frozenset[tuple[int, int]],
    stay: bool,
    metric: TunnelMetric,
) -> None:
    grid = Grid(4, 3, walls)
    # an agent kept or re-planned: ``same`` makes its two traversals equal (the common case)
    before = _plan([b for b, _, _ in agents])
    after = _plan([b if same else n for b, n, same in agents])
    olds = list(range(1, len(agents) + 2))  # one id that is in neither plan
    assert quality(grid, before, after, olds, stay, WIDTHS, metric) == reference(
        grid, before, after, olds, stay, WIDTHS, metric
    )


def test_quality_is_its_definition_on_the_stages_of_a_run() -> None:
    grid = Grid(6, 5, frozenset({(2, 1), (2, 2), (4, 3)}))
    agents = (
        Agent(1, (0, 0), (5, 4)),
        Agent(2, (5, 0), (0, 4)),
        Agent(3, (0, 2), (5, 2)),
        Agent(4, (3, 4), (3, 0)),
    )
    events = (
        Event(1, add_obstacles=((3, 2),)),
        Event(2, join=(Agent(5, (0, 4), (5, 0), join=2),)),
        Event(3, remove_obstacles=((3, 2),), add_obstacles=((4, 1),)),
    )
    inst = Instance(grid, agents, events)
    run = OnlineRun(inst)
    run.start()
    run.replay()
    plans = run.stage_plans
    assert len(plans) == len(events) + 1
    for n, plan in enumerate(plans):  # each stage's plan is valid for the events seen by then
        assert validate(Instance(grid, agents, events[:n]), plan).ok
    for before, after in pairwise(plans):
        old = [r.agent for r in before]
        for metric in TunnelMetric:
            for stay in (True, False):
                got = quality(grid, before, after, old, stay, WIDTHS, metric)
                assert got == reference(grid, before, after, old, stay, WIDTHS, metric)
    # the run re-planned someone: the comparison is not between unchanged plans only
    assert any(rec.plan_changes for rec in run.stages[1:])
