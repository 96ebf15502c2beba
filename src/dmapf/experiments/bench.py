"""``dmapf bench``: the ``paper`` and ``fast`` encodings side by side, in one run, as markdown tables.

- ``mapf``: the initial MAPF solve (stage 0) on the authors' empty-grid bases (Base-1, Base-2 of
  each group), then on MovingAI maps at full size with the first N agents of a random scenario,
  N growing until a run exceeds the time limit;
- ``dmapf``: every stage of the authors' experiment-1 instances, for each method against its
  ``paper`` formulation.

Times are wall-clock seconds from clingo calls (ground_s, solve_s) and around each stage
(total_s); the ratio is paper total / fast total of the same stage, measured in the same run.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from dmapf.asp.session import MethodSpec, Status
from dmapf.errors import BadInput
from dmapf.model import Instance
from dmapf.online import RunResult, StageRecord, run

Echo = Callable[[str], None]


@dataclass
class Row:
    name: str
    agents: int
    method: str
    stage: int
    paper: StageRecord | None
    fast: StageRecord | None

    def ratio(self) -> float | None:
        p, f = self.paper, self.fast
        if p is None or f is None or p.status != "ok" or f.status != "ok" or f.total_s <= 0:
            return None
        return p.total_s / f.total_s


def _cell(r: StageRecord | None) -> str:
    if r is None:
        return "-"
    if r.status != "ok":
        return r.status
    return f"{r.ground_s:.2f} / {r.solve_s:.2f} / {r.total_s:.2f}"


def header() -> list[str]:
    return [
        "| instance | agents | method | stage | makespan paper / fast | paper ground / solve / total s "
        "| fast ground / solve / total s | ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]


def line(row: Row) -> str:
    p, f = row.paper, row.fast
    ms = f"{p.makespan if p and p.status == 'ok' else '-'} / {f.makespan if f and f.status == 'ok' else '-'}"
    ratio = row.ratio()
    rs = f"{ratio:.1f}x" if ratio is not None else ""
    return (
        f"| {row.name} | {row.agents} | {row.method} | {row.stage} | {ms} | {_cell(p)} | {_cell(f)} | {rs} |"
    )


def summary(rows: Iterable[Row]) -> str:
    ratios = [r for row in rows if (r := row.ratio()) is not None]
    if not ratios:
        return "no stage solved by both encodings"
    return (
        f"median ratio paper/fast (total_s): {statistics.median(ratios):.1f}x over {len(ratios)} stages "
        f"(min {min(ratios):.1f}x, max {max(ratios):.1f}x)"
    )


def compare(
    name: str,
    inst: Instance,
    method: MethodSpec,
    timeout: float,
    encodings: tuple[str, ...] = ("paper", "fast"),
    initial_only: bool = False,
) -> list[Row]:
    """Run ``inst`` with each encoding; one row per stage."""
    results: dict[str, RunResult] = {}
    target = inst.without_events() if initial_only else inst
    for enc in encodings:
        results[enc] = run(target, method=method, encoding=enc, timeout=timeout)
    n = max(len(r.stages) for r in results.values())
    rows = []
    for i in range(n):
        agents = len(target.agents) + sum(len(e.join) for e in target.events[:i])
        paper, fast = (_stage(results.get(enc), i) for enc in ("paper", "fast"))
        rows.append(Row(name, agents, method.label(), i, paper, fast))
    return rows


def _stage(result: RunResult | None, i: int) -> StageRecord | None:
    return result.stages[i] if result is not None and i < len(result.stages) else None


def movingai_series(
    map_path: Path, scen_path: Path, *, start: int, step: int, limit: float, stop: int, paper_up_to: int
) -> Iterator[Row]:
    """The first N agents of ``scen_path`` on ``map_path``, N = start, start+step, ... until a
    fast run exceeds ``limit`` seconds or fails (the paper encoding only while N <= paper_up_to)."""
    from dmapf.io.movingai import instance_from_scenario

    n = start
    while n <= stop:
        try:
            inst = instance_from_scenario(map_path, scen_path, n)
        except BadInput:
            return
        encodings = ("paper", "fast") if n <= paper_up_to else ("fast",)
        rows = compare(f"{map_path.stem} ({scen_path.stem})", inst, MethodSpec(), limit, encodings)
        row = rows[0]
        yield row
        f = row.fast
        if f is None or f.status != Status.OK.value or f.total_s > limit:
            return
        n += step
