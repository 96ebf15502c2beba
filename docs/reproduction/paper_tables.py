"""The paper's appendix C tables (experiment 1) and Table 3 (experiment 2), parsed from its LaTeX source.

Usage: python docs/reproduction/paper_tables.py [PAPER.tex]  -> prints JSON
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

PAPER = Path(__file__).resolve().parents[3] / "shared" / "paper" / "dmapf-multishot-asp-tunnels.tex"
ROW = re.compile(
    r"\\centering k=(\d+) (\d+)~agents\}&\s*\\multirow\{3\}\{[^}]*\}\{\\centering (\d+)\}\s*&(.*?)\\\\"
)
NAME = re.compile(r"\\centering (Base-\d|Instance-\d)")


def _nums(cells: str) -> list[float | None]:
    out: list[float | None] = []
    for c in cells.split("&"):
        c = c.split("\\")[0].strip()
        if c:
            out.append(None if c == "-" else float(c))
    return out


def exp1(tex: str) -> list[dict]:
    """One record per (group, instance, stage): k, new agents, makespan, {method: (total, solve, ground)}."""
    start = tex.index("\\label{app:empty_grid_results}")
    tables = tex[start:].split("\\begin{table}")[1:]
    out = []
    for g, t in enumerate(tables, 1):
        lines = t.splitlines()
        header = next(line for line in lines if "Replan" in line and "TC" in line)
        cols = header.replace("\\&", "AND").replace("\\_", "_").split("&")
        methods = [m.strip().replace("AND", "&") for m in cols if m.strip()]
        methods = [m.split("\\")[0].strip() for m in methods]
        name = None
        for i, line in enumerate(lines):
            n = NAME.search(line)
            if n:
                name = n.group(1)
            m = ROW.search(line)
            if not m:
                continue
            totals = _nums(m.group(4))
            solve = _nums(lines[i + 1].rstrip("\\ ").split("\\\\")[0])
            ground = _nums(lines[i + 2].split("\\\\")[0])
            times = {meth: (totals[j], solve[j], ground[j]) for j, meth in enumerate(methods)}
            out.append(
                {
                    "group": g,
                    "instance": name,
                    "k": int(m.group(1)),
                    "new": int(m.group(2)),
                    "makespan": int(m.group(3)),
                    "times": times,
                }
            )
    return out


if __name__ == "__main__":
    tex = Path(sys.argv[1] if len(sys.argv) > 1 else PAPER).read_text(encoding="utf-8")
    print(json.dumps(exp1(tex), indent=1))
