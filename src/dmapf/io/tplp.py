"""The authors' benchmark files (Bogatarkan & Erdem, TPLP 2025): clingo facts and event streams.

Three kinds of file (see ``dmapf/data/benchmarks/dmapf-tplp2025/README.md``):

* ``grid.lp`` / ``*_grid.lp``: ``vertex(V)`` for every free cell and ``edge(V,W)`` between free
  4-neighbours; blocked cells have no fact at all. Cells are numbered row by row from 1,
  ``v = 20*y + x + 1`` (:func:`cell`).
* ``agents.lp``: ``agent(A)``, ``init(A,V)``, ``goal(A,V)``: the MAPF instance at time 0.
* ``input.txt`` / ``inputK.txt``: the event stream read by the authors' driver: ``k T`` (changes at
  time T), ``a ID INIT GOAL`` (a new agent), ``s`` (solve now), ``end``; lines with ``%`` are comments.

The facts are read by a small reader of exactly the shapes these files use: ground facts
``name(t1,...,tn).`` whose terms are integers, ranges ``a..b`` or pools ``(a;b;c)``, several per
line, ``#program base.`` and ``%`` comments. Anything else is a :class:`BadInput` naming the file
and line. :func:`convert` turns a folder of these files into dmapf instance files
(docs/semantics.md, section 11) and a ``manifest.json`` describing them (:mod:`dmapf.io.manifest`).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from dmapf.errors import BadInput
from dmapf.io.manifest import Entry, exp1_base_entry, exp1_instance_entry, exp2_entry, write_manifest
from dmapf.model import Agent, Event, Grid, Instance, Vertex, check_instance, manhattan

WIDTH = 20
"""The authors' grids are 20 x 20; ``v = WIDTH * y + x + 1``."""

Fact = tuple[str, tuple[int, ...]]


def cell(v: int, width: int = WIDTH) -> Vertex:
    """The ``(x, y)`` of the authors' vertex number ``v`` (1-based, row by row)."""
    return ((v - 1) % width, (v - 1) // width)


def number(u: Vertex, width: int = WIDTH) -> int:
    """The authors' vertex number of ``u = (x, y)``: the inverse of :func:`cell`."""
    return width * u[1] + u[0] + 1


# -- facts ----------------------------------------------------------------------------------------

_FACT = re.compile(r"([a-z][A-Za-z0-9_]*)\(([^()]*(?:\([^()]*\)[^()]*)*)\)\s*\.")
_INT = re.compile(r"-?\d+")
_RANGE = re.compile(r"(-?\d+)\.\.(-?\d+)")


def _split_top(text: str, sep: str) -> list[str]:
    """``text`` split at the ``sep`` characters outside parentheses."""
    parts, depth, start = [], 0, 0
    for i, c in enumerate(text):
        if c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
        elif c == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


def _term(text: str) -> list[int]:
    """The integers a term stands for: ``7``, ``1..400`` or ``(21;23;2)`` (a pool of the former)."""
    t = text.strip()
    if t.startswith("(") and t.endswith(")"):
        return [n for part in _split_top(t[1:-1], ";") for n in _term(part)]
    if _INT.fullmatch(t):
        return [int(t)]
    m = _RANGE.fullmatch(t)
    if m:
        return list(range(int(m.group(1)), int(m.group(2)) + 1))
    raise ValueError(f"cannot read the term {t!r} (expected an integer, a range a..b or a pool (a;b))")


def read_facts(path: Path) -> Iterator[tuple[int, Fact]]:
    """The ground facts of the clingo file ``path`` with their line numbers, pools and ranges expanded.

    Raises BadInput (file, line) on anything that is not a fact of the shapes described above.
    """
    source = str(path)
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = raw.split("%", 1)[0].strip()
        if not line or line == "#program base.":
            continue
        pos = 0
        while pos < len(line):
            if line[pos].isspace():
                pos += 1
                continue
            m = _FACT.match(line, pos)
            if m is None:
                rest = line[pos : pos + 30]
                raise BadInput(
                    f"expected a fact like name(1,2). at {rest!r}", source=source, place=f"line {n}"
                )
            try:
                args = [_term(a) for a in _split_top(m.group(2), ",")]
            except ValueError as e:
                raise BadInput(str(e), source=source, place=f"line {n}") from None
            for combo in itertools.product(*args):
                yield n, (m.group(1), combo)
            pos = m.end()


def _facts_by_name(path: Path, expected: dict[str, int]) -> dict[str, list[tuple[int, tuple[int, ...]]]]:
    """The facts of ``path`` grouped by predicate; ``expected`` gives each allowed name and arity."""
    out: dict[str, list[tuple[int, tuple[int, ...]]]] = {name: [] for name in expected}
    for n, (name, args) in read_facts(path):
        if name not in expected or len(args) != expected[name]:
            allowed = ", ".join(f"{k}/{v}" for k, v in expected.items())
            raise BadInput(
                f"unexpected fact {name}/{len(args)} (this file may hold {allowed})",
                source=str(path),
                place=f"line {n}",
            )
        out[name].append((n, args))
    return out


def read_grid(path: Path, width: int = WIDTH, height: int = WIDTH) -> Grid:
    """The grid of a ``grid.lp`` file: obstacles are the cells without a ``vertex`` fact.

    Every ``edge`` must join two free 4-neighbours, and every two free 4-neighbours must be joined
    (in both directions): dmapf's graph is the 4-connected grid, so anything else is refused.
    """
    source = str(path)
    facts = _facts_by_name(path, {"vertex": 1, "edge": 2})
    size = width * height
    free: set[Vertex] = set()
    for n, (v,) in facts["vertex"]:
        if not 1 <= v <= size:
            raise BadInput(f"vertex {v} is outside 1..{size}", source=source, place=f"line {n}")
        free.add(cell(v, width))
    edges: set[tuple[Vertex, Vertex]] = set()
    for n, (v, w) in facts["edge"]:
        a, b = cell(v, width), cell(w, width)
        if a not in free or b not in free or manhattan(a, b) != 1 or not (1 <= v <= size and 1 <= w <= size):
            raise BadInput(
                f"edge({v},{w}) does not join two free 4-neighbours", source=source, place=f"line {n}"
            )
        edges.add((a, b))
    grid = Grid(width, height, frozenset(v for v in Grid(width, height).cells() if v not in free))
    for a in sorted(free):
        for b in grid.neighbours(a):
            if b in free and (a, b) not in edges:
                raise BadInput(
                    f"no edge({number(a, width)},{number(b, width)}) between the free neighbours "
                    f"{number(a, width)} and {number(b, width)}: dmapf grids are 4-connected",
                    source=source,
                )
    return grid


def read_agents(path: Path, width: int = WIDTH) -> tuple[Agent, ...]:
    """The agents of an ``agents.lp`` file, by id."""
    source = str(path)
    facts = _facts_by_name(path, {"agent": 1, "init": 2, "goal": 2})
    ids: dict[int, int] = {}
    for n, (a,) in facts["agent"]:
        if a in ids:
            raise BadInput(f"agent({a}) is given twice", source=source, place=f"line {n}")
        ids[a] = n
    where: dict[str, dict[int, int]] = {"init": {}, "goal": {}}
    for name in ("init", "goal"):
        for n, (a, v) in facts[name]:
            if a not in ids:
                raise BadInput(
                    f"{name}({a},{v}) for an agent without agent({a})", source=source, place=f"line {n}"
                )
            if a in where[name]:
                raise BadInput(f"agent {a} has a second {name}", source=source, place=f"line {n}")
            where[name][a] = v
    agents = []
    for a, n in sorted(ids.items()):
        for name in ("init", "goal"):
            if a not in where[name]:
                raise BadInput(f"agent {a} has no {name} fact", source=source, place=f"line {n}")
        agents.append(Agent(a, cell(where["init"][a], width), cell(where["goal"][a], width)))
    return tuple(agents)


def read_input(path: Path, width: int = WIDTH) -> tuple[Event, ...]:
    """The events of an ``input.txt`` stream: one join event per ``k T`` batch."""
    source = str(path)
    events: list[Event] = []
    time: int | None = None
    batch: list[Agent] = []
    ended = False

    def close(n: int) -> None:
        nonlocal time, batch
        if time is not None:
            if not batch:
                raise BadInput(f"the batch at time {time} adds no agent", source=source, place=f"line {n}")
            events.append(Event(time, join=tuple(batch)))
        time, batch = None, []

    n = 0
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        words = raw.split()
        if not words or "%" in raw:
            continue
        if ended:
            raise BadInput(f"text after 'end': {raw.strip()!r}", source=source, place=f"line {n}")
        ok = all(_INT.fullmatch(w) for w in words[1:])
        if words[0] == "k" and len(words) == 2 and ok:
            close(n)
            time = int(words[1])
        elif words[0] == "a" and len(words) == 4 and ok:
            if time is None:
                raise BadInput(
                    "an agent line 'a ...' before any 'k T' line", source=source, place=f"line {n}"
                )
            a, v, w = (int(x) for x in words[1:])
            batch.append(Agent(a, cell(v, width), cell(w, width), join=time))
        elif words == ["s"]:
            close(n)
        elif words == ["end"]:
            close(n)
            ended = True
        else:
            raise BadInput(
                f"cannot read {raw.strip()!r} (expected 'k T', 'a ID INIT GOAL', 's' or 'end')",
                source=source,
                place=f"line {n}",
            )
    if not ended:
        raise BadInput("the stream does not finish with 'end'", source=source, place=f"line {n}")
    return tuple(events)


# -- conversion -----------------------------------------------------------------------------------


EXP1_BASE = {1: "Base-1", 2: "Base-1", 3: "Base-2", 4: "Base-2", 5: "Base-2"}
"""The paper: "Instances 1 and 2 were run with the MAPF instance Base-1; Instances 3-5 with Base-2"."""


def group_name(folder: str) -> str | None:
    """``20x20`` -> ``g1``, ``20x20_v3`` -> ``g3``; None for other folder names."""
    if folder == "20x20":
        return "g1"
    m = re.fullmatch(r"20x20_v(\d+)", folder)
    return f"g{m.group(1)}" if m else None


def map_name(grid_file: str) -> str:
    """``random20x20_10_grid.lp`` -> ``random10``, ``room20x20_grid.lp`` -> ``room``."""
    stem = grid_file.removesuffix("_grid.lp")
    m = re.fullmatch(r"([a-z]+)\d+x\d+(?:_(\d+))?", stem)
    return (m.group(1) + (m.group(2) or "")) if m else stem


@dataclass
class Converted:
    """An instance ready to be written: where to, and its manifest entry."""

    instance: Instance
    entry: Entry


@dataclass
class Conversion:
    """What :func:`collect` found: the instances, and notes on what the files lack."""

    items: list[Converted] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _instance_number(folder: Path) -> int:
    m = re.fullmatch(r"Instance(\d+)", folder.name)
    if m is None:  # pragma: no cover - callers glob Instance*
        raise BadInput("not an InstanceN folder", source=str(folder))
    return int(m.group(1))


def _instance_dirs(folder: Path) -> list[Path]:
    return sorted((p for p in folder.glob("Instance*") if p.is_dir()), key=_instance_number)


def _checked(inst: Instance, origin: list[str]) -> Instance:
    try:
        check_instance(inst)
    except BadInput as e:
        raise e.located(" + ".join(origin)) from None
    return inst


def _empty_grid_file(group: Path) -> Path:
    """The folder's ``grid.lp``, or else a sibling group's (README: all groups share one empty grid)."""
    own = group / "grid.lp"
    if own.is_file():
        return own
    for sibling in sorted(group.parent.glob("20x20*/grid.lp")):
        return sibling
    raise BadInput("no grid.lp here nor in a sibling 20x20* folder", source=str(group))


def convert_group(group: Path, root: Path, notes: list[str] | None = None) -> list[Converted]:
    """Experiment 1, one group folder: Base-1, Base-2 and its InstanceN files.

    The bases are the group's ``agents.lp`` files told apart by size (the smaller is Base-1);
    an InstanceN folder without one uses Base-1 (N = 1, 2) or Base-2 (N = 3..5), as the paper says.
    """
    g = group_name(group.name) or group.name
    grid_file = _empty_grid_file(group)
    grid = read_grid(grid_file)
    found: dict[int, list[tuple[Path, tuple[Agent, ...]]]] = {}
    for d in _instance_dirs(group):
        f = d / "agents.lp"
        if f.is_file():
            agents = read_agents(f)
            found.setdefault(len(agents), []).append((f, agents))
    if len(found) != 2:
        sizes = ", ".join(str(n) for n in sorted(found)) or "none"
        raise BadInput(
            f"expected agents.lp files of two sizes (Base-1, Base-2), found sizes {sizes}", source=str(group)
        )
    bases: dict[str, tuple[Path, tuple[Agent, ...]]] = {}
    for label, size in zip(("Base-1", "Base-2"), sorted(found), strict=True):
        files = found[size]
        for f, agents in files[1:]:
            if agents != files[0][1]:
                raise BadInput(f"differs from {files[0][0]}, another {label} of this group", source=str(f))
        bases[label] = files[0]

    def rel(p: Path) -> str:
        return p.relative_to(root).as_posix() if p.is_relative_to(root) else str(p)

    present = {_instance_number(d) for d in _instance_dirs(group)}
    for k in sorted(set(EXP1_BASE) - present):
        if notes is not None:
            notes.append(f"{rel(group)} has no Instance{k}: group {g} has no instance {k} (README anomaly)")
    inputs = {d: read_input(d / "input.txt") for d in _instance_dirs(group)}
    # the group's entry cells: where the agents of its instances join (one environment, one set
    # of doors); the planner keeps them free when an optimal plan allows (docs/semantics.md, 8)
    entries = frozenset(a.start for events in inputs.values() for e in events for a in e.join)
    out: list[Converted] = []
    for label, (f, agents) in bases.items():
        origin = [rel(grid_file), rel(f)]
        inst = _checked(Instance(grid, agents, entries=entries), origin)
        out.append(Converted(inst, exp1_base_entry(inst, g, label, origin=origin)))
    for d, events in inputs.items():
        k = _instance_number(d)
        which = EXP1_BASE.get(k)
        if which is None:
            raise BadInput("the paper has Instance1..5 per group only", source=str(d))
        own = d / "agents.lp"
        base_file, agents = (own, read_agents(own)) if own.is_file() else bases[which]
        origin = [rel(grid_file), rel(base_file), rel(d / "input.txt")]
        inst = _checked(Instance(grid, agents, events, entries=entries), origin)
        out.append(Converted(inst, exp1_instance_entry(inst, g, k, which, origin=origin)))
    return out


def convert_benchmarks(folder: Path, root: Path) -> list[Converted]:
    """Experiment 2: every ``InstanceI`` (base + ``inputK``) on every ``*_grid.lp`` map."""

    def rel(p: Path) -> str:
        return p.relative_to(root).as_posix() if p.is_relative_to(root) else str(p)

    grids = sorted(folder.glob("*_grid.lp"))
    if not grids:
        raise BadInput("no *_grid.lp map in this folder", source=str(folder))
    out: list[Converted] = []
    for gf in grids:
        m = map_name(gf.name)
        grid = read_grid(gf)
        for d in _instance_dirs(folder):
            i = _instance_number(d)
            agents_file = d / "agents.lp"
            agents = read_agents(agents_file)
            origin = [rel(gf), rel(agents_file)]
            inst = _checked(Instance(grid, agents), origin)
            out.append(Converted(inst, exp2_entry(inst, m, i, None, origin=origin)))
            inputs = sorted(d.glob("input*.txt"), key=lambda p: int(re.sub(r"\D", "", p.stem) or 0))
            for input_file in inputs:
                k = re.sub(r"\D", "", input_file.stem) or "1"
                o = [*origin, rel(input_file)]
                inst = _checked(Instance(grid, agents, read_input(input_file)), o)
                out.append(Converted(inst, exp2_entry(inst, m, i, k, origin=o)))
    return out


def collect(path: Path) -> Conversion:
    """Everything under ``path``: the whole benchmark folder, one group folder or ``MAPF_benchmarks``."""
    path = Path(path)
    out = Conversion()
    if not path.is_dir():
        raise BadInput("not a folder of the authors' instances", source=str(path))
    if group_name(path.name) is not None:
        out.items = convert_group(path, path.parent, out.notes)
        return out
    if list(path.glob("*_grid.lp")):
        out.items = convert_benchmarks(path, path.parent)
        return out
    groups = sorted(
        (p for p in path.iterdir() if p.is_dir() and group_name(p.name)),
        key=lambda p: int((group_name(p.name) or "g0")[1:]),
    )
    for g in groups:
        out.items += convert_group(g, path, out.notes)
    for b in sorted(p for p in path.iterdir() if p.is_dir() and list(p.glob("*_grid.lp"))):
        out.items += convert_benchmarks(b, path)
    if not out.items:
        raise BadInput("found no 20x20* group folder and no *_grid.lp map here", source=str(path))
    return out


def convert(path: Path, out_dir: Path, force: bool = False) -> Conversion:
    """Convert the authors' files under ``path`` into instance files under ``out_dir``.

    Writes ``out_dir/exp1/gG-base1.yaml``, ``gG-base2.yaml``, ``gG-instanceN.yaml``,
    ``out_dir/exp2/MAP-iI-base.yaml``, ``MAP-iI-inputK.yaml`` and ``out_dir/manifest.json``.
    Refuses to overwrite an existing file unless ``force``.
    """
    from dmapf.io.instance import dump_instance

    found = collect(path)
    items = found.items
    if not force:
        for c in items:
            target = out_dir / c.entry.file
            if target.exists():
                raise BadInput("exists; pass --force to overwrite it", source=str(target))
    for c in items:
        target = out_dir / c.entry.file
        target.parent.mkdir(parents=True, exist_ok=True)
        dump_instance(c.instance, target)
    write_manifest(out_dir, [c.entry for c in items], f"tplp: {path}")
    return found
