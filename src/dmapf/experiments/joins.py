"""``dmapf bench joins``: more agents joining a large MAPF plan, re-planned within 5 s (issue 12).

Each case is the first N agents of a MovingAI scenario, solved as MAPF (stage 0), and then the
next ``ceil(share * N)`` agents of the same scenario joining at time ``at`` (stage 1), each
waiting outside until its start is free. Each method runs it as a user does,
``dmapf solve INSTANCE --method ... --timeout T`` in a child process. The row gives both
stages' seconds, makespans and whether each was proven optimal, and the answer: the executed
plan checked by the independent validator. The target (issue 12, item 5) is stage 1 under
:data:`TARGET_S` seconds with Replan-All and TC_W0.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dmapf.experiments.deadlines import map_counts, scenario_paths
from dmapf.io import dump_instance, instance_from_scenario, load_plan
from dmapf.methods.spec import MethodName, MethodSpec
from dmapf.model import AtStart, Event, Instance
from dmapf.validate import validate

# The target: the stage after the join decided within this many seconds.
TARGET_S = 5.0


@dataclass(frozen=True)
class Case:
    name: str  # the map's name (its scenario is NAME-random-1.scen)
    agents: int  # N, planned at stage 0
    joining: int  # the agents that join at ``at``
    at: int


@dataclass
class Row:
    case: Case
    method: str
    exit: int
    stages: list[dict[str, Any]]
    answer: str

    def stage(self, i: int) -> dict[str, Any] | None:
        return self.stages[i] if i < len(self.stages) else None


def parse_cases(text: str, share: float, at: int) -> list[Case]:
    """``NAME=N,...``: one case each, with ``ceil(share * N)`` agents joining at ``at``."""
    return [Case(name, n, max(1, math.ceil(share * n)), at) for name, n in map_counts(text)]


def case_instance(case: Case, movingai: Path, instance_path: Path) -> Instance:
    """The case's instance: the first N agents of the scenario at stage 0, the next ones joining
    at ``case.at`` (each with that join time). A joining agent whose start is taken waits outside
    until it is free (``at_start: wait``): in a scenario's busy fleet some always are, and an
    agent appearing there would make the event impossible (docs/semantics.md, section 9)."""
    map_path, scen_path = scenario_paths(movingai, case.name)
    whole = instance_from_scenario(map_path, scen_path, case.agents + case.joining, instance_path)
    first, later = whole.agents[: case.agents], whole.agents[case.agents :]
    join = tuple(replace(a, join=case.at) for a in later)
    settings = replace(whole.settings, at_start=AtStart.WAIT)
    return replace(whole, agents=first, events=(Event(case.at, join=join),), settings=settings)


def method_arguments(spec: MethodSpec) -> list[str]:
    """The ``dmapf solve`` options of a method."""
    out = ["--method", spec.name.value]
    if spec.name is MethodName.TUNNELS:
        out += ["--tunnels", spec.tunnels.value, "--width", str(spec.width)]
    return out


def run_case(case: Case, spec: MethodSpec, movingai: Path, work: Path, timeout: float) -> Row:
    """Build the case's instance, run the command with the method, check its answer."""
    stem = work / f"{case.name}-{case.agents}-{spec.label()}"
    inst_path, plan_path, stats_path = (stem.with_suffix(s) for s in (".yaml", ".plan.json", ".stats.json"))
    instance = case_instance(case, movingai, inst_path)
    dump_instance(instance, inst_path)
    command = [sys.executable, "-m", "dmapf", "solve", str(inst_path), *method_arguments(spec)]
    command += ["--timeout", f"{timeout:g}", "-o", str(plan_path), "--stats", str(stats_path), "--force"]
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=False)
    stages = json.loads(stats_path.read_text()) if stats_path.exists() else []
    if not plan_path.exists():
        why = stages[-1].get("message") if stages else (done.stderr.strip().splitlines() or ["no answer"])[-1]
        answer = f"no plan ({why})"
    else:
        report = validate(instance, load_plan(plan_path))
        answer = "valid" if report.ok else f"INVALID plan: {report.violations[0].message}"
    return Row(case, spec.label(), done.returncode, stages, answer)


def header() -> list[str]:
    return [
        "| map | N | joining at t | method | exit | MAPF s | MAPF makespan | after the join s "
        "| makespan (lower bound) | answer |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]


def _seconds(stage: dict[str, Any] | None) -> str:
    return "-" if stage is None else f"{stage.get('total_s', 0.0):.2f}"


def _makespan(stage: dict[str, Any] | None) -> str:
    if stage is None or stage.get("makespan") is None:
        return "-"
    if stage.get("optimal"):
        return f"{stage['makespan']} (proven)"
    return f"{stage['makespan']} ({stage.get('lower_bound')})"


def line(row: Row) -> str:
    c = row.case
    first, after = row.stage(0), row.stage(1)
    late = after is not None and after.get("total_s", 0.0) > TARGET_S
    after_s = f"**{_seconds(after)}**" if late else _seconds(after)
    return (
        f"| {c.name} | {c.agents} | {c.joining} at {c.at} | {row.method} | {row.exit} | {_seconds(first)} "
        f"| {_makespan(first)} | {after_s} | {_makespan(after)} | {row.answer} |"
    )


def summary(rows: list[Row]) -> str:
    decided = [r for r in rows if (s := r.stage(1)) is not None and s.get("optimal")]
    fast = [r for r in decided if (s := r.stage(1)) is not None and s.get("total_s", 0.0) <= TARGET_S]
    valid = sum(r.answer == "valid" for r in rows)
    return (
        f"{len(fast)} of {len(rows)} runs re-planned the join proven optimal within {TARGET_S:g} s "
        f"({len(decided)} proven at all); {valid} of {len(rows)} executed plans valid; "
        f"load average {os.getloadavg()[0]:.1f} at the end."
    )
