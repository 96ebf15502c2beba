"""Each stage's attempts of the fast encoding: where a stage's time goes.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/attempts.py INSTANCE [replan|revise|tg|tc] [WIDTH]

Runs the online framework on INSTANCE with the fast encoding and prints, for every stage, the
prioritized plan's horizon (the hint; ``None`` when it found no plan) and the time it took, then
one line per attempt: its horizon, the range of its per-agent delay bounds, how many agents are
kept in corridors or on the hint's spans, the answer, and the attempt's grounding and total
seconds; and one line per horizon decided on the ladder (asp/fast/ladder.py): the ladder's
horizon, whether its window was grounded for it, the answer and the seconds. It wraps
:meth:`dmapf.asp.fast.FastSession._attempt_at`, ``_on_ladder`` and
:func:`dmapf.asp.fast.attempts.prioritized_hint` to time them and changes nothing else.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import clingo

from dmapf.asp.control import Part
from dmapf.asp.fast import FastSession
from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.graphs import StageAgent
from dmapf.asp.session import SolveStats
from dmapf.errors import BadInput
from dmapf.io import load_instance
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.model import AgentId, Grid, Plan, Settings
from dmapf.online import OnlineRun, StageRecord
from dmapf.search.prioritized import Node
from dmapf.status import Status

_attempt_at, _on_ladder = FastSession._attempt_at, FastSession._on_ladder
_prioritized_hint = policy.prioritized_hint


def attempt_at(
    self: FastSession,
    h: int,
    attempt: policy.Attempt,
    units: int,
    deadline: float | None,
    stats: SolveStats,
    extra: Callable[[int], list[Part]] | None = None,
    solve_until: Callable[[float], float | None] | None = None,
) -> tuple[Status, list[clingo.Symbol]]:
    started, ground = time.perf_counter(), stats.ground_s
    out = _attempt_at(self, h, attempt, units, deadline, stats, extra, solve_until)
    s = self._stage.index if self._stage is not None else "?"
    d = sorted(attempt.delays.values())
    took = time.perf_counter() - started
    print(
        f"  stage {s} h={h} delays {d[0]}..{d[-1]} corridors {len(attempt.narrow)} spans {len(attempt.spans)}"
        f" ({units} units) -> {out[0].value}, ground {stats.ground_s - ground:.2f} s, total {took:.2f} s"
    )
    return out


def on_ladder(
    self: FastSession, h: int, top: int, deadline: float | None, stats: SolveStats, units: int | None = None
) -> tuple[Status, list[clingo.Symbol]]:
    started, ground, before = time.perf_counter(), stats.ground_s, self._attempt
    out = _on_ladder(self, h, top, deadline, stats, units)
    s = self._stage.index if self._stage is not None else "?"
    new = " (its window grounded now)" if self._attempt > before else ""
    print(
        f"  stage {s} h={h} on the ladder at {top}{new} -> {out[0].value},"
        f" ground {stats.ground_s - ground:.2f} s, total {time.perf_counter() - started:.2f} s"
    )
    return out


def prioritized_hint(
    grid: Grid,
    settings: Settings,
    k: int,
    agents: list[StageAgent],
    lb: int,
    limit: int,
    first: int,
    last_plan: Plan | None,
    limits: policy.QuickLimits,
    raise_bound: Callable[[int], tuple[int, dict[AgentId, list[Node]] | None]] | None = None,
    displacing: bool = True,
) -> policy.Hint | None:
    started = time.perf_counter()
    out = _prioritized_hint(
        grid, settings, k, agents, lb, limit, first, last_plan, limits, raise_bound, displacing
    )
    horizon = None if out is None else out.horizon
    print(f"  time {k}: lower bound {lb}, prioritized plan {horizon} ({time.perf_counter() - started:.2f} s)")
    return out


def main(argv: list[str]) -> None:
    if not argv:
        sys.exit("usage: attempts.py INSTANCE [replan|revise|tg|tc] [WIDTH]")
    kind = argv[1] if len(argv) > 1 else "replan"
    width = int(argv[2]) if len(argv) > 2 else 0
    method = {
        "replan": MethodSpec(MethodName.REPLAN),
        "revise": MethodSpec(MethodName.REVISE),
        "tg": MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, width),
        "tc": MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, width),
    }[kind]
    FastSession._attempt_at = attempt_at  # type: ignore[method-assign]
    FastSession._on_ladder = on_ladder  # type: ignore[method-assign]
    policy.prioritized_hint = prioritized_hint  # the session calls it through the module
    try:
        instance = load_instance(argv[0])
    except BadInput as exc:  # one line naming the file and the problem, exit 2
        print(f"attempts.py: {exc}", file=sys.stderr)
        sys.exit(2)
    run = OnlineRun(instance, method=method)

    def show(rec: StageRecord) -> None:
        print(f"stage {rec.stage} at time {rec.time}: {rec.status}, makespan {rec.makespan}, ", end="")
        print(f"total {rec.total_s:.2f} s")

    show(run.start())
    try:
        run.replay(show)
    except BadInput as exc:  # an event the executed plan cannot honour (docs/semantics.md, section 9)
        print(f"refused: {exc}")


if __name__ == "__main__":
    main(sys.argv[1:])
