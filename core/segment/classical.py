"""The training-free segmenter: paint extraction, decomposition of touching markings, rules."""
import math

import cv2
import numpy as np

from .extract import brightness, paint_mask
from .parts import find_parts, measure
from .rules import classify
from .shapes import BIG_HOLE, kind

HALO_M = 8.0             # m of context around a window's core: the largest marking fits
MIN_AREA = 0.02          # m²: smaller specks are noise
MIN_CONTRAST = 0.3       # log ratio to the surround below which a white part is not paint
SMALL_HOLE = 0.05        # m²: worn patches inside a marking smaller than this are filled
SPLIT_WIDTH = 0.26       # m: opening diameter separating wide bars from thin lines
ZONE_REACH = 0.35        # m: outline pixels of a box lie this close to its hole
EDGE_BAND = 2            # px either side of the detected edge that refinement may move
BOX_DEPTH = 0.5          # m: the inside of a box reaches this far from its outline


class ClassicalSegmenter:
    """Callable on a window: (planes, valid, cell) → (classes, instances, table)."""

    def __init__(self, cell):
        self.cell = cell
        self.halo = int(math.ceil(HALO_M / min(cell)))

    def __call__(self, planes, valid):
        cell = self.cell
        mask, contrast = paint_mask(planes, valid, min(cell))
        mask = _fill_small_holes(mask, SMALL_HOLE / (cell[0] * cell[1]))
        with np.errstate(divide="ignore"):
            logb = np.where(valid, np.log(np.maximum(brightness(planes), 1.0)), np.nan)
        parts = []
        for p in find_parts(mask, logb, planes, cell, MIN_AREA):
            parts += _decompose(p, logb, planes, cell)
        parts = [p for p in parts if p.contrast >= MIN_CONTRAST or p.colour != "white"]
        markings = classify(parts, cell)
        for m in markings:
            for p in m.parts:
                _refine_edge(p, contrast)
        return _rasterise(markings, mask.shape)


def _fill_small_holes(mask, max_px):
    inverse = (~mask).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inverse, connectivity=4)
    small = stats[:, cv2.CC_STAT_AREA] <= max_px
    small[0] = False
    return mask | small[labels]


def _decompose(part, logb, planes, cell, depth=2):
    """A part that fits no shape may be several markings touching: split it, measure again."""
    if depth == 0 or kind(part, cell) is not None:
        return [part]
    pieces = _split_box(part, cell) or _split_widths(part, cell)
    if not pieces:
        return [part]
    out = []
    for crop, box in pieces:
        if crop.sum() * cell[0] * cell[1] >= MIN_AREA:
            out += _decompose(measure(crop, box, logb, planes, cell), logb, planes, cell,
                              depth - 1)
    return out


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
    wide = cv2.morphologyEx(part.mask.astype(np.uint8), cv2.MORPH_OPEN, disk) > 0
    thin = part.mask & ~(cv2.dilate(wide.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    if not wide.any() or not thin.any():
        return None
    return _components(wide, part.box) + _components(thin, part.box)


def _components(mask, box):
    """(crop, box) of each 8-connected component of `mask` (a crop placed at `box`)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8),
                                                           connectivity=8)
    out = []
    for k in range(1, n):
        c0, r0, w, h, _ = stats[k]
        out.append((labels[r0:r0 + h, c0:c0 + w] == k, (box[0] + c0, box[1] + r0, w, h)))
    return out


def _refine_edge(part, contrast):
    """Move the part's edge to where the contrast is half its own (the edge of a blurred step).

    Detection thresholds sit low to catch worn paint, which leaves the mask a little fat;
    pixels well inside keep their place, so worn patches stay filled.
    """
    c0, r0, w, h = part.box
    pad = EDGE_BAND
    a0, b0 = max(0, r0 - pad), max(0, c0 - pad)
    a1, b1 = min(contrast.shape[0], r0 + h + pad), min(contrast.shape[1], c0 + w + pad)
    local = np.zeros((a1 - a0, b1 - b0), np.uint8)
    local[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w] = part.mask
    con = contrast[a0:a1, b0:b1]
    peak = float(np.percentile(con[local > 0], 80))
    half = math.log((1.0 + math.exp(peak)) / 2.0)
    kernel = np.ones((2 * pad + 1,) * 2, np.uint8)
    inner = cv2.erode(local, kernel) > 0
    near = cv2.dilate(local, np.ones((3, 3), np.uint8)) > 0
    refined = inner | (near & (con >= half))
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
