"""Classification of a window's paint parts into the shared class table.

Single parts are told apart by their shape (shapes.kind); crossings are rows of equal stripes
or squares; lines are sorted by pairing (double lines), colour (orthos) and length.
"""
from collections import defaultdict
from dataclasses import dataclass

from ..classes import class_id
import numpy as np

from .groups import double_lines, line_chains, square_groups, stripe_groups
from .shapes import arrow_class, kind

LONG_LINE = 6.0          # m: a line at least this long is a continuous line
DASH = (1.5, 6.0)        # m: lengths of a lane dash (Taiwan 4 m; France 3 m)
STOP_MIN = 2.5           # m: a lone bar at least this long is a stop line
CHAIN_GAP = 12.0         # m: pieces of one line (or dashes of one lane line) are this close
DASH_SPREAD = 0.25       # dashes of one line differ in length by less than this share
FULL_CONTRAST = 0.7      # log contrast of fresh paint; scores fall below it


@dataclass
class Marking:
    class_id: int
    score: float
    parts: list


def classify(parts, cell):
    """Markings (each one or more parts) among `parts`; parts that fit no class are left out."""
    by_kind = defaultdict(list)
    for p in parts:
        by_kind[kind(p, cell)].append(p)
    out = []
    for p in by_kind["arrow"]:
        cid = arrow_class(p, cell)
        if cid is not None:
            out.append(_marking(cid, [p], 1.0))
    out += [_marking(class_id("motorcycle_waiting_zone"), [p], 1.0) for p in by_kind["zone"]]
    out += [_marking(class_id("speed_limit_text"), [p], 1.0) for p in by_kind["text"]]
    out += _bars(by_kind["bar"])
    out += [_marking(class_id("bicycle_crossing"), g, _mean_fill(g))
            for g in _members(by_kind["square"], square_groups)]
    out += _lines(by_kind["line"])
    return out


def _bars(bars):
    groups = stripe_groups(bars)
    out = [_marking(class_id("pedestrian_crossing"), [bars[i] for i in g],
                    _mean_fill([bars[i] for i in g])) for g in groups]
    grouped = {i for g in groups for i in g}
    out += [_marking(class_id("stop_line"), [b], b.fill) for i, b in enumerate(bars)
            if i not in grouped and b.length >= STOP_MIN]
    return out


def _members(items, grouping):
    return [[items[i] for i in g] for g in grouping(items)]


def _lines(lines):
    """Continuous lines, double lines and dashes: by pairing, colour, and the chain of
    collinear pieces each line belongs to (occlusions cut a continuous line into pieces of
    any length; a lane line's dashes are of one length)."""
    names = [_line_name(p) for p in lines]
    for i, j in double_lines(lines):
        names[i] = names[j] = "directional_restriction_line"
    for chain in line_chains(lines, CHAIN_GAP):
        free = [i for i in chain if names[i] is None]
        for i, name in zip(free, _chain_names([lines[i] for i in free])):
            names[i] = name
    return [_marking(class_id(n), [p], p.fill) for n, p in zip(names, lines) if n]


def _chain_names(pieces):
    """Names of a chain's white pieces: a continuous edge line, a dash line, or nothing."""
    lengths = np.array([p.length for p in pieces])
    whole = lengths[lengths >= DASH[0]]
    if lengths.max(initial=0) >= LONG_LINE:
        return ["edge_line"] * len(pieces)
    if len(whole) == 1 and len(pieces) == 1:
        return ["dashed_lane"]
    if len(whole) >= 2 and whole.std() <= DASH_SPREAD * whole.mean():
        return ["dashed_lane"] * len(pieces)
    if len(whole) >= 2:
        return ["edge_line"] * len(pieces)
    return [None] * len(pieces)


def _line_name(p):
    """The class a line's colour gives it (orthos), or None for white."""
    return {"red": "no_parking_line", "yellow": "directional_restriction_line"}.get(p.colour)


def _mean_fill(parts):
    return sum(p.fill for p in parts) / len(parts)


def _marking(cid, parts, fit):
    contrast = sum(p.contrast for p in parts) / len(parts)
    return Marking(cid, round(min(1.0, max(0.0, contrast / FULL_CONTRAST)) * fit, 3), parts)
