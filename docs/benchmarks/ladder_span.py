"""The ladder's span, measured: each stage's seconds with the ladder LADDER_SPAN horizons up.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/ladder_span.py SPAN METHOD INSTANCE [--no-prune]

SPAN: how many horizons above the horizon being decided the ladder's window is grounded
(``asp/fast/ladder.py``, LADDER_SPAN; the default is 1); 0 runs the search without the ladder,
every horizon on its own windows. METHOD is one of the paper's column names (Replan, R&A,
TG_W0, TC_W2, ...). ``--no-prune`` drops the rung's second constraint (no agent on a cell from
which its goal is out of reach), to measure what it saves. One line per stage: its makespan,
whether it was proven, the horizons decided and its seconds (total, grounding, solving); then
whether the executed plan is valid. It sets the constant and patches the fast backend at run
time, and changes nothing in the package. The numbers of docs/benchmarks.md, "The ladder", come
from it.
"""

from __future__ import annotations

import sys

from dmapf.asp.fast import ladder
from dmapf.asp.fast import session as fast_session
from dmapf.experiments.paper import method_spec
from dmapf.io import load_instance
from dmapf.online import OnlineRun
from dmapf.validate import validate

PRUNING = ":- by(s,a,l), at(s,a,A,N,T), dd(s,A,N,_,G), G > 0, T+G > l."


def main(argv: list[str]) -> None:
    prune = "--no-prune" not in argv
    args = [a for a in argv if a != "--no-prune"]
    if len(args) != 3 or not args[0].isdigit():
        sys.exit(__doc__)
    span = int(args[0])
    if span == 0:
        fast_session.FastSession._ladder_top = lambda *_: None  # type: ignore[method-assign,assignment]
    else:
        fast_session.LADDER_SPAN = span  # type: ignore[attr-defined]  # the name the session reads
    if not prune:
        text = ladder.ladder_program()
        if PRUNING not in text:
            sys.exit("ladder_span.py: the rung's pruning constraint is not in fast.lp as expected")
        pruned = text.replace(PRUNING, "")

        def unpruned() -> str:
            return pruned

        ladder.ladder_program = unpruned  # type: ignore[assignment]
    instance = load_instance(args[2])
    run = OnlineRun(instance, method=method_spec(args[1]))
    run.start()
    run.replay()
    for r in run.stages:
        proven = "proven" if r.optimal else "not proven"
        print(
            f"stage {r.stage} at {r.time}: {r.status.value}, makespan {r.makespan} ({proven}), horizons "
            f"{r.horizons}, {r.total_s:.2f} s (grounding {r.ground_s:.2f} s, solving {r.solve_s:.2f} s)"
        )
    report = validate(instance, run.plan) if run.plan is not None else None
    print("plan valid" if report is not None and report.ok else "no valid plan")


if __name__ == "__main__":
    main(sys.argv[1:])
