"""The report's ``--changes min`` rows of Table 2 and its changes-versus-makespan figure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from dmapf.experiments.report import change_points, write_report


def _rec(method: str, n: int, plans: int, paths: int) -> dict[str, Any]:
    return {
        "experiment": "exp2",
        "file": "exp2/room-i1-input5.yaml",
        "instance": "room-i1-input5",
        "label": "i1-input5",
        "map": "room",
        "method": method,
        "encoding": "fast",
        "timeout": 200,
        "stage": n,
        "time": 0,
        "status": "ok",
        "makespan": [25, 35][n],
        "plan_changes": None if n == 0 else plans,
        "path_changes": None if n == 0 else paths,
        "changes_optimal": None if n == 0 or "+min" not in method else False,
        "run_status": "ok",
        "timestamp": f"t-{method}",
        "wall_s": 1.0,
        "valid": True,
    }


def test_table_2_gains_a_min_row_and_the_report_a_figure(tmp_path: Path) -> None:
    recs = []
    for m, plans, paths in (("Replan", 12, 10), ("TC_W0", 17, 0), ("Replan+min", 7, 0), ("TC_W0+min", 5, 0)):
        recs += [_rec(m, n, plans, paths) for n in (0, 1)]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    text = write_report(tmp_path).read_text()
    assert "| i1-input5 | room | 25 | 35 | Replan 12; TC 17, -, -; TG -, -, - |" in text
    assert "| i1-input5 (min) | room | 25 | 35 | Replan 7; TC 5, -, -; TG -, -, - |" in text
    assert "![changes against makespan" in text
    assert (tmp_path / "changes.png").read_bytes().startswith(b"\x89PNG")
    assert change_points([]) == {}
    assert "### Fewest changes (`--changes min`)" in text
    assert "| Replan+min | 1 | 7.00 | 0.00 | 0 |" in text
    assert "(more paths, or as many paths and more plans): none." in text
    # a method that changes fewer plans at Replan's makespan is named
    recs += [_rec("TG_W0", n, 3, 0) for n in (0, 1)]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    text = write_report(tmp_path).read_text()
    assert "as many paths and more plans): room i1-input5 (TG_W0)" in text
    assert "but more plans (the order puts paths first): none." in text
    # one with more paths but fewer plans is a trade the order does not make: named apart
    recs = [r for r in recs if r["method"] != "TG_W0"] + [_rec("TC_W0", n, 3, 1) for n in (0, 1)]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    text = write_report(tmp_path).read_text()
    assert "as many paths and more plans): none." in text
    assert "(the order puts paths first): room i1-input5 (TC_W0)" in text
