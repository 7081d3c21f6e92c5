"""Curves for the corridor scene: the straight street bent along a winding path.

The corridor's layouts run along x (roads.py). Rather than redraw every builder for a winding
road, the scene is drawn and sensed straight and then bent by

    φ(x, y) = C(s) + n·N(s),   s = x − x0 (distance along the road), n = y − road_y,

with C the winding centre line (arc length s) and N its left normal. φ moves the LiDAR points,
the trajectory and the truth; the ortho is resampled through φ's inverse. Across the road φ
keeps lengths; along it, at offset n, it stretches by 1 − κ·n (κ the curvature): under 3 % on
the carriageway for the radii drawn, so markings keep their sizes, and kerbs, walls and the
scan pattern follow the bend as a real street's would.

The heading is a sum of smooth turns (one per `every` metres of road: 10–30° each, at a least
radius of 150–400 m), the first one after the drive's first stretch, so φ is the identity
there. It stays within ±40°, so x still grows along the drive (tiles are cut along x).
"""
import math

import cv2
import numpy as np
import shapely

STEP = 0.5            # metres between the centre line's tabulated points
MARGIN = 200.0        # metres of straight centre line tabulated beyond each end
TURN_DEG = (10.0, 30.0)
RADIUS = (150.0, 400.0)
HEADING_MAX_DEG = 40.0
ITERATIONS = 6        # Newton steps of the inverse (from metres off to well under 1e-6 m)


class Bend:
    """φ for a straight scene starting at x0 with its road's centre line at road_y."""

    def __init__(self, x0, road_y, length, seed, every=300.0):
        self.x0, self.road_y = float(x0), float(road_y)
        self.s = np.arange(-MARGIN, length + MARGIN + STEP, STEP)
        self.turns = _turns(length, seed, every)
        self.theta = _heading(self.s, self.turns)
        self.kappa = np.gradient(self.theta, self.s)
        self.cx, self.cy = _integrate(self.s, self.theta, self.x0, self.road_y)

    @property
    def straight(self):
        return not self.turns

    def forward(self, x, y):
        """Bent map coordinates of straight-scene points (x, y)."""
        s = np.asarray(x, float) - self.x0
        n = np.asarray(y, float) - self.road_y
        cx, cy, cos, sin = self._at(s)
        return cx - n * sin, cy + n * cos

    def inverse(self, x, y):
        """Straight-scene coordinates of bent map points: each point's foot on the centre line,
        by Newton's method on the distance along it."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        s = np.interp(x, self.cx, self.s)    # x grows along the centre line: a first guess
        for _ in range(ITERATIONS + 1):
            cx, cy, cos, sin = self._at(s)
            along = (x - cx) * cos + (y - cy) * sin
            n = (y - cy) * cos - (x - cx) * sin
            # at offset n the centre line's tangent moves 1 − κn times slower; far beyond the
            # scene (κn near 1) the step is only damped
            s = s + along / np.maximum(1.0 - np.interp(s, self.s, self.kappa) * n, 0.2)
        return s + self.x0, n + self.road_y

    def geometry(self, geom, max_segment=0.25):
        """A shapely geometry bent (densified first, so its straight edges follow the curve)."""
        if self.straight or geom is None:
            return geom
        dense = shapely.segmentize(geom, max_segment)
        return shapely.transform(dense, lambda xy: np.column_stack(self.forward(xy[:, 0],
                                                                               xy[:, 1])))

    def bounds(self, straight_bounds):
        """The bent scene's bounding box (xmin, ymin, xmax, ymax)."""
        outline = shapely.geometry.box(*straight_bounds).exterior
        return self.geometry(outline, 1.0).bounds

    def _at(self, s):
        theta = np.interp(s, self.s, self.theta)
        return (_extended(s, self.s, self.cx, self.theta, np.cos),
                _extended(s, self.s, self.cy, self.theta, np.sin), np.cos(theta), np.sin(theta))


def _turns(length, seed, every):
    """(centre s, heading change, half width) of each turn, from the seed."""
    count = int(length // every) if every > 0 else 0
    if count == 0:
        return []
    rng = np.random.default_rng([seed, 2718])
    spacing = length / (count + 1)
    sign = rng.choice([-1.0, 1.0])
    turns, heading = [], 0.0
    limit = math.radians(HEADING_MAX_DEG)
    for k in range(count):
        change = sign * math.radians(rng.uniform(*TURN_DEG))
        if abs(heading + change) > limit:   # turn back instead: the road keeps its course
            change, sign = -change, -sign
        radius = rng.uniform(*RADIUS)
        half = min(math.pi * abs(change) * radius / 4, 0.45 * spacing)   # see least_radius
        centre = spacing * (k + 1) + rng.uniform(-0.1, 0.1) * spacing
        turns.append((centre, change, half))
        heading += change
        sign = -sign if rng.random() < 0.7 else sign
    return turns


def least_radius(change, half):
    """The least radius (m) of a smooth turn by `change` radians over ±`half` metres: its
    curvature peaks at π |change| / (4 half) in the turn's middle."""
    return 4 * half / (math.pi * abs(change))


def _heading(s, turns):
    theta = np.zeros_like(s)
    for centre, change, half in turns:
        u = np.clip((s - centre) / half, -1.0, 1.0)
        theta += change * (1 + np.sin(math.pi * u / 2)) / 2
    return theta


def _integrate(s, theta, x0, y0):
    """The centre line through (x0, y0) at s = 0, by the trapezoid rule on the tabulated
    heading (exact to well under a millimetre at STEP)."""
    def run(f):
        steps = (f[1:] + f[:-1]) / 2 * np.diff(s)
        out = np.concatenate([[0.0], np.cumsum(steps)])
        return out - np.interp(0.0, s, out)
    return x0 + run(np.cos(theta)), y0 + run(np.sin(theta))


def _extended(s, table_s, table, theta, trig):
    """The tabulated coordinate at s, continued straight past the table's ends."""
    inside = np.interp(s, table_s, table)
    below, above = s < table_s[0], s > table_s[-1]
    inside = np.where(below, table[0] + (s - table_s[0]) * trig(theta[0]), inside)
    return np.where(above, table[-1] + (s - table_s[-1]) * trig(theta[-1]), inside)


def resample(bend, source, source_grid, grid, coarse=8):
    """The (bands, rows, cols) uint8 image of the bent scene on `grid`, resampled (bicubic) from
    the straight scene's raster `source` (a GDAL dataset on `source_grid`); 0 where the
    straight scene has nothing, None when none of `grid` falls in it.

    φ's inverse is exact at every `coarse`-th pixel and linear between them (the map bends
    by under 0.1 mm over that span at the radii drawn)."""
    cols, rows = _source_pixels(bend, source_grid, grid, coarse)
    window = _source_window(source_grid, cols, rows)
    if window is None:
        return None
    c0, r0, w, h = window
    image = source.ReadAsArray(c0, r0, w, h)
    maps = (np.float32(cols - c0), np.float32(rows - r0))
    return np.stack([cv2.remap(band, *maps, cv2.INTER_CUBIC, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=0) for band in image])


def _source_pixels(bend, source_grid, grid, coarse):
    """Source pixel coordinates (centre convention, as cv2.remap takes them) of every pixel
    of `grid`, from φ's inverse at every `coarse`-th pixel."""
    node_c = np.unique(np.append(np.arange(0, grid.width, coarse), grid.width - 1))
    node_r = np.unique(np.append(np.arange(0, grid.height, coarse), grid.height - 1))
    x, y = grid.to_map(node_c[None, :] + 0.5, node_r[:, None] + 0.5)
    sx, sy = bend.inverse(*np.broadcast_arrays(x, y))
    col, row = source_grid.to_pixel(sx, sy)
    return (_between(_between(col - 0.5, node_c, grid.width, 1), node_r, grid.height, 0),
            _between(_between(row - 0.5, node_c, grid.width, 1), node_r, grid.height, 0))


def _between(values, nodes, size, axis):
    """Linear interpolation along `axis` from the values at `nodes` to every index < size."""
    if len(nodes) == 1:
        return np.repeat(values, size, axis)
    at = np.arange(size)
    k = np.clip(np.searchsorted(nodes, at, side="right") - 1, 0, len(nodes) - 2)
    w = (at - nodes[k]) / (nodes[k + 1] - nodes[k])
    lo, hi = np.take(values, k, axis), np.take(values, k + 1, axis)
    return lo + (hi - lo) * (w[None, :] if axis == 1 else w[:, None])


def _source_window(source_grid, cols, rows, margin=3):
    """(col0, row0, cols, rows) of the source pixels the bicubic kernel reaches, or None."""
    c0 = max(0, int(np.floor(cols.min())) - margin)
    r0 = max(0, int(np.floor(rows.min())) - margin)
    c1 = min(source_grid.width, int(np.ceil(cols.max())) + margin)
    r1 = min(source_grid.height, int(np.ceil(rows.max())) + margin)
    return (c0, r0, c1 - c0, r1 - r0) if c1 > c0 and r1 > r0 else None
