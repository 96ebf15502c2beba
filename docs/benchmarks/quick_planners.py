"""How often the quick planners reach a stage's lower bound, and what a stage then costs.

Usage (from the repository root):

    .venv/bin/python docs/benchmarks/quick_planners.py hints INSTANCE...
    .venv/bin/python docs/benchmarks/quick_planners.py after [replan|revise|tg|tc] INSTANCE...
    .venv/bin/python docs/benchmarks/quick_planners.py stages [replan|revise|tg|tc] INSTANCE...

``hints``: for stage 0 (MAPF) of each instance, the lower bound (largest distance), the
bottleneck bound (:mod:`dmapf.search.bounds`: agents queueing at a cut vertex) and the
horizon of each quick planner's plan (``prioritized``: cooperative A*; ``displace``: planned
agents stepping aside for those that find no way; ``lacam``: PIBT with
LaCAM's configuration search, ``lacam-latest`` with its other order of priority; the fast
backend's hint is the earliest of them), with its seconds, all run on every instance, under the
hint's limit; no clingo. Each plan is validated.

``after``: the quick planners alone on the stages after the events: stage 0 is solved as
usual, and each later stage's clingo search is skipped (the stage executes the quick plan, so
only the first event's stage is exactly the real one: experiment 2 has one event). One line per
such stage, each planner's horizon and seconds; then per map (the file name's first word) how
often cooperative A* reaches the lower bound, how often the displacing planner and PIBT/LaCAM,
which run when it does not, reach the bound or find an earlier plan, and the seconds each spent.

``stages``: the whole online run with the fast encoding (``tc`` is TC_W0), one line per stage:
its lower bound, the hint's horizon and each planner's (``-``: not run, as the others are not
when cooperative A* reaches the bound), the horizons it decided and the groundings (attempts)
it needed, its makespan and seconds. It wraps ``prioritized_hint``, the three planners and one
session method to count them, and changes nothing else. Bound each run from outside
(``timeout 120 ...``).
"""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dmapf.asp import fast
from dmapf.asp.fast import attempts as policy
from dmapf.asp.fast.graphs import Graphs, lower_bound
from dmapf.errors import BadInput
from dmapf.io import load_instance
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.model import AtGoal, Plan, Traversal
from dmapf.online import OnlineRun
from dmapf.search import bounds, displace, lacam, prioritized
from dmapf.validate import validate

METHODS = {
    "replan": MethodSpec(MethodName.REPLAN),
    "revise": MethodSpec(MethodName.REVISE),
    "tg": MethodSpec(MethodName.TUNNELS, TunnelImpl.TG, 0),
    "tc": MethodSpec(MethodName.TUNNELS, TunnelImpl.TC, 0),
}


def hints(path: str) -> None:
    """Stage 0 of ``path``: the lower bound and each quick planner's horizon."""
    instance = load_instance(path)
    graphs = Graphs(instance.grid, MethodSpec())
    agents = [graphs.stage_agent(a, a.start, instance.grid.obstacles, None, None) for a in instance.agents]
    lb, _ = lower_bound(0, agents)
    travellers = [bounds.Traveller(sa.graph.begin, sa.graph.goal, sa.dstart, sa.dgoal) for sa in agents]
    started = time.perf_counter()
    cut = bounds.bottleneck_bound(agents[0].graph.links, travellers, 0)
    cut_s = time.perf_counter() - started
    limit = policy.hint_limit(0, lb, 10 * lb + 100)
    s = instance.settings
    walkers = [
        prioritized.Walker(
            sa.agent.id, sa.graph.begin, sa.graph.goal, sa.graph.links, sa.graph.vertex, sa.dgoal
        )
        for sa in agents
    ]
    stay = s.at_goal is AtGoal.STAY
    out = [f"{path}: {len(agents)} agents, lower bound {lb}, bottleneck bound {cut} ({cut_s:.2f} s)"]
    planners: dict[str, Callable[..., dict[int, list[prioritized.Node]] | None]] = {
        "prioritized": prioritized.plan,
        "displace": displace.plan,
        "lacam": lacam.plan,
        "lacam-latest": functools.partial(lacam.plan, latest=True),
    }
    for name, planner in planners.items():
        started = time.perf_counter()
        paths = planner(walkers, 0, limit, stay=stay, following=s.following_conflicts, target=lb)
        took = time.perf_counter() - started
        h = None if paths is None else max(len(p) - 1 for p in paths.values())
        if paths is not None:  # every agent is on the grid at stage 0: its nodes are vertices
            plan = Plan.of(Traversal(w.id, 0, tuple(w.vertex[n] for n in paths[w.id])) for w in walkers)
            if not validate(instance, plan).ok:
                raise SystemExit(f"{path}: the {name} plan is not valid")
        out.append(f"{name} {h} ({took:.2f} s)")
    print(", ".join(out), flush=True)


def stages(kind: str, path: str) -> None:
    """The online run of ``path``: per stage its bound, hint, horizons, groundings and time."""
    counts: dict[str, Any] = {}
    hint_of = policy.prioritized_hint
    attempt_at, on_ladder = fast.FastSession._attempt_at, fast.FastSession._on_ladder

    def hint(*args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        out = hint_of(*args, **kwargs)
        counts.update(
            lb=args[4], hint=None if out is None else out.horizon, hint_s=time.perf_counter() - started
        )
        counts.update(groundings=0, horizons=set())
        shown = ", ".join(f"{name} {counts[name]}" for name in ("prioritized", "displace", "lacam"))
        counts.update(shown=shown, prioritized=None, displace="-", lacam="-")
        return out

    def attempt(self: fast.FastSession, h: int, *args: Any) -> Any:
        counts["groundings"] += 1
        counts["horizons"].add(h)
        return attempt_at(self, h, *args)

    def ladder(self: fast.FastSession, h: int, *args: Any) -> Any:  # a horizon on the ladder
        before = self._attempt
        out = on_ladder(self, h, *args)
        counts["groundings"] += self._attempt - before  # 1 when the ladder's window was new
        counts["horizons"].add(h)
        return out

    def recorded(name: str, planner: Any) -> Any:
        def run(walkers: Any, k: int, *args: Any, **kwargs: Any) -> Any:
            out = planner(walkers, k, *args, **kwargs)
            counts[name] = None if out is None else k + max((len(p) - 1 for p in out.values()), default=0)
            return out

        return run

    counts.update(prioritized=None, displace="-", lacam="-")
    policy.prioritized_hint = hint
    prioritized.plan = recorded("prioritized", prioritized.plan)
    displace.plan = recorded("displace", displace.plan)
    lacam.plan = recorded("lacam", lacam.plan)
    fast.FastSession._attempt_at = attempt  # type: ignore[method-assign,assignment]
    fast.FastSession._on_ladder = ladder  # type: ignore[method-assign,assignment]
    run = OnlineRun(load_instance(path), method=METHODS[kind])

    def show(rec: Any) -> None:
        print(
            f"{path} stage {rec.stage} at {rec.time}: {rec.status}, lower bound {counts.get('lb')},"
            f" hint {counts.get('hint')} ({counts.get('shown')}; {counts.get('hint_s', 0):.2f} s),"
            f" makespan {rec.makespan},"
            f" horizons {sorted(counts.get('horizons', ()))}, groundings {counts.get('groundings')},"
            f" total {rec.total_s:.2f} s",
            flush=True,
        )

    show(run.start())
    try:
        run.replay(show)
    except BadInput as exc:  # an event the executed plan cannot honour (SPEC section 1)
        print(f"refused: {exc}")


def after(kind: str, paths: list[str]) -> None:
    """The quick planners on the stages after the events of each of ``paths``, and a summary."""
    stage: dict[str, Any] = {}  # the hint of the stage in progress: its bound and planners' calls
    hint_of = policy.prioritized_hint

    def hint(*args: Any, **kwargs: Any) -> Any:
        raise_bound = args[9] if len(args) > 9 else None
        stage.update(lb=args[4], calls=[])

        def raised(bound: int) -> tuple[int, Any]:
            out = raise_bound(bound) if raise_bound is not None else (bound, None)
            stage["lb"] = out[0]
            return out

        call: Any = hint_of
        return call(*args[:9], raised if raise_bound is not None else None, **kwargs)

    def timed(name: str, planner: Any) -> Any:
        def run(walkers: Any, k: int, *args: Any, **kwargs: Any) -> Any:
            started = time.perf_counter()
            out = planner(walkers, k, *args, **kwargs)
            end = None if out is None else k + max((len(p) - 1 for p in out.values()), default=0)
            if "calls" in stage:  # only those of the hint (the entries kept free call them too)
                stage["calls"].append((name, time.perf_counter() - started, end))
            return out

        return run

    search = fast.FastSession._search

    def skipped(self: fast.FastSession, stage_: Any, prefix: Any, lb: int, *args: Any) -> Any:
        if stage_.index == 0:
            return search(self, stage_, prefix, lb, *args)
        return lb - 1, "the search is skipped (quick_planners.py after)"

    policy.prioritized_hint = hint
    prioritized.plan = timed("prioritized", prioritized.plan)
    displace.plan = timed("displace", displace.plan)
    lacam.plan = timed("lacam", lacam.plan)
    fast.FastSession._search = skipped  # type: ignore[method-assign,assignment]
    tally: dict[str, dict[str, float]] = {}

    def count(path: str) -> None:
        calls, lb = stage.pop("calls", None), stage.get("lb")
        if not calls or lb is None:
            return
        (_, a_s, a_end), rest = calls[0], calls[1:]
        shown = ", ".join(f"{name} {end} ({took:.2f} s)" for name, took, end in calls)
        print(f"{path}: lower bound {lb}: {shown}", flush=True)
        t = tally.setdefault(Path(path).name.split("-")[0], {})
        counted: list[tuple[str, float]] = [
            ("stages", 1),
            ("A* at the bound", a_end is not None and a_end <= lb),
            ("A* seconds", a_s),
        ]
        for name, label in (("displace", "displacing"), ("lacam", "LaCAM")):
            ran = [(took, end) for n, took, end in rest if n == name]
            counted += [
                (f"{label} runs", bool(ran)),
                (f"{label} at the bound", any(e is not None and e <= lb for _, e in ran)),
                (
                    f"{label} earlier than A*",
                    any(e is not None and (a_end is None or e < a_end) for _, e in ran),
                ),
                (f"{label} seconds", sum(took for took, _ in ran)),
            ]
        for key, value in counted:
            t[key] = t.get(key, 0) + value

    for path in paths:
        run = OnlineRun(load_instance(path), method=METHODS[kind])
        run.start()
        stage.clear()
        try:
            run.replay(functools.partial(lambda path, rec: count(path), path))
        except BadInput as exc:
            print(f"{path}: refused: {exc}")
    for name, t in sorted(tally.items()):
        shown = (
            f"{key} {value:.1f}" if "seconds" in key else f"{key} {int(value)}" for key, value in t.items()
        )
        print(f"{name}: " + ", ".join(shown))


def main(argv: list[str]) -> None:
    if len(argv) >= 2 and argv[0] == "hints":
        for path in argv[1:]:
            hints(path)
    elif len(argv) >= 3 and argv[0] == "after" and argv[1] in METHODS:
        after(argv[1], argv[2:])
    elif len(argv) >= 3 and argv[0] == "stages" and argv[1] in METHODS:
        for path in argv[2:]:
            stages(argv[1], path)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
