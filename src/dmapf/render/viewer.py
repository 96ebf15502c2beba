"""The HTML viewer: one self-contained file (the page ``viewer.html`` with the plan embedded as
JSON; inline script and style, nothing fetched) that plays the plan on a canvas.

It has play, pause, step and a time slider; the stages of an online run (``--trace DIR``) marked
on the slider; a toggle for each agent's tunnel; and, when the plan is invalid, the validator's
violations marked at their vertex and time and listed (a click jumps to the time).
"""

from __future__ import annotations

import html
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

from dmapf.errors import BadInput
from dmapf.io.document import read_document
from dmapf.io.plan import load_plan
from dmapf.model import AgentId, Instance, Plan
from dmapf.render.scene import Scene, agent_colour, hex_colour, text_colour
from dmapf.validate import Violation, validate

_DATA_TOKEN = "__DMAPF_DATA__"
_TITLE_TOKEN = "__DMAPF_TITLE__"
_STAGE_FILE = re.compile(r"stage-(\d+)\.json")


@dataclass(frozen=True)
class Stage:
    """Stage ``number`` of an online run began at ``time`` (stage 0, the initial plan, at 0)."""

    number: int
    time: int


def first_difference(old: Plan, new: Plan) -> int | None:
    """The earliest time at which ``new`` puts an agent elsewhere than ``old`` does (finished
    traversals taken to stay at their last vertex), or has an agent that ``old`` has not (at its
    start time); None if the two agree everywhere."""
    times: list[int] = []
    for r in new:
        if r.agent not in old:
            times.append(r.start_time)
            continue
        end = max(new.horizon, old.horizon)
        for t in range(min(r.start_time, old[r.agent].start_time), end + 1):
            if new.position(r.agent, t, stay=True) != old.position(r.agent, t, stay=True):
                times.append(t)
                break
    return min(times, default=None)


def infer_stages(plans: Sequence[Plan], instance: Instance | None = None) -> list[Stage]:
    """The stages of a trace, stage N > 0 at the first time its plan differs from stage N-1's.

    A stage whose plan changes nothing is placed at its event's time when ``instance`` has one
    event per stage after the first, and left out otherwise (there is nothing to see there).
    """
    events = instance.events if instance is not None else ()
    out = [Stage(0, 0)] if plans else []
    for n in range(1, len(plans)):
        t = first_difference(plans[n - 1], plans[n])
        if t is None and len(events) == len(plans) - 1:
            t = events[n - 1].time
        if t is not None:
            out.append(Stage(n, t))
    return out


def read_stats_stages(path: Path) -> list[Stage]:
    """The stages recorded in a ``--stats`` file: a JSON list of records with "stage" and "time"."""
    doc = read_document(path, (".json",))
    if not isinstance(doc.data, list):
        raise BadInput("expected a JSON list of stage records", source=str(path))
    out: list[Stage] = []
    for i, rec in enumerate(doc.data):
        place = f"[{i}]"
        if not isinstance(rec, dict):
            raise BadInput("expected a record with 'stage' and 'time'", source=str(path), place=place)
        for key in ("stage", "time"):
            value = rec.get(key)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise BadInput(
                    f"'{key}' must be a non-negative integer, not {value!r}", source=str(path), place=place
                )
        out.append(Stage(rec["stage"], rec["time"]))
    return out


def load_stages(trace: Path, stats: Path | None = None, instance: Instance | None = None) -> list[Stage]:
    """The stages of the trace directory ``trace`` (its ``stage-N.json`` plan files): their times
    from ``stats`` when given, else inferred from the plans (:func:`infer_stages`)."""
    if not trace.is_dir():
        raise BadInput("is not a directory (expected a --trace directory of stage-N.json files)", str(trace))
    numbered = sorted((int(m.group(1)), p) for p in trace.iterdir() if (m := _STAGE_FILE.fullmatch(p.name)))
    if not numbered:
        raise BadInput("holds no stage-N.json files", source=str(trace))
    if stats is not None:
        known = {n for n, _ in numbered}
        return [s for s in read_stats_stages(stats) if s.number in known]
    return infer_stages([load_plan(p) for _, p in numbered], instance)


def viewer_data(
    instance: Instance,
    plan: Plan,
    *,
    stages: Iterable[Stage] = (),
    width: int = 0,
    tunnels: Iterable[AgentId] = (),
    time: int = 0,
    violations: Iterable[Violation] = (),
) -> dict[str, Any]:
    """What the page draws, as plain JSON-able data (positions resolved by :class:`Scene`)."""
    if width < 0:
        raise BadInput(f"the tunnel width must be a non-negative integer, not {width}", place="width")
    scene = Scene(instance, plan)
    agents = []
    for a in scene.agent_ids:
        r = plan[a]
        colour = agent_colour(a)
        goal, span = scene.goal(a), scene.goal_span(a)
        agents.append(
            {
                "id": a,
                "colour": hex_colour(colour),
                "text": hex_colour(text_colour(colour)),
                "start_time": r.start_time,
                "last_time": scene.last_time(a),
                "path": [list(v) for v in r.path],
                "goal": None if goal is None else list(goal),
                "goal_from": span[0] if span else 0,
                "goal_to": span[1] if span else -1,
                "tunnel": sorted([list(v) for v in scene.tunnel(a, width)]),
            }
        )
    return {
        "grid": {"width": instance.grid.width, "height": instance.grid.height},
        "horizon": scene.horizon,
        "obstacles": [{"time": k, "cells": sorted(list(v) for v in b)} for k, b in scene.obstacle_states()],
        "agents": agents,
        "stages": [{"stage": s.number, "time": s.time} for s in stages],
        "width": width,
        "tunnels": [a for a in dict.fromkeys(tunnels) if a in plan],
        "time": max(0, min(time, scene.horizon)),
        "violations": [v.as_dict() for v in violations],
    }


def viewer_page(data: dict[str, Any], title: str = "dmapf plan") -> str:
    """The page with ``data`` embedded."""
    template = files("dmapf.render").joinpath("viewer.html").read_text(encoding="utf-8")
    # "<" escaped so that no string in the data can close the script element.
    payload = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    return template.replace(_TITLE_TOKEN, html.escape(title)).replace(_DATA_TOKEN, payload)


def render_html(
    instance: Instance,
    plan: Plan,
    path: str | Path,
    *,
    stages: Iterable[Stage] = (),
    width: int = 0,
    tunnels: Iterable[AgentId] = (),
    time: int = 0,
    check: bool = True,
    title: str | None = None,
) -> list[Violation]:
    """Write the viewer for ``plan`` at ``path``: ``stages`` marked on the slider, tunnels of
    ``width`` available for every agent (those of ``tunnels`` shown at first), opening at
    ``time`` (the page's URL hash ``#t=T`` overrides it). With ``check`` the plan is validated and
    its violations shown; they are also returned."""
    violations = list(validate(instance, plan).violations) if check else []
    data = viewer_data(
        instance, plan, stages=stages, width=width, tunnels=tunnels, time=time, violations=violations
    )
    out = Path(path)
    out.write_text(viewer_page(data, title or f"dmapf: {out.stem}"), encoding="utf-8")
    return violations
