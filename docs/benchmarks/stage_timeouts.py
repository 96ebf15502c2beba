"""`dmapf solve --stage-timeout T` on the hardest stages of the paper's experiments: is each stage
answered within a second of its limit, with a valid plan when one is known?

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/stage_timeouts.py [T ...]      (default: 2 5)

Imports the authors' instances (``dmapf import-tplp``) into a temporary folder, then runs
``dmapf solve FILE METHOD --stage-timeout T -o PLAN --stats STATS`` on each run of RUNS, one at a
time, and checks the plan with ``dmapf validate``. One row per run: the exit code, the wall
clock, each stage's seconds (``*``: not proven optimal), whether the watchdog answered for a
stage (a rescue, ``OnlineRun.rescue``) and the validator's verdict; then a summary per limit
(docs/benchmarks.md, "`--stage-timeout` when an estimate is wrong").
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

TC_W0 = ("--method", "tunnels", "--tunnels", "tc", "--width", "0")
# the stages over 5 s in the runs of 21 December (docs/benchmarks.md): experiment, instance, method
RUNS: list[tuple[str, str, tuple[str, ...]]] = [
    *(
        ("exp2", name, TC_W0)
        for name in (
            "room-i5-input4",
            "room-i2-input10",
            "room-i3-input2",
            "room-i1-input5",
            "room-i2-input5",
            "room-i1-input8",
        )
    ),
    ("exp2", "room-i1-input7", ("--method", "replan")),
    ("exp2", "room-i1-input7", ("--method", "tunnels", "--tunnels", "tc", "--width", "5")),
    ("exp2", "room-i2-input1", TC_W0),
    ("exp2", "room-i1-input1", TC_W0),
    ("exp1", "g5-instance4", TC_W0),
    ("exp1", "g5-instance4", ("--method", "revise")),
    ("exp1", "g2-instance4", ("--method", "revise")),
]
DMAPF = [sys.executable, "-m", "dmapf"]
HEADER = (
    "| --stage-timeout | run | method | exit | wall s | stage seconds (* not proven optimal) "
    "| rescues | plan |"
)


def outputs(plan: Path, stats: Path) -> list[str]:
    """The options that write the plan and the stats records."""
    return ["-o", str(plan), "--stats", str(stats), "--force"]


SOURCE = Path("src/dmapf/data/benchmarks/dmapf-tplp2025")


@dataclass
class Row:
    """One run's answer."""

    exit: int
    wall: float
    stages: list[tuple[float, bool]]  # each stage's seconds, and whether proven optimal
    rescues: int  # stages the watchdog answered for
    verdict: str  # the validator's: valid, INVALID, or no plan

    def cells(self) -> str:
        stages = " ".join(f"{s:.2f}{'' if optimal else '*'}" for s, optimal in self.stages)
        return f"{self.exit} | {self.wall:.2f} | {stages} | {self.rescues} | {self.verdict}"


def run(folder: Path, experiment: str, name: str, method: tuple[str, ...], limit: float) -> Row:
    """One run of ``dmapf solve`` and ``dmapf validate``."""
    inst = folder / experiment / f"{name}.yaml"
    plan, stats = folder / "plan.json", folder / "stats.json"
    plan.unlink(missing_ok=True)
    started = time.monotonic()
    done = subprocess.run(
        [*DMAPF, "solve", str(inst), *method, "--stage-timeout", f"{limit:g}", *outputs(plan, stats)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    wall = time.monotonic() - started
    records = json.loads(stats.read_text())
    verdict = "no plan"
    if plan.exists():
        check = subprocess.run([*DMAPF, "validate", str(inst), str(plan)], capture_output=True, timeout=120)
        verdict = "valid" if check.returncode == 0 else "INVALID"
    stages = [(float(r["total_s"]), bool(r["optimal"])) for r in records]
    return Row(done.returncode, wall, stages, done.stderr.count("new solver session"), verdict)


def main(limits: list[float]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        subprocess.run(
            [*DMAPF, "import-tplp", str(SOURCE), "-o", str(folder)], check=True, capture_output=True
        )
        print(HEADER)
        print("|---|---|---|---|---|---|---|---|")
        summary = []
        for limit in limits:
            rows = []
            for experiment, name, method in RUNS:
                row = run(folder, experiment, name, method, limit)
                rows.append(row)
                print(f"| {limit:g} | {name} | {' '.join(method[1:])} | {row.cells()} |", flush=True)
            slowest = max(s for row in rows for s, _ in row.stages)
            with_plan = [row for row in rows if row.verdict != "no plan"]
            proven = sum(all(optimal for _, optimal in row.stages) for row in with_plan)
            valid = sum(row.verdict == "valid" for row in with_plan)
            rescues, without = sum(r.rescues for r in rows), len(rows) - len(with_plan)
            summary.append(
                f"| {limit:g} s | {len(rows)} | {slowest:.2f} s | {rescues} "
                f"| {len(with_plan)} ({valid} valid, {proven} proven optimal) | {without} |"
            )
        print()
        print("| --stage-timeout | runs | slowest stage | answered by a rescue | plans | no plan (exit 1) |")
        print("|---|---|---|---|---|---|")
        print("\n".join(summary))


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or [2.0, 5.0])
