"""Fewest changes per map of experiment 2, beside the paper's Table 2 (issue 13, item 4).

Usage (from the repository root, after `make reproduce` and `make reproduce-changes`):

    .venv/bin/python docs/benchmarks/changes_by_map.py results/reproduce/exp2-fast

Reads the folder's results.jsonl (the paper's seven methods with `--changes any` and the same
seven with `--changes min`, stored as `Replan+min`, ...) and prints, per map, one row per
method: the paper's Table 2 numbers of changed plans and paths on its sample (i1-input5,
docs/reproduction/published.json), dmapf's on the same sample with `any` and with `min`, the
mean changed plans and paths per D-MAPF stage over all of the map's instances with each, the
stages whose minimum was proven, and the seconds of all the method's stages with each; then,
per map, the instances where Replan+min, at Replan's makespan, changes more than one of the
seven methods with `any` in the order it minimises (paths, then plans), and those where it
changes fewer paths but more plans (as `dmapf report` lists them).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

from dmapf.experiments.records import Run, read_results, runs_of
from dmapf.experiments.report import against_methods, change_means, dmapf_stages

METHODS = ("Replan", "TC_W0", "TC_W2", "TC_W5", "TG_W0", "TG_W2", "TG_W5")
SAMPLE = "i1-input5"
PUBLISHED = Path(__file__).parents[1] / "reproduction" / "published.json"


def _sample(run: Run | None, count: str) -> str:
    if run is None or not run.finished or len(run.stages) < 2:
        return "-"
    return str(getattr(run.stages[-1], count))


def main(folder: str) -> None:
    runs = runs_of(read_results(Path(folder) / "results.jsonl"))
    table2 = json.loads(PUBLISHED.read_text(encoding="utf-8"))["table2"]["maps"]
    by_map: dict[str, dict[str, Run]] = defaultdict(dict)  # map -> "file method" -> run
    files: dict[str, set[str]] = defaultdict(set)
    for (f, m), run in runs.items():
        name = run.run.map or "?"
        by_map[name][f"{f} {m}"] = run
        files[name].add(f)
    for name in sorted(by_map):
        mine = by_map[name]
        paper = table2.get(name, {})
        print(f"\n### {name}\n")
        print(
            "| Method | paper sample plans / paths | any sample | min sample | any plans / paths per stage "
            "| min plans / paths per stage | min proven | any s | min s |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        sample = next((f for f in files[name] if f.endswith(f"{SAMPLE}.yaml")), None)
        for m in METHODS:
            cells = [m]
            p = paper.get("plan_changes", {}).get(m)
            q = paper.get("path_changes", {}).get(m)
            cells.append(f"{p} / {q}" if p is not None else "-")
            for label in (m, m + "+min"):
                one = mine.get(f"{sample} {label}")
                cells.append(f"{_sample(one, 'plan_changes')} / {_sample(one, 'path_changes')}")
            seconds = []
            for label in (m, m + "+min"):
                group = [r for key, r in mine.items() if key.endswith(f" {label}")]
                stages = dmapf_stages(group)
                if not stages:
                    cells.append("-")
                    seconds.append("-")
                    continue
                plans, paths, _ = change_means(stages)
                cells.append(f"{plans:.2f} / {paths:.2f}")
                seconds.append(f"{sum(s.total_s for r in group for s in r.stages):.0f}")
            proven = [s for key, r in mine.items() if key.endswith(f" {m}+min") for s in r.stages if s.stage]
            cells.append(f"{sum(1 for s in proven if s.changes_optimal)} of {len(proven)}")
            cells += seconds
            print("| " + " | ".join(cells) + " |")
        worse, traded = against_methods({k: r for k, r in runs.items() if r.run.map == name}, "exp2")
        print(f"\nReplan+min changes more than a method in its order (paths, then plans): {len(worse)} pairs")
        if worse:
            print(", ".join(worse))
        print(f"\nReplan+min changes fewer paths but more plans than a method: {len(traded)} pairs")
        if traded:
            print(", ".join(traded))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: changes_by_map.py RESULTS_FOLDER")
    main(sys.argv[1])
