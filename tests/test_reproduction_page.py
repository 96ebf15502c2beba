"""docs/reproduction/reproduce.py: the reproduction page from made-up results, and its run record."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from dmapf.experiments.records import RESULTS, Record, RunEnd, RunInfo, StageResult, write_records
from dmapf.status import Status

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "reproduction" / "reproduce.py"


@pytest.fixture(scope="module")
def reproduce() -> ModuleType:
    spec = importlib.util.spec_from_file_location("reproduce", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def published(reproduce: ModuleType) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(reproduce.PUBLISHED.read_text(encoding="utf-8"))
    return data


def stage_rec(n: int, makespan: int | None, total: float, **more: Any) -> StageResult:
    return StageResult(
        stage=n,
        time=0,
        status=Status.OK,
        makespan=makespan,
        total_s=total,
        solve_s=total / 4,
        ground_s=total / 2,
        **more,
    )


def write_run(folder: Path, run: RunInfo, end: RunEnd, stages: list[StageResult]) -> None:
    """One run's records, as dmapf experiment writes them, appended to results.jsonl."""
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / RESULTS).open("a", encoding="utf-8") as f:
        write_records(f, [Record(run, s, end, wall_s=1.0, timestamp="t") for s in stages])


def exp1_run(enc: str, instance: int, method: str) -> RunInfo:
    return RunInfo(
        experiment="exp1",
        encoding=enc,
        file=f"exp1/g1-instance{instance}.yaml",
        method=method,
        group="g1",
        base="Base-1",
        label=f"Instance{instance}",
    )


OK = RunEnd(Status.OK, valid=True)


@pytest.fixture
def results(tmp_path: Path) -> Path:
    """Made-up results: exp1 fast and paper-enc on group 1, exp2 fast on the Table 2 sample."""
    fast, paper = tmp_path / "exp1-fast", tmp_path / "exp1-paper"
    write_run(fast, exp1_run("fast", 1, "Replan"), OK, [stage_rec(0, 36, 0.5), stage_rec(1, 39, 0.5)])
    refused = RunEnd(Status.REFUSED, "agent 23 cannot appear on [0, 1] at time 3: agent 7 is there")
    write_run(
        fast,
        exp1_run("fast", 2, "Replan"),
        refused,
        [stage_rec(0, 36, 1.5), stage_rec(1, 37, 2.0)],  # the paper: 36 at k=1; the join at k=3 refused
    )
    write_run(paper, exp1_run("paper", 1, "Replan"), OK, [stage_rec(0, 36, 40.0), stage_rec(1, 39, 10.0)])
    exp2 = RunInfo(
        experiment="exp2",
        encoding="fast",
        file="exp2/random10-i1-input5.yaml",
        method="Replan",
        base="i1",
        label="i1-input5",
        map="random10",
    )
    diverted = {"0": {"22": 4, "3": 2}, "2": {}, "5": {}}
    write_run(
        tmp_path / "exp2-fast",
        exp2,
        OK,
        [stage_rec(0, 25, 0.5), stage_rec(1, 27, 1.5, plan_changes=3, path_changes=1, diverted=diverted)],
    )
    return tmp_path


def test_page_puts_dmapf_beside_the_paper(
    reproduce: ModuleType, published: dict[str, Any], results: Path
) -> None:
    text = reproduce.page(results, published)
    group1 = text.split("#### Group 1")[1].split("#### Group 2")[0]  # the total-seconds table
    rows = {
        " k=".join(line.split(" | ")[:2]): line
        for line in group1.splitlines()
        if line.startswith(("| Base-", "| Instance-"))
    }
    # Base-1: the mean of stage 0 over the runs on that base (0.5 and 1.5 s); paper-enc 40 s
    assert "| 34.45 / 1.00 (34x) / 40.00 (0.9x) |" in rows["| Base-1 k=0"]
    assert rows["| Base-1 k=0"].startswith("| Base-1 | 0 | 20 | 36 | 36 | 36 |")
    assert "| 15.61 / 0.50 (31x) / 10.00 (1.6x) |" in rows["| Instance-1 k=1"]
    # a makespan other than the paper's is bold, and listed in the summary
    assert rows["| Instance-2 k=1"].startswith("| Instance-2 | 1 | 2 | 36 | **37** | · |")
    assert "| 17.71 / refused / · |" in rows["| Instance-2 k=3"]
    assert (
        "of the paper's 60 stage rows, dmapf has a makespan for 3, and **2 equal the paper's**; "
        "without a number: 1 refused, 56 not run." in text
    )
    assert "differs: group 1 Instance-2 k=1: paper 36, dmapf 37" in text
    assert (
        f"exp1/g1-instance2.yaml Replan: {'agent 23 cannot appear on [0, 1] at time 3: agent 7 is there'}"
        in text
    )
    # R&A has no paper number after Instance-4 in group 1; groups 2-5 have no R&A column at all
    assert "| - / · / · |" in rows["| Instance-5 k=1"]
    assert "n/a / · / ·" in text
    # Table 3: 39.65 s against one finished run of 2.0 s
    assert "| random 10 % | 39.65 / 2.00 (20x) [1/1] |" in text
    # Table 2: paper / dmapf per method, and Replan's diverted agents in agent order
    assert "| #plan changes | 14 / 3 | 6 / · |" in text
    assert "| #path changes | 12 / 1 |" in text
    assert "| width 0 | 12 [6; 8; 8; 17; 9; 13; 10; 1; 3; 16; 5; 1] | 2 [2; 4] |" in text
    assert (
        "Table 2 sample (i1-input5), fast encoding: the D-MAPF makespan equals the paper's for **1 of 1**"
        in text
    )
    assert "MAPF makespan: paper 25, dmapf 25." in text


def test_no_results_still_gives_the_published_numbers(
    reproduce: ModuleType, published: dict[str, Any], tmp_path: Path
) -> None:
    text = reproduce.page(tmp_path, published)
    assert "No results found." in text
    assert "## Experiment 1" not in text


def test_run_records_command_commit_machine(reproduce: ModuleType, tmp_path: Path) -> None:
    out = tmp_path / "exp1"
    code = reproduce.run(out, "exp1", ["--methods", "NoSuchMethod", "--source", "generated", "--size", "6"])
    assert code == 2
    [info] = json.loads((out / "run.json").read_text(encoding="utf-8"))
    assert info["exit_code"] == 2
    assert (
        info["command"]
        == f"dmapf experiment exp1 --out {out} --methods NoSuchMethod --source generated --size 6"
    )
    assert info["machine"]["cores"] >= 1 and info["machine"]["clingo"]
    assert info["commit"]


def test_a_second_command_adds_its_record_and_a_rerun_replaces_its_own(
    reproduce: ModuleType, tmp_path: Path
) -> None:
    out = tmp_path / "exp1"
    options = ["--methods", "NoSuchMethod", "--source", "generated", "--size", "6"]
    reproduce.run(out, "exp1", options)
    reproduce.run(out, "exp1", [*options, "--changes", "min"])
    reproduce.run(out, "exp1", options)  # resumed: replaces the first record
    infos = json.loads((out / "run.json").read_text(encoding="utf-8"))
    assert [reproduce.is_min_command(i) for i in infos] == [True, False]
    assert len({i["command"] for i in infos}) == 2


def test_page_gives_stage_times_and_the_fewest_changes_check(
    reproduce: ModuleType, published: dict[str, Any], tmp_path: Path
) -> None:
    fast = tmp_path / "exp1-fast"
    write_run(
        fast,
        exp1_run("fast", 1, "Replan"),
        OK,
        [stage_rec(0, 36, 0.5), stage_rec(1, 39, 6.5, plan_changes=4, path_changes=2)],
    )
    write_run(
        fast,
        exp1_run("fast", 1, "Replan+min"),
        OK,
        [stage_rec(0, 36, 0.5), stage_rec(1, 39, 1.0, plan_changes=1, path_changes=0, changes_optimal=True)],
    )
    text = reproduce.page(tmp_path, published)
    # one D-MAPF stage each: Replan's 6.5 s is over the 5 s target, Replan+min's 1.0 s is not
    assert "| exp1 | Replan | 1 | 6.50 | 6.50 (g1-instance1) | 1 |" in text
    assert "| exp1 | Replan+min | 1 | 1.00 | 1.00 (g1-instance1) | 0 |" in text
    fewest = text.split("## Fewest changes, exp1")[1]
    assert "7.0 s without `--changes min`, 1.5 s with it (0.21x)" in fewest
    assert "| Replan+min | 1 | 1.00 | 0.00 | 1 |" in fewest
    assert "(more paths, or as many paths and more plans): none." in fewest
