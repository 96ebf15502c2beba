"""One ground window for several horizons: a measurement for the next step of the horizon search.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/reuse_horizons.py fresh|reuse METHOD INSTANCE H L1,L2,...

METHOD is one of the paper's column names (Replan, R&A, TG_W0, TC_W2, ...). Stage 0 is solved
as usual; then, at the stage after the first event, in place of the fast backend's search:

- ``fresh`` grounds and solves the full window of each horizon L1, L2, ... and H, one after the
  other, as the search does when no narrower window decides them;
- ``reuse`` grounds the full window of H once, adds an external ``by(L)`` per lower horizon
  with the constraint that every agent is at its goal at L, and solves it with each ``by(L)``
  switched on in turn (lowest first), then with none. A plan of the window of H that has every
  agent at its goal at L is a plan of horizon L (stay mode: the agents wait there), so each
  answer is the one of the horizon's own window. (The externals are switched by
  ``assign_external``: an external is false until assigned, and a solve assuming it true has
  no model.)

The fast backend's search now does this itself (asp/fast/ladder.py, "the ladder", with one more
constraint per rung: no agent on a cell from which its goal is out of reach by L); this script
keeps the measurement that led there, on the plain rung. One line per grounding and per solve,
with its seconds. It patches the fast backend at run
time and changes nothing in the package. Bound each run from outside (``timeout 600 ...``).
"""

from __future__ import annotations

import contextlib
import sys
from typing import Any

import clingo

from dmapf.asp import control as ctlx
from dmapf.asp import fast
from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast import facts
from dmapf.asp.fast.attempts import Attempt
from dmapf.asp.session import SolveStats
from dmapf.experiments.paper import method_spec
from dmapf.io import load_instance
from dmapf.model import AtGoal
from dmapf.online import OnlineRun
from dmapf.status import Status


class Done(Exception):
    """The measurement is over: the run stops here."""


def measure(mode: str, high: int, lows: list[int]) -> None:
    """Patch the fast backend: the stage after the first event is measured, then the run stops."""
    search, solve = fast.FastSession._search, ctlx.solve
    grounding_only = [False]

    def solved(*args: Any, **kwargs: Any) -> Any:
        return (Status.UNSAT, []) if grounding_only[0] else solve(*args, **kwargs)

    def full(stage: Any, h: int) -> Attempt:
        bound = policy.full_delay(stage, h)
        return Attempt({i: bound for i in stage.agents})

    def measured(session: fast.FastSession, stage: Any, *args: Any) -> Any:
        if stage.index == 0:
            return search(session, stage, *args)
        if session.settings.at_goal is not AtGoal.STAY:
            sys.exit("reuse_horizons.py: stay mode only (the agents wait at their goals)")
        if mode == "fresh":
            for h in [*lows, high]:
                stats = SolveStats()
                window = full(stage, h)
                status, _ = session._attempt_at(h, window, facts.window_size(stage, window, h), None, stats)
                took = f"grounding {stats.ground_s:.1f} s, solving {stats.solve_s:.1f} s"
                print(f"window at {h}: {status.value}, {took}", flush=True)
            raise Done
        stats = SolveStats()
        window = full(stage, high)
        grounding_only[0] = True  # ground the attempt, but do not solve it yet
        session._attempt_at(high, window, facts.window_size(stage, window, high), None, stats)
        grounding_only[0] = False
        n, s = session._attempt, stage.index
        at, delay = (f"{p}_{n}" for p in ("at", "delay"))
        program = " ".join(
            f"#external by({low}). :- by({low}), query({s},{n}), {delay}({s},{n},A,_), goal({s},A,N), "
            f"not {at}({s},{n},A,N,{low})."
            for low in lows
        )
        session.control.add(f"by{n}", [], program)
        ctlx.ground(session.control, [(f"by{n}", [])], stats)
        print(f"window at {high}: grounding {stats.ground_s:.1f} s", flush=True)
        for low in [*lows, None]:
            for x in lows:
                session.control.assign_external(clingo.Function("by", [clingo.Number(x)]), x == low)
            stats = SolveStats()
            status, _ = solve(session.control, None, stats)
            which = f"every agent at its goal at {low}" if low is not None else "no other constraint"
            print(f"  solved with {which}: {status.value}, {stats.solve_s:.1f} s", flush=True)
        raise Done

    ctlx.solve = solved  # type: ignore[assignment]
    fast.FastSession._search = measured  # type: ignore[method-assign,assignment]


def main(argv: list[str]) -> None:
    numbers = argv[4].split(",") if len(argv) == 5 else []
    if len(argv) != 5 or argv[0] not in ("fresh", "reuse") or not argv[3].isdigit():
        sys.exit(__doc__)
    if not numbers or not all(x.isdigit() for x in numbers) or max(map(int, numbers)) >= int(argv[3]):
        sys.exit("reuse_horizons.py: L1,L2,... must be horizons below H")
    measure(argv[0], int(argv[3]), sorted(int(x) for x in numbers))
    online = OnlineRun(load_instance(argv[2]), method=method_spec(argv[1]))
    online.start()
    with contextlib.suppress(Done):
        online.replay()


if __name__ == "__main__":
    main(sys.argv[1:])
