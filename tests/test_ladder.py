"""The ladder (asp/fast/ladder.py): horizons decided on one full window of a higher horizon.

A rung ``by(s,a,l)`` on the window of horizon ``top`` must answer exactly as the full window of
``l`` itself: a plan at ``l`` iff that window has one, and the plan, cut at ``l``, has makespan
``l`` and is valid. The checks, on the generated instances of tests/test_properties.py (stay
mode, where the ladder applies): at every stage of every method, each horizon from the lower
bound to three above it is decided on its own full window and then on the ladder of the highest
(lowest first, as the search does), and the answers agree; stage 0's plans, whole plans of the
instance before its events, go through the validator. Then whole runs with the ladder used wherever a plan is
known above the horizon being decided: the same makespans as without it, valid plans.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings

from dmapf.asp.fast import FastSession
from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast import ladder as ladders
from dmapf.asp.fast import session as fast_session
from dmapf.asp.fast.attempts import full_window
from dmapf.asp.fast.facts import window_size
from dmapf.asp.fast.models import decode, merge
from dmapf.asp.session import SolveStats
from dmapf.errors import BadInput
from dmapf.io.movingai import grid_from_rows
from dmapf.methods.spec import Changes, MethodName, MethodSpec, TunnelImpl
from dmapf.model import AtGoal, Instance, Plan
from dmapf.status import Status
from dmapf.validate import validate
from test_properties import _run, instances
from test_subset_proofs import AGENTS, ROWS, _stage

METHODS = [
    MethodSpec(MethodName.REPLAN),
    MethodSpec(MethodName.REVISE),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 1),
]
ABOVE = 3  # the horizons checked: the lower bound and this many above it
EXAMPLES = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)


def _stay(inst: Instance) -> Instance:
    assume(inst.settings.at_goal is AtGoal.STAY)
    return inst


def _no_ladder(*_: Any) -> None:
    """FastSession._ladder_top for runs without the ladder: every horizon on its own window."""
    return None


def _checking_search(inst: Instance, checked: list[tuple[int, int, Status]]) -> Any:
    """FastSession._search, after deciding the stage's first horizons both ways (see above)."""
    search = FastSession._search

    def checking(session: FastSession, stage: Any, prefix: Plan, lb: int, cap: int, *rest: Any) -> Any:
        top = min(cap, lb + ABOVE)
        stats = SolveStats()
        own: dict[int, Status] = {}
        for h in range(lb, top + 1):
            window = full_window(stage, h)
            own[h], _ = session._attempt_at(h, window, window_size(stage, window, h), None, stats)
        session._release()  # the ladder is grounded afresh, not adopted from the last attempt
        for h in range(lb, top + 1):
            status, symbols = session._on_ladder(h, top, None, stats)
            assert status is own[h], (stage.index, h, top)
            checked.append((stage.index, h, status))
            if status is not Status.OK:
                continue
            positions = ladders.cut(decode(stage, inst.grid.width, symbols), h)
            assert max(t for pos in positions.values() for t in pos) == h
            for i, pos in positions.items():
                assert pos[h] == stage.agents[i].agent.goal, (stage.index, h, i)
            if stage.index == 0:  # a whole plan of the instance before its events
                plan = merge(prefix, positions, stage.time)
                report = validate(replace(inst, events=()), plan)
                assert report.ok, report.violations
                assert report.costs.makespan <= h  # the agents may all arrive earlier
        session._release()
        session._drop_ladder()
        return search(session, stage, prefix, lb, cap, *rest)

    return checking


@settings(EXAMPLES, max_examples=15)
@given(instances())
def test_a_rung_answers_as_the_horizons_own_window(inst: Instance) -> None:
    inst = _stay(inst)
    checked: list[tuple[int, int, Status]] = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(FastSession, "_search", _checking_search(inst, checked))
        for method in METHODS:
            result = _run(inst, method)
            if result.status is Status.OK:
                assert result.plan is not None and validate(inst, result.plan).ok
    assert checked  # every run decides stage 0's lower bound both ways at least


# with --changes min, the fewest-changes attempt adds its part to the ladder's window when the
# plan is at the ladder's own horizon (FastSession._reuse)
RUN_METHODS = [*METHODS, MethodSpec(MethodName.REPLAN, changes=Changes.MIN)]


@EXAMPLES
@given(instances())
def test_runs_on_the_ladder_keep_their_makespans(inst: Instance) -> None:
    inst = _stay(inst)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(FastSession, "_ladder_top", _no_ladder)
        without = {m: _run(inst, m) for m in RUN_METHODS}
    with pytest.MonkeyPatch.context() as mp:
        # a window at the least horizon with a plan, whenever one is known above the horizon
        mp.setattr(fast_session, "enough_undecided", lambda *_: True)
        mp.setattr(fast_session, "worth_a_window", lambda *_: True)
        mp.setattr(fast_session, "LADDER_SPAN", 100)
        with_ladder = {m: _run(inst, m) for m in RUN_METHODS}
    for m in RUN_METHODS:
        a, b = without[m], with_ladder[m]
        assert a.status is b.status, m.label()
        assert [r.makespan for r in a.stages] == [r.makespan for r in b.stages], m.label()
        if b.status is Status.OK:
            assert b.plan is not None and validate(inst, b.plan).ok


def _undecided(*_: Any) -> tuple[None, None]:
    return None, None


def test_the_search_decides_horizons_on_the_ladder() -> None:
    """Two agents swap ends through a corridor with a one-cell pocket (tests/test_subset_proofs.py):
    without the prioritized plan and the subsets, the search gallops past the horizons without a
    plan to one with a plan, then decides the horizons between on that horizon's window (every
    window worth it here); the makespan is the one found without the ladder, and the plan is valid."""
    inst = Instance(grid_from_rows(ROWS, 5, lambda y, m: BadInput(m)), AGENTS)
    method = MethodSpec(MethodName.REPLAN)
    used: list[tuple[int, int]] = []
    on_ladder = FastSession._on_ladder

    def counted(session: FastSession, h: int, top: int, *rest: Any) -> Any:
        used.append((h, top))
        return on_ladder(session, h, top, *rest)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(policy, "prioritized_hint", lambda *_, **__: None)
        mp.setattr(FastSession, "_on_subsets", _undecided)  # they would decide every horizon here
        mp.setattr(FastSession, "_ladder_top", _no_ladder)
        without = _run(inst, method)
        mp.undo()
        mp.setattr(policy, "prioritized_hint", lambda *_, **__: None)
        mp.setattr(FastSession, "_on_subsets", _undecided)
        mp.setattr(fast_session, "enough_undecided", lambda *_: True)
        mp.setattr(fast_session, "worth_a_window", lambda *_: True)
        mp.setattr(FastSession, "_on_ladder", counted)
        with_ladder = _run(inst, method)
    assert used and all(h < top for h, top in used)
    assert with_ladder.status is without.status is Status.OK
    assert with_ladder.costs is not None and without.costs is not None
    assert with_ladder.costs.makespan == without.costs.makespan > 4  # the distances' bound is 4
    assert with_ladder.plan is not None and validate(inst, with_ladder.plan).ok


def _one_above(_session: FastSession, stage: Any, h: int, *_: Any) -> tuple[int, int]:
    """FastSession._ladder_top deciding every horizon on the window one above it (to ground)."""
    return h + 1, window_size(stage, full_window(stage, h + 1), h + 1)


def test_the_ladder_is_grounded_only_when_its_own_window_fits_the_budget() -> None:
    """The ladder's window (of a horizon above h) is checked against the budget when it is about
    to be grounded, not only h's own: with a budget that takes h's full window but not the
    ladder's, nothing larger than the budget allows is grounded, and the stage answers by its
    limit (no plan: the refusal) instead of overrunning it."""
    inst = Instance(grid_from_rows(ROWS, 5, lambda y, m: BadInput(m)), AGENTS)
    stage = _stage(inst)
    lb = 4  # the distances' bound
    own = window_size(stage, full_window(stage, lb), lb)
    above = window_size(stage, full_window(stage, lb + 1), lb + 1)
    assert own < above
    grounded: list[int] = []
    ground = FastSession._ground_attempt

    def recorded(session: FastSession, h: int, attempt: Any, units: int, *rest: Any) -> Any:
        grounded.append(units)
        return ground(session, h, attempt, units, *rest)

    def refusal(_budget: Any, units: int, _deadline: float | None) -> str | None:
        return "too large for the test's budget" if units > own else None

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(policy, "prioritized_hint", lambda *_, **__: None)
        mp.setattr(FastSession, "_on_subsets", _undecided)
        mp.setattr(FastSession, "_ladder_top", _one_above)  # a ladder everywhere
        mp.setattr(FastSession, "_ground_attempt", recorded)
        mp.setattr(fast_session.Budget, "refusal", refusal)
        result = _run(inst, MethodSpec(MethodName.REPLAN))
    assert max(grounded, default=0) <= own
    assert result.status is Status.TIMEOUT and result.plan is None
    assert "too large for the test's budget" in result.stages[0].message
