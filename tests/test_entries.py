"""Entry cells (``entries:``): read and written with the instance, checked, and kept free of other
agents by the fast backend when a plan of the same makespan allows (asp/fast/entries.py)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import pytest

from dmapf.errors import BadInput
from dmapf.io import dump_instance, load_instance
from dmapf.io.instance import instance_from_dict
from dmapf.io.tplp import convert_group
from dmapf.model import Agent, Event, Grid, Instance, Plan, Vertex
from dmapf.online import OnlineRun, run
from dmapf.status import Status
from dmapf.validate import validate

GRID = Grid(5, 5)
# agent 1 has many shortest ways to (4, 3), one of them through (1, 2); agent 2 only the column
AGENTS = (Agent(1, (0, 2), (4, 3)), Agent(2, (2, 0), (2, 4)))
JOIN = Event(1, join=(Agent(3, (1, 2), (1, 0), 1),))


def _on(plan: Plan, cell: Vertex, after: int) -> set[int]:
    """The agents on ``cell`` at some time after ``after``."""
    return {
        r.agent for r in plan for t, v in enumerate(r.path, start=r.start_time) if t > after and v == cell
    }


def test_entries_round_trip_through_yaml_and_json(tmp_path: Path) -> None:
    inst = Instance(GRID, AGENTS, (JOIN,), entries=frozenset({(1, 2), (4, 0)}))
    for name in ("i.yaml", "i.json"):
        dump_instance(inst, tmp_path / name)
        assert load_instance(tmp_path / name).entries == inst.entries
    assert "entries: [[4, 0], [1, 2]]" in (tmp_path / "i.yaml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("entries", "message"),
    [([[5, 0]], "entries: vertex [5, 0] is outside the 5x5 map"), ([[1, 1]], "entry [1, 1] is blocked")],
)
def test_an_entry_off_the_map_or_blocked_is_bad_input(entries: list[list[int]], message: str) -> None:
    data = {
        "grid": {"width": 5, "height": 5, "obstacles": [[1, 1]]},
        "agents": [{"id": 1, "start": [0, 0], "goal": [4, 4]}],
        "entries": entries,
    }
    with pytest.raises(BadInput) as e:
        instance_from_dict(data, "i.yaml", Path("."))
    assert message in str(e.value)
    assert "i.yaml" in str(e.value)


def test_without_entries_the_plan_steps_on_the_joining_cell() -> None:
    # the control of the next test: the same instance with no entries named is refused
    with pytest.raises(BadInput, match=r"agent 3 cannot appear on \[1, 2\] at time 1: agent 1 is there"):
        run(Instance(GRID, AGENTS, (JOIN,)))


def test_the_plan_keeps_an_entry_free_and_the_join_there_is_honoured() -> None:
    inst = Instance(GRID, AGENTS, (JOIN,), entries=frozenset({(1, 2)}))
    result = run(inst)
    assert result.status is Status.OK and result.plan is not None
    assert validate(inst, result.plan).ok
    first = result.stage_plans[0]
    assert _on(first, (1, 2), 0) == set()  # before the join nobody else steps on the entry
    alone = run(Instance(GRID, AGENTS))  # the same makespan as without entries
    assert alone.plan is not None and first.horizon == alone.plan.horizon


def test_an_entry_on_the_only_shortest_way_is_crossed_at_the_same_makespan() -> None:
    entries = frozenset({(2, 2)})  # on agent 2's column: no plan of makespan 5 avoids it
    inst = Instance(GRID, AGENTS, entries=entries)
    session = OnlineRun(inst)
    record = session.start()
    assert record.status is Status.OK and record.optimal
    assert session.plan is not None and session.plan.horizon == 5
    assert 2 in _on(session.plan, (2, 2), 0)
    assert validate(inst, session.plan).ok


def test_the_authors_groups_name_their_joining_cells_as_entries() -> None:
    from dmapf.data import benchmark_folder

    group = benchmark_folder("dmapf-tplp2025") / "20x20_v4"
    converted = convert_group(group, group.parent)
    joins = {a.start for c in converted for e in c.instance.events for a in e.join}
    assert joins and all(c.instance.entries == joins for c in converted)
    starts = {a.start for c in converted for a in c.instance.agents}
    assert not joins & starts  # the README: no joining start is a base agent's start


def test_when_the_quick_planners_find_no_such_plan_clingo_looks_on_the_full_window(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dmapf.asp.fast import entries

    monkeypatch.setattr(entries, "keep_entries_free", lambda *args, **kwargs: None)
    inst = Instance(GRID, AGENTS, (JOIN,), entries=frozenset({(1, 2)}))
    result = run(inst)
    assert result.status is Status.OK and result.plan is not None
    assert validate(inst, result.plan).ok
    assert _on(result.stage_plans[0], (1, 2), 0) == set()
    assert result.stages[0].solve_calls == 2  # the search's attempt, then the one without entries


def test_the_entries_are_forbidden_on_the_window_the_search_found_its_plan_on(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    # no quick plan: the search finds the plan on the full window, which the tie-break then reuses
    # (one more solve with the entries forbidden) instead of grounding that window again; of the
    # six shortest ways from (0, 0) to (2, 2), one avoids both entries
    from dmapf.asp.fast import attempts, entries
    from dmapf.asp.fast.session import FastSession

    monkeypatch.setattr(attempts, "prioritized_hint", lambda *_, **__: None)
    monkeypatch.setattr(entries, "keep_entries_free", lambda *_, **__: None)
    inst = Instance(Grid(3, 3), (Agent(1, (0, 0), (2, 2)),), entries=frozenset({(1, 0), (1, 1)}))
    with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
        reused = run(inst)
    messages = [r.getMessage() for r in caplog.records]
    assert "stage 0, entries kept free at horizon 4 on the window of attempt 1 (horizon 4): ok" in messages
    monkeypatch.setattr(FastSession, "_holding", lambda *_, **__: None)  # the window grounded anew
    fresh = run(inst)
    for result in (reused, fresh):
        assert result.status is Status.OK and result.plan is not None
        assert validate(inst, result.plan).ok
        assert result.plan[1].path == ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2))
        assert result.stages[0].makespan == 4 and result.stages[0].optimal
        assert result.stages[0].solve_calls == 2  # the search's, then the one without entries
    assert reused.stages[0].atoms < fresh.stages[0].atoms  # no second copy of the window


def test_on_a_ladder_the_entries_are_kept_free_at_the_rung_of_the_plan(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    # the quick plan made two steps late (the agent waits at its start), and the ladder taken
    # whatever its window's size: the search decides the lower bound 4 on the window of horizon 5
    # (a rung, asp/fast/ladder.py), and the tie-break forbids the entries on that window, its
    # rung of 4 on
    from dmapf.asp.fast import attempts, ladder
    from dmapf.asp.fast.attempts import HINT_SLACK, Hint, spans_of

    quick = attempts.prioritized_hint

    def late(*args: Any, **kwargs: Any) -> Hint | None:
        hint = quick(*args, **kwargs)
        if hint is None:
            return None
        paths = {i: [p[0], p[0], *p] for i, p in hint.paths.items()}
        delays = {i: d + 2 for i, d in hint.delays.items()}
        spans = {i: spans_of(p, args[2], HINT_SLACK) for i, p in paths.items()}
        return Hint(hint.horizon + 2, delays, spans, paths)

    monkeypatch.setattr(attempts, "prioritized_hint", late)
    monkeypatch.setattr(ladder, "LADDER_GROWTH", 100.0)
    inst = Instance(Grid(3, 3), (Agent(1, (0, 0), (2, 2)),), entries=frozenset({(1, 0), (1, 1)}))
    with caplog.at_level(logging.DEBUG, logger="dmapf.asp.fast.session"):
        result = run(inst)
    messages = [r.getMessage() for r in caplog.records]
    assert "stage 0, horizon 4 on the window of attempt 1 (horizon 5): ok" in messages
    assert "stage 0, entries kept free at horizon 4 on the window of attempt 1 (horizon 5): ok" in messages
    assert result.status is Status.OK and result.plan is not None
    assert validate(inst, result.plan).ok
    assert result.stages[0].optimal and result.stages[0].makespan == 4
    assert result.plan[1].path == ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2))
