"""The watchdog of `dmapf solve` (dmapf.cli.watchdog) and the answer it gives (OnlineRun.answer_now).

The session keeps its limits by estimates; the watchdog keeps them when an estimate is wrong. To
make one wrong on purpose, the commands below run in a child process whose groundings of a
horizon's window first sleep for a minute (``SLOW_GROUNDING``): from the session's side that is a
grounding that cannot be interrupted and takes far longer than predicted. Every plan goes through
the independent validator.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from dmapf.io import load_instance, load_plan
from dmapf.limits import MIB
from dmapf.model import Agent, Event, Grid, Instance
from dmapf.online import Abandoned, OnlineRun
from dmapf.status import Status
from dmapf.validate import validate

# A corridor with a pocket below (1,0): the agents swap ends; the least makespan is 5, the
# distance bound 3. The quick planners find the plan at 5; the search then grounds horizon 3.
POCKET = {
    "grid": {"rows": ["....", "@.@@"]},
    "agents": [{"id": 1, "start": [0, 0], "goal": [3, 0]}, {"id": 2, "start": [3, 0], "goal": [0, 0]}],
}

# The child: `dmapf solve` with every grounding of a window (the parts named step...) made slow:
# first a sleep, or, with HOG set, memory taken 16 MiB at a time, held, then the sleep.
SLOW_GROUNDING = """
import sys, time
import dmapf.asp.control as ctlx

real, hog, held = ctlx.ground, int(sys.argv[1]), []

def slow(control, parts, stats):
    if any(name.startswith("step") for name, _ in parts):
        for _ in range(hog // 16):
            held.append(b"x" * (16 << 20))
            time.sleep(0.02)
        time.sleep(60)
    real(control, parts, stats)

ctlx.ground = slow
from dmapf.cli import main
main(sys.argv[2:], prog_name="dmapf")
"""


def slow_solve(
    tmp_path: Path, *args: str, hog_mib: int = 0, instance: dict[str, Any] = POCKET
) -> tuple[subprocess.CompletedProcess[str], float]:
    """``dmapf solve`` on ``instance`` (pocket.json) with slow groundings; the finished process
    and its wall time."""
    driver = tmp_path / "slow.py"
    driver.write_text(SLOW_GROUNDING)
    inst = tmp_path / "pocket.json"
    inst.write_text(json.dumps(instance))
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, str(driver), str(hog_mib), "solve", str(inst), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return done, time.monotonic() - started


def test_a_grounding_past_the_time_limit_is_answered_for_by_the_watchdog(tmp_path: Path) -> None:
    plan, stats = tmp_path / "plan.json", tmp_path / "stats.json"
    done, wall = slow_solve(tmp_path, "--timeout", "3", "-o", str(plan), "--stats", str(stats))
    assert done.returncode == 0, done.stderr
    assert wall < 3 + 1.5  # the promise is one second; a generous margin for a loaded machine
    (record,) = json.loads(stats.read_text())
    assert record["status"] == "ok" and record["makespan"] == 5
    assert record["optimal"] is False and record["lower_bound"] == 3
    assert "not proven optimal" in done.stderr and "time limit" in done.stderr
    report = validate(load_instance(tmp_path / "pocket.json"), load_plan(plan))
    assert report.ok, report.violations
    assert "solved: makespan 5" in done.stdout


def test_a_grounding_past_a_stage_limit_is_answered_for_and_the_run_goes_on(tmp_path: Path) -> None:
    # an obstacle removed at time 1: a second stage, whose groundings are slow too
    instance = {**POCKET, "events": [{"time": 1, "remove_obstacles": [[2, 1]]}]}
    plan, stats = tmp_path / "plan.json", tmp_path / "stats.json"
    done, wall = slow_solve(
        tmp_path, "--stage-timeout", "2", "-o", str(plan), "--stats", str(stats), instance=instance
    )
    assert done.returncode == 0, done.stderr
    assert wall < 2 * 2 + 4  # two stages, each answered 0.2 s past its limit; a margin for a loaded machine
    first, second = json.loads(stats.read_text())
    assert first["status"] == second["status"] == "ok"
    assert first["makespan"] == 5 and first["optimal"] is False and first["lower_bound"] == 3
    assert "new solver session" in done.stderr
    whole = load_instance(tmp_path / "pocket.json")
    report = validate(whole, load_plan(plan))
    assert report.ok, report.violations


def test_a_grounding_near_the_memory_limit_is_answered_for_by_the_watchdog(tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    # what the child needs before it grounds (Python, clingo, dmapf), measured in a child like it
    probe = subprocess.run(
        [
            sys.executable,
            "-c",
            "import clingo, dmapf.cli, dmapf.online; from dmapf.limits import resident_memory;"
            " print(resident_memory())",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    limit_mib = int(probe.stdout) // MIB + 200
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    done, wall = slow_solve(tmp_path, "--memory-limit", str(limit_mib), "-o", str(plan), hog_mib=1024)
    assert done.returncode == 0, done.stderr
    assert "memory limit" in done.stderr
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    assert peak <= limit_mib * MIB or before * 1024 >= peak  # (an earlier child may hold the peak)
    assert wall < 60  # answered, not slept through
    report = validate(load_instance(tmp_path / "pocket.json"), load_plan(plan))
    assert report.ok, report.violations


def test_the_watchdog_stands_down_when_the_command_answers_in_time(tmp_path: Path) -> None:
    inst, plan = tmp_path / "pocket.json", tmp_path / "plan.json"
    inst.write_text(json.dumps(POCKET))
    done = subprocess.run(
        [sys.executable, "-m", "dmapf", "solve", str(inst), "--timeout", "30", "-o", str(plan)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "not proven optimal" not in done.stderr
    assert validate(load_instance(inst), load_plan(plan)).ok


# ---- answer_now in the process -----------------------------------------------------------------

CORRIDOR = Instance(
    Grid(5, 2, frozenset({(0, 1), (2, 1), (3, 1), (4, 1)})),
    (Agent(1, (0, 0), (4, 0)),),
    events=(Event(2, join=(Agent(2, (4, 0), (0, 0)),)),),
)


def test_answer_now_between_stages_times_the_next_event_out() -> None:
    runner = OnlineRun(CORRIDOR)
    runner.start()
    result = runner.answer_now("the limit")
    assert [r.status for r in result.stages] == [Status.OK, Status.TIMEOUT]
    assert result.stages[1].time == 2 and result.stages[1].message == "the limit"
    assert result.status is Status.TIMEOUT and result.plan is None
    assert validate(Instance(CORRIDOR.grid, CORRIDOR.agents), runner.stage_plans[0]).ok


def test_answer_now_after_the_last_stage_keeps_the_plan() -> None:
    single = Instance(CORRIDOR.grid, CORRIDOR.agents)
    runner = OnlineRun(single)
    runner.start()
    result = runner.answer_now("the limit")
    assert result.status is Status.OK and result.plan is not None
    assert [r.status for r in result.stages] == [Status.OK]
    assert validate(single, result.plan).ok


def test_answer_now_before_the_session_began_the_stage_has_no_plan() -> None:
    runner = OnlineRun(CORRIDOR)
    runner.start()
    runner._change(CORRIDOR.events[0], 0)  # the event's state changes done, the session not yet asked
    result = runner.answer_now("the limit")
    assert [r.status for r in result.stages] == [Status.OK, Status.TIMEOUT]
    assert result.stages[1].lower_bound == 2 and result.plan is None


def test_a_rescued_stage_is_executed_and_the_run_goes_on_with_a_new_session(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """OnlineRun.rescue while stage 1's session is inside a grounding (held here until released)."""
    import dmapf.asp.control as ctlx

    real, inside, release = ctlx.ground, threading.Event(), threading.Event()

    def held(control: Any, parts: Any, stats: Any) -> None:
        if any(name.startswith("step") for name, _ in parts) and runner.stages:
            inside.set()
            release.wait(30)
        real(control, parts, stats)

    monkeypatch.setattr(ctlx, "ground", held)
    two = Instance(
        CORRIDOR.grid,
        CORRIDOR.agents,
        events=(CORRIDOR.events[0], Event(6, add_obstacles=((3, 1),))),
    )
    runner = OnlineRun(two, stage_timeout=60)
    assert runner.rescue("nothing to answer for") is None  # no stage in progress
    runner.start()
    ended: list[BaseException | None] = []

    def stage_one() -> None:
        try:
            runner.observe(two.events[0], 0)
            ended.append(None)
        except BaseException as exc:
            ended.append(exc)

    old = runner.session
    worker = threading.Thread(target=stage_one)
    worker.start()
    assert inside.wait(30)
    assert not runner.overdue(0.2)  # within its minute
    assert runner.rescue("the stage's limit") is True
    assert runner.session is not old and runner.stages[1].status is Status.OK
    assert runner.stages[1].message == "the stage's limit"
    runner.replay()  # the event at 6, on the new session
    release.set()
    worker.join(30)
    assert len(ended) == 1 and isinstance(ended[0], Abandoned)  # its late answer is not taken
    assert [(r.time, r.status) for r in runner.stages] == [(0, Status.OK), (2, Status.OK), (6, Status.OK)]
    result = runner.result()
    assert result.plan is not None
    report = validate(two, result.plan)
    assert report.ok, report.violations


def test_a_stage_of_the_paper_encoding_is_not_rescued() -> None:
    runner = OnlineRun(CORRIDOR, encoding="paper")
    runner.start()
    runner._change(CORRIDOR.events[0], 0)  # a stage in progress
    assert runner.rescue("the limit") is False  # the paper's session cannot take up a run


# ---- dmapf bench deadlines ---------------------------------------------------------------------


def test_bench_deadlines_runs_the_command_and_validates_its_answer() -> None:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "dmapf",
            "bench",
            "deadlines",
            "--cases",
            "room-32-32-4=8",
            "--timeouts",
            "20",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    row = next(line for line in done.stdout.splitlines() if line.startswith("| room-32-32-4 | 8 | 20 | 0 |"))
    assert "valid, makespan" in row and "optimal" in row
    assert "1 of 1 commands returned within 1 s of their limit" in done.stdout
    assert "1 of 1 plans valid" in done.stdout


def test_bench_deadlines_refuses_a_malformed_case() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "dmapf", "bench", "deadlines", "--cases", "room-32-32-4"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "MAP=N" in done.stderr


def test_answer_now_during_a_stage_times_out_the_next_event_not_the_same_one() -> None:
    two = Instance(
        CORRIDOR.grid,
        CORRIDOR.agents,
        events=(CORRIDOR.events[0], Event(6, add_obstacles=((3, 1),))),
    )
    runner = OnlineRun(two)
    runner.start()
    # the first event's stage solved by its session but not yet recorded: the watchdog came first
    change = runner._change(two.events[0], 0)
    runner.session.solve_change(change, None)
    result = runner.answer_now("the limit")
    assert [(r.time, r.status) for r in result.stages] == [
        (0, Status.OK),
        (2, Status.OK),
        (6, Status.TIMEOUT),
    ]
    assert result.stages[1].message == "the limit"
    assert validate(Instance(two.grid, two.agents, two.events[:1]), runner.stage_plans[1]).ok


# ---- dmapf bench joins -------------------------------------------------------------------------


def test_bench_joins_replans_the_join_and_validates_the_executed_plan() -> None:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "dmapf",
            "bench",
            "joins",
            "--cases",
            "room-32-32-4=10",
            "--methods",
            "Replan,TC_W0",
            "--timeout",
            "60",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line.startswith("| room-32-32-4 | 10 | 1 at 5 |")]
    assert [row.split(" | ")[3] for row in rows] == ["Replan", "TC_W0"]
    for row in rows:
        cells = row.split(" | ")
        assert cells[4] == "0" and cells[-1] == "valid |"  # exit 0; the validator's verdict
        assert "(proven)" in cells[6] and "(proven)" in cells[8]
    assert "2 of 2 executed plans valid" in done.stdout


def test_bench_joins_refuses_a_malformed_case() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "dmapf", "bench", "joins", "--cases", "room-32-32-4=x"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "MAP=N" in done.stderr
