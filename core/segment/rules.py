"""Classification of a window's paint parts into the shared class table.

Single parts are told apart by their shape (shapes.kind); crossings are rows of equal stripes
or squares (one row of squares: a dotted pedestrian crossing's edge; two: a bicycle
crossing); lines are sorted by pairing (double lines), colour (orthos) and length; digits
come in rows. Symbols that stand alone — stop lines, arrows — are only kept with road
context: a line, crossing or waiting zone close by, or for a stop line a number in its lane
(roof edges and façade bands are bright bars too, but no lane line runs beside them, nor
a row of digits); a single white digit upright in a stop line's span and that line vouch
for each other, and worn paint too faint to count alone counts beside such a partner. A
line's pieces are dashes only where the road beyond their ends is seen bare: pieces that
end at a crown, a car or a hole in the data are what is seen of a continuous line, however
regular the trees that cut it.
"""
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import box

from ..classes import class_id
from .groups import (ANGLE_TOL, angle_diff, collinear, double_lines, line_chains,
                     paired_rows, square_groups, stripe_groups, text_rows)
from .shapes import arrow_class, kind
from .standards import DASH_GAP, DASH_LENGTH, STOP_LENGTH

LONG_LINE = DASH_LENGTH[1] + 0.5    # m: longer than any dash (6 m motorway dashes) with
                         # its blur: a continuous line (at 6 m, the demo's dashed lanes in
                         # intensity gain 0.04 IoU, but motorway dashes become edge lines)
DASH_MIN = 1.5           # m: the shortest whole lane dash counted (standards go to 1 m, but
                         # pieces that short are mostly what occluders leave of a line)
STOP = STOP_LENGTH       # m: length of a stop line (a lane at least, a carriageway at most)
CHAIN_GAP = DASH_GAP[1]  # m: pieces of one line (or dashes of one lane line) are this close
DASH_SPREAD = 0.25       # dashes of one line differ in length by less than this share
CONTEXT = 10.0           # m: a stop line or an arrow has a line or crossing this close
ACROSS = np.radians(60.0)  # at least this far off parallel counts as across
UPRIGHT = np.pi / 2 - ANGLE_TOL   # a number's digits stand this far off its stop line
ZONE = class_id("motorcycle_waiting_zone")
STRAIGHT = class_id("straight_arrow")
FULL_CONTRAST = 0.7      # log contrast of fresh paint; scores fall below it
CLEARANCE = 0.3          # m: an arrow keeps at least this far from the lines beside it
END_LOOK = (0.1, 0.6)    # m beyond a line's end where the road shows whether it ends there
ONE_FLAG = 1.5           # strokes: a 1's flag widens it to 0.3-0.5 m; a lane line's dash
                         # is one stroke wide
BARE_END = 0.6           # share of that stretch seen bare for the end to be the paint's own


@dataclass
class Marking:
    class_id: int
    score: float
    parts: list


def classify(parts, cell, bare=None, faint=()):
    """Markings (each one or more parts) among `parts`; parts that fit no class are left out.
    `bare`: the window's road seen to hold no paint (None: every line's ends count as seen).
    `faint`: parts too faint for paint on their own, kept only as a stop line or a number's
    character that a partner which is not faint vouches for (_lane_pairs)."""
    by_kind, faint_kind = _by_kind(parts, cell), _by_kind(faint, cell)
    context = [_marking(class_id("motorcycle_waiting_zone"), [p], 1.0) for p in by_kind["zone"]]
    # squares in single rows are the broken edges of a dotted pedestrian crossing (a
    # crossing's depth apart, farther than a bicycle crossing's two rows)
    context += [_marking(class_id("bicycle_crossing" if paired_rows(g) else
                                  "pedestrian_crossing"), g, _mean_fill(g))
                for g in _members(by_kind["square"], square_groups)]
    crossings, bars = _crossings(by_kind["bar"])
    texts, by_kind["line"] = _texts(by_kind["text"], by_kind["line"])
    context += crossings + _lines(by_kind["line"], lambda p: _ends_bare(p, bare, cell))
    # lane lines end at a stop line, crossing stripes run across it, and a number painted in
    # the lane runs along travel into it (on a narrow street the only other paint); a bar on
    # the axis of a line is that line drawn fat (an edge line merged with its kerb at coarse
    # cells)
    bars = [b for b in bars if _stop_shaped(b, by_kind["line"])]
    stops = _near([_marking(class_id("stop_line"), [b], b.fill) for b in bars],
                  [m for m in context if m.class_id != ZONE] + texts, across=True)
    # an arrow or a lone digit stands in a lane: not inside a crossing (a stripe's broken
    # end, a ladder's faint rail)
    inside = shapely.MultiPolygon([_rect(b) for m in crossings for b in m.parts]).convex_hull \
        if crossings else None

    def off_crossings(p):
        return inside is None or not inside.contains(shapely.Point(p.centre))
    # a bar with no other context and a digit of the number before it vouch for each other,
    # worn paint too faint alone beside a partner that is not (where lines or crossings
    # support the stop line, what stands before it is more often a broken arrow)
    lone = [b for b in bars if not any(b is m.parts[0] for m in stops)]
    faint_bars = [p for p in faint_kind["bar"] if _stop_shaped(p, by_kind["line"])]
    chars = [p for p in by_kind["text"] + faint_kind["text"] if off_crossings(p)]
    paired_bars, paired_chars = _lane_pairs([b for b in lone + faint_bars if off_crossings(b)],
                                            chars, {id(p) for p in faint})
    stops += [_marking(class_id("stop_line"), [b], b.fill) for b in paired_bars]
    in_rows = {id(p) for m in texts for p in m.parts}
    texts += [_marking(class_id("speed_limit_text"), [c], 1.0) for c in paired_chars
              if id(c) not in in_rows]
    # nor does a straight arrow hug a line (a kerb strip with a blob stuck on)
    arrows = [_marking(arrow_class(p, cell), [p], 1.0) for p in by_kind["arrow"]
              if off_crossings(p)]
    arrows = _near([m for m in arrows if m.class_id != STRAIGHT
                    or _clear_of(m.parts[0], by_kind["line"])], context + stops)
    return context + stops + arrows + texts


def _by_kind(parts, cell):
    """{shapes.kind: the parts of that kind, in their order}."""
    by_kind = defaultdict(list)
    for p in parts:
        by_kind[kind(p, cell)].append(p)
    return by_kind


def _texts(chars, lines):
    """Speed-limit numbers (rows of characters, 1s among them), and the lines that are no 1.
    A 1 is a white line with a flag, ONE_FLAG strokes wide at least (coloured lines are
    centre and kerb lines)."""
    ones = [q for q in lines if q.colour == "white" and q.width >= ONE_FLAG * q.stroke]
    items = chars + ones
    groups = [[items[i] for i in g] for g in text_rows(chars, ones)]
    taken = {id(q) for g in groups for q in g}
    return ([_marking(class_id("speed_limit_text"), g, 1.0) for g in groups],
            [q for q in lines if id(q) not in taken])


def _stop_shaped(bar, lines):
    """True if a bar is as long as a stop line and not on the axis of a line."""
    return STOP[0] <= bar.length <= STOP[1] and not any(collinear(bar, q, CHAIN_GAP)
                                                        for q in lines)


def _lane_pairs(bars, chars, faint):
    """(bars, characters) that vouch for each other: a number painted in the lane before
    its stop line (on a narrow street the only paint, the number's other digits perhaps
    under a car or a crown), a white character within CONTEXT of a bar, upright to it and
    within its span (_in_lane; a car's coloured rim is no digit). Two parts whose ids are in
    `faint` (too faint for paint alone) do not vouch for each other."""
    found_bars, found_chars = {}, {}
    for b in bars:
        for c in chars:
            if id(b) in faint and id(c) in faint or c.colour != "white":
                continue
            if _rect(b).distance(_rect(c)) <= CONTEXT and _in_lane(c, b):
                found_bars[id(b)], found_chars[id(c)] = b, c
    return list(found_bars.values()), list(found_chars.values())


def _in_lane(c, b):
    """True if character `c` stands upright to bar `b` (digits along the lane, its stop line
    across it; a shadow's ragged edge meets a sunlit strip at any angle) and across travel
    within the bar's span (a kerb's strip or a car's rim beside the lane is not)."""
    if angle_diff(b.angle, c.angle) < UPRIGHT:
        return False
    return abs(np.subtract(c.centre, b.centre) @ b.axis) + c.width / 2 <= b.length / 2


def _crossings(bars):
    """Pedestrian crossings among bars, and the bars left over."""
    groups = stripe_groups(bars)
    grouped = {i for g in groups for i in g}
    return ([_marking(class_id("pedestrian_crossing"), [bars[i] for i in g],
                      _mean_fill([bars[i] for i in g])) for g in groups],
            [b for i, b in enumerate(bars) if i not in grouped])


def _near(markings, context, across=False):
    """The markings within CONTEXT of a context part (`across`: of one at right angles)."""
    others = [p for m in context for p in m.parts]
    if not others:
        return []
    tree = shapely.STRtree([_rect(p) for p in others])

    def supported(p):
        hits = tree.query(_rect(p), predicate="dwithin", distance=CONTEXT)
        return any(not across or _runs_into(others[k], p) for k in hits)
    return [m for m in markings if any(supported(p) for p in m.parts)]


def _clear_of(p, lines):
    """True unless a line runs along straight arrow `p` closer than CLEARANCE (an arrow
    stands mid-lane; a kerb strip with a blob stuck on lies beside the edge line). A turn
    arrow's branch may reach out nearer a line."""
    rect = _rect(p)
    return not any(angle_diff(p.angle, q.angle) < ANGLE_TOL and
                   rect.distance(_rect(q)) < CLEARANCE for q in lines)


def _runs_into(q, p):
    """True if `q` lies across `p` and its axis, carried on, passes through `p`."""
    if angle_diff(p.angle, q.angle) < ACROSS:
        return False
    offset = abs(np.subtract(p.centre, q.centre) @ q.normal)
    reach = abs(p.length / 2 * (p.axis @ q.normal)) + abs(p.width / 2 * (p.normal @ q.normal))
    return offset <= reach + q.width / 2


def _rect(p):
    """A part's minimum-area rectangle as a polygon (window-local metres)."""
    r = box(-p.length / 2, -p.width / 2, p.length / 2, p.width / 2)
    r = affinity.rotate(r, p.angle, origin=(0, 0), use_radians=True)
    return affinity.translate(r, *p.centre)


def _members(items, grouping):
    return [[items[i] for i in g] for g in grouping(items)]


def _lines(lines, ends_bare):
    """Continuous lines, double lines and dashes: by pairing, colour, and the chain of
    collinear pieces each line belongs to (occlusions cut a continuous line into pieces of
    any length; a lane line's dashes are of one length and end on bare road)."""
    names = [_line_name(p) for p in lines]
    for i, j in double_lines(lines):
        names[i] = names[j] = "directional_restriction_line"
    for chain in line_chains(lines, CHAIN_GAP):
        free = [lines[i] for i in chain if names[i] is None]
        name = _chain_name(free, [ends_bare(p) for p in free])
        for i in chain:
            names[i] = names[i] or name
    return [_marking(class_id(n), [p], p.fill) for n, p in zip(names, lines) if n]


def _chain_name(pieces, bare_ends):
    """Name of a chain's white pieces: a continuous edge line (a long piece, pieces of unequal
    lengths, or several cut off by what hides them), a dash line (one dash, or dashes of one
    length), or nothing (crumbs)."""
    lengths = np.array([p.length for p in pieces])
    whole = lengths[(lengths >= DASH_MIN) & np.array(bare_ends, bool)]
    if len(lengths) == 0 or lengths.max() < DASH_MIN:
        return None
    if lengths.max() >= LONG_LINE:
        return "edge_line"
    if len(whole) == 0:
        # no dash seen whole: one piece may be a dash under a car, several a hidden line
        return "dashed_lane" if (lengths >= DASH_MIN).sum() == 1 else "edge_line"
    if len(whole) == 1 or whole.std() <= DASH_SPREAD * whole.mean():
        return "dashed_lane"
    return "edge_line"


def _ends_bare(p, bare, cell):
    """True if the road beyond both ends of line `p` is seen bare (no raster: True)."""
    if bare is None:
        return True
    return all(_bare_share(bare, cell, np.asarray(p.centre) + sign * p.length / 2 * p.axis,
                           sign * p.axis) >= BARE_END for sign in (1, -1))


def _bare_share(bare, cell, start, direction):
    """Share of the END_LOOK stretch from `start` along `direction` seen as bare road."""
    steps = np.arange(END_LOOK[0], END_LOOK[1], min(cell))
    xy = np.asarray(start) + np.outer(steps, direction)
    cols = np.floor(xy[:, 0] / cell[0]).astype(int)
    rows = np.floor(-xy[:, 1] / cell[1]).astype(int)
    inside = (rows >= 0) & (rows < bare.shape[0]) & (cols >= 0) & (cols < bare.shape[1])
    seen = np.zeros(len(steps), bool)
    seen[inside] = bare[rows[inside], cols[inside]]
    return float(seen.mean())


def _line_name(p):
    """The class a line's colour gives it (orthos), or None for white."""
    return {"red": "no_parking_line", "yellow": "directional_restriction_line"}.get(p.colour)


def _mean_fill(parts):
    return sum(p.fill for p in parts) / len(parts)


def _marking(cid, parts, fit):
    contrast = sum(p.contrast for p in parts) / len(parts)
    return Marking(cid, round(min(1.0, max(0.0, contrast / FULL_CONTRAST)) * fit, 3), parts)
