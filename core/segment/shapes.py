"""What a single paint component looks like: a bar, a square, a line, an arrow, text, a box.

Sizes are in metres and come from the ranges real marking standards span (standards.py):
lines 0.10-0.30 m wide, crossing stripes and stop lines 0.2-0.6 m, arrows 1.5-9 m long with
heads 0.45-1.8 m wide, digits 1.2-6 m tall with strokes thinner than a bar's, waiting-zone
boxes several metres. An arrow's own proportions (how far a straight head reaches off the
shaft, how far back a head goes) scale with its length: REFERENCE_ARROW is the length at
which they are given.
"""
import math

import cv2
import numpy as np

from ..classes import class_id
from .standards import (ARROW_LENGTH, ARROW_MAX, ARROW_SHAFT, BAR_WIDTH, DIGIT_HEIGHT,
                        DIGIT_MAX, LINE_WIDTH)

BAR_STROKE = 0.28    # m: bars (stop lines, crossing stripes) are wider than lines
# a worn bar's ragged paint lowers its stroke below BAR_STROKE, but its rectangle stays wider
# than any line with its blur (0.30 m + 0.1 m, and a pixel more for the staircase: at 5 cm a
# curved 0.26 m edge line measures 0.41 m) and solidly filled, and its stroke as wide as the
# narrowest bar painted (two lines of a double line merged into one part have each line's
# stroke, 0.16 m in bench_segment's randomized intensity)
WORN_BAR = (LINE_WIDTH[1] + 0.1, BAR_WIDTH[1] + 0.2)
WORN_STROKE = BAR_WIDTH[0]
THICK_SHARE = 0.05   # lines and outlines have (almost) no pixel in a thick stroke
BIG_HOLE = 1.5       # m²: a hole this big makes an outline box (a waiting zone)
BOX_INSIDE = 0.4     # of its rectangle a box's hole fills at least (a ladder crossing's
                     # stripes and rails enclose gaps of a stripe's pitch, a tenth of it)
ARROW_HOLE = 0.2     # m²: an arrow has no hole bigger than this (a branch's barb closes one)
SIDE_DRAWN = 0.5     # share of a side's length an outline box draws
RIM = 0.3            # m: an outline's pixels lie this close to its rectangle's edges
REFERENCE_ARROW = 5.0   # m: the arrow length at which the proportions below are given
# the gate a part passes before its arrow shape is looked at: lane-use arrows from the
# shortest (the MUTCD's 8 ft, 2.4 m) to the longest; mean strokes from a thin shaft's with
# its head (0.15 m). Shorter ones (1.5 m bicycle-lane arrows) and thinner strokes are left
# out: below that, cars' rims and window strips pass for arrows (bench_segment, randomized
# scenes: ortho false positives 20 % → 32 % with the gate at 1.35 m and 0.10 m)
ARROW_GATE = (0.9 * 2.4, ARROW_MAX)
# digits up to TALL_DIGIT tall need be 0.4 m wide; taller ones, as long as lane dashes,
# DIGIT_ASPECT of their height (two side by side in a narrow lane: 0.15-0.3): a worn dash with
# ragged edges is narrower (bench_segment, randomized, 2 cm intensity: highway dashes 0.50 →
# 0.61 median IoU with it), and so are shorter digits cut apart along their seams
TALL_DIGIT = 4.0     # m
DIGIT_ASPECT = 0.13
ARROW_STROKE = 0.15
TURN_REACH = 0.8     # m off the shaft: farther than a straight head reaches (0.45 m)
NEAR_AXIS = 0.6      # m: what lies farther off the shaft belongs to a turn branch
BRANCH = 0.3         # m²: the least paint a turn branch holds (scales with the area)
HEAD_REACH = 1.6     # m: how far back from the tip a head reaches
HEAD_BASE = 0.4      # m: the head's base is measured this far behind the tip, or more
HEAD_POINT = 0.3     # m: the tip's own slice
HEAD_RATIO = 1.6     # a head is at least this many times as wide as the shaft
HEAD_MARGIN = 0.3    # m, and this much wider
CENTRAL_TIP = 0.4    # m: the tip of a straight head lies this close to the shaft
BARB = 0.075         # m: each barb of a head reaches this far beyond the shaft's edge
SHAFT_MAX = ARROW_SHAFT[1] + 0.2    # m: an arrow's tail is a single shaft, no wider
SHAFT_TILT = math.radians(30)   # a turn branch tilts the rectangle this far off the shaft
SLICE = 0.1          # m: slices across the axis in which an arrow's width is measured
SHAFT_FITS = 2       # fits of the shaft's direction, each on the last one's tail third
IN_SHAFT = 0.7       # share of an arrow's tail third inside its shaft


def kind(part, cell):
    """'zone', 'arrow', 'text', 'bar', 'square', 'line' or None (not a marking shape)."""
    L, W, fill, stroke = part.length, part.width, part.fill, part.stroke
    thin = part.thick <= THICK_SHARE
    if thin and 2.0 <= L <= 10.0 and W >= 1.5 and _outline(part, cell):
        return "zone"
    if ARROW_GATE[0] <= L <= ARROW_LENGTH[1] and 0.5 <= W <= 3.5 and L >= 1.2 * W \
            and ARROW_STROKE <= stroke <= 0.6 and fill <= 0.65 \
            and not _holed(part, _scale(part)) and arrow_class(part, cell) is not None:
        return "arrow"
    if _worn_bar(part, cell):
        return "bar"
    if thin and stroke < BAR_STROKE and DIGIT_HEIGHT[0] <= L <= DIGIT_MAX \
            and _least_digit_width(L) <= W <= 1.6 and fill <= 0.75:
        return "text"
    if fill >= 0.7 and BAR_STROKE <= stroke and W <= 0.8 + cell[0] and L >= 1.0 \
            and L >= 2.5 * W:
        return "bar"
    if fill >= 0.7 and W >= 0.2 and L <= 0.8 and L <= 1.6 * W:
        return "square"
    if thin and stroke < BAR_STROKE and W <= 0.4 and L >= 0.8 and fill >= 0.5:
        return "line"
    return None


def _worn_bar(part, cell):
    """True for a stripe or stop line worn ragged: wider than any line, solidly filled, long
    (a digit's strokes leave most of its rectangle bare, a line is narrower)."""
    return WORN_STROKE <= part.stroke < BAR_STROKE \
        and WORN_BAR[0] + cell[0] <= part.width <= WORN_BAR[1] \
        and part.fill >= 0.7 and part.length >= max(1.0, 2.5 * part.width)


def _least_digit_width(height):
    """The least width (m) of a digit `height` m tall."""
    return max(0.4, DIGIT_ASPECT * height) if height > TALL_DIGIT else 0.4


def _holed(part, k=1.0):
    return bool(part.holes) and part.holes[0] > ARROW_HOLE * max(k, 1.0) ** 2


def _outline(part, cell):
    """A box drawn as an outline: a big hole that is most of its inside, or (when one side is
    lost) its pixels on the rim of the rectangle with at least three of the four sides
    drawn."""
    if part.holes and part.holes[0] >= BIG_HOLE:
        return part.holes[0] >= BOX_INSIDE * part.length * part.width
    if part.fill > 0.35:
        return False
    u, v = _frame(part.points(cell), np.asarray(part.centre), part.axis)
    half_l, half_w = part.length / 2 - RIM, part.width / 2 - RIM
    rim = (np.abs(u) >= half_l) | (np.abs(v) >= half_w)
    sides = [(u >= half_l, v, part.width), (u <= -half_l, v, part.width),
             (v >= half_w, u, part.length), (v <= -half_w, u, part.length)]
    drawn = sum(_covered(along[near], extent) >= SIDE_DRAWN for near, along, extent in sides)
    return rim.mean() >= 0.85 and drawn >= 3


def _covered(along, extent, step=0.1):
    """Share of a side of `extent` metres that pixels at positions `along` cover."""
    bins = np.unique(np.floor((along + extent / 2) / step).astype(int))
    return len(bins) * step / max(extent, step)


def arrow_class(part, cell):
    """Which of the four arrow classes a part of kind 'arrow' is."""
    pts = part.points(cell)
    axis, centre = part.axis, np.asarray(part.centre)
    u, v = _frame(pts, centre, axis)
    if not _head_at_tip(u, cell):
        axis = -axis                     # the head (the wide end) must lie at +u
        u, v = -u, -v
    axis, v0, spread = _shaft(pts, centre, axis, u, cell)
    if spread > SHAFT_MAX:
        return None
    u, v = _frame(pts, centre, axis)
    v = v - v0
    tail = _tail(u)
    if (np.abs(v[tail]) <= spread / 2 + 2 * cell[0]).mean() < IN_SHAFT:
        return None                      # no single shaft: lines or a kerb glued on
    px = cell[0] * cell[1]
    k = _scale(part)
    head = u > 0
    reach, near, branch = TURN_REACH * k, NEAR_AXIS * k, BRANCH * k * k
    left = v[head].max(initial=0.0) > reach and (head & (v > near)).sum() * px >= branch
    right = -v[head].min(initial=0.0) > reach and (head & (v < -near)).sum() * px >= branch
    if left and right:
        return class_id("left_right_arrow")
    if not _central_head(u, v, spread, k):
        return None
    if left:
        return class_id("straight_left_arrow")
    if right:
        return class_id("straight_right_arrow")
    return class_id("straight_arrow")


def _scale(part):
    """An arrow's proportions relative to the REFERENCE_ARROW's: its length over that, for
    shorter arrows (longer ones keep the reference's, which already reach past any straight
    head: a glued part's length says nothing about its head)."""
    return float(np.clip(part.length / REFERENCE_ARROW, ARROW_LENGTH[0] / REFERENCE_ARROW,
                         1.0))


def _central_head(u, v, shaft, k=1.0):
    """A head on the axis: a triangle, wide at its base behind the tip, narrow at the tip,
    its barbs reaching out on both sides of the shaft (a blob hanging off one side of a kerb
    strip is no head). Lengths scale by `k` (the arrow's length over REFERENCE_ARROW)."""
    near = np.abs(v) <= NEAR_AXIS * k
    tip = u.max()
    base = v[near & (u < tip - HEAD_BASE * k) & (u >= tip - HEAD_REACH * k)]
    point = v[near & (u >= tip - HEAD_POINT * k)]
    if base.size == 0 or point.size == 0:
        return False
    widest = float(np.ptp(base))
    return (widest >= max(HEAD_RATIO * shaft, shaft + HEAD_MARGIN * min(k, 1.0))
            and min(base.max(), -base.min()) >= shaft / 2 + BARB * min(k, 1.0)
            and float(np.ptp(point)) <= 0.6 * widest
            and abs(float(np.median(point))) < CENTRAL_TIP * k)


def _frame(pts, centre, axis):
    d = pts - centre
    normal = np.array([-axis[1], axis[0]])   # the left of the axis
    return d @ axis, d @ normal


def _head_at_tip(u, cell):
    """True if the widest slice across the axis in the third at +u is wider than any in the
    third at −u (a turn branch's head lies in the middle third).

    A slice's width is its paint area over its length, so a few stray pixels stuck to the
    tail (a car's lights, a sun fleck) barely widen it, as they would its extent across."""
    widths = np.bincount(_slices(u)) * (cell[0] * cell[1]) / SLICE
    third = max(1, len(widths) // 3)
    return widths[-third:].max() >= widths[:third].max()


def _shaft(pts, centre, axis, u, cell):
    """The shaft's direction, its offset across `axis` and its width, from the tail third.

    A turn branch tilts the part's rectangle off the shaft, and a spur, a ragged edge or a
    car's rim glued on bends one of the shaft's edges: the direction is that of the
    straighter of its two edges (each fitted robustly to the extreme pixels of the tail
    third's slices), refitted on the tail third along it. The width is that of the median
    slice (its paint area over its length, which a spur in a few slices does not change)."""
    for _ in range(SHAFT_FITS):
        tail = pts[_tail(u)]
        tu, tv = _frame(tail, centre, axis)
        slices = _slices(tu)
        keys = np.unique(slices)[1:-1]            # the end slices are cut short
        if len(keys) < 4:
            break
        t = _straighter_edge([tu[slices == k].mean() for k in keys],
                             [tv[slices == k] for k in keys])
        axis = math.cos(t) * axis + math.sin(t) * np.array([-axis[1], axis[0]])
        u, _ = _frame(pts, centre, axis)
    tu, tv = _frame(pts[_tail(u)], centre, axis)
    counts = np.bincount(_slices(tu))
    width = float(np.median(counts[counts > 0])) * cell[0] * cell[1] / SLICE
    return axis, float(np.median(tv)), width


def _tail(u):
    """Mask of the positions `u` in the third of the part at −u (its tail)."""
    return u <= u.min() + (u.max() - u.min()) / 3


def _slices(u):
    """Index of the SLICE-long slice along the axis each position `u` falls in."""
    return np.floor((u - u.min()) / SLICE).astype(int)


def _straighter_edge(us, vs):
    """Angle (rad, off the frame's axis) of the straighter of a strip's two edges, given the
    slices' positions along the axis and their pixels' positions across it."""
    best = None
    for edge in ([v.min() for v in vs], [v.max() for v in vs]):
        line = np.column_stack([us, edge]).astype(np.float32)
        vx, vy, x0, y0 = cv2.fitLine(line, cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
        off = np.abs((line[:, 1] - y0) * vx - (line[:, 0] - x0) * vy)
        if best is None or np.median(off) < best[0]:
            best = (np.median(off), math.atan2(vy * np.sign(vx), abs(vx)))
    return best[1] if abs(best[1]) < SHAFT_TILT else 0.0
