"""Markings made of several parts: crossings (rows of equal stripes or squares), the digits of
a number, and lines that belong together (double lines, the pieces of one line)."""
import math

import numpy as np

from .standards import SQUARE_ROWS, STRIPE_PITCH

ANGLE_TOL = math.radians(10.0)     # stripes of one crossing are parallel to this
LINE_ANGLE_TOL = math.radians(3.0)
DIGIT_GAP = 0.2          # of a digit's height: the widest gap between two digits of a number
ONE_ALIGN = 0.15         # of a digit's height: a 1 stands this level with the digits beside it
                         # (a lane line's dash beside a number is level with it by chance)


def angle_diff(a, b):
    """Difference of two undirected angles, in [0, π/2]."""
    d = abs(a - b) % math.pi
    return min(d, math.pi - d)


def stripe_groups(bars, min_members=3):
    """Groups (lists of indices) of parallel, similar bars side by side at a regular pitch."""
    def linked(a, b):
        if angle_diff(a.angle, b.angle) > ANGLE_TOL:
            return False
        if not (0.4 <= a.length / b.length <= 2.5 and 0.6 <= a.width / b.width <= 1.6):
            return False
        d = np.subtract(b.centre, a.centre)
        along, across = abs(d @ a.axis), abs(d @ a.normal)
        w = (a.width + b.width) / 2
        return along < 0.5 * max(a.length, b.length) and \
            1.2 * w <= across <= max(4 * w, STRIPE_PITCH[1])
    return _groups(bars, linked, min_members)


def square_groups(squares, min_members=3):
    """Groups of similar squares in rows (a bicycle crossing's two rows make one group).
    Rows up to 4.5 sizes apart (1.8 m for 0.4 m squares) are linked: linking rows as far
    apart as some standards paint them (SQUARE_ROWS, 3 m) groups stray squares into crossings
    (bench_segment, randomized scenes: ortho false positives 25 % → 29 %)."""
    def linked(a, b):
        if not 0.6 <= a.length / b.length <= 1.6:
            return False
        size = (a.length + b.length) / 2
        return 1.5 * size <= math.dist(a.centre, b.centre) <= 4.5 * size
    return _groups(squares, linked, min_members)


def paired_rows(squares):
    """True if most squares have a twin in a parallel row, SQUARE_ROWS away across their own
    row: a bicycle crossing's two rows. A dotted pedestrian crossing's edges are single rows
    of such squares, a crossing's depth apart, meeting at its corners."""
    centres = np.array([q.centre for q in squares], float)
    d = centres[None, :, :] - centres[:, None, :]
    dist = np.hypot(d[..., 0], d[..., 1])
    np.fill_diagonal(dist, np.inf)
    size = float(np.mean([q.length for q in squares]))
    twins = 0
    for i in range(len(squares)):
        along = d[i, np.argmin(dist[i])] / dist[i].min()     # the nearest square is in the row
        u, v = d[i] @ along, d[i] @ np.array([-along[1], along[0]])
        twins += bool(np.any((np.abs(u) <= size) & (np.abs(v) >= SQUARE_ROWS[0] - size)
                             & (np.abs(v) <= SQUARE_ROWS[1] + size)))
    return twins >= 0.5 * len(squares)


def text_rows(chars, ones=(), min_members=2):
    """Groups (indices into chars + ones) of characters of one height standing side by side
    (the digits of a number). `ones`: strokes that may be the digit 1 (alone, a line),
    linked only as close as digits stand, in rows that hold a character."""
    strokes = {id(o) for o in ones}

    def linked(a, b):
        if angle_diff(a.angle, b.angle) > 2 * ANGLE_TOL or not 0.7 <= a.length / b.length <= 1.4:
            return False
        d = np.subtract(b.centre, a.centre)
        along, across = abs(d @ a.axis), abs(d @ a.normal)
        if id(a) in strokes or id(b) in strokes:
            return along <= ONE_ALIGN * a.length and \
                across - (a.width + b.width) / 2 <= DIGIT_GAP * a.length
        return along <= 0.4 * a.length and \
            across <= 2 * max(a.width, b.width) + DIGIT_GAP * a.length
    groups = _groups(list(chars) + list(ones), linked, min_members)
    return [g for g in groups if min(g) < len(chars)]


def double_lines(lines):
    """Pairs (i, j) of parallel lines 0.15–0.6 m apart that run side by side."""
    pairs = []
    for i, a in enumerate(lines):
        for j in range(i + 1, len(lines)):
            b = lines[j]
            if angle_diff(a.angle, b.angle) > LINE_ANGLE_TOL:
                continue
            d = np.subtract(b.centre, a.centre)
            if not 0.15 <= abs(d @ a.normal) <= 0.6:
                continue
            if _overlap(a, b, d @ a.axis) >= 0.5 * min(a.length, b.length):
                pairs.append((i, j))
    return pairs


def collinear(a, b, max_gap):
    """True if parts `a` and `b` lie on one axis with a gap of at most `max_gap` m, or were
    cut from one curved line."""
    if a.curve and a.curve == b.curve:
        return True
    if angle_diff(a.angle, b.angle) > LINE_ANGLE_TOL * 2:
        return False
    longer = a if a.length >= b.length else b
    d = np.subtract(b.centre, a.centre)
    if abs(d @ longer.normal) > 0.1 + (a.width + b.width) / 2:
        return False
    return abs(d @ longer.axis) - (a.length + b.length) / 2 <= max_gap


def line_chains(lines, max_gap):
    """Groups of lines on one axis with gaps of at most `max_gap` m (single lines included)."""
    return _groups(lines, lambda a, b: collinear(a, b, max_gap), 1,
                   reach=lambda it: it.length / 2 + max_gap)


def _overlap(a, b, shift):
    lo = max(-a.length / 2, shift - b.length / 2)
    hi = min(a.length / 2, shift + b.length / 2)
    return hi - lo


def _groups(items, linked, min_members, reach=None):
    """Connected groups of at least `min_members` under the pairwise relation `linked`."""
    parent = list(range(len(items)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    centres = np.array([it.centre for it in items]).reshape(-1, 2)
    reach = reach or (lambda it: max(it.length, 1.5) * 4.5)
    far = max((reach(it) for it in items), default=0)
    for i in range(len(items)):
        near = np.nonzero(np.abs(centres - centres[i]).max(axis=1) <= reach(items[i]) + far)[0]
        for j in near[near > i]:
            if linked(items[i], items[j]):
                parent[root(i)] = root(j)
    out = {}
    for i in range(len(items)):
        out.setdefault(root(i), []).append(i)
    return [g for g in out.values() if len(g) >= min_members]
