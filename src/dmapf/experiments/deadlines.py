"""``dmapf bench deadlines``: does `dmapf solve --timeout T` keep its promise (SPEC section 3)?

Each case is a real command in a child process, as a user runs it: ``dmapf solve INSTANCE
--timeout T -o PLAN --stats STATS`` on the first N agents of a MovingAI scenario. The row gives
its exit code, its wall time from the start of the child to its end, how far past the limit that
is, its peak memory (the kernel's count for the child), and its answer: the plan (checked by the
independent validator), its makespan, whether it was proven optimal, and the lower bound.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from dmapf.io import dump_instance, instance_from_scenario, load_plan
from dmapf.limits import MIB
from dmapf.model import Instance
from dmapf.validate import validate

# A promise kept: the command returns within this many seconds of its limit.
PROMISE_S = 1.0


@dataclass
class Case:
    name: str  # the map's name (its scenario is NAME-random-1.scen)
    agents: int
    timeout: float


@dataclass
class Row:
    case: Case
    exit: int
    wall_s: float
    peak_mib: float
    answer: str

    @property
    def late_s(self) -> float:
        return self.wall_s - self.case.timeout


def map_counts(text: str) -> list[tuple[str, int]]:
    """``NAME=N,...``: each map's name and number of agents (ValueError for a malformed item)."""
    out = []
    for item in (t.strip() for t in text.split(",")):
        name, sep, n = item.partition("=")
        if not sep or not n.strip().isdigit() or int(n) < 1:
            raise ValueError(f"{item!r} is not MAP=N with N a positive number of agents")
        out.append((name.strip(), int(n)))
    return out


def parse_cases(text: str, timeouts: list[float]) -> list[Case]:
    """``NAME=N,...`` and the timeouts: one case each (map, then timeout)."""
    return [Case(name, n, t) for name, n in map_counts(text) for t in timeouts]


def scenario_paths(movingai: Path, name: str) -> tuple[Path, Path]:
    """The map ``name`` in the MovingAI folder ``movingai`` and its scenario ``NAME-random-1.scen``."""
    return movingai / "maps" / f"{name}.map", movingai / "scen" / f"{name}-random-1.scen"


def run_case(case: Case, movingai: Path, work: Path, memory_limit_mib: int | None = None) -> Row:
    """Build the case's instance, run the command, check its answer."""
    map_path, scen_path = scenario_paths(movingai, case.name)
    stem = work / f"{case.name}-{case.agents}-{case.timeout:g}"
    inst_path, plan_path, stats_path = (stem.with_suffix(s) for s in (".yaml", ".plan.json", ".stats.json"))
    instance = instance_from_scenario(map_path, scen_path, case.agents, inst_path)
    dump_instance(instance, inst_path)
    command = [sys.executable, "-m", "dmapf", "solve", str(inst_path), "--timeout", f"{case.timeout:g}"]
    command += ["-o", str(plan_path), "--stats", str(stats_path), "--force"]
    if memory_limit_mib is not None:
        command += ["--memory-limit", str(memory_limit_mib)]
    started = time.monotonic()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.monotonic() - started
    code = child.returncode = os.waitstatus_to_exitcode(status)  # reaped: Popen must not wait again
    return Row(case, code, wall, usage.ru_maxrss * 1024 / MIB, _answer(instance, plan_path, stats_path))


def _answer(instance: Instance, plan_path: Path, stats_path: Path) -> str:
    """What the command answered, in words: no plan, or the validated plan and its bound."""
    records = json.loads(stats_path.read_text()) if stats_path.exists() else []
    last = records[-1] if records else {}
    if not plan_path.exists():
        return f"no plan ({last.get('message') or 'no stage record'})"
    report = validate(instance, load_plan(plan_path))
    if not report.ok:
        return f"INVALID plan: {report.violations[0].message}"
    proven = "optimal" if last.get("optimal") else f"not optimal (lower bound {last.get('lower_bound')})"
    return f"valid, makespan {report.costs.makespan}, {proven}"


def header() -> list[str]:
    return [
        "| map | agents | --timeout | exit | wall s | past the limit s | peak MiB | answer |",
        "|---|---|---|---|---|---|---|---|",
    ]


def line(row: Row) -> str:
    c = row.case
    late = f"**{row.late_s:+.2f}**" if row.late_s > PROMISE_S else f"{row.late_s:+.2f}"
    return (
        f"| {c.name} | {c.agents} | {c.timeout:g} | {row.exit} | {row.wall_s:.2f} | {late} "
        f"| {row.peak_mib:.0f} | {row.answer} |"
    )


def summary(rows: list[Row], memory_limit_mib: int) -> str:
    kept = sum(r.late_s <= PROMISE_S for r in rows)
    plans = [r for r in rows if r.exit == 0]
    valid = sum(r.answer.startswith("valid") for r in plans)
    peak = max((r.peak_mib for r in rows), default=0.0)
    worst = max((r.late_s for r in rows), default=0.0)
    return (
        f"{kept} of {len(rows)} commands returned within {PROMISE_S:g} s of their limit (the latest "
        f"{worst:+.2f} s); {valid} of {len(plans)} plans valid; peak memory {peak:.0f} MiB "
        f"(limit {memory_limit_mib} MiB); load average {os.getloadavg()[0]:.1f} at the end."
    )
