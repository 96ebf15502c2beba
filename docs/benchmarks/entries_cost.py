"""What the entries tie-break costs: the time its quick planners and its clingo attempt take.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/entries_cost.py

Imports the authors' instances (``dmapf import-tplp``) into a temporary folder and runs each of
experiment 1's instances with Replan, R&A, TC_W0, TG_W0 and TC_W20 in this process
(``OnlineRun``, limit 200 s per run, as ``dmapf experiment``). It wraps
``entries.keep_entries_free`` (the quick planners' search for a plan with the entries free) and
``FastSession._entries_attempt`` (the clingo attempt on the full window) to time them, changes
nothing else, and prints the runs' seconds, each part's seconds, calls and plans found, and the attempt's
grounding and solving seconds
(docs/benchmarks.md, "The entries tie-break bounded").
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dmapf.asp.fast import entries, session
from dmapf.io import load_instance
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.online import OnlineRun

SOURCE = Path("src/dmapf/data/benchmarks/dmapf-tplp2025")
METHODS = [
    MethodSpec(MethodName.REPLAN),
    MethodSpec(MethodName.REVISE),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 0),
    MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 20),
]
TIMEOUT = 200.0


def timed(f: Callable[..., Any], into: list[tuple[float, bool]]) -> Callable[..., Any]:
    """``f``, adding the seconds of each call and whether it found a plan to ``into``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        found = f(*args, **kwargs)
        into.append((time.perf_counter() - start, found is not None))
        return found

    return wrapper


def line(name: str, calls: list[tuple[float, bool]]) -> str:
    found = sum(ok for _, ok in calls)
    return f"entries, {name}: {sum(t for t, _ in calls):.1f} s in {len(calls)} calls, {found} found a plan"


def split(f: Callable[..., Any], into: list[tuple[float, float]]) -> Callable[..., Any]:
    """``FastSession._entries_attempt``, adding the grounding and solving seconds of each call
    (from its ``stats`` argument, the stage's) to ``into``."""

    def wrapper(self: Any, stage: Any, prefix: Any, h: int, deadline: Any, stats: Any, *rest: Any) -> Any:
        ground, solve = stats.ground_s, stats.solve_s
        try:
            return f(self, stage, prefix, h, deadline, stats, *rest)
        finally:
            into.append((stats.ground_s - ground, stats.solve_s - solve))

    return wrapper


def main() -> int:
    quick: list[tuple[float, bool]] = []
    attempt: list[tuple[float, bool]] = []
    parts: list[tuple[float, float]] = []
    entries.keep_entries_free = timed(entries.keep_entries_free, quick)  # type: ignore[method-assign]
    clingo_attempt = split(session.FastSession._entries_attempt, parts)
    session.FastSession._entries_attempt = timed(clingo_attempt, attempt)  # type: ignore[method-assign]
    total = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "tplp"
        command = [sys.executable, "-m", "dmapf", "import-tplp", str(SOURCE), "-o", str(folder)]
        subprocess.run(command, check=True, capture_output=True)
        for path in sorted((folder / "exp1").glob("g*-instance*.yaml")):
            instance = load_instance(path)
            for method in METHODS:
                start = time.perf_counter()
                run = OnlineRun(instance, method=method, timeout=TIMEOUT)
                run.start()
                run.replay()
                total += time.perf_counter() - start
    print(f"runs: {total:.1f} s")
    print(line("quick planners", quick))
    ground, solve = sum(g for g, _ in parts), sum(s for _, s in parts)
    print(line("clingo attempt", attempt))
    print(f"  of which grounding {ground:.1f} s, solving {solve:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
