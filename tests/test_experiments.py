"""Generators, the runner's bookkeeping and the report formatter (hand-written results)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from dmapf.data import MOVINGAI as MOVINGAI_NAME
from dmapf.data import PACKAGED, TPLP2025
from dmapf.experiments.generators import (
    EXP2_MAPS,
    SETUPS,
    generate,
    generate_exp1,
    generate_exp2,
    reachable,
    scale_grid,
)
from dmapf.experiments.paper import METHODS, method_spec
from dmapf.experiments.records import read_results, recorded
from dmapf.experiments.report import render, write_report
from dmapf.experiments.runner import Task, select
from dmapf.io.instance import load_instance
from dmapf.io.manifest import Entry, read_manifest
from dmapf.model import manhattan

MOVINGAI = PACKAGED / MOVINGAI_NAME
TPLP = PACKAGED / TPLP2025


def test_method_names_map_to_specs() -> None:
    for label in ("Replan", "R&A", "TG_W0", "TG_W2", "TG_W5", "TG_W20", "TC_W0", "TC_W2", "TC_W5", "TC_W20"):
        assert method_spec(label).label() == label
    assert len(METHODS) == 10


def test_exp1_shape_and_determinism() -> None:
    a = generate_exp1(5)
    b = generate_exp1(5)
    assert [g.instance for g in a] == [g.instance for g in b]
    assert [g.instance for g in a] != [g.instance for g in generate_exp1(6)]
    instances = [g for g in a if not g.entry.is_base]
    assert len(instances) == 25
    labels = {g.entry.setup: g.entry.setup_label for g in instances}
    assert labels == {1: "20+5", 2: "20+2+3", 3: "30+5", 4: "30+10", 5: "30+2+2+2+2+2"}
    for g in a:
        inst = g.instance
        assert inst.grid.width == inst.grid.height == 20 and not inst.grid.obstacles
        agents = list(inst.all_agents().values())
        for ag in agents:  # opposite diagonal quadrants; the base in corner regions of side 6
            cx, cy = ag.start[0] >= 10, ag.start[1] >= 10
            assert (ag.goal[0] >= 10, ag.goal[1] >= 10) == (not cx, not cy)
            if ag.join == 0:
                assert manhattan(ag.start, ag.goal) >= 2 * (20 - 2 * 6)
        assert len({x.start for x in agents}) == len(agents)
        assert len({x.goal for x in agents}) == len(agents)
        for e in inst.events:  # a joiner can appear: nobody can be on its start at the join time
            for j in e.join:
                assert all(manhattan(j.start, x.start) > e.time - x.join for x in agents if x.join < e.time)
    by_group: dict[str, dict[str, Any]] = {}
    for g in a:
        by_group.setdefault(g.entry.group or "", {})[g.entry.instance] = g.instance
    for grp in by_group.values():
        assert grp["Base-2"].agents[:20] == grp["Base-1"].agents
        for k, (n, joins) in SETUPS.items():
            inst = grp[f"Instance{k}"]
            assert len(inst.agents) == n
            assert [(e.time, len(e.join)) for e in inst.events] == list(joins)


def test_exp1_small_and_scaled(tmp_path: Path) -> None:
    entries = generate("exp1", tmp_path, 1, size=8, scale=0.2)
    assert len(entries) == 35
    inst = load_instance(tmp_path / "exp1" / "g1-instance5.yaml")
    assert inst.grid.width == 8
    assert len(inst.agents) == 6
    assert [len(e.join) for e in inst.events] == [1, 1, 1, 1, 1]


def test_generated_files_identical_for_a_seed(tmp_path: Path) -> None:
    generate("exp1", tmp_path / "a", 3, size=10)
    generate("exp1", tmp_path / "b", 3, size=10)
    for f in sorted((tmp_path / "a" / "exp1").iterdir()):
        assert f.read_bytes() == (tmp_path / "b" / "exp1" / f.name).read_bytes()


def test_scaling_rules_against_the_authors_maps() -> None:
    from dmapf.io.movingai import read_map

    ratios = {}
    for rule in ("crop", "nearest", "majority", "any"):
        grids = [scale_grid(read_map(MOVINGAI / "maps" / f"{n}.map"), 20, rule) for n in EXP2_MAPS.values()]
        ratios[rule] = [len(g.obstacles) / 4 for g in grids]
    assert ratios["crop"] == [12.25, 18.25, 33.5]  # the authors' maps
    assert ratios["nearest"] == [11.5, 20.75, 51.75]
    from dmapf.io.tplp import read_grid

    files = ["random20x20_10_grid.lp", "random20x20_20_grid.lp", "room20x20_grid.lp"]
    for f, name in zip(files, EXP2_MAPS.values(), strict=True):
        authors = read_grid(TPLP / "MAPF_benchmarks" / f)
        assert scale_grid(read_map(MOVINGAI / "maps" / f"{name}.map"), 20, "crop") == authors


def test_exp2_shape(tmp_path: Path) -> None:
    grids, items = generate_exp2(11, movingai=MOVINGAI)
    d_mapf = [g for g in items if not g.entry.is_base]
    assert len(d_mapf) == 150
    assert len(items) == 165
    for g in d_mapf:
        inst = g.instance
        grid = grids[g.entry.map or ""]
        assert len(inst.agents) == 20
        assert [(e.time, len(e.join)) for e in inst.events] == [(0, 20)]
        for a in inst.all_agents().values():
            for other in grids.values():
                assert a.start not in other.obstacles and a.goal not in other.obstacles
                assert a.goal in reachable(other, a.start)
        assert inst.grid == grid
    entries = generate("exp2", tmp_path, 11)  # the MovingAI folder of the data lookup
    inst = load_instance(tmp_path / "exp2" / "room-i2-input3.yaml")
    assert inst.grid == grids["room"]
    assert (tmp_path / "exp2" / "maps" / "room.map").is_file()
    assert len(read_manifest(tmp_path / "manifest.json")) == len(entries) == 165


def test_select_limits_per_setup(tmp_path: Path) -> None:
    generate("exp1", tmp_path, 0, size=8, scale=0.2)
    entries = read_manifest(tmp_path / "manifest.json")
    assert len(select(entries, "exp1")) == 25
    one = select(entries, "exp1", 1)
    assert [e.name for e in one] == [f"g1-instance{k}" for k in range(1, 6)]
    assert len(select(entries, "exp1", 2)) == 10


# -- results and the report -----------------------------------------------------------------------


def stage_rec(file: str, method: str, n: int, **kw: Any) -> dict[str, Any]:
    base = {
        "experiment": "exp1",
        "file": file,
        "instance": Path(file).stem,
        "label": "Instance2",
        "setup": 2,
        "setup_label": "20+2+3",
        "group": "g1",
        "map": None,
        "base": "Base-1",
        "method": method,
        "encoding": "fast",
        "timeout": 200,
        "stage": n,
        "time": [0, 1, 3][n],
        "status": "ok",
        "makespan": [36, 36, 41][n],
        "ground_s": 1.0 + n,
        "solve_s": 0.5,
        "total_s": 1.5 + n,
        "plan_changes": 2,
        "path_changes": 1,
        "diverted": {"0": {"3": 4, "1": 2}, "2": {"3": 1}, "5": {}},
        "agents": 20,
        "new_agents": [0, 2, 3][n],
        "run_status": "ok",
        "timestamp": f"t-{method}",
        "wall_s": 1.0,
        "valid": True,
    }
    return {**base, **kw}


def write_results(path: Path, records: list[dict[str, Any]]) -> None:
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")


def test_report_tables_and_timeouts(tmp_path: Path) -> None:
    f = "exp1/g1-instance2.yaml"
    recs = [stage_rec(f, "Replan", n) for n in range(3)]
    # R&A: stage 0 done, stage 1 timed out, stage 2 never reached
    recs += [stage_rec(f, "R&A", 0, run_status="timeout")]
    recs += [stage_rec(f, "R&A", 1, run_status="timeout", status="timeout", makespan=None)]
    write_results(tmp_path / "results.jsonl", recs)
    text = write_report(tmp_path).read_text()
    assert "| Base-1 | k=0, 20 agents | 36 | 1.50 / 0.50 / 1.00 | 1.50 / 0.50 / 1.00 |" in text
    assert "| Instance2 | k=1, 2 agents | 36 | 2.50 / 0.50 / 2.00 | timeout |" in text
    assert "| Instance2 | k=3, 3 agents | 41 | 3.50 / 0.50 / 3.00 | - |" in text
    assert "| 2 (20+2+3) | 7.50 | timeout |" in text  # the figure's averages: all stages
    assert (tmp_path / "times.png").stat().st_size > 0
    assert (tmp_path / "times.svg").is_file()


def test_report_exp2_quality_and_table3(tmp_path: Path) -> None:
    recs = []
    for m in ("Replan", "TC_W0", "TC_W2", "TC_W5", "TG_W0", "TG_W2", "TG_W5"):
        for n in (0, 1):
            recs.append(
                stage_rec(
                    "exp2/room-i1-input1.yaml",
                    m,
                    n,
                    experiment="exp2",
                    map="room",
                    label="i1-input1",
                    setup=None,
                    group=None,
                    time=0,
                    makespan=[25, 35][n],
                    plan_changes=None if n == 0 else 20,
                    path_changes=None if n == 0 else 19,
                )
            )
    recs.append(
        stage_rec(
            "exp2/room-i1-input2.yaml", "Replan", 0, experiment="exp2", map="room", run_status="timeout"
        )
    )
    write_results(tmp_path / "results.jsonl", recs)
    text = render(read_results(tmp_path / "results.jsonl"))
    assert "| room | 4.00 (1 timeout) | 4.00 |" in text
    assert "Replan 20; TC 20, 20, 20; TG 20, 20, 20" in text
    assert "| 2 [2; 4] | 1 [1] | 0 |" in text
    assert "| i1-input1 | room | 25 | 35 |" in text


def test_resume_bookkeeping(tmp_path: Path) -> None:
    results = tmp_path / "results.jsonl"
    f = "exp1/g1-instance2.yaml"
    write_results(
        results,
        [
            stage_rec(f, "Replan", 0),
            stage_rec(f, "TG_W0", 0, stage=None, run_status="error", timestamp="e1"),
        ],
    )
    with results.open("a") as out:
        out.write('{"half a line')
    assert recorded(results) == {(f, "Replan", "fast")}
    # a crash retried later and finished: the finished attempt counts
    with results.open("a") as out:
        out.write("\n" + json.dumps(stage_rec(f, "TG_W0", 0, timestamp="later")) + "\n")
    runs = [r for r in read_results(results) if r.run.method == "TG_W0"]
    assert [r.end.status for r in runs] == ["ok"]
    task = Task("exp1", "/x.yaml", entry(f), "Replan", "fast", 1)
    assert task.key in recorded(results)


def entry(file: str) -> Entry:
    """A manifest entry for a hand-written instance file."""
    stem = Path(file).stem
    return Entry(file, "exp1", stem, stem, base="Base-1", agents=1, joins={"1": 1}, bound=2)


def test_a_refused_join_keeps_the_stages_before_it(tmp_path: Path) -> None:
    """Agent 1 sits on its goal (2,0) when agent 2 should appear there: stage 0 stays recorded."""
    from dmapf.experiments.records import runs_of
    from dmapf.experiments.report import stage_cell
    from dmapf.experiments.runner import execute
    from dmapf.status import Status

    inst = tmp_path / "refused.yaml"
    inst.write_text(
        "grid: {width: 3, height: 1, obstacles: []}\n"
        "agents: [{id: 1, start: [0, 0], goal: [2, 0]}]\n"
        "events: [{time: 3, join: [{id: 2, start: [2, 0], goal: [0, 0]}]}]\n",
        encoding="utf-8",
    )
    records = execute(Task("exp1", str(inst), entry("refused.yaml"), "Replan", "fast", 30.0))
    assert [r.stage and r.stage.stage for r in records] == [0]
    stage = records[0].stage
    assert stage is not None and stage.status == "ok" and stage.makespan == 2
    assert records[0].end.status is Status.REFUSED
    assert "agent 2 cannot appear on [2, 0] at time 3: agent 1 is there" in records[0].end.message
    assert "events[0].join[0].start" in records[0].end.message
    (run,) = runs_of(records).values()
    assert stage_cell(run, 1) == Status.REFUSED
    assert stage_cell(run, 0).count("/") == 2


def test_bench_runs_each_encoding_in_a_child_and_keeps_a_refusal() -> None:
    from dmapf.experiments.bench import compare, line, summary
    from dmapf.methods.spec import MethodSpec
    from dmapf.model import Agent, Event, Grid, Instance

    grid = Grid(3, 2, frozenset())
    agents = (Agent(1, (0, 0), (2, 0)),)
    ok_inst = Instance(grid, agents, (Event(1, join=(Agent(2, (2, 1), (0, 1), join=1),)),))
    rows = compare("tiny", ok_inst, MethodSpec(), timeout=30.0)
    assert [(r.stage, r.paper and r.paper.makespan, r.fast and r.fast.makespan) for r in rows] == [
        (0, 2, 2),
        (1, 3, 3),
    ]
    assert all(r.ratio() is not None for r in rows)
    lines = summary(rows).splitlines()
    assert [x.split(":")[0] for x in lines] == [
        "median ratio paper/fast (total_s)",
        "MAPF stages",
        "D-MAPF stages",
        "D-MAPF stages, Replan",
    ]
    assert all("over 1 stages" in x for x in lines[1:]) and "over 2 stages" in lines[0]
    refused = Instance(grid, agents, (Event(3, join=(Agent(2, (2, 0), (0, 1), join=3),)),))
    rows = compare("refused", refused, MethodSpec(), timeout=30.0, encodings=("fast",))
    assert [r.fast and r.fast.status for r in rows] == ["ok", "refused"]
    assert rows[1].fast is not None and "agent 2 cannot appear on [2, 0] at time 3" in rows[1].fast.message
    assert "| refused |" in line(rows[1])


def test_bench_marks_a_makespan_not_proven_by_its_limit() -> None:
    from dmapf.experiments.bench import Row, line
    from dmapf.online import StageRecord
    from dmapf.status import Status

    cut = StageRecord(stage=0, time=0, status=Status.OK, makespan=5, optimal=False, lower_bound=3)
    proven = StageRecord(stage=0, time=0, status=Status.OK, makespan=5, optimal=True, lower_bound=5)
    assert "| - / 5 (not proven, lower bound 3) |" in line(Row("pocket", 2, "Replan", 0, None, cut))
    assert "| - / 5 |" in line(Row("pocket", 2, "Replan", 0, None, proven))


def test_bench_configurations_table() -> None:
    from dmapf.experiments.bench import configurations_table
    from dmapf.model import Agent, Grid, Instance

    inst = Instance(Grid(3, 2, frozenset()), (Agent(1, (0, 0), (2, 0)), Agent(2, (2, 1), (0, 1))), ())
    lines = list(configurations_table([("tiny", inst)], ["auto", "trendy"], timeout=30.0))
    assert lines[0] == "| base | makespan | auto solve s | trendy solve s |"
    assert lines[2].startswith("| tiny | 2 | ")
    assert lines[-1].startswith("| median (ratio to the first) | | ") and "(1.00x)" in lines[-1]


def test_a_killed_run_keeps_the_stages_it_finished(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The worker passes its finished stages on as it goes; a child killed at the outer limit (the
    paper's grounding cannot be interrupted) leaves them, and the runner records them as a timeout."""
    import pickle
    import subprocess

    from dmapf.experiments import harness, runner
    from dmapf.experiments.records import StageResult, runs_of
    from dmapf.experiments.report import stage_cell
    from dmapf.experiments.worker import run_instance

    inst = tmp_path / "two.yaml"
    inst.write_text(
        "grid: {width: 3, height: 2, obstacles: []}\n"
        "agents: [{id: 1, start: [0, 0], goal: [2, 0]}]\n"
        "events: [{time: 1, join: [{id: 2, start: [2, 1], goal: [0, 1]}]}]\n",
        encoding="utf-8",
    )
    written: list[StageResult] = []
    end = run_instance(str(inst), "Replan", "fast", 30.0, written.append)
    assert end.status == "ok" and end.valid is True
    assert [r.stage for r in written] == [0, 1]
    assert written[1].makespan == 3

    def killed_after_stage_0(cmd: list[str], **kwargs: Any) -> None:
        (Path(cmd[-1]) / harness.ITEMS).write_bytes(pickle.dumps(written[:1]))
        raise subprocess.TimeoutExpired(cmd, kwargs.get("timeout", 0))

    monkeypatch.setattr(harness.subprocess, "run", killed_after_stage_0)
    records = runner.execute(runner.Task("exp1", str(inst), entry("two.yaml"), "Replan", "fast", 30.0))
    assert [r.stage and r.stage.stage for r in records] == [0]
    assert records[0].end.status == "timeout" and "outer limit" in records[0].end.message
    (run,) = runs_of(records).values()
    assert stage_cell(run, 1) == "timeout"
    assert stage_cell(run, 0).count("/") == 2


def test_comma_lists_and_the_authors_groups() -> None:
    from dmapf.errors import BadInput
    from dmapf.experiments.selection import comma_list, exp1_files, method_specs

    assert comma_list(" Replan, R&A,,TG_W0 ") == ["Replan", "R&A", "TG_W0"]
    assert comma_list(None) == comma_list("") == []
    assert [s.label() for s in method_specs("TC_W2, Replan")] == ["TC_W2", "Replan"]
    with pytest.raises(BadInput, match="unknown method 'Nope'"):
        method_specs("Replan,Nope")
    files = [Path(f"exp1/g{g}-{k}.yaml") for g in (1, 2, 3) for k in ("base1", "instance1", "instance4")]
    assert [p.stem for p in exp1_files(files, "1, 3", "4")] == ["g1-instance4", "g3-instance4"]
    assert [p.stem for p in exp1_files(files, "2")] == ["g2-base1", "g2-instance1", "g2-instance4"]
    assert exp1_files(files, "") == []


def test_experiment_modules_import_no_circle() -> None:
    """Within dmapf.experiments, the imports form no circle (report and runner once did)."""
    import ast
    import importlib.util

    folder = Path(importlib.util.find_spec("dmapf.experiments").origin or "").parent  # type: ignore[union-attr]
    graph: dict[str, set[str]] = {}
    for path in folder.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        graph[path.stem] = {m.rsplit(".", 1)[1] for m in names if m.startswith("dmapf.experiments.")}

    def reaches(start: str, goal: str, seen: set[str]) -> bool:
        nexts = graph.get(start, set()) - seen
        return any(n == goal or reaches(n, goal, seen | {n}) for n in nexts)

    assert {"runner", "report", "records", "harness", "worker"} <= set(graph)
    assert [m for m in graph if reaches(m, m, set())] == []
