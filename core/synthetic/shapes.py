"""Marking shapes in a local frame: x along the direction of travel, y to the driver's left.

Each function returns a shapely geometry centred on the origin (arrows, text) or placed in the
frame it is given (crossings, teeth), sizes in metres. The defaults are the Taiwanese standard
the demo scenes draw; `ArrowSpec` and the keyword arguments take the other standards' sizes
(core/standards.py).
"""
import math
from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

SHAFT_W = 0.30
HEAD_W = 0.90
HEAD_L = 1.4


@dataclass(frozen=True)
class ArrowSpec:
    """An arrow's sizes and style. The defaults are the demo's 5 m Taiwanese arrow."""
    length: float = 5.0
    shaft_w: float = SHAFT_W
    head_w: float = HEAD_W
    head_l: float = HEAD_L
    head: str = "triangle"        # triangle, barbed (concave back), slender (shouldered)
    turn_deg: float = 45.0        # angle of a turn branch off the shaft

    @property
    def plain(self):
        """The demo's own arrow, drawn with its original numbers (keeps default scenes as
        they were)."""
        return self == ArrowSpec()

    @property
    def back(self):
        """Distance from the tip back to where the shaft meets the head."""
        return 0.7 * self.head_l if self.head == "barbed" else self.head_l


DEFAULT_ARROW = ArrowSpec()


def _head(tip_x, tip_y=0.0, angle=0.0, spec=DEFAULT_ARROW):
    """Arrow head with its tip at (tip_x, tip_y), pointing along `angle` degrees."""
    w, length = spec.head_w / 2, spec.head_l
    if spec.head == "barbed":
        pts = [(0, 0), (-length, w), (-0.7 * length, 0), (-length, -w)]
    elif spec.head == "slender":
        pts = [(0, 0), (-0.8 * length, w), (-length, w), (-length, -w), (-0.8 * length, -w)]
    else:
        pts = [(0, 0), (-length, w), (-length, -w)]
    tri = affinity.rotate(Polygon(pts), angle, origin=(0, 0))
    return affinity.translate(tri, tip_x, tip_y)


def _branch(side, spec=DEFAULT_ARROW):
    """A turn branch leaving the shaft towards `side` (+1 left, -1 right)."""
    if spec.plain:
        start = (-0.6, 0.0)
        end = (0.5, side * 0.9)
        stem = LineString([start, end]).buffer(SHAFT_W / 2, cap_style="flat")
        angle = 45.0 * side
        return unary_union([stem, _head(end[0] + 0.55, end[1] + side * 0.55, angle)])
    s = spec.length / 5.0
    a = math.radians(spec.turn_deg)
    start = (-0.6 * s, 0.0)
    reach = 1.2 * s + 0.3 * spec.head_l   # the stem's length before the head
    end = (start[0] + reach * math.cos(a), side * reach * math.sin(a))
    stem = LineString([start, end]).buffer(spec.shaft_w / 2, cap_style="flat")
    tip = (end[0] + spec.back * math.cos(a), end[1] + side * spec.back * math.sin(a))
    return unary_union([stem, _head(*tip, side * spec.turn_deg, spec)])


def straight_arrow(length=5.0, spec=None):
    spec = spec or ArrowSpec(length=length)
    if spec.plain:
        length = spec.length
        shaft = box(-length / 2, -SHAFT_W / 2, length / 2 - HEAD_L + 0.01, SHAFT_W / 2)
        return unary_union([shaft, _head(length / 2)])
    half = spec.length / 2
    shaft = box(-half, -spec.shaft_w / 2, half - spec.back + 0.01, spec.shaft_w / 2)
    return unary_union([shaft, _head(half, 0.0, 0.0, spec)])


def straight_left_arrow(length=5.0, spec=None):
    spec = spec or ArrowSpec(length=length)
    return unary_union([straight_arrow(spec=spec), _branch(+1, spec)])


def straight_right_arrow(length=5.0, spec=None):
    spec = spec or ArrowSpec(length=length)
    return unary_union([straight_arrow(spec=spec), _branch(-1, spec)])


def _stem(spec):
    """The shaft of an arrow whose heads are all on branches: tail to the branch point."""
    if spec.plain:
        return box(-spec.length / 2, -SHAFT_W / 2, 0.0, SHAFT_W / 2)
    return box(-spec.length / 2, -spec.shaft_w / 2, -0.6 * spec.length / 5.0 + spec.shaft_w,
               spec.shaft_w / 2)


def left_right_arrow(length=5.0, spec=None):
    spec = spec or ArrowSpec(length=length)
    return unary_union([_stem(spec), _branch(+1, spec), _branch(-1, spec)])


def turn_arrow(side, spec=DEFAULT_ARROW):
    """A turn-only arrow: the shaft bends to `side` (+1 left, -1 right), one head."""
    return unary_union([_stem(spec), _branch(side, spec)])


def merge_arrow(side, spec=DEFAULT_ARROW):
    """A lane-drop arrow: straight, then a slant of 20° towards `side`, one head."""
    half = spec.length / 2
    a = math.radians(20.0)
    knee = (-half + 0.45 * spec.length, 0.0)
    run = spec.length - 0.45 * spec.length - spec.back
    end = (knee[0] + run * math.cos(a), side * run * math.sin(a))
    path = LineString([(-half, 0.0), knee, end]).buffer(spec.shaft_w / 2, cap_style="flat",
                                                        join_style="mitre")
    tip = (end[0] + spec.back * math.cos(a), end[1] + side * spec.back * math.sin(a))
    return unary_union([path, _head(*tip, side * 20.0, spec)])


# Stroke paths of the digits, in a 1 × 2 cell (x up the character, y to its left).
_DIGITS = {
    "5": [[(1.0, -0.5), (1.0, 0.5), (0.55, 0.5), (0.55, -0.3), (0.25, -0.5), (0.0, -0.3),
           (0.0, 0.5)]],
    "0": [[(0.0, -0.5), (1.0, -0.5), (1.0, 0.5), (0.0, 0.5), (0.0, -0.5)]],
    "1": [[(0.0, 0.0), (1.0, 0.0), (0.8, 0.3)]],
    "2": [[(1.0, 0.5), (1.0, -0.5), (0.5, -0.5), (0.5, 0.5), (0.0, 0.5), (0.0, -0.5)]],
    "3": [[(1.0, 0.5), (1.0, -0.5), (0.0, -0.5), (0.0, 0.5)], [(0.5, 0.4), (0.5, -0.5)]],
    "4": [[(1.0, 0.5), (0.45, 0.5), (0.45, -0.5)], [(1.0, -0.2), (0.0, -0.2)]],
    "6": [[(1.0, -0.5), (1.0, 0.5), (0.0, 0.5), (0.0, -0.5), (0.5, -0.5), (0.5, 0.5)]],
    "7": [[(1.0, 0.5), (1.0, -0.5), (0.0, 0.1)]],
    "8": [[(0.0, -0.5), (1.0, -0.5), (1.0, 0.5), (0.0, 0.5), (0.0, -0.5)],
          [(0.5, 0.5), (0.5, -0.5)]],
    "9": [[(0.0, 0.5), (0.0, -0.5), (1.0, -0.5), (1.0, 0.5), (0.5, 0.5), (0.5, -0.5)]],
}


def speed_text(text="50", height=2.5, width=0.8, stroke=0.15):
    """Digits elongated along travel (as painted, so a driver reads them), as one geometry."""
    parts = []
    for i, ch in enumerate(text):
        y_off = (len(text) - 1) / 2 * (width + 0.3) - i * (width + 0.3)
        for path in _DIGITS[ch]:
            pts = [(x * height - height / 2, y * width + y_off) for x, y in path]
            parts.append(LineString(pts).buffer(stroke / 2, cap_style="flat", join_style="mitre"))
    return unary_union(parts)


def outline_box(length, width, line_w=0.15):
    """Rectangle outline (a polygon with a hole), for the motorcycle waiting zone."""
    outer = box(-length / 2, -width / 2, length / 2, width / 2)
    return outer.difference(outer.buffer(-line_w, join_style="mitre"))


# --- crossings, in an arm's frame: x along the road (away from the centre), y across -------

def stripes(x0, length, y_lo, y_hi, width=0.4, gap=0.4, margin=0.5):
    """Bars along travel, repeated across the road: zebra and continental crossings."""
    return unary_union([box(x0, y, x0 + length, y + width)
                        for y in np.arange(y_lo + margin, y_hi - width, width + gap)])


def ladder(x0, length, y_lo, y_hi, width=0.4, gap=0.6, line_w=0.3):
    """Two transverse lines with bars between them (a ladder crossing)."""
    rails = [box(x0, y_lo + 0.3, x0 + line_w, y_hi - 0.3),
             box(x0 + length - line_w, y_lo + 0.3, x0 + length, y_hi - 0.3)]
    return unary_union(rails + [stripes(x0, length, y_lo, y_hi, width, gap)])


def dotted(x0, length, y_lo, y_hi, dash=0.5, gap=0.5, line_w=0.4):
    """Two transverse broken lines bounding the crossing (no bars between them)."""
    ys = np.arange(y_lo + 0.3, y_hi - dash, dash + gap)
    return unary_union([box(x, y, x + line_w, y + dash) for x in (x0, x0 + length - line_w)
                        for y in ys])


def squares(x0, y_lo, y_hi, size=0.4, gap=0.4, rows=(0.0, 1.6)):
    """Rows of squares across the road: the bicycle crossing."""
    return unary_union([box(x0 + dx, y, x0 + dx + size, y + size) for dx in rows
                        for y in np.arange(y_lo + 0.5, y_hi - size, size + gap)])


def shark_teeth(x0, y_lo, y_hi, base=0.5, height=0.6, gap=0.3):
    """Give-way triangles across the lanes, their tips towards the approaching driver (+x)."""
    return unary_union([Polygon([(x0, y), (x0, y + base), (x0 + height, y + base / 2)])
                        for y in np.arange(y_lo + 0.2, y_hi - base, base + gap)])


def broken_line(x0, y_lo, y_hi, width=0.3, dash=0.5, gap=0.25):
    """A transverse broken give-way line."""
    return unary_union([box(x0, y, x0 + width, y + dash)
                        for y in np.arange(y_lo + 0.2, y_hi - dash, dash + gap)])


def hatched(area, width=0.3, gap=1.5, angle=45.0, line_w=0.15):
    """A hatched (chevron) area: its outline and diagonal stripes clipped to it."""
    minx, miny, maxx, maxy = area.bounds
    reach = math.hypot(maxx - minx, maxy - miny)
    cx, cy = (minx + maxx) / 2, (miny + maxy) / 2
    bars = [affinity.rotate(box(cx + t, cy - reach, cx + t + width, cy + reach), angle,
                            origin=(cx, cy))
            for t in np.arange(-reach, reach, width + gap)]
    outline = area.difference(area.buffer(-line_w, join_style="mitre"))
    return unary_union([outline, unary_union(bars).intersection(area)])


def bicycle_symbol(size=1.6, stroke=0.1):
    """A bicycle as painted on cycle lanes: two wheels and a frame, ridden along +x."""
    r = 0.28 * size
    wheels = [Point(x, 0.0).buffer(r).exterior.buffer(stroke / 2) for x in (-0.33 * size,
                                                                           0.33 * size)]
    frame = LineString([(-0.33 * size, 0.0), (0.0, 0.25 * size), (0.33 * size, 0.0),
                        (-0.05 * size, 0.0), (0.0, 0.25 * size)]).buffer(stroke / 2)
    return unary_union(wheels + [frame])
