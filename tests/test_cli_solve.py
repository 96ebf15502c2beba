"""``dmapf solve``: the files it writes, its exit codes and its one-line errors.

See docs/semantics.md, sections 11 and 12.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner, Result

from dmapf.cli import main
from dmapf.io import load_instance, load_plan
from dmapf.model import Instance
from dmapf.validate import validate

RECORD_KEYS = {
    "stage",
    "time",
    "method",
    "makespan",
    "ground_s",
    "solve_s",
    "total_s",
    "plan_changes",
    "path_changes",
}

# a 5x4 grid, three agents, a join at 1 and an obstacle change and a leave at 3
INSTANCE: dict[str, Any] = {
    "grid": {"rows": [".....", ".@...", ".....", "....."]},
    "agents": [
        {"id": 1, "start": [0, 0], "goal": [4, 3]},
        {"id": 2, "start": [4, 0], "goal": [0, 3]},
        {"id": 3, "start": [2, 0], "goal": [2, 3]},
    ],
    "events": [
        # [4, 3] and [1, 1] cannot be occupied at these times: 1 step from a start at most
        {"time": 1, "join": [{"id": 4, "start": [0, 3], "goal": [4, 0]}]},
        {"time": 3, "leave": [3], "remove_obstacles": [[1, 1]]},
    ],
}


def write(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def invoke(*args: str | Path) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(result: Result, code: int, *words: str) -> str:
    assert result.exit_code == code, (result.output, result.stderr)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def valid(instance: Instance, plan_path: Path) -> None:
    report = validate(instance, load_plan(plan_path))
    assert report.ok, report.violations


@pytest.mark.parametrize(
    "args",
    [
        ["--method", "replan"],
        ["--method", "revise"],
        ["--method", "tunnels", "--tunnels", "tc", "--width", "1"],
    ],
    ids=["replan", "revise", "tc1"],
)
def test_solve_writes_plan_stats_and_trace(tmp_path: Path, args: list[str]) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path, stats_path, trace = tmp_path / "plan.json", tmp_path / "stats.json", tmp_path / "trace"
    result = invoke("solve", inst_path, "-o", plan_path, "--stats", stats_path, "--trace", trace, *args)
    assert result.exit_code == 0, (result.output, result.stderr)
    assert "solved: makespan" in result.output
    instance = load_instance(inst_path)

    plan = json.loads(plan_path.read_text())
    assert {"agents", "makespan", "soc", "sop"} <= set(plan)
    assert sorted(a["id"] for a in plan["agents"]) == [1, 2, 3, 4]
    for a in plan["agents"]:
        assert {"id", "start_time", "path"} <= set(a)
        assert all(isinstance(v, list) and len(v) == 2 for v in a["path"])
    valid(instance, plan_path)
    report = validate(instance, load_plan(plan_path))
    assert (plan["makespan"], plan["soc"], plan["sop"]) == (
        report.costs.makespan,
        report.costs.soc,
        report.costs.sop,
    )
    checked = invoke("validate", inst_path, plan_path)
    assert checked.exit_code == 0, checked.output
    assert checked.output.startswith("valid:")

    stats = json.loads(stats_path.read_text())
    assert isinstance(stats, list) and [r["stage"] for r in stats] == [0, 1, 2]
    assert [r["time"] for r in stats] == [0, 1, 3]
    for r in stats:
        assert set(r) >= RECORD_KEYS
        assert r["total_s"] >= 0 and r["ground_s"] >= 0 and r["solve_s"] >= 0
    assert stats[0]["plan_changes"] is None and stats[0]["label"] == "MAPF"
    assert all(isinstance(r["plan_changes"], int) and isinstance(r["path_changes"], int) for r in stats[1:])
    assert stats[-1]["makespan"] == plan["makespan"]
    if args[1] != "replan":
        assert all(r["path_changes"] == 0 for r in stats[1:] if "--width" not in args)

    stages = sorted(trace.glob("stage-*.json"))
    assert [p.name for p in stages] == ["stage-0.json", "stage-1.json", "stage-2.json"]
    for n, p in enumerate(stages):
        data = json.loads(p.read_text())
        assert {"agents", "makespan", "soc", "sop"} <= set(data)
        upto = dict(INSTANCE, events=INSTANCE["events"][:n])
        valid(load_instance(write(tmp_path / f"upto-{n}.json", upto)), p)


def test_solve_in_a_real_process(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path = tmp_path / "out" / "plan.json"
    exe = Path(sys.executable).parent / "dmapf"
    done = subprocess.run(
        [str(exe), "solve", str(inst_path), "-o", str(plan_path), "--method", "tunnels", "--width", "0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    valid(load_instance(inst_path), plan_path)
    checked = subprocess.run(
        [str(exe), "validate", str(inst_path), str(plan_path)], capture_output=True, text=True, timeout=120
    )
    assert checked.returncode == 0 and checked.stdout.startswith("valid:"), checked.stdout


def test_a_real_process_ends_once_its_answer_is_out(tmp_path: Path) -> None:
    """As its own process, `dmapf solve` ends without freeing its ground programs
    (cli.app.end_process): every line printed, every file written, the exit code kept."""
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path, stats_path = tmp_path / "plan.json", tmp_path / "stats.json"
    command = [sys.executable, "-m", "dmapf", "solve", str(inst_path), "-o", str(plan_path)]
    done = subprocess.run([*command, "--stats", str(stats_path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    stages = json.loads(stats_path.read_text())
    assert len(lines) == len(stages) + 1 and lines[-1].startswith("solved: makespan ")
    valid(load_instance(inst_path), plan_path)
    unsolvable = write(
        tmp_path / "unsolvable.json",
        {"grid": {"rows": ["..@.."]}, "agents": [{"id": 1, "start": [0, 0], "goal": [4, 0]}]},
    )
    failed = subprocess.run(
        [sys.executable, "-m", "dmapf", "solve", str(unsolvable)], capture_output=True, text=True, timeout=120
    )
    assert failed.returncode == 1
    assert failed.stderr.strip().splitlines()[-1].startswith("dmapf: unsat:"), failed.stderr


def test_unsolvable_exits_1(tmp_path: Path) -> None:
    inst_path = write(
        tmp_path / "inst.json",
        {"grid": {"rows": ["..@.."]}, "agents": [{"id": 1, "start": [0, 0], "goal": [4, 0]}]},
    )
    plan_path = tmp_path / "plan.json"
    line = one_line_error(invoke("solve", inst_path, "-o", plan_path), 1, "unsat", "agent 1")
    assert "cannot reach its goal" in line
    assert not plan_path.exists()


def test_timeout_exits_1(tmp_path: Path) -> None:
    # a corridor swap: unsolvable, and no cheap reason tells so
    swap = {
        "grid": {"rows": ["......"]},
        "agents": [{"id": 1, "start": [0, 0], "goal": [5, 0]}, {"id": 2, "start": [5, 0], "goal": [0, 0]}],
    }
    inst_path = write(tmp_path / "inst.json", swap)
    one_line_error(invoke("solve", inst_path, "--timeout", "0.3"), 1, "timeout")


def test_stats_and_trace_are_written_when_a_later_stage_fails(tmp_path: Path) -> None:
    # the obstacle at 1 walls agent 2 off from its goal: stage 0 solved, stage 1 unsat
    data = {
        "grid": {"rows": ["....."]},
        "agents": [{"id": 1, "start": [4, 0], "goal": [4, 0]}, {"id": 2, "start": [0, 0], "goal": [3, 0]}],
        "events": [{"time": 1, "add_obstacles": [[2, 0]]}],
    }
    inst_path = write(tmp_path / "inst.json", data)
    stats_path, trace = tmp_path / "stats.json", tmp_path / "trace"
    result = invoke("solve", inst_path, "--stats", stats_path, "--trace", trace)
    one_line_error(result, 1, "unsat")
    stats = json.loads(stats_path.read_text())
    assert [r["status"] for r in stats] == ["ok", "unsat"]
    assert [p.name for p in trace.glob("stage-*.json")] == ["stage-0.json"]


@pytest.mark.parametrize(
    ("data", "words"),
    [
        ({"grid": {"rows": ["..."]}, "agents": "x"}, ["agents"]),
        ({"grid": {"rows": ["..."]}, "agents": [{"id": 1, "start": [0, 0]}]}, ["goal"]),
        ({"grid": {"rows": ["..."]}, "agents": [{"id": 1, "start": [5, 0], "goal": [0, 0]}]}, ["outside"]),
        (
            {
                "grid": {"rows": ["..."]},
                "agents": [{"id": 1, "start": [0, 0], "goal": [2, 0]}],
                "events": [{"time": 1, "leave": [9]}],
            },
            ["agent 9"],
        ),
    ],
    ids=["agents-not-a-list", "missing-goal", "off-map", "unknown-leaver"],
)
def test_malformed_instance_exits_2(tmp_path: Path, data: dict[str, Any], words: list[str]) -> None:
    inst_path = write(tmp_path / "bad.json", data)
    one_line_error(invoke("solve", inst_path), 2, "bad.json", *words)


def test_missing_file_exits_2(tmp_path: Path) -> None:
    one_line_error(invoke("solve", tmp_path / "nowhere.yaml"), 2, "nowhere.yaml")


def test_negative_width_exits_2(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    one_line_error(invoke("solve", inst_path, "--method", "tunnels", "--width", "-1"), 2, "--width")


def test_event_that_cannot_be_honoured_exits_2(tmp_path: Path) -> None:
    # agent 1 stays on its start (its goal) for ever: an obstacle on it at time 1 is refused
    data = {
        "grid": {"rows": ["...."]},
        "agents": [{"id": 1, "start": [0, 0], "goal": [0, 0]}, {"id": 2, "start": [3, 0], "goal": [2, 0]}],
        "events": [{"time": 1, "add_obstacles": [[0, 0]]}],
    }
    inst_path = write(tmp_path / "inst.json", data)
    one_line_error(invoke("solve", inst_path), 2, "events[0]", "[0, 0]", "agent 1")


def test_paper_encoding_refuses_unsupported_features(tmp_path: Path) -> None:
    data = dict(INSTANCE, settings={"at_goal": "vanish"})
    inst_path = write(tmp_path / "inst.json", data)
    one_line_error(invoke("solve", inst_path, "--encoding", "paper"), 2, "paper encoding", "vanish")
    leaving = write(tmp_path / "leave.json", INSTANCE)  # its second event has a leave
    one_line_error(invoke("solve", leaving, "--encoding", "paper"), 2, "leaving agents")


def test_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path = tmp_path / "plan.json"
    plan_path.write_text("keep me", encoding="utf-8")
    one_line_error(invoke("solve", inst_path, "-o", plan_path), 2, "plan.json", "--force")
    assert plan_path.read_text() == "keep me"
    stats_path = tmp_path / "stats.json"
    stats_path.write_text("keep me too", encoding="utf-8")
    one_line_error(invoke("solve", inst_path, "--stats", stats_path), 2, "stats.json", "--force")
    trace = tmp_path / "trace"
    trace.mkdir()
    (trace / "stage-0.json").write_text("{}", encoding="utf-8")
    one_line_error(invoke("solve", inst_path, "--trace", trace), 2, "trace", "--force")
    one_line_error(invoke("solve", inst_path, "-o", inst_path, "--force"), 2, "overwrite the instance")
    forced = invoke("solve", inst_path, "-o", plan_path, "--force")
    assert forced.exit_code == 0, forced.stderr
    valid(load_instance(inst_path), plan_path)


def test_a_refused_event_names_the_instance_file(tmp_path: Path) -> None:
    """Agent 1 vanishes at its goal at time 2, so its leave at time 4 cannot be honoured."""
    inst = tmp_path / "gone.yaml"
    inst.write_text(
        "grid: {width: 3, height: 1, obstacles: []}\n"
        "agents: [{id: 1, start: [0, 0], goal: [2, 0]}]\n"
        "events: [{time: 4, leave: [1]}]\n"
        "settings: {at_goal: vanish}\n",
        encoding="utf-8",
    )
    out = tmp_path / "plan.json"
    line = one_line_error(invoke("solve", inst, "-o", out), 2, str(inst), "events[0].leave[0]", "vanished")
    assert line.startswith(f"dmapf: error: {inst}: ")
    assert not out.exists()


# --- the command line around solve: python -m, logging, the demo, the files the README names ------

REPO = Path(__file__).resolve().parents[1]


def test_python_dash_m_dmapf_is_the_command_line(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    done = subprocess.run(
        [sys.executable, "-m", "dmapf", "solve", str(inst_path)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1].startswith("solved: makespan ")
    usage = subprocess.run([sys.executable, "-m", "dmapf", "--help"], capture_output=True, text=True)
    assert usage.returncode == 0 and usage.stdout.startswith("Usage: dmapf "), usage.stdout


@pytest.mark.parametrize(("flags", "shown"), [([], False), (["-v"], True), (["-vv"], True)])
def test_verbose_shows_clingos_messages(tmp_path: Path, flags: list[str], shown: bool) -> None:
    # The fast encoding's program makes clingo say "atom does not occur in any rule head" (an
    # info message, logged at debug level): on stderr only when asked for.
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    result = invoke(*flags, "solve", inst_path)
    assert result.exit_code == 0, result.stderr
    clingo_lines = [x for x in result.stderr.splitlines() if "dmapf.asp.control: clingo " in x]
    assert bool(clingo_lines) is shown, result.stderr
    assert result.stdout.splitlines()[-1].startswith("solved: ")  # stdout stays the same


def test_demo_solves_validates_and_draws(tmp_path: Path) -> None:
    from dmapf.demo import METHODS, example_instance, plan_file

    out = tmp_path / "demo"
    result = invoke("demo", "-o", out)
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith("warehouse example ") and "8x6 grid, 4 robots, 2 events" in lines[0]
    # R&A cannot keep robot 1's path once the pallet at [4, 2] blocks it: the table says so.
    verdicts = {m.label(): "unsat" if m.label() == "R&A" else "valid" for m in METHODS}
    assert [r.split()[:2] for r in lines[2:-2]] == [[m, v] for m, v in verdicts.items()]
    assert "dmapf serve" in lines[-1]  # how to start the service on the same example
    instance, where = example_instance()
    assert Path(where).is_file()
    for spec in METHODS:
        if verdicts[spec.label()] == "valid":
            valid(instance, out / plan_file(spec))
        else:
            assert not (out / plan_file(spec)).exists()
    assert (out / "replan.gif").stat().st_size > 0 and (out / "replan.html").stat().st_size > 0


def test_the_files_the_readme_names_exist() -> None:
    import re

    text = (REPO / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"(?<![\w/.])((?:src|docs|examples|tests)/[\w./-]*\w)", text))
    assert "src/dmapf/data/examples/warehouse.yaml" in named  # the example `make demo` solves
    missing = sorted(p for p in named if not (REPO / p).exists())
    assert not missing, f"README.md names files that do not exist: {missing}"


def test_bench_leaves_no_temporary_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # bench converts the authors' files into a temporary folder; it is gone when the command ends.
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    args = ["bench", "config", "--groups", "1", "--configurations", "auto"]
    result = invoke(*args, "--timeout", "30")
    assert result.exit_code == 0, result.output
    assert "| g1-base1 | 36 |" in result.stdout
    assert list(scratch.iterdir()) == []


# Blocks the optional packages in a child process: each import of them fails as if not installed.
WITHOUT_EXTRAS = """
import sys
for name in {modules!r}:
    sys.modules[name] = None
from dmapf.cli import main
main(sys.argv[1:], prog_name="dmapf")
"""


def run_without_extras(*args: str | Path) -> subprocess.CompletedProcess[str]:
    from dmapf.cli import EXTRAS

    code = WITHOUT_EXTRAS.format(modules=sorted(EXTRAS))
    return subprocess.run(
        [sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, timeout=120
    )


def test_solve_and_validate_need_no_extra(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path = tmp_path / "plan.json"
    solved = run_without_extras("solve", inst_path, "--method", "revise", "-o", plan_path)
    assert solved.returncode == 0, solved.stderr
    checked = run_without_extras("validate", inst_path, plan_path)
    assert checked.returncode == 0 and checked.stdout.startswith("valid:"), checked.stderr


def test_a_missing_extra_is_one_line_naming_it(tmp_path: Path) -> None:
    inst_path = write(tmp_path / "inst.json", INSTANCE)
    plan_path = tmp_path / "plan.json"
    assert invoke("solve", inst_path, "-o", plan_path).exit_code == 0
    drawn = run_without_extras("render", inst_path, plan_path, "-o", tmp_path / "plan.gif")
    assert drawn.returncode == 2
    assert drawn.stderr.splitlines() == [
        "dmapf: error: this command needs PIL, from dmapf's render extra: pip install 'dmapf[render]'"
    ]


def test_usage_errors_are_one_line_naming_the_option_and_the_help() -> None:
    """Click's usage errors keep their exit code 2 and say what is wrong on one line, with the
    command whose --help explains it; a group called alone still shows its help."""
    one_line_error(
        invoke("solve", "x.yaml", "--stage-timeout", "-1"), 2, "'--stage-timeout'", "solve --help'"
    )
    one_line_error(invoke("solve", "x.yaml", "--width", "x"), 2, "'--width'", "not a valid integer")
    one_line_error(invoke("solve"), 2, "Missing argument 'INSTANCE'")
    one_line_error(invoke("--bogus"), 2, "No such option '--bogus'", " --help'")
    alone = invoke()
    assert alone.exit_code in (0, 2) and "Usage: " in alone.output and "Commands:" in alone.output
