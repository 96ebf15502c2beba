"""The `paper` and `fast` encodings side by side on the same instances, in one run.

    .venv/bin/python benchmarks/bench_encodings.py INSTANCE.yaml [...] [--methods Replan,TG_W0]
        [--timeout 200]

Prints a markdown table: instance, method, stage, agents, makespan per encoding, ground_s,
solve_s, total_s per encoding, and the ratio paper/fast of total_s. Convert the authors'
instances first with `dmapf import-tplp ../shared/benchmarks/dmapf-tplp2025 -o DIR`.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from dmapf.experiments.worker import method_spec
from dmapf.io import load_instance
from dmapf.online import run


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("instances", nargs="+", type=Path)
    ap.add_argument("--methods", default="Replan")
    ap.add_argument("--timeout", type=float, default=200.0)
    args = ap.parse_args()
    print(
        "| instance | method | stage | makespan paper / fast | paper ground / solve / total s |"
        " fast ground / solve / total s | ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for path in args.instances:
        inst = load_instance(path)
        for label in args.methods.split(","):
            spec = method_spec(label)
            res = {
                enc: run(inst, method=spec, encoding=enc, timeout=args.timeout) for enc in ("paper", "fast")
            }
            n = max(len(r.stages) for r in res.values())
            for i in range(n):
                p = res["paper"].stages[i] if i < len(res["paper"].stages) else None
                f = res["fast"].stages[i] if i < len(res["fast"].stages) else None

                def cell(r):
                    if r is None:
                        return "-"
                    if r.status != "ok":
                        return r.status
                    return f"{r.ground_s:.2f} / {r.solve_s:.2f} / {r.total_s:.2f}"

                ms = f"{p.makespan if p else '-'} / {f.makespan if f else '-'}"
                ratio = ""
                if p and f and p.status == "ok" and f.status == "ok" and f.total_s > 0:
                    ratios.append(p.total_s / f.total_s)
                    ratio = f"{p.total_s / f.total_s:.1f}x"
                print(f"| {path.stem} | {label} | {i} | {ms} | {cell(p)} | {cell(f)} | {ratio} |")
    if ratios:
        print(
            f"\nmedian ratio paper/fast (total_s): {statistics.median(ratios):.1f}x over {len(ratios)} stages"
        )


if __name__ == "__main__":
    main()
