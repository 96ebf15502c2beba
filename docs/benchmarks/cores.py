"""Windows grown from unsatisfiable cores: an idea for the hard stages, measured and not adopted.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/cores.py off|double|full METHOD INSTANCE...

METHOD: one of the paper's column names (Replan, R&A, TG_W0, TC_W2, ...).

When a window that cuts something has no plan at a horizon, the fast backend grounds the next,
wider one (``asp/fast/attempts.py``): uniform delay bounds, then the full window. This script
tries instead to let the window grow only where the plan needs room. Every agent of an attempt
gets an external ``off(s,a,A)`` (the agent left out: no positions, no goal), and the attempt is
solved assuming every ``off`` false; when it has no plan, clingo's unsatisfiable core of those
assumptions names agents that have no plan together in their windows. The next attempt widens
only them: ``double`` doubles their delay bounds, ``full`` gives them their full windows (no
corridor either), the other agents keep theirs. A core whose agents all have their full windows
proves the horizon impossible. The windows grow while they have at most ``WORTH_SHARE`` of the
full window's units; then the full window decides, as without cores. ``off``: the same
program and assumptions, no widening (the fast backend as it is, to compare in one run).

It patches the step program's text, the solve call and the attempt policy of the fast backend at
run time (and turns off its ladder, asp/fast/ladder.py, as it was on 20 December, when this was
measured) and changes nothing in the package. One line per stage after an event: its horizons,
groundings, makespan, and its seconds (total, grounding, solving). Bound each run from outside
(``timeout 600 ...``).
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

import clingo

from dmapf.asp import control as ctlx
from dmapf.asp import fast
from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast import program
from dmapf.asp.fast.attempts import Attempt
from dmapf.errors import BadInput
from dmapf.experiments.paper import method_spec
from dmapf.io import load_instance
from dmapf.online import OnlineRun
from dmapf.status import Status


def step_with_off(text: str) -> str:
    """The step program with ``off(s,a,A)``: an agent's start and its goal need it false."""
    text = text.replace(
        "at(s,a,A,N,K) :- stagetime(s,K), cell(s,a,A,N,K), query(s,a).",
        "#external off(s,a,A) : delay(s,a,A,_).\n"
        "at(s,a,A,N,K) :- stagetime(s,K), cell(s,a,A,N,K), query(s,a), not off(s,a,A).",
    )
    text = text.replace("not at(s,a,A,N,h).", "not at(s,a,A,N,h), not off(s,a,A).")
    text = text.replace("not reached(s,a,A).", "not reached(s,a,A), not off(s,a,A).")
    assert text.count("off(s,a,A)") == 4, "the step program changed: update this script"
    return text


class Cores:
    """The patches, and what the last attempt learnt."""

    def __init__(self, grow: str) -> None:
        self.grow = grow
        self.current: tuple[Any, int, Attempt] | None = None  # session, attempt number, window
        self.core: list[int] | None = None
        self.stage: dict[str, Any] = {}

    def install(self) -> None:
        text = step_with_off(program.step_program())
        program.step_program = lambda: text  # type: ignore[assignment]
        names = (*program.ATTEMPT_PREDICATES, "off")
        program._ATTEMPT_NAME = re.compile(r"\b(" + "|".join(names) + r")\(")
        solve, attempt_at, worth = ctlx.solve, fast.FastSession._attempt_at, policy.worth_grounding
        cores = self

        def attempt(session: Any, h: int, window: Attempt, *args: Any, **kwargs: Any) -> Any:
            cores.current = (session, session._attempt + 1, window)
            cores.stage["groundings"] = cores.stage.get("groundings", 0) + 1
            cores.stage.setdefault("horizons", set()).add(h)
            try:
                return attempt_at(session, h, window, *args, **kwargs)
            finally:
                cores.current = None

        def solved(ctl: clingo.Control, deadline: Any, stats: Any, assumptions: Any = ()) -> Any:
            if cores.current is None or assumptions:
                return solve(ctl, deadline, stats, assumptions)
            session, n, window = cores.current
            s, a = clingo.Number(session._stage.index), clingo.Number(n)
            present = {}
            for i in window.delays:
                symbol = clingo.Function(program.renamed("off", n), [s, a, clingo.Number(i)])
                atom = ctl.symbolic_atoms[symbol]
                if atom is not None:
                    present[atom.literal] = (i, symbol)
            symbols: list[clingo.Symbol] = []

            def on_model(model: clingo.Model) -> None:
                symbols[:] = model.symbols(shown=True)

            started = time.perf_counter()
            assumed = [(symbol, False) for _, symbol in present.values()]
            with ctl.solve(assumptions=assumed, on_model=on_model, async_=True) as handle:
                handle.wait()  # these runs have no deadline
                result = handle.get()
                literals = list(handle.core()) if result.unsatisfiable else []
            stats.solve_s += time.perf_counter() - started
            stats.solve_calls += 1
            ctlx.record_statistics(ctl, stats)
            cores.core = sorted({present[abs(x)][0] for x in literals if abs(x) in present})
            return (Status.OK, symbols) if result.satisfiable else (Status.UNSAT, [])

        def ladder(
            tries: list[Attempt], size: Callable[[Attempt], int], fits: Callable[[int], bool]
        ) -> Iterator[tuple[Attempt, int]]:
            if cores.grow == "off":
                yield from worth(tries, size, fits)
                return
            last = tries[-1]
            full_delay = max(last.delays.values())
            for window, units in worth(tries, size, fits):
                cores.core = None
                yield window, units  # the session stops here when the window has a plan
                if window is last:
                    return
                if not (window.subset or window.spans) and cores.core:
                    break
            full_units = size(last)
            while cores.core:
                core = cores.core
                if all(window.delays[i] >= full_delay and i not in window.narrow for i in core):
                    return  # proven: the core's agents have no plan on their full windows
                delays, narrow = dict(window.delays), dict(window.narrow)
                for i in core:
                    narrow.pop(i, None)
                    grown = full_delay if cores.grow == "full" else max(2 * delays[i], policy.FIRST_DELAY)
                    delays[i] = min(full_delay, grown)
                window = Attempt(delays, narrow)
                units = size(window)
                if window.cuts_nothing(full_delay) or (
                    fits(full_units) and units > policy.WORTH_SHARE * full_units
                ):
                    break
                cores.core = None
                yield window, units
            yield last, full_units

        ctlx.solve = solved  # type: ignore[assignment]
        fast.FastSession._attempt_at = attempt  # type: ignore[method-assign,assignment]
        policy.worth_grounding = ladder  # type: ignore[assignment]
        # every horizon on its own windows, as when this was measured (before asp/fast/ladder.py)
        fast.FastSession._ladder_top = lambda *_: None  # type: ignore[method-assign,assignment]


def run(grow: str, kind: str, path: str, cores: Cores) -> None:
    online = OnlineRun(load_instance(path), method=method_spec(kind))
    online.start()

    def show(rec: Any) -> None:
        print(
            f"{path} [{grow}] stage {rec.stage} at {rec.time}: {rec.status}, makespan {rec.makespan},"
            f" optimal {rec.optimal}, horizons {sorted(cores.stage.get('horizons', ()))},"
            f" groundings {cores.stage.get('groundings')}, total {rec.total_s:.1f} s"
            f" (grounding {rec.ground_s:.1f}, solving {rec.solve_s:.1f})",
            flush=True,
        )
        cores.stage.clear()

    cores.stage.clear()
    try:
        online.replay(show)
    except BadInput as exc:
        print(f"refused: {exc}")


def main(argv: list[str]) -> None:
    if len(argv) < 3 or argv[0] not in ("off", "double", "full"):
        sys.exit(__doc__)
    cores = Cores(argv[0])
    cores.install()
    for path in argv[2:]:
        run(argv[0], argv[1], path, cores)


if __name__ == "__main__":
    main(sys.argv[1:])
