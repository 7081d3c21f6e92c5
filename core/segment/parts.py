"""Connected paint components and their geometry in metres.

Coordinates are window-local metres in the map's orientation (x east, y north, origin at the
window's top-left corner), so angles and left/right are those of the map.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np

from .colour import RED, YELLOW

COLOURS = {YELLOW: "yellow", RED: "red"}
THICK = 0.32          # m: wider than any line, thinner than a bar
RING = (0.04, 0.12)   # m: the band around a component that gives its surround brightness


@dataclass
class Part:
    box: tuple            # (col0, row0, cols, rows) in window pixels
    mask: np.ndarray      # bool, the component inside box
    area: float           # m²
    length: float         # m, long side of the minimum-area rectangle
    width: float          # m, short side
    angle: float          # rad in [0, π): direction of the long side
    centre: tuple         # (x, y) of the rectangle, window-local metres
    fill: float           # area / area of the rectangle through the edge pixels' centres
    stroke: float         # m, typical stroke width (from the distance transform)
    thick: float          # share of pixels inside strokes wider than THICK
    holes: list           # areas of enclosed holes, m², largest first
    contrast: float       # log ratio of the component's brightness to its surround
    colour: str = "white"  # white, yellow or red (orthos only)
    curve: int = 0        # pieces cut from one curved line share this id (0: not cut so)

    @property
    def axis(self):
        return np.array([math.cos(self.angle), math.sin(self.angle)])

    @property
    def normal(self):
        return np.array([-math.sin(self.angle), math.cos(self.angle)])

    def points(self, cell):
        """Window-local metre coordinates of the component's pixel centres, (n, 2)."""
        rows, cols = np.nonzero(self.mask)
        return np.column_stack([(cols + self.box[0] + 0.5) * cell[0],
                                -(rows + self.box[1] + 0.5) * cell[1]])


def find_parts(mask, logb, hue, cell, min_area):
    """Parts of a paint mask with at least `min_area` m²; cell = (dx, dy)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8),
                                                           connectivity=8)
    px_area = cell[0] * cell[1]
    parts = []
    for k in range(1, n):
        c0, r0, w, h, count = stats[k]
        if count * px_area < min_area:
            continue
        crop = labels[r0:r0 + h, c0:c0 + w] == k
        parts.append(measure(crop, (c0, r0, w, h), logb, hue, cell))
    return parts


def measure(crop, box, logb, hue, cell):
    """The Part of one component mask `crop` placed at `box` in the window."""
    area = float(crop.sum()) * cell[0] * cell[1]
    length, width, angle, centre, rect_area = _rectangle(crop, box, cell)
    normal = (-math.sin(angle), math.cos(angle))
    stroke, thick = _strokes(crop, cell)
    return Part(box=box, mask=crop, area=area, length=length, width=width, angle=angle,
                centre=centre, fill=min(1.0, area / max(rect_area, 1e-12)),
                stroke=stroke, thick=thick, holes=_holes(crop, cell),
                contrast=_surround_contrast(crop, box, logb, cell, centre, normal),
                colour=_colour(crop, box, hue))


def _rectangle(crop, box, cell):
    contours, _ = cv2.findContours(crop.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    pts = np.concatenate(contours)[:, 0, :].astype(np.float64)
    xy = np.column_stack([(pts[:, 0] + box[0] + 0.5) * cell[0],
                          -(pts[:, 1] + box[1] + 0.5) * cell[1]]).astype(np.float32)
    (cx, cy), (a, b), deg = cv2.minAreaRect(xy)
    # contour points are pixel centres: the painted extent is one pixel more; the fill is
    # taken against the rectangle through the centres, which pixel staircases along a
    # slanted edge do not inflate
    rect_area = max(a, cell[0]) * max(b, cell[1])
    a, b = a + cell[0], b + cell[1]
    angle = math.radians(deg) if a >= b else math.radians(deg) + math.pi / 2
    return (float(max(a, b)), float(min(a, b)), angle % math.pi, (float(cx), float(cy)),
            float(rect_area))


def _strokes(crop, cell):
    """(typical stroke width, share of pixels in thick strokes).

    The typical width is 4 × the mean distance to the edge: the width of a strip, whatever
    its length. A pixel is in a thick stroke when it lies deeper than THICK / 2.
    """
    dist = cv2.distanceTransform(np.pad(crop, 1).astype(np.uint8), cv2.DIST_L2, 3)
    inside = dist[dist > 0] - 0.5   # a pixel's centre is half a pixel inside
    size = math.sqrt(cell[0] * cell[1])
    return 4 * max(float(inside.mean()), 0.25) * size, float((inside * size > THICK / 2).mean())


def _holes(crop, cell):
    inside = np.pad(~crop, 1, constant_values=True).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inside, connectivity=4)
    border = labels[0, 0]
    areas = [stats[k, cv2.CC_STAT_AREA] * cell[0] * cell[1] for k in range(1, n)
             if k != border]
    return sorted(areas, reverse=True)


def _surround_contrast(crop, box, logb, cell, centre, normal):
    """Median log brightness of the part minus that of the brighter side of a ring around it.

    The ring is split along the part's long axis: a kerb is bright against the asphalt on one
    side but not against the pavement on the other; paint stands out on both sides.
    """
    d0 = int(round(RING[0] / cell[0]))
    d1 = max(d0 + 1, int(round(RING[1] / cell[0])))
    c0, r0, w, h = box
    rows, cols = logb.shape
    a0, b0 = max(0, r0 - d1), max(0, c0 - d1)
    a1, b1 = min(rows, r0 + h + d1), min(cols, c0 + w + d1)
    local = np.zeros((a1 - a0, b1 - b0), np.uint8)
    local[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w] = crop
    near = cv2.dilate(local, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * d0 + 1,) * 2)) \
        if d0 else local
    far = cv2.dilate(local, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * d1 + 1,) * 2))
    ring = (far > 0) & (near == 0) & np.isfinite(logb[a0:a1, b0:b1])
    rr, rc = np.nonzero(ring)
    side = ((rc + b0 + 0.5) * cell[0] - centre[0]) * normal[0] \
        - ((rr + a0 + 0.5) * cell[1] + centre[1]) * normal[1] > 0
    values = logb[a0:a1, b0:b1][rr, rc]
    inner = logb[r0:r0 + h, c0:c0 + w][crop]
    inner = inner[np.isfinite(inner)]     # small nodata holes inside a part are filled
    sides = [values[side], values[~side]]
    if min(len(v) for v in sides) == 0 or inner.size == 0:
        return 0.0
    return float(np.median(inner)) - max(float(np.median(v)) for v in sides)


def _colour(crop, box, hue):
    """The paint colour most of the part's pixels have (white unless chromatic ones win)."""
    c0, r0, w, h = box
    counts = np.bincount(hue[r0:r0 + h, c0:c0 + w][crop], minlength=RED + 1)
    code = int(np.argmax(counts[1:]) + 1)
    return COLOURS[code] if counts[code] * 2 > crop.sum() else "white"
