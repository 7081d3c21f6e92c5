"""Marking shapes in a local frame: x along the direction of travel, y to the driver's left.

Each function returns a shapely geometry centred on the origin, sizes in metres (Taiwanese
standard dimensions, rounded).
"""
from shapely import affinity
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

SHAFT_W = 0.30
HEAD_W = 0.90
HEAD_L = 1.4


def _head(tip_x, tip_y=0.0, angle=0.0):
    """Triangular arrow head with its tip at (tip_x, tip_y), pointing along `angle` degrees."""
    tri = Polygon([(0, 0), (-HEAD_L, HEAD_W / 2), (-HEAD_L, -HEAD_W / 2)])
    tri = affinity.rotate(tri, angle, origin=(0, 0))
    return affinity.translate(tri, tip_x, tip_y)


def _branch(side):
    """A turn branch leaving the shaft at 45° towards `side` (+1 left, -1 right)."""
    start = (-0.6, 0.0)
    end = (0.5, side * 0.9)
    stem = LineString([start, end]).buffer(SHAFT_W / 2, cap_style="flat")
    angle = 45.0 * side
    return unary_union([stem, _head(end[0] + 0.55, end[1] + side * 0.55, angle)])


def straight_arrow(length=5.0):
    shaft = box(-length / 2, -SHAFT_W / 2, length / 2 - HEAD_L + 0.01, SHAFT_W / 2)
    return unary_union([shaft, _head(length / 2)])


def straight_left_arrow(length=5.0):
    return unary_union([straight_arrow(length), _branch(+1)])


def straight_right_arrow(length=5.0):
    return unary_union([straight_arrow(length), _branch(-1)])


def left_right_arrow(length=5.0):
    stem = box(-length / 2, -SHAFT_W / 2, 0.0, SHAFT_W / 2)
    return unary_union([stem, _branch(+1), _branch(-1)])


# Stroke paths of the two digits we need, in a 1 × 2 cell (x up the character, y left).
_DIGITS = {
    "5": [[(1.0, -0.5), (1.0, 0.5), (0.55, 0.5), (0.55, -0.3), (0.25, -0.5), (0.0, -0.3),
           (0.0, 0.5)]],
    "0": [[(0.0, -0.5), (1.0, -0.5), (1.0, 0.5), (0.0, 0.5), (0.0, -0.5)]],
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
