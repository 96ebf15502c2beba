"""Instance files (docs/semantics.md, section 11): YAML (``.yaml``, ``.yml``) or JSON (``.json``), one schema.

The graph is either ``map:`` (a MovingAI map, its path relative to the instance file) or an
inline ``grid:`` with ``obstacles`` or ``rows``. Reading checks the schema field by field, then
the rules of :func:`dmapf.model.check_instance`; every complaint is a BadInput naming the file,
the line (where the format gives one) and the field.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from dmapf.errors import BadInput
from dmapf.io.document import (
    JSON_SUFFIXES,
    YAML_SUFFIXES,
    Document,
    dumps_json,
    dumps_yaml,
    flow,
    read_document,
    write_text,
)
from dmapf.io.movingai import grid_from_rows, read_map
from dmapf.model import (
    Agent,
    AtGoal,
    AtStart,
    Event,
    Grid,
    Instance,
    Objective,
    Settings,
    Vertex,
    check_instance,
)

T = TypeVar("T")

TOP_KEYS = ("map", "grid", "agents", "events", "settings", "entries")
AGENT_KEYS = ("id", "start", "goal")
EVENT_KEYS = ("time", "join", "leave", "add_obstacles", "remove_obstacles")
SETTINGS_KEYS = ("at_goal", "at_start", "following_conflicts", "objective", "bound")


def load_instance(path: Path | str) -> Instance:
    """The instance in the file ``path`` (format by suffix), checked; BadInput on any fault."""
    path = Path(path)
    doc = read_document(path)
    return _instance(doc, path.parent)


def instance_from_dict(data: object, source: str, base_dir: Path) -> Instance:
    """The instance described by ``data`` (the parsed file ``source``), checked.

    A ``map:`` path is resolved against ``base_dir``. Errors name ``source`` and the field path.
    """
    return _instance(Document(source, data), base_dir)


def _instance(doc: Document, base_dir: Path) -> Instance:
    top = doc.mapping(doc.data, "", required=("agents",), optional=TOP_KEYS)
    grid, map_path = _graph(doc, top, base_dir)
    agents = tuple(_agent(doc, a, p, 0) for a, p in doc.items(top["agents"], "agents"))
    events = tuple(_event(doc, e, p) for e, p in doc.items(_given(top, "events", []), "events"))
    settings = _settings(doc, _given(top, "settings", {}), "settings")
    entries = frozenset(doc.vertices(_given(top, "entries", []), "entries"))
    inst = Instance(grid, agents, events, settings, map_path, entries)
    try:
        check_instance(inst)
    except BadInput as e:
        raise doc.relocate(e) from None
    return inst


def event_from_dict(data: object, source: str, place: str) -> Event:
    """One event as an entry of ``events:`` reads it (schema only; whether it fits the instance is
    :func:`dmapf.model.check_instance`'s business). Errors name ``source`` and ``place`` (such as
    ``events[3]``) followed by the field."""
    doc = Document(source, data)
    return _event(doc, data, place)


def _given(data: dict[str, Any], key: str, empty: object) -> Any:
    """``data[key]``, or ``empty`` when the key is missing or null (``events:`` with nothing)."""
    value = data.get(key)
    return empty if value is None else value


def _graph(doc: Document, top: dict[str, Any], base_dir: Path) -> tuple[Grid, str | None]:
    """The grid from ``map:`` or ``grid:`` (exactly one), and the map reference as written."""
    if ("map" in top) == ("grid" in top):
        both = "both" if "map" in top else "neither"
        raise doc.error("map" if "map" in top else "", f"give exactly one of 'map' and 'grid', not {both}")
    if "map" in top:
        name = doc.string(top["map"], "map")
        path = base_dir / name
        if not path.is_file():
            raise doc.error("map", f"map file {name!r} not found (looked for {path})")
        return read_map(path), name
    return _grid(doc, top["grid"], "grid"), None


def _grid(doc: Document, value: object, place: str) -> Grid:
    g = doc.mapping(value, place, optional=("width", "height", "obstacles", "rows"))
    width = doc.optional(g, "width", place, lambda v, p: doc.integer(v, p, minimum=1))
    height = doc.optional(g, "height", place, lambda v, p: doc.integer(v, p, minimum=1))
    if "rows" in g:
        if "obstacles" in g:
            raise doc.error(f"{place}.rows", "give either 'rows' or 'obstacles', not both")
        return _rows(doc, g["rows"], f"{place}.rows", width, height)
    if width is None or height is None:
        key = "width" if width is None else "height"
        raise doc.error(place, f"missing key {key!r} (needed unless the grid is given by 'rows')")
    obstacles = doc.vertices(_given(g, "obstacles", []), f"{place}.obstacles")
    return Grid(width, height, frozenset(obstacles))


def _rows(doc: Document, value: object, place: str, width: int | None, height: int | None) -> Grid:
    rows = [doc.string(r, p) for r, p in doc.items(value, place)]
    if not rows:
        raise doc.error(place, "a grid needs at least one row")
    if height is not None and height != len(rows):
        raise doc.error(place, f"the grid has height {height} but {len(rows)} rows")
    expected = len(rows[0]) if width is None else width
    return grid_from_rows(rows, expected, lambda y, message: doc.error(f"{place}[{y}]", message))


def _agent(doc: Document, value: object, place: str, join: int) -> Agent:
    a = doc.mapping(value, place, required=AGENT_KEYS)
    return Agent(
        id=doc.integer(a["id"], f"{place}.id"),
        start=doc.vertex(a["start"], f"{place}.start"),
        goal=doc.vertex(a["goal"], f"{place}.goal"),
        join=join,
    )


def _event(doc: Document, value: object, place: str) -> Event:
    e = doc.mapping(value, place, required=("time",), optional=EVENT_KEYS)
    time = doc.integer(e["time"], f"{place}.time", minimum=0)

    def field(key: str) -> tuple[Any, str]:
        return _given(e, key, []), f"{place}.{key}"

    join, join_place = field("join")
    leave, leave_place = field("leave")
    return Event(
        time=time,
        join=tuple(_agent(doc, a, p, time) for a, p in doc.items(join, join_place)),
        leave=tuple(doc.integer(i, p) for i, p in doc.items(leave, leave_place)),
        add_obstacles=doc.vertices(*field("add_obstacles")),
        remove_obstacles=doc.vertices(*field("remove_obstacles")),
    )


def _settings(doc: Document, value: object, place: str) -> Settings:
    s = doc.mapping(value, place, optional=SETTINGS_KEYS)
    default = Settings()

    def read(key: str, reader: Callable[[Any, str], T], fallback: T) -> T:
        got = doc.optional(s, key, place, reader)
        return fallback if got is None else got

    return Settings(
        at_goal=read("at_goal", lambda v, p: doc.choice(v, p, AtGoal), default.at_goal),
        at_start=read("at_start", lambda v, p: doc.choice(v, p, AtStart), default.at_start),
        following_conflicts=read("following_conflicts", doc.boolean, default.following_conflicts),
        objective=read("objective", lambda v, p: doc.choice(v, p, Objective), default.objective),
        bound=read("bound", doc.integer, default.bound),
    )


# -- writing ------------------------------------------------------------------------------------


def _xy(v: Vertex) -> list[int]:
    return [v[0], v[1]]


def _agent_dict(a: Agent) -> dict[str, Any]:
    return {"id": a.id, "start": _xy(a.start), "goal": _xy(a.goal)}


def instance_to_dict(inst: Instance) -> dict[str, Any]:
    """The file form of ``inst``: ``map:`` when it came from a map file, else an inline grid.

    Events list only the changes they make; settings are written in full.
    """
    out: dict[str, Any] = {}
    if inst.map_path is not None:
        out["map"] = inst.map_path
    else:
        g = inst.grid
        out["grid"] = {
            "width": g.width,
            "height": g.height,
            "obstacles": [_xy(v) for v in sorted(g.obstacles, key=lambda v: (v[1], v[0]))],
        }
    out["agents"] = [_agent_dict(a) for a in inst.agents]
    if inst.events:
        out["events"] = [event_to_dict(e) for e in inst.events]
    if inst.entries:
        out["entries"] = [_xy(v) for v in sorted(inst.entries, key=lambda v: (v[1], v[0]))]
    s = inst.settings
    out["settings"] = {
        "at_goal": s.at_goal.value,
        "at_start": s.at_start.value,
        "following_conflicts": s.following_conflicts,
        "objective": s.objective.value,
        "bound": s.bound,
    }
    return out


def event_to_dict(e: Event) -> dict[str, Any]:
    """The file form of one event: only the changes it makes."""
    out: dict[str, Any] = {"time": e.time}
    if e.join:
        out["join"] = [_agent_dict(a) for a in e.join]
    if e.leave:
        out["leave"] = list(e.leave)
    if e.add_obstacles:
        out["add_obstacles"] = [_xy(v) for v in e.add_obstacles]
    if e.remove_obstacles:
        out["remove_obstacles"] = [_xy(v) for v in e.remove_obstacles]
    return out


def dumps_instance(inst: Instance, fmt: str = "yaml") -> str:
    """The text of ``inst`` as an instance file, ``fmt`` ``"yaml"`` or ``"json"``."""
    data = instance_to_dict(inst)
    if fmt == "json":
        return dumps_json(data)
    if fmt != "yaml":
        raise ValueError(f"unknown instance format {fmt!r}")
    # agents, events and vertex lists stay on one line each; the rest is block style
    data["agents"] = [flow(a) for a in data["agents"]]
    if "grid" in data:
        data["grid"] = {**data["grid"], "obstacles": flow(data["grid"]["obstacles"])}
    if "events" in data:
        data["events"] = [{k: flow(v) for k, v in e.items()} for e in data["events"]]
    if "entries" in data:
        data["entries"] = flow(data["entries"])
    return dumps_yaml(data)


def dump_instance(inst: Instance, path: Path) -> None:
    """Write ``inst`` to ``path``, as JSON for ``.json`` and YAML for ``.yaml``/``.yml``.

    A ``map:`` reference is written as stored in ``inst.map_path`` (relative to the instance file).
    """
    suffix = path.suffix.lower()
    if suffix not in (*YAML_SUFFIXES, *JSON_SUFFIXES):
        raise BadInput(
            f"unknown instance file type {suffix or path.name!r}; expected .yaml, .yml or .json",
            source=str(path),
        )
    write_text(path, dumps_instance(inst, "json" if suffix in JSON_SUFFIXES else "yaml"))
