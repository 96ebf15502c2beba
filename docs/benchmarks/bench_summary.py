"""Medians and minima of a ``dmapf bench`` table, by stage kind and method.

Usage (from the repository root):

    .venv/bin/dmapf bench dmapf --groups 1 --instances 1,2,3,4,5 --timeout 200 > bench-dmapf.md
    .venv/bin/python docs/benchmarks/bench_summary.py bench-dmapf.md

Reads the markdown rows the bench prints (instance, agents, method, stage, makespans, paper and
fast times, ratio) and prints: the MAPF stages' (stage 0) and the D-MAPF stages' ratio median,
minimum and maximum, the same per method for D-MAPF, the range of the fast D-MAPF totals, the
rows without a ratio (a side timed out, or was never reached), and any stage whose makespans
differ between the encodings.
"""

from __future__ import annotations

import statistics
import sys
from collections import defaultdict


def main(path: str) -> None:
    mapf: list[float] = []
    dmapf: dict[str, list[float]] = defaultdict(list)
    fast_totals: list[float] = []
    with open(path, encoding="utf-8") as f:
        rows = [line.split("|")[1:-1] for line in f if line.startswith("| ")]
    for cells in rows:
        if len(cells) != 8 or cells[0].strip() == "instance":
            continue  # another table's row, or a header
        inst, _, method, stage, makespans, paper, fast, ratio = (c.strip() for c in cells)
        a, b = (m.strip() for m in makespans.split("/"))
        if a != "-" and b != "-" and a != b:
            print(f"makespans differ: {inst} {method} stage {stage}: {makespans}")
        if not ratio:
            print(f"no ratio: {inst} {method} stage {stage} (paper: {paper}; fast: {fast})")
            continue
        x = float(ratio.rstrip("x"))
        if stage == "0":
            mapf.append(x)
        else:
            dmapf[method].append(x)
            fast_totals.append(float(fast.split("/")[2]))

    def line(name: str, xs: list[float]) -> str:
        spread = f"min {min(xs):.1f}x, max {max(xs):.1f}x"
        return f"{name}: {len(xs)} stages, median {statistics.median(xs):.1f}x, {spread}"

    if mapf:
        print(line("MAPF", mapf))
    every = [x for xs in dmapf.values() for x in xs]
    if every:
        print(line("D-MAPF", every))
        for method, xs in dmapf.items():
            print("  " + line(method, xs))
        print(f"fast D-MAPF total s: {min(fast_totals):.2f}-{max(fast_totals):.2f}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: bench_summary.py BENCH_OUTPUT.md")
    main(sys.argv[1])
