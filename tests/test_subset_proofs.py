"""Horizons proven impossible on a subset of the agents (asp/fast/attempts.subsets).

Leaving agents out of an attempt is a relaxation: if the agents kept have no plan at a horizon,
the team has none. So a subset's unsat proves the horizon impossible, a subset's plan proves
nothing. The checks: a swap in a corridor with a one-cell pocket, where the two agents that
must swap are the bottleneck and a third agent elsewhere has time to spare; the makespan is the
paper encoding's, proven, and the subsets decided the horizons below it. (On seeded random
instances, tests/test_fast_encoding.py compares the fast encoding's makespans with the paper's.)
"""

from __future__ import annotations

import logging

import pytest

from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.graphs import Graphs, Stage
from dmapf.errors import BadInput
from dmapf.io.movingai import grid_from_rows
from dmapf.methods.spec import MethodName, MethodSpec
from dmapf.model import Agent, Instance
from dmapf.online import OnlineRun
from dmapf.status import Status
from dmapf.validate import validate

REPLAN = MethodSpec(MethodName.REPLAN)
ROWS = [".....", "@@.@@", "@@@@@", "....."]
AGENTS = (Agent(1, (0, 0), (4, 0)), Agent(2, (4, 0), (0, 0)), Agent(3, (0, 3), (2, 3)))


def _instance() -> Instance:
    return Instance(grid_from_rows(ROWS, 5, lambda y, m: BadInput(m)), AGENTS)


def test_the_subsets_keep_the_agents_with_little_time_to_spare() -> None:
    inst = _instance()
    graphs = Graphs(inst.grid, REPLAN)
    stage = Stage(
        0, 0, {a.id: graphs.stage_agent(a, a.start, inst.grid.obstacles, None, None) for a in AGENTS}
    )
    [subset] = policy.subsets(4, 4 - 2, stage)  # slack 1 and 3 keep the same two agents: one subset
    assert subset.subset and set(subset.delays) == {1, 2}


def test_a_swap_in_a_corridor_is_decided_on_the_two_agents_that_swap(
    caplog: pytest.LogCaptureFixture,
) -> None:
    inst = _instance()
    makespans: dict[str, int | None] = {}
    for encoding in ("fast", "paper"):
        with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
            session = OnlineRun(inst, method=REPLAN, encoding=encoding)
            record = session.start()
        assert record.status is Status.OK and session.plan is not None
        assert validate(inst, session.plan).ok
        makespans[encoding] = record.makespan
        if encoding == "fast":
            assert record.optimal and record.lower_bound == record.makespan
            assert "(2 of 3 agents)" in caplog.text  # the horizons below were decided on the subset
    fast = makespans["fast"]
    assert fast is not None and fast == makespans["paper"] and fast > 4  # above the distance bound, 4
