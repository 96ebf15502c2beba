"""Plan files: round trips, the compact layout, and malformed plans."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dmapf.costs import Costs
from dmapf.errors import BadInput
from dmapf.io import dump_plan, dumps_plan, load_plan, plan_from_dict, plan_to_dict
from dmapf.model import Plan, Traversal

PLAN = Plan.of(
    [
        Traversal(2, 0, ((3, 0), (3, 1), (3, 2))),
        Traversal(1, 0, ((0, 0), (1, 0))),
        Traversal(7, 4, ((5, 5),)),
    ]
)


def test_tiny_plan(assets: Path) -> None:
    plan = load_plan(assets / "tiny-plan.json")
    assert [r.agent for r in plan] == [1, 2, 3]
    assert plan[3] == Traversal(3, 1, ((0, 1), (0, 0)))
    assert plan.horizon == 5


@pytest.mark.parametrize("costs", [None, Costs(4, 6, 3)])
def test_round_trip(tmp_path: Path, costs: Costs | None) -> None:
    dump_plan(PLAN, tmp_path / "p.json", costs)
    first = load_plan(tmp_path / "p.json")
    assert first == PLAN
    dump_plan(first, tmp_path / "q.json", costs)
    assert load_plan(tmp_path / "q.json") == first
    data = json.loads((tmp_path / "q.json").read_text())
    assert {k: data[k] for k in ("makespan", "soc", "sop") if k in data} == (costs.as_dict() if costs else {})


def test_round_trip_yaml(tmp_path: Path) -> None:
    (tmp_path / "p.yaml").write_text(dumps_plan(PLAN))  # JSON is YAML
    assert load_plan(tmp_path / "p.yaml") == PLAN


def test_one_agent_per_line() -> None:
    lines = dumps_plan(PLAN, Costs(4, 6, 3)).splitlines()
    assert lines[2] == '    {"id": 1, "start_time": 0, "path": [[0, 0], [1, 0]]},'
    assert len(lines) == 10


def test_dict_round_trip() -> None:
    data = plan_to_dict(PLAN, Costs(1, 2, 3))
    assert data["sop"] == 3
    assert plan_from_dict(json.loads(json.dumps(data)), "mem") == PLAN


AGENT = '{"id": 1, "start_time": 0, "path": [[0, 0], [1, 0]]}'

BAD = [
    ("top-list", "[1]", "line 1", ["expected a mapping"]),
    ("no-agents", '{"makespan": 3}', "line 1", ['missing key "agents"']),
    (
        "unknown-key",
        '{"agents": [],\n "cost": 3}',
        "line 2: cost",
        ['unknown key "cost"', "agents, makespan, soc, sop"],
    ),
    (
        "makespan-bool",
        '{"agents": [], "makespan": true}',
        "line 1: makespan",
        ["expected an integer, got true"],
    ),
    (
        "agent-no-path",
        '{"agents": [\n {"id": 1, "start_time": 0}]}',
        "line 2: agents[0]",
        ['missing key "path"'],
    ),
    (
        "id-zero",
        '{"agents": [\n {"id": 0, "start_time": 0, "path": [[0, 0]]}]}',
        "line 2: agents[0].id",
        ["positive integer, got 0"],
    ),
    (
        "id-twice",
        '{"agents": [\n ' + AGENT + ",\n " + AGENT + "]}",
        "line 3: agents[1].id",
        ["agent 1 has two paths (also at agents[0])"],
    ),
    (
        "negative-start",
        '{"agents": [\n {"id": 1, "start_time": -1, "path": [[0, 0]]}]}',
        "line 2: agents[0].start_time",
        ["non-negative integer, got -1"],
    ),
    (
        "path-empty",
        '{"agents": [\n {"id": 1, "start_time": 0, "path": []}]}',
        "line 2: agents[0].path",
        ["the path is empty"],
    ),
    (
        "path-bad-vertex",
        '{"agents": [\n '
        + AGENT
        + ',\n {"id": 2, "start_time": 0,\n  "path": [[0, 1], [1, 1], [2], [3, 1]]}]}',
        "line 4: agents[1].path[2]",
        ["expected [x, y] with two integers, got [2]"],
    ),
    (
        "path-not-list",
        '{"agents": [{"id": 1, "start_time": 0, "path": "east"}]}',
        "line 1: agents[0].path",
        ["expected a list"],
    ),
    ("malformed", '{"agents": [\n}', "line 2, column 1", ["malformed JSON"]),
    ("empty", "", None, ["the file is empty"]),
]


@pytest.mark.parametrize(("text", "where", "words"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_plan(tmp_path: Path, text: str, where: str | None, words: list[str]) -> None:
    path = tmp_path / "plan.json"
    path.write_text(text)
    with pytest.raises(BadInput) as info:
        load_plan(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {where}: " if where else f"{path}: "), message
    for word in words:
        assert word in message, message


def test_missing_plan(tmp_path: Path) -> None:
    with pytest.raises(BadInput) as info:
        load_plan(tmp_path / "nope.json")
    assert str(info.value) == f"{tmp_path / 'nope.json'}: no such file"


def test_dict_error_names_field() -> None:
    with pytest.raises(BadInput) as info:
        plan_from_dict({"agents": [{"id": 1, "start_time": 0, "path": [[0, 0], [0, "1"]]}]}, "mem")
    assert str(info.value) == 'mem: agents[0].path[1]: expected [x, y] with two integers, got [0, "1"]'
