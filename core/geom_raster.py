"""Burn shapely polygons into a pixel window of a Grid (OpenCV fill, holes respected)."""
import math

import cv2
import numpy as np

_SUB = 4  # fixed-point bits: sub-pixel precision for cv2.fillPoly


def _rings(geom):
    for poly in getattr(geom, "geoms", [geom]):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        yield np.asarray(poly.exterior.coords), [np.asarray(r.coords) for r in poly.interiors]


def burn(grid, items, dtype=np.uint8, fill=0, out=None):
    """Rasterize (geometry, value) pairs onto `grid`; later items paint over earlier ones.

    A pixel takes a value when its centre lies inside the polygon.
    """
    arr = np.full((grid.height, grid.width), fill, dtype=dtype) if out is None else out
    scale = 1 << _SUB
    x0, y0, x1, y1 = grid.bounds
    for geom, value in items:
        gx0, gy0, gx1, gy1 = geom.bounds
        if gx1 < x0 or gx0 > x1 or gy1 < y0 or gy0 > y1:
            continue
        # Fill on the polygon's whole pixel box, then paste the part inside the window: a box
        # clipped at the window edge would shift slanted edges by a pixel with the window's
        # position (OpenCV's fill), and tiles would not join. It is also far faster than a
        # window-sized mask per polygon.
        c0, r0 = grid.to_pixel(gx0, gy1)
        c1, r1 = grid.to_pixel(gx1, gy0)
        c0, r0 = math.floor(c0) - 1, math.floor(r0) - 1
        c1, r1 = math.ceil(c1) + 1, math.ceil(r1) + 1
        own = grid.window(c0, r0, c1 - c0, r1 - r0)
        mask = np.zeros((own.height, own.width), np.uint8)
        for ext, holes in _rings(geom):
            cv2.fillPoly(mask, [_to_px(own, ext, scale)], 1, cv2.LINE_8, _SUB)
            if holes:
                cv2.fillPoly(mask, [_to_px(own, h, scale) for h in holes], 0, cv2.LINE_8, _SUB)
        a0, b0 = max(c0, 0), max(r0, 0)
        a1, b1 = min(c1, grid.width), min(r1, grid.height)
        if a1 <= a0 or b1 <= b0:
            continue
        inside = mask[b0 - r0:b1 - r0, a0 - c0:a1 - c0].astype(bool)
        arr[b0:b1, a0:a1][inside] = value
    return arr


def _to_px(grid, coords, scale):
    # fillPoly treats integer vertex (i, j) as the centre of pixel (i, j): shift by half a pixel
    col, row = grid.to_pixel(coords[:, 0], coords[:, 1])
    return np.round(np.stack([col - 0.5, row - 0.5], axis=1) * scale).astype(np.int32)
