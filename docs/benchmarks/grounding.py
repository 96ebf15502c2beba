"""What grounding a window takes, against what the budget estimates before it starts.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/grounding.py

Runs ``dmapf -v solve`` on CASES, one at a time, in a child process each, and reads the
session's log line of every attempt that grounds a window of the whole team (a subset's window
is shaped otherwise and does not teach the budget, :mod:`dmapf.asp.fast.session`): its units and
its grounding seconds. Each row sets them beside :class:`dmapf.asp.limits.Budget`'s estimate at
its rates before any run has raised them (without the safety factor, at no load), and the ratio
of the measured time to that estimate; the budget refuses a grounding whose estimate times
``SAFETY`` exceeds what is left, so a ratio under ``SAFETY`` means the estimate was on the safe
side (docs/benchmarks.md, "Grounding a window faster").
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

from dmapf.asp import limits
from dmapf.asp.fast.attempts import grounding_seconds

TC_W0 = ("--method", "tunnels", "--tunnels", "tc", "--width", "0")
SOURCE = Path("src/dmapf/data/benchmarks/dmapf-tplp2025")
MOVINGAI = Path("src/dmapf/data/benchmarks/movingai")
# (label, how the instance is made, the method's options, the command's --timeout)
CASES: list[tuple[str, tuple[str, ...], tuple[str, ...], str]] = [
    ("exp1 g5-instance4 TC_W0", ("tplp", "exp1/g5-instance4.yaml"), TC_W0, "120"),
    ("exp1 g5-instance4 R&A", ("tplp", "exp1/g5-instance4.yaml"), ("--method", "revise"), "120"),
    ("exp2 room-i3-input2 TC_W0", ("tplp", "exp2/room-i3-input2.yaml"), TC_W0, "120"),
    ("exp2 room-i2-input1 TC_W0", ("tplp", "exp2/room-i2-input1.yaml"), TC_W0, "120"),
    ("room-32-32-4, 140 agents", ("movingai", "room-32-32-4", "140"), ("--method", "replan"), "60"),
    ("random-32-32-10, 264 agents", ("movingai", "random-32-32-10", "264"), ("--method", "replan"), "60"),
    ("room-32-32-4, 200 agents", ("movingai", "room-32-32-4", "200"), ("--method", "replan"), "60"),
    ("maze-32-32-2, 140 agents", ("movingai", "maze-32-32-2", "140"), ("--method", "replan"), "60"),
]
LINE = re.compile(
    r"stage (\d+), attempt (\d+) at horizon (\d+)(?: grounded)?: (\d+) units, (?:grounding )?([\d.]+) s"
)
DMAPF = [sys.executable, "-m", "dmapf"]


def instance(how: tuple[str, ...], work: Path) -> Path:
    """The case's instance file: one of the authors' (imported once), or the first N agents of a
    MovingAI scenario."""
    if how[0] == "tplp":
        folder = work / "tplp"
        if not folder.exists():
            run = [*DMAPF, "import-tplp", str(SOURCE), "-o", str(folder)]
            subprocess.run(run, check=True, capture_output=True)
        return folder / how[1]
    name, agents = how[1], how[2]
    out = work / f"{name}-{agents}.yaml"
    scen = MOVINGAI / "scen" / f"{name}-random-1.scen"
    run = [
        *DMAPF,
        "instance",
        str(MOVINGAI / "maps" / f"{name}.map"),
        str(scen),
        "-k",
        agents,
        "-o",
        str(out),
    ]
    subprocess.run(run, check=True, capture_output=True)
    return out


def groundings(log: str) -> list[tuple[str, str, str, int, float]]:
    """Stage, attempt, horizon, units and seconds of each grounding of the whole team's window
    in a ``dmapf -v`` log, from LEARN_MIN_UNITS units on (smaller ones are dominated by the fixed
    cost, and the budget does not learn from them)."""
    out = []
    for line in log.splitlines():
        m = LINE.search(line)  # a subset's window does not match: "(2 of 40 agents)" before ":"
        if m is not None and int(m.group(4)) >= limits.LEARN_MIN_UNITS:
            out.append((m.group(1), m.group(2), m.group(3), int(m.group(4)), float(m.group(5))))
    return out


def main() -> int:
    print("| case | stage | attempt | horizon | units | grounding s | estimate s | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for label, how, method, timeout in CASES:
            path = instance(how, work)
            command = [*DMAPF, "-v", "solve", str(path), *method, "--timeout", timeout]
            command += ["-o", str(work / "plan.json"), "--force"]
            done = subprocess.run(command, capture_output=True, text=True, check=False)
            for s, n, h, units, seconds in groundings(done.stderr):
                guess = grounding_seconds(units)
                worst = max(worst, seconds / guess)
                cells = (s, n, h, f"{units:,}", f"{seconds:.2f}", f"{guess:.2f}", f"{seconds / guess:.2f}")
                print(f"| {label} | " + " | ".join(cells) + " |")
    print(
        f"\nlargest ratio of measured to estimated: {worst:.2f} (the budget's safety factor: {limits.SAFETY})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
