"""A still of one time step as PNG (Pillow) or SVG, optionally with agents' tunnels drawn over
their paths, as in the paper's tunnel figure (section 5)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from PIL import Image

from dmapf.errors import BadInput
from dmapf.model import AgentId, Instance, Plan
from dmapf.render.frames import paint
from dmapf.render.scene import Scene
from dmapf.render.shapes import Shape, background, foreground, layout_for, tunnel_overlay
from dmapf.render.svg import svg_document

STILL_SUFFIXES = (".png", ".svg")


def _widths(width: int | Sequence[int]) -> list[int]:
    out = [width] if isinstance(width, int) else list(width)
    if not out or any(w < 0 for w in out):
        raise BadInput(f"tunnel widths must be non-negative integers, not {out}", place="width")
    return out


def still_shapes(
    instance: Instance,
    plan: Plan,
    *,
    time: int = 0,
    tunnels: Iterable[AgentId] = (),
    width: int | Sequence[int] = 0,
    cell: int | None = None,
) -> tuple[tuple[int, int], list[Shape], list[Shape]]:
    """The picture's size, its background shapes (map, obstacles at ``time``, tunnels) and its
    foreground shapes (goals, agents, time). Raises :class:`BadInput` for a time outside the plan
    or a tunnel agent without a path."""
    scene = Scene(instance, plan)
    if not 0 <= time <= scene.horizon:
        raise BadInput(f"time {time} is outside the plan's times 0..{scene.horizon}", place="time")
    ids = list(dict.fromkeys(tunnels))
    missing = scene.check_agents(ids)
    if missing:
        raise BadInput(
            f"agent {missing[0]} has no path in the plan, so it has no tunnel to draw", place="tunnels"
        )
    layout = layout_for(instance.grid, cell)
    blocked = scene.blocked_at(time)
    under = tunnel_overlay(scene, layout, ids, _widths(width), blocked) if ids else []
    back = [*background(layout, blocked), *under]
    return layout.size, back, foreground(scene, layout, time)


def render_still(
    instance: Instance,
    plan: Plan,
    path: str | Path,
    *,
    time: int = 0,
    tunnels: Iterable[AgentId] = (),
    width: int | Sequence[int] = 0,
    cell: int | None = None,
) -> None:
    """Write the state at ``time`` as ``.png`` or ``.svg`` (by ``path``'s suffix). With ``tunnels``
    (agent ids) their paths are drawn with their tunnels of ``width`` around them; several widths
    (e.g. ``(0, 1, 2)``) are drawn nested, the narrower ones stronger."""
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in STILL_SUFFIXES:
        raise BadInput(f"a still is written as {' or '.join(STILL_SUFFIXES)}", source=str(out))
    size, back, front = still_shapes(instance, plan, time=time, tunnels=tunnels, width=width, cell=cell)
    if suffix == ".svg":
        out.write_text(svg_document(size, [*back, *front]), encoding="utf-8")
        return
    image = Image.new("RGB", size, (255, 255, 255))
    paint(image, [*back, *front], None)
    image.save(out, format="PNG", optimize=True)
