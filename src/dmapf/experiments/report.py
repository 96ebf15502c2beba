"""``dmapf report DIR``: the paper's tables and figure regenerated from ``DIR/results.jsonl``.

``DIR/report.md`` holds, per experiment found in the results:

* experiment 1, per group (appendix C): one row per MAPF base (stage 0, the mean over the runs
  that share it) and per D-MAPF stage of each instance; the makespan, then per method
  ``total / solve / ground`` seconds;
* experiment 1, per setup: the figure's averages (grounding and solving, summed over a run's
  stages, averaged over the setup's instances);
* experiment 2, Table 3: the average run time (all stages) per map and method;
* experiment 2, Table 2: per instance and map, the MAPF and D-MAPF makespans, the plan and path
  changes (Replan; TC and TG with widths 0, 2, 5) and Replan's agents diverted outside tunnels of
  width 0, 2, 5, with how many vertices each visits outside (in agent order); below it, a row
  ``(min)`` for the same methods run with ``--changes min`` (labels ``Replan+min``, ...) if any ran;
* experiment 2, ``changes.png``: changes against makespan, one point per method and the front.

A run that timed out shows ``timeout`` where a number would be, a run whose event was refused
(docs/semantics.md, section 9: a joining agent's start is occupied in the executed plan) shows
``refused`` at that stage, and ``-`` marks the stages a run never reached; nothing is filled in.
``DIR/times.png`` and ``DIR/times.svg`` draw the average grounding and solving time per setup
(experiment 1) or map (experiment 2) and method as stacked bars; a bar with a timed-out run is drawn
at the timeout, hatched and labelled.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from statistics import mean

from dmapf.errors import BadInput
from dmapf.experiments.paper import DEFAULT_METHODS, METHODS
from dmapf.experiments.records import RESULTS, Record, Run, RunInfo, StageResult, read_results, runs_of
from dmapf.methods.spec import Changes, changes_suffix
from dmapf.status import Status

MISSING = "-"


def _num(x: float | None) -> str:
    return MISSING if x is None else f"{x:.2f}"


def method_order(present: Iterable[str], experiment: str) -> list[str]:
    """The methods found, in the paper's order for the experiment, then the others in METHODS order."""
    found = set(present)
    first = [m for m in DEFAULT_METHODS.get(experiment, ()) if m in found]
    return first + [m for m in METHODS if m in found and m not in first] + sorted(found - set(METHODS))


def stage_cell(run: Run | None, n: int) -> str:
    """``total / solve / ground`` of stage ``n``; ``timeout`` where the run stopped there, else ``-``."""
    if run is None:
        return MISSING
    r = run.stage(n)
    if r is not None:
        if r.status is Status.OK:
            return f"{_num(r.total_s)} / {_num(r.solve_s)} / {_num(r.ground_s)}"
        return str(r.status)
    last = run.last_stage
    at_last = run.stage(last)
    stopped_there = last < 0 or (at_last is not None and at_last.status is Status.OK)
    status = run.end.status
    if status in (Status.TIMEOUT, Status.REFUSED) and n == last + 1 and stopped_there:
        return str(status)  # the run ran out of time, or its event was refused, in this stage
    return MISSING


def makespans(cells: dict[str, StageResult | None]) -> str:
    """The makespan of a row: one number when the methods agree, else each method's."""
    values = {m: r.makespan for m, r in cells.items() if r is not None and r.status is Status.OK}
    distinct = sorted({v for v in values.values() if v is not None})
    if not distinct:
        return MISSING
    if len(distinct) == 1:
        return str(distinct[0])
    common = max(distinct, key=lambda v: sum(1 for x in values.values() if x == v))
    others = ", ".join(f"{m}: {v}" for m, v in values.items() if v != common)
    return f"{common} ({others})"


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(row) + " |" for row in rows]
    return out


# -- experiment 1 ---------------------------------------------------------------------------------


def _times(stages: Sequence[StageResult]) -> str:
    """``total / solve / ground``: the means over ``stages``."""
    means = (
        mean(z.total_s for z in stages),
        mean(z.solve_s for z in stages),
        mean(z.ground_s for z in stages),
    )
    return " / ".join(_num(x) for x in means)


def exp1_group_table(runs: dict[tuple[str, str], Run], files: list[str], methods: list[str]) -> list[str]:
    """Appendix C's table for one group: bases (stage 0) and every D-MAPF stage of the instances."""
    info = {f: runs_first(runs, f) for f in files}
    rows: list[list[str]] = []
    for base in sorted({info[f].base or "" for f in files}):
        mine = sorted((f for f in files if info[f].base == base), key=lambda f: info[f].setup or 0)
        cells: list[str] = []
        firsts: dict[str, StageResult | None] = {}
        for m in methods:
            tried = [runs[(f, m)] for f in mine if (f, m) in runs]
            ok = [z for run in tried if (z := run.stage(0)) is not None and z.status is Status.OK]
            firsts[m] = ok[0] if ok else None
            if ok:
                cells.append(_times(ok))
            else:
                cells.append(failure_label(tried) if tried else MISSING)
        first = next((z for z in firsts.values() if z is not None), None)
        agents = f", {first.agents} agents" if first is not None else ""
        rows.append([base, "k=0" + agents, makespans(firsts), *cells])
        for f in mine:
            mine_runs = [run for m in methods if (run := runs.get((f, m))) is not None]
            for n in sorted({s.stage for run in mine_runs for s in run.stages if s.stage != 0}):
                recs = {m: run.stage(n) if (run := runs.get((f, m))) else None for m in methods}
                any_rec = next(r for r in recs.values() if r is not None)  # stage n is some run's
                rows.append(
                    [
                        info[f].label or f,
                        f"k={any_rec.time}, {any_rec.new_agents} agents",
                        makespans(recs),
                        *(stage_cell(runs.get((f, m)), n) for m in methods),
                    ]
                )
    return _table(["Instance", "Stage", "Mkspn", *methods], rows)


def run_sums(run: Run) -> tuple[float, float, float] | None:
    """(ground, solve, total) seconds summed over a finished run's stages; None if it did not finish."""
    if not run.finished:
        return None
    return (
        sum(s.ground_s for s in run.stages),
        sum(s.solve_s for s in run.stages),
        sum(s.total_s for s in run.stages),
    )


def averages(runs: Iterable[Run]) -> tuple[float, float, float, int, int]:
    """Mean ground, solve, total over the finished runs; how many finished, how many did not."""
    sums = [run_sums(r) for r in runs]
    ok = [s for s in sums if s is not None]
    if not ok:
        return (0.0, 0.0, 0.0, 0, len(sums))
    return (
        mean(s[0] for s in ok),
        mean(s[1] for s in ok),
        mean(s[2] for s in ok),
        len(ok),
        len(sums) - len(ok),
    )


def failure_label(runs: list[Run], counts: bool = False) -> str:
    """What the unfinished ``runs`` ended with (``timeout``, ``error``, ``unsat``), by status."""
    tally: dict[str, int] = defaultdict(int)
    for run in runs:
        if not run.finished:
            tally[str(run.end.status)] += 1
    if counts:
        return ", ".join(f"{n} {s}" for s, n in sorted(tally.items()))
    return ", ".join(sorted(tally)) or str(Status.TIMEOUT)


def avg_cell(runs: list[Run]) -> str:
    if not runs:
        return MISSING
    _, _, total, ok, failed = averages(runs)
    if not ok:
        return failure_label(runs)
    return _num(total) + (f" ({failure_label(runs, counts=True)})" if failed else "")


def by_category(records: list[Record], experiment: str) -> dict[str, dict[str, list[Run]]]:
    """Runs by setup (exp1, ``1 (20+5)``) or map (exp2), then method."""
    out: dict[str, dict[str, list[Run]]] = defaultdict(lambda: defaultdict(list))
    for (_, m), run in runs_of(r for r in records if r.run.experiment == experiment).items():
        r = run.run
        cat = f"{r.setup} ({r.setup_label})" if experiment == "exp1" else str(r.map)
        out[cat][m].append(run)
    return {k: dict(v) for k, v in sorted(out.items())}


# -- experiment 2 ---------------------------------------------------------------------------------


def _diverted(r: StageResult | None, width: str) -> str:
    if r is None:
        return MISSING
    d = r.diverted.get(width)
    if d is None:
        return MISSING
    amounts = [n for _, n in sorted(((int(a), n) for a, n in d.items()), key=lambda x: x[0]) if n]
    return f"{len(amounts)}" + (f" [{'; '.join(str(n) for n in amounts)}]" if amounts else "")


def _changes(run: Run | None, count: Callable[[StageResult], int | None]) -> str:
    """A finished run's changes (plan or path) summed over its D-MAPF stages."""
    if run is None:
        return MISSING
    if not run.finished:
        return str(Status.TIMEOUT)
    return str(sum(count(s) or 0 for s in run.stages if s.stage != 0))


def exp2_quality(runs: dict[tuple[str, str], Run]) -> list[str]:
    """Table 2 for every exp2 instance and map that Replan ran on; below each instance's row, a
    row for the same methods with ``--changes min`` (labels ``+min``) when any of them ran."""
    rows = []
    files = sorted({f for f, _ in runs}, key=lambda f: (runs_first(runs, f).label, f))
    suffix = changes_suffix(Changes.MIN, 0)
    for f in files:
        rows.append(_quality_row(runs, f, ""))
        if any(g == f and m.endswith(suffix) for g, m in runs):
            rows.append(_quality_row(runs, f, suffix))
    header = ["Instance", "Grid", "MAPF Mkspn", "D-MAPF Mkspn", "#Plan changes", "#Path changes"]
    return _table([*header, "Diverted W0", "Diverted W2", "Diverted W5"], rows)


def _quality_row(runs: dict[tuple[str, str], Run], f: str, suffix: str) -> list[str]:
    """Table 2's row of instance file ``f`` for the methods whose labels end in ``suffix``."""
    first = runs_first(runs, f)
    replan = runs.get((f, "Replan" + suffix))
    base = replan.stage(0) if replan is not None else None
    last = replan.stages[-1] if replan is not None and replan.finished and replan.stages else None

    def line(count: Callable[[StageResult], int | None]) -> str:
        parts = [f"Replan {_changes(runs.get((f, 'Replan' + suffix)), count)}"]
        for impl in ("TC", "TG"):
            widths = (_changes(runs.get((f, f"{impl}_W{w}{suffix}")), count) for w in (0, 2, 5))
            parts.append(f"{impl} " + ", ".join(widths))
        return "; ".join(parts)

    return [
        str(first.label) + (f" ({suffix.lstrip('+')})" if suffix else ""),
        str(first.map),
        str(base.makespan) if base is not None and base.status is Status.OK else MISSING,
        str(last.makespan) if last else (str(Status.TIMEOUT) if replan is not None else MISSING),
        line(lambda s: s.plan_changes),
        line(lambda s: s.path_changes),
        *(_diverted(last, w) for w in ("0", "2", "5")),
    ]


def _total(run: Run, count: str) -> int:
    """A run's changes (``plan_changes`` or ``path_changes``) summed over its D-MAPF stages."""
    return sum(getattr(s, count) or 0 for s in run.stages if s.stage != 0)


def changes_summary(runs: dict[tuple[str, str], Run], experiment: str) -> list[str]:
    """The issue's targets for ``--changes min`` (docs/benchmarks.md, "Fewest changes"): the
    total time with and without it, the mean changed plans and paths per D-MAPF stage of each
    method, and the instances where Replan+min, at Replan's makespan, changes more than one of
    the paper's methods of ``experiment`` (:func:`against_methods`); empty without ``+min``
    runs."""
    suffix = changes_suffix(Changes.MIN, 0)
    if not any(m.endswith(suffix) for _, m in runs):
        return []
    totals = {True: 0.0, False: 0.0}
    rows = []
    for m in method_order((m for _, m in runs), experiment):
        mine = [run for (_, n), run in runs.items() if n == m]
        totals[suffix in m] += sum(s.total_s for run in mine for s in run.stages)
        stages = dmapf_stages(mine)
        if stages:
            plans, paths, proven = change_means(stages)
            rows.append([m, str(len(stages)), f"{plans:.2f}", f"{paths:.2f}", str(proven)])
    worse, traded = against_methods(runs, experiment)
    ratio = totals[True] / totals[False] if totals[False] else float("nan")
    return [
        f"Total time (all stages, all runs): {totals[False]:.1f} s without `--changes min`, "
        f"{totals[True]:.1f} s with it ({ratio:.2f}x).",
        "",
        *_table(
            ["Method", "D-MAPF stages", "Changed plans / stage", "Changed paths / stage", "Proven"], rows
        ),
        "",
        "Instances where Replan+min, at Replan's makespan, changes more than a method in the order "
        "it minimises (more paths, or as many paths and more plans): "
        + (", ".join(worse) if worse else "none."),
        "",
        "Instances where Replan+min changes fewer paths than a method at Replan's makespan but more "
        "plans (the order puts paths first): " + (", ".join(traded) if traded else "none."),
    ]


def dmapf_stages(runs: Iterable[Run]) -> list[StageResult]:
    """The D-MAPF stages (after an event) of the finished ``runs``."""
    return [s for run in runs if run.finished for s in run.stages if s.stage != 0]


def change_means(stages: Sequence[StageResult]) -> tuple[float, float, int]:
    """The mean changed plans and changed paths per stage of ``stages`` (not empty), and how
    many have their fewest changes proven."""
    plans = mean(s.plan_changes or 0 for s in stages)
    paths = mean(s.path_changes or 0 for s in stages)
    return plans, paths, sum(1 for s in stages if s.changes_optimal)


def against_methods(runs: dict[tuple[str, str], Run], experiment: str) -> tuple[list[str], list[str]]:
    """The (instance, method) pairs of ``experiment``'s methods whose run, at the makespan of
    Replan+min, changes fewer old agents than Replan+min over all D-MAPF stages: those fewer in
    the order ``--changes min`` minimises (paths, then plans), and those with more paths but
    fewer plans (a trade the order does not make)."""
    suffix = changes_suffix(Changes.MIN, 0)
    worse: list[str] = []
    traded: list[str] = []
    for f in sorted({f for f, _ in runs}):
        best = runs.get((f, "Replan" + suffix))
        if best is None or not best.finished:
            continue
        last = best.stages[-1]
        mine = (_total(best, "path_changes"), _total(best, "plan_changes"))
        instance = f"{best.run.map or best.run.group} {best.run.label}"
        for m in DEFAULT_METHODS[experiment]:
            other = runs.get((f, m))
            if other is None or not other.finished or other.stages[-1].makespan != last.makespan:
                continue
            theirs = (_total(other, "path_changes"), _total(other, "plan_changes"))
            name = f"{instance} ({m})"
            if theirs < mine:
                worse.append(name)
            elif theirs[1] < mine[1]:
                traded.append(name)
    return worse, traded


def runs_first(runs: dict[tuple[str, str], Run], f: str) -> RunInfo:
    """What the first run on instance file ``f`` says about the instance."""
    return next(run.run for (g, _), run in runs.items() if g == f)


# -- the whole report -----------------------------------------------------------------------------


def render(records: list[Record]) -> str:
    """The report's markdown text."""
    out = ["# dmapf experiments", ""]
    statuses: dict[str, int] = defaultdict(int)
    for run in runs_of(records).values():
        statuses[str(run.end.status)] += 1
    invalid = sum(1 for run in runs_of(records).values() if run.end.valid is False)
    versions = sorted({str(r.version) for r in records})
    encodings = sorted({str(r.run.encoding) for r in records})
    out.append(
        f"{sum(statuses.values())} runs ("
        + ", ".join(f"{n} {s}" for s, n in sorted(statuses.items()))
        + f"); encodings {', '.join(encodings)}; dmapf {', '.join(versions)}; "
        + f"plans failing the validator: {invalid}."
    )
    out.append("")
    out.append("Times are seconds from clingo, `total / solve / ground`; `timeout` marks a run that did not")
    out.append("finish in its time limit, `-` a stage it never reached or a run not made.")
    for exp in ("exp1", "exp2"):
        mine = [r for r in records if r.run.experiment == exp]
        if not mine:
            continue
        runs = runs_of(mine)
        methods = method_order((m for _, m in runs), exp)
        cats = by_category(records, exp)
        if exp == "exp1":
            out += ["", "## Experiment 1: empty grids (appendix C)", ""]
            groups = sorted({str(run.run.group) for run in runs.values()}, key=lambda g: (len(g), g))
            for g in groups:
                files = sorted({f for (f, _), run in runs.items() if str(run.run.group) == g})
                out += [f"### Group {g}", "", *exp1_group_table(runs, files, methods), ""]
            out += ["### Average time per setup (the figure; all stages of a run)", ""]
            rows = [[c, *(avg_cell(cats[c].get(m, [])) for m in methods)] for c in cats]
            out += [*_table(["Setup", *methods], rows), ""]
        else:
            out += ["", "## Experiment 2: maps with obstacles", ""]
            out += ["### Table 3: average run time (all stages)", ""]
            rows = [[c, *(avg_cell(cats[c].get(m, [])) for m in methods)] for c in cats]
            out += [*_table(["Grid", *methods], rows), ""]
            out += ["### Table 2: quality of the D-MAPF plans", ""]
            out += [
                "Changes count old agents whose plan / path differs from the MAPF plan (TC and TG at widths"
            ]
            out += ["0, 2, 5); diverted: agents of Replan's plan outside their tunnel of width 0, 2, 5"]
            out += ["[vertices outside, by agent].", ""]
            out += [*exp2_quality(runs), ""]
            if change_points(mine):
                out += ["![changes against makespan, per method, with the front](changes.png)", ""]
        if summary := changes_summary(runs, exp):
            out += ["### Fewest changes (`--changes min`)", "", *summary, ""]
    return "\n".join(out) + "\n"


def plot(records: list[Record], png: Path, svg: Path) -> None:
    """Stacked bars of mean grounding and solving time per setup / map and method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exps = [e for e in ("exp1", "exp2") if any(r.run.experiment == e for r in records)]
    fig, axes = plt.subplots(len(exps) or 1, 1, figsize=(10, 4 * max(1, len(exps))), squeeze=False)
    for ax, exp in zip(axes[:, 0], exps, strict=False):
        cats = by_category(records, exp)
        methods = method_order({m for c in cats.values() for m in c}, exp)
        width = 0.8 / max(1, len(methods))
        limit = max((r.run.timeout for r in records if r.run.experiment == exp), default=0.0)
        for j, m in enumerate(methods):
            xs, ground, solve, hatched = [], [], [], []
            labels: list[tuple[float, float, str]] = []
            for i, c in enumerate(cats):
                runs = cats[c].get(m, [])
                if not runs:
                    continue
                g, s, _, ok, failed = averages(runs)
                xs.append(i + (j - (len(methods) - 1) / 2) * width)
                timed_out = any(r.end.status is Status.TIMEOUT for r in runs)
                if timed_out or not ok:
                    # a timeout bounds the mean from below only at the limit; crashes have no time at all
                    ground.append(0.0)
                    solve.append(0.0)
                    hatched.append((xs[-1], (limit or g + s) if timed_out else 0.0, failure_label(runs)))
                else:
                    ground.append(g)
                    solve.append(s)
                    if failed:  # the mean of the finished runs; the others crashed or were refused
                        labels.append((xs[-1], g + s, failure_label(runs, counts=True)))
            colour = f"C{j % 10}"
            ax.bar(xs, ground, width, color=colour, label=f"{m} ground", edgecolor="black", linewidth=0.3)
            ax.bar(
                xs, solve, width, bottom=ground, color=colour, alpha=0.45, edgecolor="black", linewidth=0.3
            )
            for x, h, label in hatched:
                ax.bar([x], [h], width, color="white", edgecolor=colour, hatch="//")
                ax.text(x, h, label, rotation=90, ha="center", va="bottom", fontsize=7)
            for x, h, label in labels:
                ax.text(x, h, label, rotation=90, ha="center", va="bottom", fontsize=7)
        ax.set_xticks(range(len(cats)))
        ax.set_xticklabels([f"Setup {c}" if exp == "exp1" else c for c in cats])
        ax.set_ylabel("seconds (dark: grounding, light: solving)")
        title = "empty 20x20 grids" if exp == "exp1" else "maps with obstacles"
        ax.set_title(f"Average grounding and solving times, {title}")
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    fig.savefig(svg)
    plt.close(fig)


def change_points(records: list[Record]) -> dict[str, tuple[float, float]]:
    """Experiment 2, per method: the mean D-MAPF makespan (the last stage's, over its finished
    runs) and the mean number of old agents with a changed plan per D-MAPF stage."""
    per_method: dict[str, list[Run]] = defaultdict(list)
    for (_, m), run in runs_of([r for r in records if r.run.experiment == "exp2"]).items():
        if run.finished and run.stages:
            per_method[m].append(run)
    out: dict[str, tuple[float, float]] = {}
    for m, runs in per_method.items():
        stages = [s for run in runs for s in run.stages if s.stage != 0 and s.plan_changes is not None]
        spans = [run.stages[-1].makespan for run in runs if run.stages[-1].makespan is not None]
        if stages and spans:
            out[m] = (mean(spans), mean(s.plan_changes or 0 for s in stages))
    return out


def plot_changes(records: list[Record], png: Path) -> bool:
    """The changes-versus-makespan figure of experiment 2: one point per method (``+min``: with
    ``--changes min``) and the front of the points no other point betters in both; False (and no
    file) without experiment-2 results."""
    points = change_points(records)
    if not points:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def beaten(m: str) -> bool:
        x, y = points[m]
        return any(u <= x and v <= y and (u, v) != (x, y) for u, v in points.values())

    fig, ax = plt.subplots(figsize=(7, 4.5))
    best = sorted((xy for m, xy in points.items() if not beaten(m)), key=lambda xy: xy)
    ax.plot([x for x, _ in best], [y for _, y in best], "-", color="black", label="front")
    for j, (m, (x, y)) in enumerate(sorted(points.items())):
        ax.scatter([x], [y], color=f"C{j % 10}", marker="o" if "+min" in m else "s", label=m)
    ax.set_xlabel("mean D-MAPF makespan")
    ax.set_ylabel("mean old agents with a changed plan, per stage")
    ax.set_title("Experiment 2: changes against makespan")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return True


def write_report(out_dir: Path) -> Path:
    """Write ``report.md``, ``times.png`` and ``times.svg`` in ``out_dir`` from its results, and
    ``changes.png`` (changes against makespan) when there are experiment-2 results."""
    records = read_results(out_dir / RESULTS)
    if not records:
        raise BadInput("no results to report (results.jsonl is missing or empty)", source=str(out_dir))
    path = out_dir / "report.md"
    path.write_text(render(records), encoding="utf-8")
    plot(records, out_dir / "times.png", out_dir / "times.svg")
    plot_changes(records, out_dir / "changes.png")
    return path
