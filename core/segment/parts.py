"""Connected paint components and their geometry in metres.

Coordinates are window-local metres in the map's orientation (x east, y north, origin at the
window's top-left corner), so angles and left/right are those of the map.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np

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
    fill: float           # area / rectangle area
    stroke: float         # m, typical stroke width (from the distance transform)
    holes: list           # areas of enclosed holes, m², largest first
    contrast: float       # log ratio of the component's brightness to its surround
    colour: str = "white"  # white, yellow or red (orthos only)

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


def find_parts(mask, logb, planes, cell, min_area):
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
        parts.append(measure(crop, (c0, r0, w, h), logb, planes, cell))
    return parts


def measure(crop, box, logb, planes, cell):
    """The Part of one component mask `crop` placed at `box` in the window."""
    c0, r0, w, h = box
    area = float(crop.sum()) * cell[0] * cell[1]
    length, width, angle, centre = _rectangle(crop, box, cell)
    normal = (-math.sin(angle), math.cos(angle))
    return Part(box=box, mask=crop, area=area, length=length, width=width, angle=angle,
                centre=centre, fill=min(1.0, area / max(length * width, 1e-12)),
                stroke=_stroke(crop, cell), holes=_holes(crop, cell),
                contrast=_surround_contrast(crop, box, logb, cell, centre, normal),
                colour=_colour(crop, box, planes) if planes.shape[0] >= 3 else "white")


def _rectangle(crop, box, cell):
    contours, _ = cv2.findContours(crop.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    pts = np.concatenate(contours)[:, 0, :].astype(np.float64)
    xy = np.column_stack([(pts[:, 0] + box[0] + 0.5) * cell[0],
                          -(pts[:, 1] + box[1] + 0.5) * cell[1]]).astype(np.float32)
    (cx, cy), (a, b), deg = cv2.minAreaRect(xy)
    # contour points are pixel centres: the painted extent is one pixel more
    a, b = a + cell[0], b + cell[1]
    angle = math.radians(deg) if a >= b else math.radians(deg) + math.pi / 2
    return float(max(a, b)), float(min(a, b)), angle % math.pi, (float(cx), float(cy))


def _stroke(crop, cell):
    """4 × mean distance to the edge: the width of a strip, whatever its length."""
    dist = cv2.distanceTransform(np.pad(crop, 1).astype(np.uint8), cv2.DIST_L2, 3)
    mean = float(dist[dist > 0].mean()) - 0.5   # a pixel's centre is half a pixel inside
    return 4 * max(mean, 0.25) * math.sqrt(cell[0] * cell[1])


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
    d0, d1 = (max(1, int(round(r / cell[0]))) for r in RING)
    d1 = max(d1, d0 + 1)
    c0, r0, w, h = box
    rows, cols = logb.shape
    a0, b0 = max(0, r0 - d1), max(0, c0 - d1)
    a1, b1 = min(rows, r0 + h + d1), min(cols, c0 + w + d1)
    local = np.zeros((a1 - a0, b1 - b0), np.uint8)
    local[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w] = crop
    near = cv2.dilate(local, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * d0 + 1,) * 2))
    far = cv2.dilate(local, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * d1 + 1,) * 2))
    ring = (far > 0) & (near == 0) & np.isfinite(logb[a0:a1, b0:b1])
    rr, rc = np.nonzero(ring)
    side = ((rc + b0 + 0.5) * cell[0] - centre[0]) * normal[0] \
        - ((rr + a0 + 0.5) * cell[1] + centre[1]) * normal[1] > 0
    values = logb[a0:a1, b0:b1][rr, rc]
    inner = float(np.median(logb[r0:r0 + h, c0:c0 + w][crop]))
    sides = [values[side], values[~side]]
    if min(len(v) for v in sides) == 0:
        return 0.0
    return inner - max(float(np.median(v)) for v in sides)


def _colour(crop, box, planes):
    """Paint colour from chroma: red and yellow paint stay chromatic in shade."""
    c0, r0, w, h = box
    r, g, b = (np.median(p[r0:r0 + h, c0:c0 + w][crop]) for p in planes[:3])
    v = max(r, g, b, 1.0)
    if (r - max(g, b)) / v > 0.3:
        return "red"
    if (min(r, g) - b) / v > 0.3:
        return "yellow"
    return "white"
