"""The fast driver's cost policies (issue 12, item 5): TC grounds like TG, the quick planners'
work is bounded by what they can save, and windows nearly as large as the full one are skipped.

None of these changes a stage's answer: TC and TG have the same plans, a quick plan only sizes a
window, and a skipped window cuts cells (it could never prove anything). The runs below check
that through the validator and against the same stage without the policy.
"""

from __future__ import annotations

import logging
import time

import pytest

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.attempts import Attempt, QuickLimits
from dmapf.asp.fast.graphs import Graphs
from dmapf.asp.fast.session import FastSession
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.methods.tunnels import tunnel_vertices
from dmapf.model import Agent, Event, Grid, Instance, check_instance
from dmapf.online import run
from dmapf.search import lacam, prioritized
from dmapf.status import Status
from dmapf.validate import validate

TC_W1 = MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 1)
TG_W1 = MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 1)


def test_tc_and_tg_give_an_agent_the_same_graph_in_the_fast_encoding() -> None:
    grid = Grid(6, 4, frozenset({(2, 1), (3, 1)}))
    path = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
    tunnel = tunnel_vertices(grid, path, 1)
    agent = Agent(1, (0, 0), (5, 0))
    made = [Graphs(grid, m).stage_agent(agent, (1, 0), grid.obstacles, tunnel, None) for m in (TC_W1, TG_W1)]
    tc, tg = made
    assert tc.graph.links == tg.graph.links and tc.graph.vertex == tg.graph.vertex
    assert tc.dstart == tg.dstart and tc.dgoal == tg.dgoal
    assert set(tc.graph.vertex.values()) == tunnel - grid.obstacles  # nothing outside the tunnel


def _crossing() -> Instance:
    """Four agents along the rows of an open 7x5 grid; two more appear at 2 on the free middle
    row and cross the others' rows to their goals."""
    agents = tuple(Agent(i + 1, (0, y), (6, y)) for i, y in enumerate((0, 1, 3, 4)))
    joins = (Agent(5, (3, 2), (5, 4), 2), Agent(6, (4, 2), (1, 0), 2))
    inst = Instance(Grid(7, 5, frozenset()), agents, (Event(2, join=joins),))
    check_instance(inst)
    return inst


@pytest.mark.parametrize("width", [0, 1])
def test_tc_and_tg_plan_the_same_makespans(width: int) -> None:
    inst = _crossing()
    makespans = []
    for impl in (TunnelImpl.TC, TunnelImpl.TG):
        result = run(inst, method=MethodSpec(MethodName.TUNNELS, impl, width), max_horizon=30)
        assert result.status is Status.OK, result.message
        assert result.plan is not None
        report = validate(inst, result.plan)
        assert report.ok, report.violations
        assert all(r.optimal for r in result.stages)
        makespans.append([r.makespan for r in result.stages])
    assert makespans[0] == makespans[1]


def test_the_quick_planners_work_is_a_share_of_what_they_save() -> None:
    small, large = policy.planning_limits(None, 40, 0.8), policy.planning_limits(None, 40, 1.0)
    assert small.expansions < large.expansions and small.moves < large.moves
    assert small.expansions == int(policy.EXPANSIONS_PER_SECOND * policy.ASTAR_SHARE * 0.8)
    assert small.moves == int(policy.MOVES_PER_SECOND * policy.LACAM_SHARE * 0.8)
    # a tiny stage still gets the floors; a huge one no more than the planners' own budgets
    tiny = policy.planning_limits(None, 2, 0.0)
    assert tiny.expansions == int(policy.EXPANSIONS_PER_SECOND * policy.ASTAR_FLOOR_SECONDS)
    assert tiny.moves == int(policy.MOVES_PER_SECOND * policy.LACAM_FLOOR_SECONDS)
    huge = policy.planning_limits(None, 300, 1000.0)
    assert huge == QuickLimits(prioritized.EXPANSION_BUDGET, lacam.MOVE_BUDGET)
    # the same estimate gives the same budgets whatever the deadline: counted work, not time
    assert policy.planning_limits(time.monotonic() + 50, 40, 0.8).expansions == small.expansions


def test_a_quick_plan_that_is_likely_the_answer_gets_the_anytime_budget() -> None:
    """No estimate: the full window at the lower bound cannot start before the deadline."""
    deadline = time.monotonic() + 10
    limits = policy.planning_limits(deadline, 100, None)
    assert limits.expansions == max(prioritized.EXPANSION_BUDGET, policy.ANYTIME_EXPANSIONS_PER_AGENT * 100)
    assert limits.deadline is not None and limits.deadline < deadline
    assert policy.planning_limits(None, 100, None) == QuickLimits(
        prioritized.EXPANSION_BUDGET, lacam.MOVE_BUDGET
    )


def test_grounding_estimates_grow_faster_than_the_units() -> None:
    a, b = policy.grounding_seconds(50_000), policy.grounding_seconds(100_000)
    assert b - policy.grounding_seconds(0) > 2 * (a - policy.grounding_seconds(0))


def test_windows_nearly_as_large_as_the_full_one_are_skipped_when_it_fits() -> None:
    narrow, wide, full = Attempt({1: 2}), Attempt({1: 4}), Attempt({1: 9})
    spans = Attempt({1: 2}, spans={1: [(("v", 0), 0, 3)]})
    sizes = {id(spans): 900, id(narrow): 400, id(wide): 700, id(full): 1000}
    sized: list[Attempt] = []

    def size(a: Attempt) -> int:
        sized.append(a)
        return sizes[id(a)]

    tries = [spans, narrow, wide, full]
    kept = list(policy.worth_grounding(tries, size, lambda units: True))
    assert kept == [(spans, 900), (narrow, 400), (full, 1000)]  # the hint's spans hold a plan: kept
    # when the full window cannot be grounded in the time or memory left, every window may help
    everything = list(policy.worth_grounding(tries, size, lambda units: False))
    assert everything == [(spans, 900), (narrow, 400), (wide, 700), (full, 1000)]
    # at the hint's horizon nothing can be skipped: the full window is sized only when reached
    sized.clear()
    ladder = policy.worth_grounding([spans, full], size, lambda units: True)
    assert next(ladder) == (spans, 900) and sized == [spans]


def test_a_stage_decides_the_same_horizon_without_the_skipped_windows(
    caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same run with every window tried (WORTH_SHARE 1) and with all but the full one and
    the hint's skipped (0): the same makespans, proven, and plans the validator accepts; fewer
    groundings with the skips. No quick plan and no subsets, so that every horizon climbs the
    whole ladder: two agents cross a one-cell bottleneck (lower bound 4, makespan 5), a third has
    one step to go in a corridor of its own (so that the full window at 4 is wider than the first
    one's)."""
    rows = ["...@.", "@.@@.", "...@."]
    blocked = frozenset((x, y) for y, row in enumerate(rows) for x, c in enumerate(row) if c == "@")
    agents = (Agent(1, (0, 0), (2, 2)), Agent(2, (2, 0), (0, 2)), Agent(3, (4, 0), (4, 1)))
    inst = Instance(Grid(5, 3, blocked), agents)
    check_instance(inst)
    monkeypatch.setattr(policy, "prioritized_hint", lambda *_, **__: None)
    monkeypatch.setattr(FastSession, "_on_subsets", lambda *_: (None, None))  # they would decide
    counts, makespans = [], []
    for share in (1.0, 0.0):
        monkeypatch.setattr(policy, "WORTH_SHARE", share)
        caplog.clear()
        with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
            result = run(inst, max_horizon=30)
        assert result.status is Status.OK and result.plan is not None, result.message
        assert validate(inst, result.plan).ok
        assert all(r.optimal for r in result.stages)
        makespans.append([r.makespan for r in result.stages])
        counts.append(sum("attempt" in r.getMessage() for r in caplog.records))
    assert makespans[0] == makespans[1] == [5]
    assert counts[1] < counts[0]
