"""MovingAI benchmark files: ``.map`` grids and ``.scen`` scenarios (movingai.com/benchmarks/formats).

A ``.map`` is a header ``type octile``, ``height H``, ``width W``, ``map``, then H rows of W
characters: ``.`` and ``G`` (and swamp ``S``) are free; ``@``, ``O``, ``T`` (and water ``W``) are
blocked. A ``.scen`` is ``version 1`` then one tab-separated row per agent: bucket, map, width,
height, start x, start y, goal x, goal y, optimal length, with x the column and y the row.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from dmapf.errors import BadInput
from dmapf.io.document import read_text, show, write_text
from dmapf.model import Agent, Grid, Instance, Vertex, check_instance, fmt_vertex

FREE = ".GS"
BLOCKED = "@OTW"


def row_obstacles(row: str, y: int) -> list[Vertex]:
    """The blocked cells of ``row``, the ``y``-th row of a grid.

    Raises ValueError, saying which character at which column is unknown, for the caller to locate.
    """
    out: list[Vertex] = []
    for x, c in enumerate(row):
        if c in BLOCKED:
            out.append((x, y))
        elif c not in FREE:
            raise ValueError(
                f"unknown character {show(c)} in column {x} (free: {' '.join(FREE)}; "
                f"blocked: {' '.join(BLOCKED)})"
            )
    return out


def grid_from_rows(rows: Sequence[str], width: int, locate: Callable[[int, str], BadInput]) -> Grid:
    """The grid drawn by ``rows``, each of ``width`` MovingAI characters.

    A row of another length or with an unknown character raises ``locate(y, message)``.
    """
    obstacles: list[Vertex] = []
    for y, row in enumerate(rows):
        if len(row) != width:
            raise locate(y, f"row {y} has {len(row)} characters, expected the width {width}")
        try:
            obstacles += row_obstacles(row, y)
        except ValueError as e:
            raise locate(y, f"row {y}: {e}") from None
    return Grid(width, len(rows), frozenset(obstacles))


# -- .map ---------------------------------------------------------------------------------------


def read_map(path: Path | str) -> Grid:
    """The grid of the MovingAI map ``path``; CRLF line ends and trailing blank lines are fine.

    Every malformed header or row is a BadInput naming the file and the line.
    """
    path = Path(path)
    source = str(path)
    lines = read_text(path).splitlines()

    def error(n: int, message: str) -> BadInput:
        return BadInput(message, source=source, place=f"line {n + 1}")

    header: dict[str, tuple[int, str]] = {}
    for n, line in enumerate(lines):
        words = line.split()
        if words == ["map"]:
            break
        if len(words) != 2 or words[0] not in ("type", "height", "width"):
            raise error(
                n, f"expected a header line 'type octile', 'height H', 'width W' or 'map', got {show(line)}"
            )
        header[words[0]] = (n, words[1])
    else:
        raise error(max(len(lines) - 1, 0), "no 'map' line: the header is type, height, width, map")
    first = n + 1
    size: dict[str, int] = {}
    for key in ("height", "width"):
        if key not in header:
            raise error(n, f"the header has no '{key}' line")
        at, value = header[key]
        if not value.isdigit() or int(value) == 0:
            raise error(at, f"the {key} must be a positive integer, got {show(value)}")
        size[key] = int(value)
    height, width = size["height"], size["width"]

    rows = lines[first:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise error(first + min(len(rows), height), f"expected {height} rows after 'map', got {len(rows)}")
    return grid_from_rows(rows, width, lambda y, message: error(first + y, message))


def write_map(grid: Grid, path: Path) -> None:
    """Write ``grid`` as a MovingAI map (``.`` free, ``@`` blocked)."""
    header = ["type octile", f"height {grid.height}", f"width {grid.width}", "map"]
    write_text(path, "\n".join([*header, *grid.rows()]) + "\n")


# -- .scen --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScenEntry:
    """One row of a scenario: one agent's start and goal on the map ``map_name``."""

    bucket: int
    map_name: str
    width: int
    height: int
    start: Vertex
    goal: Vertex
    optimal_length: float


SCEN_COLUMNS = (
    "bucket",
    "map",
    "width",
    "height",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "optimal_length",
)


def read_scen(path: Path | str) -> list[ScenEntry]:
    """The rows of the MovingAI scenario ``path``, in file order (blank lines skipped).

    The first line must be ``version 1``; every row has the nine columns of :data:`SCEN_COLUMNS`
    (tab-separated, or separated by spaces when there is no tab).
    """
    path = Path(path)
    return [e for _, e in _read_scen_lines(path)]


def _read_scen_lines(path: Path) -> list[tuple[int, ScenEntry]]:
    """The entries of the scenario ``path`` with their line numbers."""
    source = str(path)
    lines = read_text(path).splitlines()
    if not lines or lines[0].split()[:1] != ["version"]:
        first = show(lines[0]) if lines else "an empty file"
        raise BadInput(f"expected the first line 'version 1', got {first}", source=source, place="line 1")
    out: list[tuple[int, ScenEntry]] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        place = f"line {n}"
        if len(fields) != len(SCEN_COLUMNS):
            raise BadInput(
                f"expected {len(SCEN_COLUMNS)} columns ({', '.join(SCEN_COLUMNS)}), got {len(fields)}",
                source=source,
                place=place,
            )
        numbers = []
        for name, text in zip(SCEN_COLUMNS[2:8], fields[2:8], strict=True):
            if not text.strip().isdigit():
                raise BadInput(
                    f"{name} must be a non-negative integer, got {show(text)}", source=source, place=place
                )
            numbers.append(int(text))
        if not fields[0].strip().lstrip("-").isdigit():
            raise BadInput(f"bucket must be an integer, got {show(fields[0])}", source=source, place=place)
        try:
            length = float(fields[8])
        except ValueError:
            raise BadInput(
                f"optimal_length must be a number, got {show(fields[8])}", source=source, place=place
            ) from None
        w, h, sx, sy, gx, gy = numbers
        out.append((n, ScenEntry(int(fields[0]), fields[1].strip(), w, h, (sx, sy), (gx, gy), length)))
    return out


def _number(x: float) -> str:
    return str(int(x)) if x.is_integer() else repr(x)


def write_scen(entries: Iterable[ScenEntry], path: Path) -> None:
    """Write ``entries`` as a MovingAI scenario (``version 1``, tab-separated rows)."""
    rows = ["version 1"]
    for e in entries:
        cells = [e.bucket, e.map_name, e.width, e.height, *e.start, *e.goal, _number(e.optimal_length)]
        rows.append("\t".join(str(c) for c in cells))
    write_text(path, "\n".join(rows) + "\n")


# -- instances from benchmarks ------------------------------------------------------------------


def relative_path(target: Path, base_dir: Path) -> str:
    """``target`` as a POSIX path relative to ``base_dir`` (absolute when on another drive)."""
    try:
        return Path(os.path.relpath(target.resolve(), base_dir.resolve())).as_posix()
    except ValueError:  # pragma: no cover - Windows, different drives
        return target.resolve().as_posix()


def instance_from_scenario(
    map_path: Path, scen_path: Path, k: int, instance_path: Path | None = None
) -> Instance:
    """The MAPF instance of the first ``k`` rows of ``scen_path`` on ``map_path``: agents 1..k.

    The instance keeps a reference to the map, relative to the folder of ``instance_path`` (the
    file it will be written to) or else to the working directory. Raises BadInput when ``k`` is not
    in 1..rows, a row's size disagrees with the map, or a start or goal is outside or blocked.
    """
    grid = read_map(map_path)
    entries = _read_scen_lines(scen_path)
    if k < 1:
        raise BadInput(f"the number of agents must be positive, got {k}", source=str(scen_path))
    if k > len(entries):
        raise BadInput(
            f"asks for {k} agents, but the scenario has only {len(entries)} rows", source=str(scen_path)
        )
    agents = [
        _scen_agent(i, n, e, grid, map_path, scen_path) for i, (n, e) in enumerate(entries[:k], start=1)
    ]
    base = instance_path.parent if instance_path is not None else Path.cwd()
    inst = Instance(grid, tuple(agents), map_path=relative_path(map_path, base))
    try:
        check_instance(inst)
    except BadInput as e:
        raise e.located(str(scen_path)) from None
    return inst


def _scen_agent(i: int, line: int, e: ScenEntry, grid: Grid, map_path: Path, scen_path: Path) -> Agent:
    """Agent ``i`` from the scenario row ``e`` on ``line``, checked against ``grid``."""
    place = f"line {line}"
    if (e.width, e.height) != (grid.width, grid.height):
        raise BadInput(
            f"the row is for a {e.width}x{e.height} map, but {map_path.name} is {grid.width}x{grid.height}",
            source=str(scen_path),
            place=place,
        )
    for what, v in (("start", e.start), ("goal", e.goal)):
        if not grid.in_bounds(v):
            raise BadInput(
                f"agent {i}: the {what} {fmt_vertex(v)} is outside the map",
                source=str(scen_path),
                place=place,
            )
        if v in grid.obstacles:
            raise BadInput(
                f"agent {i}: the {what} {fmt_vertex(v)} is blocked in {map_path.name}",
                source=str(scen_path),
                place=place,
            )
    return Agent(i, e.start, e.goal)
