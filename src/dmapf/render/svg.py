"""The shapes of :mod:`dmapf.render.shapes` written as an SVG document (plain rects, circles,
lines and text; every element carries a ``class`` naming what it shows, agents a ``data-agent``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

from dmapf.render.scene import RGB, hex_colour
from dmapf.render.shapes import Circle, Label, Polyline, Rect, Shape

SVG_NS = "http://www.w3.org/2000/svg"


def _n(v: float) -> str:
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _paint(colour: RGB | None) -> str:
    return "none" if colour is None else hex_colour(colour)


def svg_document(size: tuple[int, int], shapes: Iterable[Shape]) -> str:
    """An SVG document of ``size`` pixels drawing ``shapes`` in order."""
    w, h = size
    root = ET.Element("svg", xmlns=SVG_NS, width=str(w), height=str(h), viewBox=f"0 0 {w} {h}", version="1.1")
    for s in shapes:
        if isinstance(s, Rect):
            if s.x0 == s.x1 or s.y0 == s.y1:
                stroke = _paint(s.outline or s.fill)
                ends = {"x1": _n(s.x0), "y1": _n(s.y0), "x2": _n(s.x1), "y2": _n(s.y1)}
                ET.SubElement(root, "line", {"class": s.kind, **ends, "stroke": stroke})
                continue
            # SVG centres a stroke on the edge, Pillow draws it inside: move the edge in by half.
            half = s.line / 2 if s.outline is not None else 0.0
            attrs = {
                "class": s.kind,
                "x": _n(s.x0 + half),
                "y": _n(s.y0 + half),
                "width": _n(s.x1 - s.x0 - 2 * half),
                "height": _n(s.y1 - s.y0 - 2 * half),
                "fill": _paint(s.fill),
            }
            if s.outline is not None:
                attrs |= {"stroke": _paint(s.outline), "stroke-width": _n(s.line)}
            ET.SubElement(root, "rect", attrs)
        elif isinstance(s, Circle):
            ET.SubElement(
                root,
                "circle",
                {
                    "class": s.kind,
                    "data-agent": str(s.agent),
                    "cx": _n(s.cx),
                    "cy": _n(s.cy),
                    "r": _n(s.r),
                    "fill": _paint(s.fill),
                },
            )
        elif isinstance(s, Polyline):
            points = " ".join(f"{_n(x)},{_n(y)}" for x, y in s.points)
            ET.SubElement(
                root,
                "polyline",
                {
                    "class": s.kind,
                    "points": points,
                    "fill": "none",
                    "stroke": _paint(s.colour),
                    "stroke-width": _n(s.line),
                    "stroke-linejoin": "round",
                    "stroke-linecap": "round",
                },
            )
        elif isinstance(s, Label):
            text = ET.SubElement(
                root,
                "text",
                {
                    "class": s.kind,
                    "x": _n(s.x),
                    "y": _n(s.y),
                    "fill": _paint(s.colour),
                    "font-size": str(s.size),
                    "font-family": "sans-serif",
                    "text-anchor": "middle" if s.centred else "start",
                    "dominant-baseline": "central",
                },
            )
            text.text = s.text
    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
