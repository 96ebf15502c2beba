"""``dmapf bench``: the ``paper`` and ``fast`` encodings side by side, in one run, as markdown tables.

- ``mapf``: the initial MAPF solve (stage 0) on the authors' empty-grid bases (Base-1, Base-2 of
  each group), then on MovingAI maps at full size with the first N agents of a random scenario,
  N growing until a run exceeds the time limit;
- ``dmapf``: every stage of the authors' experiment-1 instances, for each method against its
  ``paper`` formulation;
- ``config``: the fast encoding's stage 0 on the bases under each clingo ``--configuration``.

Times are wall-clock seconds from clingo calls (ground_s, solve_s) and around each stage
(total_s); the ratio is paper total / fast total of the same stage, measured in the same run.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from dmapf.errors import BadInput
from dmapf.experiments.harness import outer_limit, play, run_in_child
from dmapf.methods.spec import MethodSpec
from dmapf.model import Instance
from dmapf.online import StageRecord
from dmapf.status import Status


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
        if p is None or f is None or p.status != Status.OK or f.status != Status.OK or f.total_s <= 0:
            return None
        return p.total_s / f.total_s


def _cell(r: StageRecord | None) -> str:
    if r is None:
        return "-"
    if r.status != Status.OK:
        return str(r.status)
    return f"{r.ground_s:.2f} / {r.solve_s:.2f} / {r.total_s:.2f}"


def _makespan(r: StageRecord | None) -> str:
    """The stage's makespan; one not proven optimal (a limit came first) with its lower bound."""
    if r is None or r.status != Status.OK:
        return "-"
    return str(r.makespan) if r.optimal else f"{r.makespan} (not proven, lower bound {r.lower_bound})"


def header() -> list[str]:
    return [
        "| instance | agents | method | stage | makespan paper / fast | paper ground / solve / total s "
        "| fast ground / solve / total s | ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]


def line(row: Row) -> str:
    p, f = row.paper, row.fast
    ms = f"{_makespan(p)} / {_makespan(f)}"
    ratio = row.ratio()
    rs = f"{ratio:.1f}x" if ratio is not None else ""
    return (
        f"| {row.name} | {row.agents} | {row.method} | {row.stage} | {ms} | {_cell(p)} | {_cell(f)} | {rs} |"
    )


def summary(rows: Iterable[Row]) -> str:
    """The median, least and largest ratio over the stages both encodings solved; with D-MAPF
    stages among them, the same for the MAPF stages, the D-MAPF stages, and each method's."""
    rows = list(rows)
    ratios = [r for row in rows if (r := row.ratio()) is not None]
    if not ratios:
        return "no stage solved by both encodings"
    lines = [f"median ratio paper/fast (total_s): {_spread(ratios)}"]
    if any(row.stage > 0 for row in rows):
        groups: dict[str, list[float]] = {"MAPF stages": [], "D-MAPF stages": []}
        for row in rows:
            if (r := row.ratio()) is not None:
                groups["MAPF stages" if row.stage == 0 else "D-MAPF stages"].append(r)
                if row.stage > 0:
                    groups.setdefault(f"D-MAPF stages, {row.method}", []).append(r)
        lines += [f"{name}: {_spread(rs)}" for name, rs in groups.items() if rs]
    return "\n".join(lines)


def _spread(ratios: list[float]) -> str:
    return (
        f"{statistics.median(ratios):.1f}x over {len(ratios)} stages "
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
    """Run ``inst`` with each encoding, one after the other; one row per stage."""
    results: dict[str, list[StageRecord]] = {}
    target = inst.without_events() if initial_only else inst
    for enc in encodings:
        results[enc] = bounded_stages(target, method, enc, timeout)
    n = max(len(r) for r in results.values())
    rows = []
    for i in range(n):
        agents = len(target.agents) + sum(len(e.join) for e in target.events[:i])
        paper, fast = (_stage(results.get(enc), i) for enc in ("paper", "fast"))
        rows.append(Row(name, agents, method.label(), i, paper, fast))
    return rows


def bounded_stages(
    inst: Instance, method: MethodSpec, encoding: str, timeout: float, solver_args: tuple[str, ...] = ()
) -> list[StageRecord]:
    """The stages of one online run, made in a child process killed at the outer limit
    (:mod:`dmapf.experiments.harness`). A run that did not end by itself ends with a record for
    the stage it was in: ``timeout`` (killed), ``error`` (crashed) or ``refused`` (an event the
    executed plan cannot honour, with its message)."""
    child = run_in_child(_stages, (inst, method, encoding, timeout, solver_args), outer_limit(timeout))
    stages: list[StageRecord] = child.items
    n = len(stages)
    if child.status is not None:
        stages.append(
            StageRecord(
                stage=n, time=-1, method=method.name.value, status=child.status, message=child.message
            )
        )
    elif child.result:
        time_ = inst.events[n - 1].time if 0 < n <= len(inst.events) else -1
        stages.append(
            StageRecord(
                stage=n, time=time_, method=method.name.value, status=Status.REFUSED, message=child.result
            )
        )
    return stages


def _stages(
    inst: Instance,
    method: MethodSpec,
    encoding: str,
    timeout: float,
    solver_args: tuple[str, ...],
    emit: Callable[[StageRecord], None],
) -> str:
    """The child of :func:`bounded_stages`: each stage record as it is made; the message of a
    refused event ("" if none)."""
    return play(inst, method, encoding, timeout, emit, solver_args).refused


def _stage(result: list[StageRecord] | None, i: int) -> StageRecord | None:
    return result[i] if result is not None and i < len(result) else None


def movingai_series(
    map_path: Path, scen_path: Path, *, start: int, step: int, limit: float, stop: int, paper_up_to: int
) -> Iterator[Row]:
    """The first N agents of ``scen_path`` on ``map_path``, N = start, start+step, ... until a
    fast run exceeds ``limit`` seconds, fails, or answers a plan it could not prove optimal by
    its limit (the paper encoding only while N <= paper_up_to)."""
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
        if f is None or f.status != Status.OK or not f.optimal or f.total_s > limit:
            return
        n += step


def configurations_table(
    bases: list[tuple[str, Instance]], configurations: list[str], timeout: float
) -> Iterator[str]:
    """Stage 0 of each base with the fast encoding under each clingo ``--configuration``: solve
    seconds per cell (ground seconds do not depend on it), then each configuration's median and
    its ratio to the first one's."""
    yield "| base | makespan | " + " | ".join(f"{c} solve s" for c in configurations) + " |"
    yield "|---|---|" + "---|" * len(configurations)
    solve: dict[str, list[float]] = {c: [] for c in configurations}
    for name, inst in bases:
        cells: list[str] = []
        makespans: set[int] = set()
        for c in configurations:
            (rec, *_) = bounded_stages(
                inst.without_events(), MethodSpec(), "fast", timeout, (f"--configuration={c}",)
            )
            if rec.status == Status.OK and rec.makespan is not None:
                solve[c].append(rec.solve_s)
                makespans.add(rec.makespan)
                cells.append(f"{rec.solve_s:.2f}")
            else:
                cells.append(rec.status)
        yield f"| {name} | {'/'.join(str(m) for m in sorted(makespans)) or '-'} | " + " | ".join(cells) + " |"
    first = statistics.median(solve[configurations[0]]) if solve[configurations[0]] else None
    medians = []
    for c in configurations:
        if not solve[c]:
            medians.append("-")
            continue
        m = statistics.median(solve[c])
        medians.append(f"{m:.2f}" + (f" ({m / first:.2f}x)" if first else ""))
    yield "| median (ratio to the first) | | " + " | ".join(medians) + " |"
