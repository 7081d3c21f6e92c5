"""Burn shapely polygons into a pixel window of a Grid (scanline fill, holes respected).

A pixel is burnt when its centre lies inside the polygon (even-odd rule over all rings, so
holes stay empty): a 10 × 20 m box on a 1 m grid, aligned with the pixel edges, burns exactly
10 × 20 pixels. Crossings are computed in the polygon's own pixel box, whose position on the
grid does not depend on the window asked for, so tiles of one grid join without seams.
"""
import math

import numpy as np

_QUANTUM = 1.0 / 1024   # px: vertices are snapped to this, so that the same polygon gives
#                         the same crossings whichever window's origin it is measured from


def _rings(geom):
    for poly in getattr(geom, "geoms", [geom]):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        yield np.asarray(poly.exterior.coords)
        for ring in poly.interiors:
            yield np.asarray(ring.coords)


def burn(grid, items, dtype=np.uint8, fill=0, out=None):
    """Rasterize (geometry, value) pairs onto `grid`; later items paint over earlier ones.

    A pixel takes a value when its centre lies inside the polygon.
    """
    arr = np.full((grid.height, grid.width), fill, dtype=dtype) if out is None else out
    x0, y0, x1, y1 = grid.bounds
    for geom, value in items:
        gx0, gy0, gx1, gy1 = geom.bounds
        if gx1 < x0 or gx0 > x1 or gy1 < y0 or gy0 > y1:
            continue
        c0, r0 = grid.to_pixel(gx0, gy1)
        c1, r1 = grid.to_pixel(gx1, gy0)
        c0, r0 = math.floor(c0) - 1, math.floor(r0) - 1
        c1, r1 = math.ceil(c1) + 1, math.ceil(r1) + 1
        a0, b0 = max(c0, 0), max(r0, 0)
        a1, b1 = min(c1, grid.width), min(r1, grid.height)
        if a1 <= a0 or b1 <= b0:
            continue
        own = grid.window(c0, r0, c1 - c0, r1 - r0)
        inside = _inside(own, geom)[b0 - r0:b1 - r0, a0 - c0:a1 - c0]
        arr[b0:b1, a0:a1][inside] = value
    return arr


def _inside(grid, geom):
    """Bool (rows, cols) of `grid`'s pixels whose centre is inside `geom` (even-odd rule)."""
    rows, cols = grid.height, grid.width
    starts = np.zeros((rows, cols + 1), np.int32)
    for coords in _rings(geom):
        col, row = grid.to_pixel(coords[:, 0], coords[:, 1])
        col = np.round(col / _QUANTUM) * _QUANTUM
        row = np.round(row / _QUANTUM) * _QUANTUM
        ya, yb, xa, xb = row[:-1], row[1:], col[:-1], col[1:]
        lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
        # rows whose centre (r + 0.5) lies in [lo, hi): each vertex counted once
        first = np.ceil(lo - 0.5).astype(np.int64)
        last = np.ceil(hi - 0.5).astype(np.int64)          # exclusive
        n = np.maximum(last - first, 0)
        if not n.any():
            continue
        edge = np.repeat(np.arange(len(n)), n)
        r = first[edge] + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
        yc = r + 0.5
        x = xa[edge] + (yc - ya[edge]) * (xb[edge] - xa[edge]) / (yb[edge] - ya[edge])
        # pixels from the crossing on: centres c + 0.5 ≥ x
        c = np.clip(np.ceil(x - 0.5).astype(np.int64), 0, cols)
        np.add.at(starts, (r, c), 1)
    return (np.cumsum(starts, axis=1)[:, :cols] & 1).astype(bool)
