"""The training-free segmenter (method "classical"), for UAV orthos and LiDAR intensity.

Per window: (1) paint = thin strokes brighter than the road around them: a white top-hat of
log brightness (extract.py; robust to shadows, uneven light and intensity falloff; in an
ortho, levels that follow the asphalt's grain, so worn paint counts), minus
pixels whose colour rules paint out (colour.py: green, blue, sun flecks or sunlit bays
warmer than the shaded road within FLECK_REACH, and white bodies wider than any paint);
(2) its connected parts are measured in metres (parts.py: minimum-area rectangle, fill,
stroke width, holes, contrast against both sides, paint colour), and two within JOIN_GAP
that together make an arrow are joined (a soft shadow edge breaks heads off); (3) a part
that fits no marking shape is split — by paint colour, along the seams between digits
painted closer than the sensor resolves, off fainter ground grown onto it (a kerb's bright
asphalt on a stop line's end), around a box-shaped hole, by stroke width, across a line that
bends (a curved road's lines, into straight pieces that stay one line), along a straight
run — and measured again; (4) rules name parts and groups of parts
(shapes.py, groups.py, rules.py); (5) each kept part's edge is moved to its half-contrast
level.

How well it separates the 13 classes at 2, 5 and 10 cm cells, tuning and held-out seeds apart,
on the demo's standard and on randomized scenes: bench/bench_segment.py (figures in README,
Stage 2). Cell size: the rasterizer's maximum filter is eroded back (extract.undo_max_filter)
and from 4 cm up partly covered pixels are cut (extract.half_contrast), so strokes keep their
painted width; lines longer than any arrow are split off the symbols glued to them.
The zebra crossing of the 0.2 m IGN ortho is found; on the IGN LiDAR HD intensity at 0.2 m
(a stripe two or three cells wide, its contrast near the noise) nothing is found yet.
Arrows are what occlusions hurt most: a white car on one is cut off as a body (colour.py),
pieces a soft shadow edge broke apart are joined when together they make an arrow, and the
arrow rules (shapes.py) resist stray pixels and spurs. Still missed: arrows whose head lies
under a car or a crown; a turn arrow whose branch is hidden comes out as a straight arrow.
Edge lines are long and mostly hidden by crowns and cars (the truth counts what is seen of
them, the pieces between are short). No-parking lines are told by their red paint only: an
intensity raster has no colour, so there they come out as edge lines (the nearest class),
and in the ortho the red line touches the kerb and, in shade, is barely brighter than the
asphalt. Kerb edges and parked cars' sills are the intensity raster's false positives; roof
parapets and façade bands the ortho's.
"""
import itertools
import math

import cv2
import numpy as np

from .colour import not_paint, paint_hue
from .extract import (EDGE_KEEP, GROW_TEXTURE, MIN_BLUR, brightness, contrast_scale,
                      paint_mask, undo_max_filter)
from .parts import find_parts, measure
from .rules import classify
from .shapes import BAR_STROKE, BIG_HOLE, SHAFT_MAX, THICK_SHARE, kind
from .standards import ARROW_MAX, DIGIT_HEIGHT, DIGIT_MAX, LINE_WIDTH

CORE = 2048              # px: core of a window (about 8 MP with its halo)
HALO_M = 8.0             # m of context around a window's core: the largest marking fits
MIN_AREA = 0.02          # m²: smaller specks are noise
MIN_CONTRAST = 0.3       # log ratio to the surround below which a white part is not paint
ARROW_CONTRAST = 0.6     # share of that an arrow needs: its shape is evidence enough (worn
                         # paint in the sun, beside sunlit asphalt)
PART_TEXTURE = 3.5       # … or this many times the ground's texture, where that is lower,
FAINT_SHARE = 0.73       # but no lower than this share of it (as extract.FAINT_HIGH)
MIXED = (0.15, 0.85)     # chromatic share of a part made of coloured and white paint
SMALL_HOLE = 0.05        # m²: worn patches inside a marking smaller than this are filled
SPLIT_WIDTH = 0.32       # m: opening diameter separating wide bars from thin lines
ZONE_REACH = 0.35        # m: outline pixels of a box lie this close to its hole
LINE_SHARE, BAR_SHARE = 0.5, 0.9   # of a part that is a line (a bar) with bits stuck on
LINE_RUN = 1.0           # m: the straight run that tells a line from what touches it
INTENSITY_EDGE = 0.5    # edge level in intensity rasters (see ClassicalSegmenter)
BOX_DEPTH = 0.5          # m: the inside of a box reaches this far from its outline
FLECK_REACH = 0.5        # m: the road around a pixel whose tint tells a sun fleck
BODY_WIDTH = 0.8         # m: brighter than sunlit road and this wide is a body, no paint:
                         # wider than a bar (0.6 m) and than the square that fits in the
                         # widest arrow head (1.2 m × 1.5-2.5 m: 0.67-0.81 m), narrower
                         # than a car (bench_segment, randomized: 1.0 m lets 3 % more
                         # false positives through)
BODY_RIM = 0.1           # m around a body that its rim takes
JOIN_GAP = 0.2           # m: pieces of an arrow a shadow's edge broke apart, or worn paint
                         # cut across its shaft, are this close
JOINABLE = (None, "bar", "line", "arrow")   # kinds of part an arrow may be broken into (the
                         # head with a stub of shaft is an arrow already)
LONG_RUN = ARROW_MAX     # m: a straight run longer than any arrow is a line
RUN_TILTS = np.radians([-0.4, 0.0, 0.4])   # around each line's direction, for the run
SYMBOLS = ("arrow", "bar", "zone", "square")   # what a line may be split off for
CURVE_MIN = 3.0          # m: a bent stroke shorter than this is no line of a curved road
CURVE_SLACK = 1.5        # cells beyond half a stroke that a curved line's pixels may stray
_CURVES = itertools.count(1)   # ids shared by the pieces of one curved line
FAINT_PART = 0.4         # of the way from the road to a part's paint: fainter pixels are
                         # other ground grown onto it
PAINT_PEAK = 90          # percentile of a part's contrast taken as its paint's (the faint
                         # ground grown on may be most of the part)
SEAM = 0.12              # m: the widest seam between characters painted close together
                         # (digits 0.05-0.2 m apart) that the sensor's blur fills with paint
SEAM_DEPTH = 0.2         # share of a part's contrast a seam lies below the paint either side
SEAM_BLUR = 0.02         # m: Gaussian sigma against pixel noise before seams are looked for
SEAM_RUN = 0.3           # m: gaps along a seam (where the paint closed it) bridged along the
                         # part's axis: digits stand side by side across it


class ClassicalSegmenter:
    """Callable on a window: (planes, valid) → (classes, instances, table)."""

    def __init__(self, cell, sensor="ortho", max_filter=0):
        self.cell = cell
        self.core = CORE
        self.halo = int(math.ceil(HALO_M / min(cell)))
        # the rasterizer's maximum filter (3 px by default) fattens marks by a pixel a side,
        # a line's width at 10 cm cells: undone before anything is measured
        self.max_filter = max_filter
        self.edge_level = INTENSITY_EDGE if sensor == "intensity" else 0.5
        # an ortho's edge cuts through roofs and yards, whose strips along it would pass for
        # lines; an intensity raster ends on the road, where squares beyond its edge only
        # trimmed kerb pieces into line-like ones (bench_segment)
        self.open_edges = sensor != "intensity"
        # an ortho's paint fades to a fifth of its contrast (worn, dirty, bright asphalt);
        # retroreflective paint in intensity stays far above the grain
        self.relative = sensor != "intensity"

    def __call__(self, planes, valid):
        cell = self.cell
        planes = undo_max_filter(planes, valid, self.max_filter)
        hue = paint_hue(planes)
        reach = int(round(FLECK_REACH / min(cell)))
        body = (int(round(BODY_WIDTH / min(cell))) | 1, max(1, int(round(BODY_RIM / min(cell)))))
        mask, contrast, bare, tex = paint_mask(
            planes, valid, min(cell), lambda road: not_paint(planes, hue, reach, road, body),
            self.open_edges, relative=self.relative)
        mask = _fill_small_holes(mask, SMALL_HOLE / (cell[0] * cell[1]))
        logb = np.where(valid, np.log(np.maximum(brightness(planes), 1.0)), np.nan)
        parts = []
        for p in _join_arrows(find_parts(mask, logb, hue, cell, MIN_AREA), mask.shape, logb,
                              hue, cell):
            parts += _decompose(p, logb, hue, cell, contrast)
        least = MIN_CONTRAST * contrast_scale(min(cell))
        out = [p.colour != "white" or _stands_out(p, least, tex, cell) for p in parts]
        faint = [p for p, o in zip(parts, out) if not o and _clear_of_grain(p, tex)]
        markings = classify([p for p, o in zip(parts, out) if o], cell, bare, faint)
        for m in markings:
            for p in m.parts:
                _refine_edge(p, contrast, self.edge_level, min(cell))
        return _rasterise(markings, mask.shape)


def _stands_out(part, least, tex, cell):
    """True if a white part is as much brighter than its surround as its shape needs:
    `least`, lowered where the ground's texture is fine (_least) but for characters (the
    ragged strips of roofs and kerbs pair into rows like digits'), and ARROW_CONTRAST of
    that for an arrow."""
    shape = kind(part, cell)
    need = least if shape == "text" else _least(least, part, tex)
    return part.contrast >= (ARROW_CONTRAST * need if shape == "arrow" else need)


def _clear_of_grain(part, tex):
    """True if a part too faint for paint on its own still stands as far above the ground as
    the paint mask's extent reaches (GROW_TEXTURE times the finest texture in its box): worn
    paint that a marking beside it may vouch for (rules.classify). No texture measured (an
    intensity raster, coarse cells): False."""
    if tex is None:
        return False
    c0, r0, w, h = part.box
    return part.contrast >= GROW_TEXTURE * float(tex[r0:r0 + h, c0:c0 + w].min())


def _least(least, part, tex):
    """The contrast a white part needs: `least`, or PART_TEXTURE times the finest ground
    texture in its box where that is lower, down to FAINT_SHARE of `least` (a crossing's
    stripes raise the texture measured among them, not beside them)."""
    if tex is None:
        return least
    c0, r0, w, h = part.box
    finest = float(tex[r0:r0 + h, c0:c0 + w].min())
    return max(FAINT_SHARE * least, min(least, PART_TEXTURE * finest))


def _fill_small_holes(mask, max_px):
    inverse = (~mask).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inverse, connectivity=4)
    small = stats[:, cv2.CC_STAT_AREA] <= max_px
    small[0] = False
    return mask | small[labels]


def _decompose(part, logb, hue, cell, contrast, depth=5):
    """Touching markings make one part: split paint colours apart, then a part that fits no
    shape by its seams, contrast, outlines and widths; measure the pieces again."""
    pieces, curve = _split_colours(part, hue), 0
    if not pieces and depth > 0 and kind(part, cell) is None:
        pieces = _split_seams(part, logb, hue, cell) or \
            _split_faint(part, contrast, logb, hue, cell) or \
            _split_long_line(part, logb, hue, cell) or _split_box(part, cell) or \
            _split_widths(part, cell)
        if not pieces:
            pieces = _split_curve(part, cell)
            curve = (part.curve or next(_CURVES)) if pieces else 0
        pieces = pieces or _split_line(part, cell)
    if not pieces or depth == 0:
        return [part]
    out = []
    for crop, box in pieces:
        if crop.sum() * cell[0] * cell[1] >= MIN_AREA:
            piece = measure(crop, box, logb, hue, cell)
            piece.curve = curve
            out += _decompose(piece, logb, hue, cell, contrast, depth - 1)
    return out


def _join_arrows(parts, shape, logb, hue, cell):
    """Pairs of parts of a JOINABLE kind (no marking shape, a bar, a line, an arrow) within
    JOIN_GAP of each other, joined where together they make an arrow: a shadow's soft edge
    across an arrow can break off its head, leaving a bar (the shaft) and a triangle, and
    paint worn off across the shaft leaves a bar and a shorter arrow (two arrows stay two)."""
    loose = sorted((i for i, p in enumerate(parts) if kind(p, cell) in JOINABLE),
                   key=lambda i: -parts[i].area)
    canvas = np.zeros(shape, np.int32)
    for i in loose:
        c0, r0, w, h = parts[i].box
        canvas[r0:r0 + h, c0:c0 + w][parts[i].mask] = i + 1
    gap = max(1, int(round(JOIN_GAP / min(cell))))
    used, joined = set(), []
    for i in loose:
        if i in used:
            continue
        c0, r0, w, h = parts[i].box
        a0, b0 = max(0, r0 - gap), max(0, c0 - gap)
        local = np.zeros((min(shape[0], r0 + h + gap) - a0, min(shape[1], c0 + w + gap) - b0),
                         np.uint8)
        local[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w] = parts[i].mask
        reach = cv2.dilate(local, np.ones((2 * gap + 1,) * 2, np.uint8)) > 0
        for j in np.unique(canvas[a0:a0 + local.shape[0], b0:b0 + local.shape[1]][reach]) - 1:
            if j < 0 or j == i or j in used:
                continue
            if not _may_join(parts[i], parts[j], cell):
                continue
            whole = _union(parts[i], parts[j], logb, hue, cell)
            if kind(whole, cell) == "arrow" and _extends(whole, parts[i], parts[j], cell):
                joined.append(whole)
                used.update((i, j))
                break
    return [p for i, p in enumerate(parts) if i not in used] + joined


def _may_join(a, b, cell):
    """Two arrows stay two; an arrow joins only a strip no wider than a shaft (its tail
    worn off), not a car's rim or a blob beside it."""
    kinds = (kind(a, cell), kind(b, cell))
    if kinds == ("arrow", "arrow"):
        return False
    if "arrow" in kinds:
        other = b if kinds[0] == "arrow" else a
        return other.width <= SHAFT_MAX
    return True


def _extends(whole, a, b, cell):
    """True unless an arrow joined a strip that does not carry it on along its axis (the
    whole is then hardly longer than the arrow)."""
    arrows = [p for p in (a, b) if kind(p, cell) == "arrow"]
    if not arrows:
        return True
    other = b if arrows[0] is a else a
    return whole.length >= arrows[0].length + 0.8 * other.length


def _union(a, b, logb, hue, cell):
    """The Part made of parts `a` and `b`."""
    c0, r0 = min(a.box[0], b.box[0]), min(a.box[1], b.box[1])
    c1 = max(a.box[0] + a.box[2], b.box[0] + b.box[2])
    r1 = max(a.box[1] + a.box[3], b.box[1] + b.box[3])
    crop = np.zeros((r1 - r0, c1 - c0), bool)
    for p in (a, b):
        pc, pr, pw, ph = p.box
        crop[pr - r0:pr - r0 + ph, pc - c0:pc - c0 + pw] |= p.mask
    return measure(crop, (c0, r0, c1 - c0, r1 - r0), logb, hue, cell)


def _split_colours(part, hue):
    """Red or yellow paint apart from the white (or grey kerb) it touches."""
    c0, r0, w, h = part.box
    chroma = (hue[r0:r0 + h, c0:c0 + w] > 0) & part.mask
    share = chroma.sum() / part.mask.sum()
    if not MIXED[0] <= share <= MIXED[1]:
        return None
    grown = cv2.dilate(chroma.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    # the blurred rim of coloured paint is paler: opening drops those slivers from the white
    white = cv2.morphologyEx((part.mask & ~grown).astype(np.uint8), cv2.MORPH_OPEN,
                             np.ones((3, 3), np.uint8)) > 0
    return _components(part.mask & grown, part.box) + _components(white, part.box)


def _split_seams(part, logb, hue, cell):
    """Characters painted closer than the sensor resolves (the digits of a number) apart
    along the darker seams between them: pixels a closing by SEAM lifts by SEAM_DEPTH of the
    part's contrast. Only when that frees two characters or more: splitting by width would
    cut the number's merged strokes off its digits. A number is white paint no longer than
    its digits are tall (a longer part is a kerb's or a lane's bright band, whose grain has
    seams anywhere; yellow boxes and lines fell apart into rows of characters)."""
    n = int(round(SEAM / min(cell))) | 1
    if n < 3 or part.contrast <= 0 or part.colour != "white" \
            or not DIGIT_HEIGHT[0] <= part.length <= DIGIT_MAX:
        return None
    pieces = _components(part.mask & ~_seams(part, logb, cell, n), part.box)
    chars = sum(kind(measure(crop, box, logb, hue, cell), cell) == "text"
                for crop, box in pieces if crop.sum() * cell[0] * cell[1] >= MIN_AREA)
    return pieces if chars >= 2 else None


def _seams(part, logb, cell, n):
    """Mask (the part's box) of its seams: pixels inside it that a closing by an `n` px disk
    lifts by SEAM_DEPTH of its contrast, carried on SEAM_RUN along its axis."""
    c0, r0, w, h = part.box
    a0, b0 = max(0, r0 - n), max(0, c0 - n)
    local = logb[a0:r0 + h + n, b0:c0 + w + n]
    local = np.where(np.isfinite(local), local, np.nanmin(local)).astype(np.float32)
    if SEAM_BLUR / min(cell) >= MIN_BLUR:
        local = cv2.GaussianBlur(local, (0, 0), SEAM_BLUR / min(cell))
    closed = cv2.morphologyEx(local, cv2.MORPH_CLOSE,
                              cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (n, n)))
    lift = (closed - local)[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w]
    # seams lie inside the paint; an edge pixel a closing lifts is a concave corner's
    inside = cv2.erode(part.mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    seam = (inside & (lift >= SEAM_DEPTH * part.contrast)).astype(np.uint8)
    return cv2.dilate(seam, _axis_kernel(part.angle, int(round(SEAM_RUN / min(cell))) | 1)) > 0


def _split_faint(part, contrast, logb, hue, cell):
    """A marking apart from fainter ground it touches (bright asphalt along a kerb, which the
    hysteresis grows onto a stop line's end): its pixels at least FAINT_PART of the way up
    to its own paint's contrast, when that frees a bar (the bright strips of a kerb's band
    would come out as lines, its blobs as arrows and squares: bench_segment, randomized,
    2 cm ortho, 0.4-1.2 m² more false positives on three of nine scenes with any symbol)."""
    c0, r0, w, h = part.box
    con = contrast[r0:r0 + h, c0:c0 + w]
    peak = float(np.percentile(con[part.mask], PAINT_PEAK))
    core = part.mask & (con >= math.log1p(FAINT_PART * math.expm1(peak)))
    if core.sum() == part.mask.sum():
        return None
    pieces = _components(core, part.box)
    if not any(kind(measure(crop, box, logb, hue, cell), cell) == "bar"
               for crop, box in pieces if crop.sum() * cell[0] * cell[1] >= MIN_AREA):
        return None
    return pieces


def _split_box(part, cell):
    """The outline around a big box-shaped hole, and whatever touches it (edge, stop lines)."""
    if not part.holes or part.holes[0] < BIG_HOLE:
        return None
    crop = part.mask
    inside = np.pad(~crop, 1, constant_values=True).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inside, connectivity=4)
    depth = cv2.distanceTransform(inside, cv2.DIST_L2, 3) * min(cell)
    box_like = np.zeros(n, bool)
    for k in range(1, n):
        if k != labels[0, 0] and stats[k, cv2.CC_STAT_AREA] * cell[0] * cell[1] >= BIG_HOLE:
            # a box's inside is wide; the slit between two lines joined at their ends is not
            box_like[k] = depth[labels == k].max() >= BOX_DEPTH
    if not box_like.any():
        return None
    holes = box_like[labels][1:-1, 1:-1].astype(np.uint8)
    r = max(1, int(round(ZONE_REACH / min(cell))))
    near = cv2.dilate(holes, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2))
    ring = crop & (near > 0)
    return _components(ring, part.box) + _components(crop & ~ring, part.box)


def _split_widths(part, cell):
    """Bars (wider than SPLIT_WIDTH) apart from the thin lines they touch."""
    d = int(round(SPLIT_WIDTH / min(cell))) | 1
    if d < 3:
        return None
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d))
    # padded: OpenCV's erosion takes what lies beyond the crop for paint, which keeps any
    # stroke along the crop's edge (a curved line's crest) as if it were wide
    padded = np.pad(part.mask.astype(np.uint8), d)
    wide = cv2.morphologyEx(padded, cv2.MORPH_OPEN, disk)[d:-d, d:-d] > 0
    thin = part.mask & ~(cv2.dilate(wide.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    if not wide.any() or not thin.any():
        return None
    return _components(wide, part.box) + _components(thin, part.box)


def _split_curve(part, cell):
    """A line that bends (the edge or centre line of a curved road) cut across its chord in
    two, until each piece is straight enough to measure as a line (rules.py chains the pieces
    back into one line by their `curve`). Only a thin stroke along one smooth arc — a cubic
    across the chord holds every pixel within half a stroke — so car rims, glued corners and
    kerb outlines stay whole."""
    if part.stroke >= BAR_STROKE or part.thick > THICK_SHARE or part.length < CURVE_MIN \
            or part.width <= part.stroke + 2 * max(cell):     # it does not bend
        return None
    xy = part.points(cell) - np.asarray(part.centre)
    u, v = xy @ part.axis, xy @ part.normal
    off = v - np.polyval(np.polyfit(u, v, 3), u)
    if np.abs(off).max() > part.stroke / 2 + CURVE_SLACK * max(cell):
        return None
    rows, cols = np.nonzero(part.mask)
    first = u < np.median(u)
    halves = []
    for side in (first, ~first):
        half = np.zeros(part.mask.shape, bool)
        half[rows[side], cols[side]] = True
        halves += _components(half, part.box)
    return halves


def _split_line(part, cell):
    """A straight line or bar apart from the bits that stick to it: what a LINE_RUN long
    segment along the part's axis fits in, when that is most of the part."""
    if part.length < 2 * LINE_RUN:
        return None
    kernel = _axis_kernel(part.angle, int(round(LINE_RUN / min(cell))) | 1)
    line = cv2.morphologyEx(part.mask.astype(np.uint8), cv2.MORPH_OPEN, kernel) > 0
    rest = part.mask & ~(cv2.dilate(line.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    if not rest.any() or line.sum() < (LINE_SHARE if part.stroke < BAR_STROKE else BAR_SHARE) \
            * part.mask.sum():
        return None
    return _components(line, part.box) + _components(rest, part.box)


def _axis_kernel(angle, n):
    """An `n` px (odd) structuring element: a segment in direction `angle` (map orientation)."""
    kernel = np.zeros((n, n), np.uint8)
    dx, dy = np.cos(angle) * (n // 2), -np.sin(angle) * (n // 2)   # rows run south
    cv2.line(kernel, (int(round(n // 2 - dx)), int(round(n // 2 - dy))),
             (int(round(n // 2 + dx)), int(round(n // 2 + dy))), 1)
    return kernel


def _split_long_line(part, logb, hue, cell):
    """Lines longer than any arrow apart from the symbols they touch: at coarse cells (or
    where a turn arrow's branch reaches the lane line) arrows, stop lines and boxes merge
    with the lines beside them, and splitting by width would cut the arrows into heads and
    shafts. Only when a SYMBOLS shape is freed: a kerb along a line would otherwise come out
    as one more line."""
    n = int(round(LONG_RUN / min(cell)))
    if part.length < LONG_RUN:
        return None
    mask = part.mask.astype(np.uint8)
    line = np.zeros(mask.shape, bool)
    for angle in _long_directions(mask, n):
        for tilt in RUN_TILTS:
            line |= _run_along(mask, angle + tilt, n)
    # slivers along the run (a kerb's rim, a ragged edge) stay with the line, or they would
    # come out as rows of short lines
    r = max(1, int(round(LINE_WIDTH[1] / 2 / min(cell))))
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2)
    line = part.mask & (cv2.dilate(line.astype(np.uint8), disk) > 0)
    rest = _components(part.mask & ~(cv2.dilate(line.astype(np.uint8), np.ones((3, 3),
                                                                             np.uint8)) > 0),
                       part.box)
    if not line.any() or not any(kind(measure(crop, box, logb, hue, cell), cell) in SYMBOLS
                                 for crop, box in rest if crop.sum() * cell[0] * cell[1]
                                 >= MIN_AREA):
        return None
    return _components(line, part.box) + rest


def _long_directions(mask, n):
    """Directions (rad, map orientation, in [0, π)) of the straight runs of at least `n` px
    in `mask` (a glued corner of an intersection holds lines both ways), 1° apart."""
    segments = cv2.HoughLinesP(mask * 255, 1, np.pi / 720, max(10, n // 2), minLineLength=n,
                               maxLineGap=2)
    if segments is None:
        return []
    x1, y1, x2, y2 = segments[:, 0, :].T.astype(float)
    angles = np.sort(np.arctan2(y1 - y2, x2 - x1) % np.pi)    # rows run south
    keep = np.concatenate([[True], np.diff(angles) > np.radians(1.0)])
    return list(angles[keep])


def _run_along(mask, angle, n):
    """Pixels of `mask` on straight runs of `n` px in direction `angle` (map orientation):
    an opening by a line, done on the mask turned so that the line is a row."""
    rows, cols = mask.shape
    side = int(math.ceil(math.hypot(rows, cols))) + 2
    turn = cv2.getRotationMatrix2D((cols / 2, rows / 2), -math.degrees(angle), 1.0)
    turn[:, 2] += ((side - cols) / 2, (side - rows) / 2)
    turned = cv2.warpAffine(mask, turn, (side, side), flags=cv2.INTER_NEAREST)
    opened = cv2.morphologyEx(turned, cv2.MORPH_OPEN, np.ones((1, n), np.uint8))
    back = cv2.warpAffine(opened, turn, (cols, rows),
                          flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP)
    return (back > 0) & (mask > 0)


def _components(mask, box):
    """(crop, box) of each 8-connected component of `mask` (a crop placed at `box`)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8),
                                                           connectivity=8)
    out = []
    for k in range(1, n):
        c0, r0, w, h, _ = stats[k]
        out.append((labels[r0:r0 + h, c0:c0 + w] == k, (box[0] + c0, box[1] + r0, w, h)))
    return out


def _refine_edge(part, contrast, level, cell):
    """Move the part's edge to where the brightness is `level` of the way from the
    background to the part's own (0.5: the edge of a blurred step).

    Detection thresholds sit low to catch worn paint, which leaves the mask a little fat;
    pixels deeper inside than EDGE_KEEP keep their place, so worn patches stay filled.
    """
    c0, r0, w, h = part.box
    pad = max(1, int(round(EDGE_KEEP / cell)))
    a0, b0 = max(0, r0 - pad), max(0, c0 - pad)
    a1, b1 = min(contrast.shape[0], r0 + h + pad), min(contrast.shape[1], c0 + w + pad)
    local = np.zeros((a1 - a0, b1 - b0), np.uint8)
    local[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w] = part.mask
    con = contrast[a0:a1, b0:b1]
    peak = float(np.percentile(con[local > 0], 80))
    edge = math.log(1.0 + level * (math.exp(peak) - 1.0))
    kernel = np.ones((2 * pad + 1,) * 2, np.uint8)
    inner = cv2.erode(local, kernel) > 0
    near = cv2.dilate(local, np.ones((3, 3), np.uint8)) > 0
    refined = inner | (near & (con >= edge))
    part.box = (b0, a0, b1 - b0, a1 - a0)
    part.mask = refined


def _rasterise(markings, shape):
    """Class raster, instance raster and {instance id: (class id, score)} of a window."""
    classes = np.zeros(shape, np.uint8)
    instances = np.zeros(shape, np.int32)
    table = {}
    for i, m in enumerate(markings, start=1):
        table[i] = (m.class_id, m.score)
        for p in m.parts:
            c0, r0, w, h = p.box
            classes[r0:r0 + h, c0:c0 + w][p.mask] = m.class_id
            instances[r0:r0 + h, c0:c0 + w][p.mask] = i
    return classes, instances, table
