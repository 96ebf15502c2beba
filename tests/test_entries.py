"""Entry cells (``entries:``): read and written with the instance, checked, and kept free of other
agents by the fast backend when a plan of the same makespan allows (asp/fast/entries.py)."""

from __future__ import annotations

from pathlib import Path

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
