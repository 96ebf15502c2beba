"""Two runs of one experiment side by side, for example the fast encoding at two commits.

Usage (from the repository root):

    .venv/bin/python docs/reproduction/commits.py results/exp1-fast-53097a5 results/exp1-fast-fc0bc2f

Pairs the D-MAPF stages (stage > 0) that both runs solved (same instance, method and stage) and
prints, per method, a markdown row: how many stages, how many have equal makespans, the mean
number of old agents whose plan / path changed in each run, and each run's median, slowest and
summed stage seconds and its stages above 5 s (issue 12's target), then a row for all methods.
Reads each folder's ``results.jsonl`` through dmapf's own ``read_results``.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path
from statistics import mean, median

from dmapf.experiments.records import StageResult, read_results

Key = tuple[str, str, int]
TARGET_S = 5.0  # issue 12: every D-MAPF stage under 5 s


def solved(folder: str) -> dict[Key, StageResult]:
    """The D-MAPF stages of a run folder that have a plan, by (instance, method, stage)."""
    out = {}
    for r in read_results(Path(folder) / "results.jsonl"):
        s = r.stage
        if s is not None and s.stage > 0 and s.makespan is not None:
            out[(r.run.instance, r.run.method, s.stage)] = s
    return out


def table(a_dir: str, b_dir: str) -> list[str]:
    a, b = solved(a_dir), solved(b_dir)
    by_method: dict[str, list[Key]] = defaultdict(list)
    for key in sorted(set(a) & set(b)):
        by_method[key[1]].append(key)
    name_a, name_b = Path(a_dir).name, Path(b_dir).name
    lines = [
        f"D-MAPF stages solved in both `{name_a}` (A) and `{name_b}` (B):",
        "",
        "| method | stages | equal makespans | plan changes A / B (mean) "
        "| path changes A / B (mean) | stage s A / B (median) | slowest A / B | sum A / B (ratio) "
        "| over 5 s A / B |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for method, keys in by_method.items():
        equal = sum(a[k].makespan == b[k].makespan for k in keys)

        def avg(run: dict[Key, StageResult], plan: bool, keys: list[Key] = keys) -> str:
            counts = (run[k].plan_changes if plan else run[k].path_changes for k in keys)
            return f"{mean(n or 0 for n in counts):.1f}"

        def med(run: dict[Key, StageResult], keys: list[Key] = keys) -> str:
            return f"{median(run[k].total_s for k in keys):.3f}"

        lines.append(
            f"| {method} | {len(keys)} | {equal} | {avg(a, True)} / {avg(b, True)} "
            f"| {avg(a, False)} / {avg(b, False)} | {med(a)} / {med(b)} | {times(a, b, keys)} |"
        )
    every = [k for keys in by_method.values() for k in keys]
    equal = sum(a[k].makespan == b[k].makespan for k in every)
    lines.append(f"| all | {len(every)} | {equal} | | | | {times(a, b, every)} |")
    return lines


def times(a: dict[Key, StageResult], b: dict[Key, StageResult], keys: list[Key]) -> str:
    """The slowest stage, the summed seconds (A's over B's) and the stages above 5 s, A / B."""
    slowest = " / ".join(f"{max(run[k].total_s for k in keys):.2f}" for run in (a, b))
    sum_a, sum_b = (sum(run[k].total_s for k in keys) for run in (a, b))
    ratio = f"{sum_a / sum_b:.2f}x" if sum_b > 0 else "-"
    over = " / ".join(str(sum(run[k].total_s > TARGET_S for k in keys)) for run in (a, b))
    return f"{slowest} | {sum_a:.1f} / {sum_b:.1f} ({ratio}) | {over}"


def main(argv: list[str]) -> None:
    if len(argv) != 2:
        sys.exit("usage: commits.py RESULTS_A RESULTS_B")
    print("\n".join(table(*argv)))


if __name__ == "__main__":
    main(sys.argv[1:])
