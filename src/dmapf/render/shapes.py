"""The picture as a list of simple shapes in pixels, shared by the Pillow and the SVG backends.

Keeping the composition (what goes where, in which colour) apart from the rasterising means a PNG
and an SVG of the same time step show the same thing, and each backend is a short loop.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from dmapf.model import AgentId, Grid, Vertex
from dmapf.render.scene import RGB, Scene, agent_colour, text_colour, tint

WHITE: RGB = (255, 255, 255)
BLACK: RGB = (0, 0, 0)
OBSTACLE: RGB = (60, 60, 66)
GRID_LINE: RGB = (218, 218, 224)
HEADER: RGB = (245, 245, 247)

# Below these cell sizes the detail would be noise: grid lines at 6 px, id numbers at 14 px.
MIN_CELL_FOR_LINES = 6
MIN_CELL_FOR_IDS = 14
# The automatic cell size aims at pictures about this many pixels across.
TARGET_PX = 640


@dataclass(frozen=True)
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float
    fill: RGB | None = None
    outline: RGB | None = None
    line: float = 1.0
    kind: str = "cell"


@dataclass(frozen=True)
class Circle:
    cx: float
    cy: float
    r: float
    fill: RGB
    agent: AgentId
    kind: str = "agent"


@dataclass(frozen=True)
class Polyline:
    points: tuple[tuple[float, float], ...]
    colour: RGB
    line: float
    kind: str = "path"


@dataclass(frozen=True)
class Label:
    x: float
    y: float
    text: str
    colour: RGB
    size: int
    centred: bool = True
    kind: str = "label"


Shape = Rect | Circle | Polyline | Label


@dataclass(frozen=True)
class Layout:
    """Pixel geometry: ``cell`` pixels per grid cell, a header strip of ``header`` pixels on top."""

    grid: Grid
    cell: int
    header: int

    @property
    def size(self) -> tuple[int, int]:
        return self.grid.width * self.cell, self.header + self.grid.height * self.cell

    def corner(self, x: float, y: float) -> tuple[float, float]:
        return x * self.cell, self.header + y * self.cell

    def centre(self, x: float, y: float) -> tuple[float, float]:
        return (x + 0.5) * self.cell, self.header + (y + 0.5) * self.cell

    def cell_rect(
        self,
        v: Vertex,
        *,
        inset: float = 0.0,
        fill: RGB | None = None,
        outline: RGB | None = None,
        line: float = 1.0,
        kind: str = "cell",
    ) -> Rect:
        x0, y0 = self.corner(*v)
        c = self.cell
        return Rect(x0 + inset, y0 + inset, x0 + c - inset, y0 + c - inset, fill, outline, line, kind)


def auto_cell(grid: Grid) -> int:
    """A cell size that makes the picture about ``TARGET_PX`` wide, within 4..48 pixels."""
    return max(4, min(48, TARGET_PX // max(grid.width, grid.height, 1)))


def layout_for(grid: Grid, cell: int | None = None) -> Layout:
    c = auto_cell(grid) if cell is None else cell
    if c < 1:
        raise ValueError("the cell size must be at least 1 pixel")
    # The time label needs room even when cells are tiny.
    return Layout(grid, c, header=max(18, min(32, c)))


def background(layout: Layout, blocked: Iterable[Vertex]) -> list[Shape]:
    """The empty map with the obstacles of one obstacle state."""
    w, h = layout.size
    out: list[Shape] = [
        Rect(0, 0, w, h, fill=WHITE, kind="background"),
        Rect(0, 0, w, layout.header, fill=HEADER, kind="header"),
    ]
    if layout.cell >= MIN_CELL_FOR_LINES:
        top = layout.header
        for x in range(layout.grid.width + 1):
            out.append(Rect(x * layout.cell, top, x * layout.cell, h, outline=GRID_LINE, kind="gridline"))
        for y in range(layout.grid.height + 1):
            yy = top + y * layout.cell
            out.append(Rect(0, yy, w, yy, outline=GRID_LINE, kind="gridline"))
    out.extend(layout.cell_rect(v, fill=OBSTACLE, kind="obstacle") for v in sorted(blocked))
    return out


def time_label(layout: Layout, t: int, horizon: int) -> Label:
    size = max(10, layout.header - 6)
    return Label(6, layout.header / 2, f"t = {t} / {horizon}", BLACK, size, centred=False, kind="time")


def step_bar(layout: Layout, filled: float) -> Rect:
    """A thin bar along the foot of the header, ``filled`` (0..1) of the way across: how far the
    current time step has played. It also keeps the sub-frames of a step distinct, which stops the
    GIF writer from merging a held frame into the one before (the frame count stays exact)."""
    w, _ = layout.size
    top = layout.header - 3
    return Rect(0, top, max(1.0, round(w * filled)), layout.header, fill=(120, 120, 130), kind="step")


def foreground(scene: Scene, layout: Layout, t: int, frac: float = 0.0) -> list[Shape]:
    """Goals (hollow, in the agent's colour), agents (filled discs, with their ids when the cells
    are large enough) and the time, at time ``t + frac``."""
    cell = layout.cell
    out: list[Shape] = []
    ring = max(1.0, cell / 8)
    for a, g in scene.goals_at(t):
        out.append(layout.cell_rect(g, inset=ring, outline=agent_colour(a), line=ring, kind="goal"))
    ids = cell >= MIN_CELL_FOR_IDS
    font = max(8, int(cell * 0.45))
    for p in scene.placed(t, frac):
        cx, cy = layout.centre(p.x, p.y)
        colour = agent_colour(p.agent)
        out.append(Circle(cx, cy, cell * 0.4, colour, p.agent))
        if ids:
            out.append(Label(cx, cy, str(p.agent), text_colour(colour), font, kind="id"))
    out.append(time_label(layout, t, scene.horizon))
    return out


def tunnel_overlay(
    scene: Scene,
    layout: Layout,
    agents: Sequence[AgentId],
    widths: Sequence[int],
    blocked: frozenset[Vertex] = frozenset(),
) -> list[Shape]:
    """The tunnels of ``agents`` as tinted cells (a wider tunnel paler, drawn first so the narrower
    ones show inside it, as in the paper's tunnel figure) and each agent's path as a line. Cells
    in ``blocked`` are left out, so that the obstacles drawn below stay visible."""
    out: list[Shape] = []
    levels = sorted(set(widths))
    for rank in reversed(range(len(levels))):
        # The narrowest tunnel gets the strongest tint, the widest the palest.
        amount = 0.45 if len(levels) == 1 else 0.45 - 0.3 * rank / (len(levels) - 1)
        for a in agents:
            colour = tint(agent_colour(a), amount)
            cells = sorted(scene.tunnel(a, levels[rank]) - blocked)
            out.extend(layout.cell_rect(v, fill=colour, kind="tunnel") for v in cells)
    for a in agents:
        pts = tuple(layout.centre(*v) for v in scene.traversal(a).vertices())
        colour = agent_colour(a)
        if len(pts) > 1:
            out.append(Polyline(pts, colour, max(1.0, layout.cell / 6)))
    return out
