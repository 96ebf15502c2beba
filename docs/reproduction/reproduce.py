"""Run the paper's experiments, then write docs/reproduction.md from their results.

Usage (from the repository root; `make reproduce` and `make reproduce-paper` do exactly this):

    python docs/reproduction/reproduce.py run DIR/exp1-fast exp1 [options of dmapf experiment]
    python docs/reproduction/reproduce.py page DIR [-o docs/reproduction.md]

``run OUT EXP ...`` runs ``dmapf experiment EXP --out OUT ...`` and records in ``OUT/run.json``
the command, the commit, the machine and the wall clock. ``page DIR`` reads the result folders
``DIR/exp1-fast``, ``DIR/exp2-fast``, ``DIR/exp1-paper`` and ``DIR/exp2-paper`` (those present)
and writes the page: every number the paper publishes (``published.json``, beside this script:
appendix C's makespans and times, Tables 2 and 3) beside dmapf's, with the ratio of the times.
No dmapf number on the page is typed by hand.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from datetime import UTC, datetime
from pathlib import Path
from statistics import mean, median
from typing import Any, TypeVar

from dmapf.experiments.records import RESULTS, Run, StageResult, read_results, runs_of
from dmapf.experiments.report import changes_summary, run_sums, stage_cell
from dmapf.status import Status

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PUBLISHED = HERE / "published.json"
RUN_INFO = "run.json"
FOLDERS = {  # (experiment, encoding) -> result folder under DIR
    ("exp1", "fast"): "exp1-fast",
    ("exp2", "fast"): "exp2-fast",
    ("exp1", "paper"): "exp1-paper",
    ("exp2", "paper"): "exp2-paper",
}
ENCODINGS = {"fast": "fast", "paper": "paper-enc"}  # column names: dmapf's two encodings
EXP1_METHODS = ("Replan", "R&A", "TG_W0", "TG_W20", "TC_W0", "TC_W20")  # appendix C's columns
EXP2_METHODS = ("Replan", "TC_W0", "TC_W2", "TC_W5", "TG_W0", "TG_W2", "TG_W5")  # Tables 2 and 3
MAP_NAMES = {"random10": "random 10 %", "random20": "random 20 %", "room": "room"}
WIDTHS = ("0", "2", "5")
NOT_RUN = "·"
NOT_REACHED = "-"  # what dmapf.experiments.report.stage_cell shows for a stage a run never reached
WHY_NONE = {NOT_RUN: "not run", NOT_REACHED: "not reached"}  # the summary's words for them
TIME_KEYS = {"total": 0, "solve": 1, "ground": 2}  # index in the paper's (total, solve, ground)
SECONDS: dict[str, Callable[[StageResult], float]] = {  # the same seconds of a dmapf stage
    "total": lambda s: s.total_s,
    "solve": lambda s: s.solve_s,
    "ground": lambda s: s.ground_s,
}

Runs = dict[tuple[str, str], Run]
Fields = dict[str, str | int | None]  # RunInfo fields and the values a selection asks of them
_V = TypeVar("_V")


# -- running --------------------------------------------------------------------------------------


def git_commit() -> str:
    """The commit of the working tree (short), with ``+changes`` when it differs from it."""
    try:
        head = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            # the page itself does not count: `make reproduce` rewrites it between its steps
            [
                "git",
                "-C",
                str(REPO),
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                ":!docs/reproduction.md",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+changes" if dirty else "")


def machine() -> dict[str, Any]:
    """What the times were measured on: processor, cores, memory, system and software versions."""
    import clingo

    import dmapf

    cpu = platform.processor() or platform.machine()
    memory = None
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        for line in Path("/proc/meminfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("MemTotal:"):
                memory = round(int(line.split()[1]) / 2**20, 1)  # kB -> GiB
                break
    except OSError:
        pass  # not Linux: the processor name of ``platform`` and no memory figure
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gib": memory,
        "system": platform.platform(),
        "python": platform.python_version(),
        "clingo": clingo.__version__,
        "dmapf": dmapf.__version__,
    }


def run(out: Path, experiment: str, options: Sequence[str]) -> int:
    """``dmapf experiment EXPERIMENT --out OUT OPTIONS``, recorded in ``OUT/run.json``; its exit code."""
    command = ["dmapf", "experiment", experiment, "--out", str(out), *options]
    started = datetime.now(UTC)
    clock = time.monotonic()
    code = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from dmapf.cli import main; sys.argv[0] = 'dmapf'; main()",
            *command[1:],
        ],
        check=False,
    ).returncode
    info = {
        "command": " ".join(command),
        "commit": git_commit(),
        "started": started.isoformat(timespec="seconds"),
        "wall_s": round(time.monotonic() - clock, 1),
        "exit_code": code,
        "machine": machine(),
    }
    out.mkdir(parents=True, exist_ok=True)
    # one entry per command: a rerun (resumed) replaces its own, another command adds one
    infos = [i for i in read_infos(out / RUN_INFO) if i.get("command") != info["command"]]
    (out / RUN_INFO).write_text(json.dumps([*infos, info], indent=1) + "\n", encoding="utf-8")
    return code


def read_infos(path: Path) -> list[dict[str, Any]]:
    """The run records of ``run.json``: a list (one per command), or the one record that pages
    written before ``make reproduce-changes`` kept there."""
    if not path.is_file():
        return []
    data = json.loads(path.read_text(encoding="utf-8"))
    return data if isinstance(data, list) else [data]


def is_min_command(info: dict[str, Any]) -> bool:
    """Whether the recorded command ran with ``--changes min`` (its runs are the ``+min`` ones)."""
    return "--changes min" in str(info.get("command", ""))


# -- numbers --------------------------------------------------------------------------------------


def fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def ratio(paper: float | None, ours: float | None) -> float | None:
    """How many times the paper's seconds are dmapf's (above 1: dmapf was faster)."""
    if paper is None or ours is None or ours <= 0:
        return None
    return paper / ours


def fmt_ratio(r: float | None) -> str:
    if r is None:
        return ""
    return f" ({r:.0f}x)" if r >= 10 else f" ({r:.1f}x)"


def failure(runs: Iterable[Run], n: int) -> str:
    """Why the runs have no number at stage ``n``: their statuses there, or ``·`` for no run."""
    seen = sorted({stage_cell(r, n) for r in runs})
    return "/".join(seen) if seen else NOT_RUN


class Results:
    """One result folder: its records grouped into runs, and what ``run.json`` says about it."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.records = read_results(folder / RESULTS)
        self.runs: Runs = runs_of(self.records)
        self.infos = read_infos(folder / RUN_INFO)

    def runs_where(self, method: str, **fields: str | int | None) -> list[Run]:
        """The runs of ``method`` whose :class:`RunInfo` has every one of ``fields`` (by name)."""
        return [
            run
            for (_, m), run in self.runs.items()
            if m == method and all(getattr(run.run, k) == v for k, v in fields.items())
        ]


def stage_values(runs: Sequence[Run], n: int, value: Callable[[StageResult], _V | None]) -> list[_V]:
    """``value`` of stage ``n`` of each run that solved it, where it has one."""
    out: list[_V] = []
    for run in runs:
        r = run.stage(n)
        if r is not None and r.status is Status.OK and (v := value(r)) is not None:
            out.append(v)
    return out


def makespan(s: StageResult) -> int | None:
    return s.makespan


# -- experiment 1: appendix C ---------------------------------------------------------------------


def exp1_selector(row: dict[str, Any], rows: Sequence[dict[str, Any]]) -> tuple[Fields, int]:
    """The run fields and the stage that a published row of appendix C is about.

    A base row is stage 0 of every instance on that base; an instance's rows are its stages 1, 2, ...
    in order (the authors' instance N is dmapf's ``InstanceN`` of group ``gG``).
    """
    group, name = f"g{row['group']}", row["instance"]
    if name.startswith("Base"):
        return {"group": group, "base": name}, 0
    mine = [r for r in rows if r["group"] == row["group"] and r["instance"] == name]
    return {"group": group, "label": name.replace("-", "")}, 1 + mine.index(row)


def exp1_makespan(results: Results, fields: Fields, n: int) -> tuple[str, int | None]:
    """dmapf's makespan cell for a row (every distinct value, or why none) and the value if only one."""
    runs = [run for m in EXP1_METHODS for run in results.runs_where(m, **fields)]
    values = sorted(set(stage_values(runs, n, makespan)))
    if not values:
        return failure(runs, n), None
    return ", ".join(str(v) for v in values), values[0] if len(values) == 1 else None


def exp1_time(results: Results, fields: Fields, n: int, method: str, key: str) -> float | str:
    """dmapf's mean seconds (``total``, ``solve`` or ``ground``) for a row and method, or why none."""
    runs = results.runs_where(method, **fields)
    values = stage_values(runs, n, SECONDS[key])
    return mean(values) if values else failure(runs, n)


def exp1_tables(published: dict[str, Any], exp1: dict[str, Results], key: str) -> list[str]:
    """Appendix C, one table per group: the paper's makespan and ``key`` seconds beside dmapf's."""
    rows = published["appendix_c"]["rows"]
    out: list[str] = []
    encs = list(exp1)
    for g in sorted({r["group"] for r in rows}):
        head = ["Instance", "k", "new", "Mkspn paper", *(f"Mkspn {ENCODINGS[e]}" for e in encs)]
        head += [f"{m}: paper / {' / '.join(ENCODINGS[e] for e in encs)}" for m in EXP1_METHODS]
        lines = [f"#### Group {g}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in (r for r in rows if r["group"] == g):
            fields, n = exp1_selector(row, rows)
            cells = [row["instance"], str(row["k"]), str(row["new"]), str(row["makespan"])]
            for e in encs:
                text, single = exp1_makespan(exp1[e], fields, n)
                cells.append(text if single is None or single == row["makespan"] else f"**{text}**")
            for m in EXP1_METHODS:
                times = row["times"].get(m)
                paper = times[TIME_KEYS[key]] if times else None
                parts = [fmt(paper) if times else "n/a"]
                for e in encs:
                    ours = exp1_time(exp1[e], fields, n, m, key)
                    parts.append(ours if isinstance(ours, str) else fmt(ours) + fmt_ratio(ratio(paper, ours)))
                cells.append(" / ".join(parts))
            lines.append("| " + " | ".join(cells) + " |")
        out += [*lines, ""]
    return out


def exp1_agreement(published: dict[str, Any], results: Results) -> dict[str, Any]:
    """How many appendix C rows have a dmapf makespan, how many equal the paper's, and which do not."""
    rows = published["appendix_c"]["rows"]
    compared = equal = 0
    differ: list[str] = []
    missing: Counter[str] = Counter()
    for row in rows:
        fields, n = exp1_selector(row, rows)
        text, single = exp1_makespan(results, fields, n)
        if text[:1].isdigit():
            compared += 1
            if single == row["makespan"]:
                equal += 1
            else:
                where = f"group {row['group']} {row['instance']} k={row['k']}"
                differ.append(f"{where}: paper {row['makespan']}, dmapf {text}")
        else:
            missing[text] += 1
    return {
        "rows": len(rows),
        "compared": compared,
        "equal": equal,
        "differ": differ,
        "missing": dict(missing),
    }


def exp1_time_ratios(published: dict[str, Any], results: Results) -> list[str]:
    """Per method: the paper's total seconds over dmapf's, median and range over the rows with both."""
    rows = published["appendix_c"]["rows"]
    out = ["| method | rows with both | paper ÷ dmapf, median | min | max |", "|---|---|---|---|---|"]
    for m in EXP1_METHODS:
        ratios = []
        for row in rows:
            times = row["times"].get(m)
            fields, n = exp1_selector(row, rows)
            ours = exp1_time(results, fields, n, m, "total")
            r = ratio(times[0] if times else None, ours if isinstance(ours, float) else None)
            if r is not None:
                ratios.append(r)
        if ratios:
            out.append(
                f"| {m} | {len(ratios)} | {median(ratios):.1f}x | {min(ratios):.1f}x | {max(ratios):.1f}x |"
            )
        else:
            out.append(f"| {m} | 0 | - | - | - |")
    return out


# -- experiment 2: Tables 2 and 3 -----------------------------------------------------------------


def run_total(run: Run) -> float | None:
    """A finished run's seconds, all stages; None for a run that did not finish."""
    sums = run_sums(run)
    return None if sums is None else sums[2]


def _mean_total(runs: Sequence[Run]) -> float | None:
    """The mean seconds of the finished runs among ``runs``; None when none finished."""
    totals = [t for t in (run_total(r) for r in runs) if t is not None]
    return mean(totals) if totals else None


def table3(published: dict[str, Any], exp2: dict[str, Results]) -> list[str]:
    """Table 3: average seconds per run, by map and method; dmapf's over its finished runs."""
    maps = published["table3"]["maps"]
    encs = list(exp2)
    head = ["Grid", *(f"{m}: paper / {' / '.join(ENCODINGS[e] for e in encs)}" for m in EXP2_METHODS)]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, paper_row in maps.items():
        cells = [MAP_NAMES.get(name, name)]
        for m in EXP2_METHODS:
            paper = paper_row.get(m)
            parts = [fmt(paper)]
            for e in encs:
                runs = exp2[e].runs_where(m, map=name, experiment="exp2")
                if not runs:
                    parts.append(NOT_RUN)
                    continue
                ours = _mean_total(runs)
                done = sum(1 for r in runs if run_total(r) is not None)
                count = f" [{done}/{len(runs)}]" if (done, len(runs)) != (50, 50) else ""
                parts.append(fmt(ours) + fmt_ratio(ratio(paper, ours)) + count)
            cells.append(" / ".join(parts))
        out.append("| " + " | ".join(cells) + " |")
    return out


def _count(r: StageResult | None, value: Callable[[StageResult], int | None]) -> str:
    if r is None:
        return NOT_RUN
    v = value(r)
    return "-" if v is None else str(v)


def _diverted(r: StageResult | None, width: str) -> str:
    if r is None:
        return NOT_RUN
    per_agent = r.diverted.get(width)
    if per_agent is None:
        return "-"
    values = [per_agent[a] for a in sorted(per_agent, key=int)]
    return f"{len(values)} [{'; '.join(str(v) for v in values)}]" if values else "0"


def table2(published: dict[str, Any], exp2: dict[str, Results]) -> list[str]:
    """Table 2 for the paper's sample instance, one small table per map: published / dmapf."""
    t2 = published["table2"]
    encs = list(exp2)
    out: list[str] = []
    for name, paper in t2["maps"].items():
        found = {
            (e, m): exp2[e].runs_where(m, map=name, label=t2["sample"]) for e in encs for m in EXP2_METHODS
        }

        def record(
            e: str, m: str, n: int, found: dict[tuple[str, str], list[Run]] = found
        ) -> StageResult | None:
            return found[(e, m)][0].stage(n) if found[(e, m)] else None

        mapf = sorted({v for runs in found.values() for v in stage_values(runs, 0, makespan)})
        head = ["", *EXP2_METHODS]
        lines = [
            f"#### {MAP_NAMES.get(name, name)}",
            "",
            f"MAPF makespan: paper {paper['mapf_makespan']}, dmapf "
            + (", ".join(str(v) for v in mapf) if mapf else "not run")
            + ".",
            "",
            "| " + " | ".join(head) + " |",
            "|" + "---|" * len(head),
        ]
        quantities: tuple[tuple[str, Callable[[StageResult], int | None], dict[str, Any]], ...] = (
            ("D-MAPF makespan", makespan, dict.fromkeys(EXP2_METHODS, paper["dmapf_makespan"])),
            ("#plan changes", lambda s: s.plan_changes, paper["plan_changes"]),
            ("#path changes", lambda s: s.path_changes, paper["path_changes"]),
        )
        for label, value, theirs in quantities:
            cells = [label]
            for m in EXP2_METHODS:
                cells.append(
                    " / ".join([str(theirs.get(m, "-")), *(_count(record(e, m, 1), value) for e in encs)])
                )
            lines.append("| " + " | ".join(cells) + " |")
        lines += [
            "",
            "| Replan-All: agents outside their tunnel [vertices outside, by agent] | paper | "
            + " | ".join(ENCODINGS[e] for e in encs)
            + " |",
            "|---|---|" + "---|" * len(encs),
        ]
        for w in WIDTHS:
            listed = paper["diverted"][w]
            theirs_w = f"{len(listed)} [{'; '.join(str(v) for v in listed)}]" if listed else "0"
            ours = [_diverted(record(e, "Replan", 1), w) for e in encs]
            lines.append(f"| width {w} | {theirs_w} | " + " | ".join(ours) + " |")
        out += [*lines, ""]
    return out


STAGE_TARGET_S = 5.0  # issue 12: every D-MAPF stage of both experiments, every method, under 5 s


def stage_times(exp: str, res: Results) -> list[str]:
    """The D-MAPF stages' seconds per method: how many ran, the median, the slowest (with its
    instance) and how many took longer than :data:`STAGE_TARGET_S`."""
    rows = []
    for m in sorted({m for _, m in res.runs}, key=lambda m: (m.endswith("+min"), m)):
        stages = [
            (s.total_s, run.run.file)
            for (_, name), run in res.runs.items()
            if name == m
            for s in run.stages
            if s.stage != 0 and s.status is Status.OK
        ]
        if not stages:
            continue
        worst, where = max(stages)
        over = sum(1 for t, _ in stages if t > STAGE_TARGET_S)
        rows.append(
            f"| {exp} | {m} | {len(stages)} | {median(t for t, _ in stages):.2f} | "
            f"{worst:.2f} ({Path(where).stem}) | {over} |"
        )
    return rows


# -- the page -------------------------------------------------------------------------------------


def runs_table(found: dict[tuple[str, str], Results]) -> list[str]:
    out = [
        "| results | command | commit | started | wall clock | runs | statuses | invalid plans |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (exp, enc), res in found.items():
        for info in res.infos or [{}]:
            # a --changes min command made the +min runs of the folder, the others the rest
            runs = [
                run
                for (_, m), run in res.runs.items()
                if not res.infos or m.endswith("+min") == is_min_command(info)
            ]
            statuses = Counter(run.end.status for run in runs)
            invalid = sum(1 for run in runs if run.end.valid is False)
            wall = f"{info['wall_s'] / 60:.1f} min" if "wall_s" in info else "-"
            out.append(
                f"| `{FOLDERS[(exp, enc)]}` | `{info.get('command', '-')}` | `{info.get('commit', '-')}` "
                f"| {info.get('started', '-')} | {wall} | {len(runs)} "
                f"| {', '.join(f'{n} {s}' for s, n in sorted(statuses.items()))} | {invalid} |"
            )
    return out


def machine_table(found: dict[tuple[str, str], Results]) -> list[str]:
    seen = {
        json.dumps(i["machine"], sort_keys=True) for r in found.values() for i in r.infos if "machine" in i
    }
    machines = [json.loads(s) for s in sorted(seen)] or [machine()]
    out = [
        "| processor | cores | memory | system | Python | clingo | dmapf |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in machines:
        memory = f"{m['memory_gib']} GiB" if m.get("memory_gib") is not None else "-"
        cells = [m["cpu"], m["cores"], memory, m["system"], m["python"], m["clingo"], m["dmapf"]]
        out.append("| " + " | ".join(str(c) for c in cells) + " |")
    return out


def refusals(found: dict[tuple[str, str], Results]) -> list[str]:
    out = []
    for (exp, enc), res in found.items():
        for (file, method), run in sorted(res.runs.items()):
            if run.end.status is Status.REFUSED:
                out.append(f"* `{FOLDERS[(exp, enc)]}` {file} {method}: {run.end.message}")
    return out


def summary(published: dict[str, Any], found: dict[tuple[str, str], Results]) -> list[str]:
    out = []
    for (exp, enc), res in found.items():
        if exp != "exp1":
            continue
        a = exp1_agreement(published, res)
        missing = ", ".join(f"{n} {WHY_NONE.get(why, why)}" for why, n in sorted(a["missing"].items()))
        line = (
            f"* Appendix C, {enc} encoding: of the paper's {a['rows']} stage rows, dmapf has a "
            f"makespan for {a['compared']}, and **{a['equal']} equal the paper's**"
            + (f"; without a number: {missing}" if missing else "")
            + "."
        )
        out.append(line)
        out += [f"  * differs: {d}" for d in a["differ"]]
    for (exp, enc), res in found.items():
        if exp != "exp2":
            continue
        ratios = [
            r
            for name, row in published["table3"]["maps"].items()
            for m, paper in row.items()
            for r in [ratio(paper, _mean_total(res.runs_where(m, map=name, experiment="exp2")))]
            if r is not None
        ]
        if ratios:
            out.append(
                f"* Table 3, {enc} encoding: the paper's average seconds per run are "
                f"{min(ratios):.1f}x to {max(ratios):.1f}x dmapf's (median {median(ratios):.1f}x, "
                f"{len(ratios)} map and method pairs)."
            )
        sample = published["table2"]["sample"]
        pairs = equal = 0
        for name, paper in published["table2"]["maps"].items():
            for m in EXP2_METHODS:
                values = stage_values(res.runs_where(m, map=name, label=sample), 1, makespan)
                if values:
                    pairs += 1
                    equal += values[0] == paper["dmapf_makespan"]
        if pairs:
            out.append(
                f"* Table 2 sample ({sample}), {enc} encoding: the D-MAPF makespan equals the "
                f"paper's for **{equal} of {pairs}** map and method pairs."
            )
    for (exp, enc), res in found.items():
        for label, fewest in (("", False), (" with `--changes min`", True)):
            runs = [run for (_, m), run in res.runs.items() if m.endswith("+min") == fewest]
            refused = sum(1 for run in runs if run.end.status is Status.REFUSED)
            if refused:
                out.append(
                    f"* `{FOLDERS[(exp, enc)]}`: {refused} of {len(runs)} runs{label} refused a join"
                    " (listed below)."
                )
    return out


def page(folder: Path, published: dict[str, Any]) -> str:
    """The markdown of docs/reproduction.md from the result folders under ``folder``."""
    found = {
        key: Results(folder / name) for key, name in FOLDERS.items() if (folder / name / RESULTS).is_file()
    }
    found = {k: r for k, r in found.items() if r.records}
    exp1 = {enc: r for (exp, enc), r in found.items() if exp == "exp1"}
    exp2 = {enc: r for (exp, enc), r in found.items() if exp == "exp2"}
    out = [
        "# Reproducing Bogatarkan & Erdem (TPLP 2025) with dmapf",
        "",
        "<!-- Written by docs/reproduction/reproduce.py (`make reproduce`, `make reproduce-paper`); "
        "edit the script, not this page. -->",
        "",
        f"The numbers published in {published['source']}",
        "(copied into `docs/reproduction/published.json`) beside those dmapf measured on the authors'",
        "own instances (shipped in `src/dmapf/data/benchmarks/dmapf-tplp2025`). `make reproduce` runs",
        "both experiments in full with the fast encoding; `make reproduce-paper` adds the paper encoding",
        "on one instance per setup (exp1) and per map (exp2). A time cell reads `paper / dmapf (ratio)`:",
        "the ratio is the paper's seconds divided by dmapf's, measured on another machine in another year.",
        f"`n/a` is a method the paper has no column for, `{NOT_REACHED}` a number the paper does not give",
        f"(in dmapf's cells: a stage its run did not reach), `{NOT_RUN}` a run not made, `refused` a run",
        "stopped by a join on an occupied cell (docs/semantics.md, section 9), `timeout` a run that",
        "reached its limit, and a makespan in bold differs from the paper's.",
        "",
        f"Page written at commit `{git_commit()}`. The hand-written analysis of earlier full runs (why",
        "joins are refused, the trends by tunnel width) is in",
        "[reproduction/earlier-runs.md](reproduction/earlier-runs.md).",
        "",
        "## Summary",
        "",
        *(summary(published, found) or ["No results found."]),
        "",
        "## Machine, software, runs",
        "",
        *machine_table(found),
        "",
        *runs_table(found),
        "",
    ]
    if exp1:
        out += ["## Experiment 1: empty 20x20 grids (appendix C)", "", "### Total seconds per stage", ""]
        out += exp1_tables(published, exp1, "total")
        for enc, res in exp1.items():
            out += [
                f"Paper ÷ dmapf ({ENCODINGS[enc]}), total seconds per stage:",
                "",
                *exp1_time_ratios(published, res),
                "",
            ]
    if exp2:
        out += ["## Experiment 2: maps with obstacles", "", "### Table 3: average seconds per run", ""]
        out += [
            "Over every finished run of each map (the paper: its 50 instances per map); `[n/m]` says how",
            "many of the runs made finished, where that is not 50 of 50.",
            "",
            *table3(published, exp2),
            "",
        ]
        out += [
            f"### Table 2: the sample instance ({published['table2']['sample']})",
            "",
            f"Each cell: paper / {' / '.join(ENCODINGS[e] for e in exp2)}. The paper does not name its",
            "sample; base Instance1 with input5 is the one whose lower bounds give its makespans (see",
            "`docs/reproduction/paper_tables.py`).",
            "",
            *table2(published, exp2),
        ]
    times = [row for (exp, enc), res in found.items() if enc == "fast" for row in stage_times(exp, res)]
    if times:
        out += [
            "## D-MAPF stage times, fast encoding",
            "",
            f"Seconds of each D-MAPF stage (`total_s`), per experiment and method; the last column counts "
            f"the stages above {STAGE_TARGET_S:g} s (issue 12's target: none).",
            "",
            "| experiment | method | stages | median | slowest | over target |",
            "|---|---|---|---|---|---|",
            *times,
            "",
        ]
    for (exp, enc), res in found.items():
        if enc == "fast" and (fewest := changes_summary(res.runs, exp)):
            out += [
                f"## Fewest changes, {exp} (`--changes min`, `make reproduce-changes`)",
                "",
                "The same runs with `--changes min` (methods `+min`) beside the paper's methods, as"
                " `dmapf report` writes them.",
                "",
                *fewest,
                "",
            ]
    refused = refusals(found)
    if refused:
        out += ["## Refused joins", "", *refused, ""]
    if exp1:
        for key in ("solve", "ground"):
            out += [f"## Appendix: experiment 1, {key} seconds per stage", ""]
            out += exp1_tables(published, exp1, key)
    return "\n".join(out).rstrip() + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one experiment and record how")
    r.add_argument("out", type=Path)
    r.add_argument("experiment", choices=["exp1", "exp2"])
    r.add_argument("options", nargs=argparse.REMAINDER)
    p = sub.add_parser("page", help="write the reproduction page")
    p.add_argument("folder", type=Path)
    p.add_argument("-o", "--output", type=Path, default=REPO / "docs" / "reproduction.md")
    p.add_argument("--published", type=Path, default=PUBLISHED)
    args = parser.parse_args(argv)
    if args.command == "run":
        return run(args.out, args.experiment, args.options)
    text = page(args.folder, json.loads(args.published.read_text(encoding="utf-8")))
    args.output.write_text(text, encoding="utf-8")
    print(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
