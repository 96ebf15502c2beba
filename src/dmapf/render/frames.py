"""Frames drawn with Pillow: one pre-rendered background per obstacle state, then a few shapes per
frame on a copy of it. No matplotlib per frame, so a 32x32 map with 100 agents animates in seconds.

Frames are palette ("P") images sharing one :class:`Palette`: the colours come from a small fixed
set (the agent table, tints, a few greys), so a GIF needs no per-frame quantisation, which is both
the slow part of writing GIFs and the part that would shift the agents' colours.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import lru_cache

from PIL import Image, ImageDraw, ImageFont

from dmapf.render.scene import RGB, Scene
from dmapf.render.shapes import (
    Circle,
    Label,
    Layout,
    Polyline,
    Rect,
    Shape,
    background,
    foreground,
    step_bar,
)


class Palette:
    """Colour -> palette index, allocated on first use; when all 256 are taken, the nearest."""

    def __init__(self) -> None:
        self._colours: list[RGB] = []
        self._index: dict[RGB, int] = {}

    def __call__(self, colour: RGB) -> int:
        i = self._index.get(colour)
        if i is None:
            if len(self._colours) < 256:
                i = len(self._colours)
                self._colours.append(colour)
            else:
                i = min(range(256), key=lambda j: _distance(self._colours[j], colour))
            self._index[colour] = i
        return i

    def flat(self) -> list[int]:
        padded = self._colours + [(0, 0, 0)] * (256 - len(self._colours))
        return [v for c in padded for v in c]


def _distance(a: RGB, b: RGB) -> int:
    return sum((p - q) ** 2 for p, q in zip(a, b, strict=True))


@lru_cache(maxsize=32)
def font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    # Pillow's bundled font scales when FreeType is available, and falls back to a fixed bitmap.
    return ImageFont.load_default(size=size)


@lru_cache(maxsize=4096)
def _text_mask(text: str, size: int, anchor: str) -> tuple[Image.Image, tuple[int, int]]:
    """``text`` as a 1-bit mask and the offset of its corner from the anchor point."""
    f = font(size)
    left, top, right, bottom = (round(v) for v in f.getbbox(text, anchor=anchor))
    mask = Image.new("1", (max(1, right - left), max(1, bottom - top)), 0)
    ImageDraw.Draw(mask).text((-left, -top), text, fill=1, font=f, anchor=anchor)
    return mask, (left, top)


def paint(image: Image.Image, shapes: Iterable[Shape], palette: Palette | None) -> None:
    """Draw ``shapes`` on ``image`` (a "P" image with ``palette``, or an "RGB" one without)."""
    draw = ImageDraw.Draw(image)

    def ink(colour: RGB | None) -> int | RGB | None:
        if colour is None or palette is None:
            return colour
        return palette(colour)

    for s in shapes:
        if isinstance(s, Rect):
            if s.x0 == s.x1 or s.y0 == s.y1:
                draw.line([(s.x0, s.y0), (s.x1, s.y1)], fill=ink(s.outline or s.fill), width=1)
            else:
                # Pillow includes the right and bottom edges; the shapes give them exclusive.
                box = (s.x0, s.y0, s.x1 - 1, s.y1 - 1)
                draw.rectangle(box, fill=ink(s.fill), outline=ink(s.outline), width=round(s.line))
        elif isinstance(s, Circle):
            draw.ellipse((s.cx - s.r, s.cy - s.r, s.cx + s.r, s.cy + s.r), fill=ink(s.fill))
        elif isinstance(s, Polyline):
            draw.line(list(s.points), fill=ink(s.colour), width=max(1, round(s.line)), joint="curve")
        elif isinstance(s, Label):
            anchor = "mm" if s.centred else "lm"
            if palette is None:
                draw.text((s.x, s.y), s.text, fill=ink(s.colour), font=font(s.size), anchor=anchor)
            else:
                # Palette images get unsmoothed text anyway; stamping a cached mask of the same
                # glyphs is much faster than laying the text out again for every agent and frame.
                mask, (dx, dy) = _text_mask(s.text, s.size, anchor)
                image.paste(palette(s.colour), (round(s.x) + dx, round(s.y) + dy), mask)


class FrameMaker:
    """Draws the frames of one scene; backgrounds (with ``under``, e.g. tunnels, drawn below the
    agents) are drawn once per obstacle state."""

    def __init__(
        self, scene: Scene, layout: Layout, *, palette: Palette | None = None, under: Sequence[Shape] = ()
    ) -> None:
        self.scene = scene
        self.layout = layout
        self.palette = palette
        self.under = tuple(under)
        self._states = scene.obstacle_states()
        self._backgrounds: dict[int, Image.Image] = {}

    def _state_index(self, t: int) -> int:
        return max(n for n, (k, _) in enumerate(self._states) if k <= t or n == 0)

    def background(self, t: int) -> Image.Image:
        i = self._state_index(t)
        img = self._backgrounds.get(i)
        if img is None:
            mode = "P" if self.palette is not None else "RGB"
            img = Image.new(mode, self.layout.size, 0 if mode == "P" else (255, 255, 255))
            paint(img, [*background(self.layout, self._states[i][1]), *self.under], self.palette)
            self._backgrounds[i] = img
        return img

    def frame(self, t: int, frac: float = 0.0, played: float | None = None) -> Image.Image:
        """The picture at time ``t + frac``; with ``played``, the step bar filled that far."""
        img = self.background(t).copy()
        shapes = foreground(self.scene, self.layout, t, frac)
        if played is not None:
            shapes.append(step_bar(self.layout, played))
        paint(img, shapes, self.palette)
        if self.palette is not None:
            # Indices are stable, so the palette as it stands now is right for every frame so far.
            img.putpalette(self.palette.flat())
        return img
