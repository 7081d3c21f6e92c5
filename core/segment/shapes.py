"""What a single paint component looks like: a bar, a square, a line, an arrow, text, a box.

Sizes are in metres and follow common marking standards (Taiwanese, as in the paper, with
room for European ones): lines 0.10–0.30 m wide, crossing stripes and stop lines 0.3–0.6 m,
arrows 3–7.5 m long, digits 1.2–4 m tall, waiting-zone boxes several metres.
"""
import math

import cv2
import numpy as np

from ..classes import class_id

THIN = 0.30          # m: the widest a line stroke gets (intensity max filter included)
BIG_HOLE = 1.5       # m²: a hole this big makes an outline box (a waiting zone)
SMALL_HOLE = 0.1     # m²: arrows and bars have no hole bigger than this (worn paint aside)
RIM = 0.3            # m: an outline's pixels lie this close to its rectangle's edges
TURN_REACH = 0.8     # m off the shaft: farther than a straight head reaches (0.45 m)
NEAR_AXIS = 0.6      # m: what lies farther off the shaft belongs to a turn branch
BRANCH = 0.3         # m²: the least paint a turn branch holds
HEAD_REACH = 1.6     # m: how far back from the tip a head reaches
HEAD_RATIO = 2.0     # a head is at least this many times as wide as the shaft
SHAFT_MAX = 0.7      # m: an arrow's tail is a single shaft, no wider than this
CENTRAL_TIP = 0.4    # m: the tip of a straight head lies this close to the shaft


def kind(part, cell):
    """'zone', 'arrow', 'text', 'bar', 'square', 'line' or None (not a marking shape)."""
    L, W, fill, stroke = part.length, part.width, part.fill, part.stroke
    if stroke <= THIN and 2.0 <= L <= 10.0 and W >= 1.5 and _outline(part, cell):
        return "zone"
    if 2.5 <= L <= 8.0 and 0.5 <= W <= 3.5 and L >= 1.2 * W and 0.22 <= stroke <= 0.6 \
            and fill <= 0.65 and not _holed(part):
        return "arrow"
    if stroke <= 0.25 and 1.2 <= L <= 4.0 and 0.4 <= W <= 1.6 and fill <= 0.75:
        return "text"
    if fill >= 0.7 and 0.25 <= W <= 0.8 and L >= 1.0 and L >= 2.5 * W:
        return "bar"
    if fill >= 0.7 and W >= 0.2 and L <= 0.8 and L <= 1.6 * W:
        return "square"
    if W <= THIN and L >= 0.8 and fill >= 0.5:
        return "line"
    return None


def _holed(part):
    return bool(part.holes) and part.holes[0] > SMALL_HOLE


def _outline(part, cell):
    """A box drawn as an outline: a big hole, or (when a side is lost) its pixels on the rim."""
    if part.holes and part.holes[0] >= BIG_HOLE:
        return True
    u, v = _frame(part.points(cell), np.asarray(part.centre), part.axis)
    rim = (np.abs(u) >= part.length / 2 - RIM) | (np.abs(v) >= part.width / 2 - RIM)
    return rim.mean() >= 0.85 and part.fill <= 0.35


def arrow_class(part, cell):
    """Which of the four arrow classes a part of kind 'arrow' is."""
    pts = part.points(cell)
    axis, centre = part.axis, np.asarray(part.centre)
    u, v = _frame(pts, centre, axis)
    if _end_spread(u, v, tip=False) > _end_spread(u, v, tip=True):
        axis = -axis                     # the head (the wide end) must lie at +u
        u, v = -u, -v
    axis, v0, spread = _shaft(pts, centre, axis, u)
    if spread > SHAFT_MAX:
        return None
    u, v = _frame(pts, centre, axis)
    v = v - v0
    px = cell[0] * cell[1]
    head = u > 0
    left = v[head].max(initial=0.0) > TURN_REACH and (head & (v > NEAR_AXIS)).sum() * px >= BRANCH
    right = -v[head].min(initial=0.0) > TURN_REACH and \
        (head & (v < -NEAR_AXIS)).sum() * px >= BRANCH
    if left and right:
        return class_id("left_right_arrow")
    if not _central_head(u, v, spread):
        return None
    if left:
        return class_id("straight_left_arrow")
    if right:
        return class_id("straight_right_arrow")
    return class_id("straight_arrow")


def _central_head(u, v, shaft):
    """A head on the axis: wider than the shaft near the tip, narrowing to a point."""
    near = np.abs(v) <= NEAR_AXIS
    tip = u.max()
    sel = near & (u >= tip - HEAD_REACH)
    if not sel.any():
        return False
    widest = float(np.ptp(v[sel]))
    at_tip = v[near & (u >= tip - 0.15)]
    return widest >= HEAD_RATIO * shaft and np.abs(np.median(at_tip)) < CENTRAL_TIP


def _frame(pts, centre, axis):
    d = pts - centre
    normal = np.array([-axis[1], axis[0]])   # the left of the axis
    return d @ axis, d @ normal


def _end_spread(u, v, tip):
    """Spread across the axis of the last (tip) or first quarter of the part."""
    span = u.max() - u.min()
    sel = u >= u.max() - span / 4 if tip else u <= u.min() + span / 4
    return float(np.ptp(v[sel])) if sel.any() else 0.0


def _shaft(pts, centre, axis, u):
    """The shaft's direction, its offset across `axis` and its width, from the tail third."""
    tail = pts[u <= u.min() + (u.max() - u.min()) / 3]
    if len(tail) >= 10:
        vx, vy, _, _ = cv2.fitLine(tail.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01)
        fitted = np.array([float(vx[0]), float(vy[0])])
        if fitted @ axis < 0:
            fitted = -fitted
        if fitted @ axis > math.cos(math.radians(20)):
            axis = fitted
    _, v = _frame(tail, centre, axis)
    lo, mid, hi = np.percentile(v, [2, 50, 98])
    return axis, float(mid), float(hi - lo)
