"""Burn shapely polygons into a pixel window of a Grid (OpenCV fill, holes respected)."""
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
        # work in the polygon's own pixel box: a window-sized mask per marking is far slower
        c0, r0 = grid.to_pixel(gx0, gy1)
        c1, r1 = grid.to_pixel(gx1, gy0)
        c0, r0 = max(int(c0) - 1, 0), max(int(r0) - 1, 0)
        c1, r1 = min(int(c1) + 2, grid.width), min(int(r1) + 2, grid.height)
        sub = grid.window(c0, r0, c1 - c0, r1 - r0)
        view = arr[r0:r1, c0:c1]
        for ext, holes in _rings(geom):
            mask = np.zeros(view.shape, np.uint8)
            cv2.fillPoly(mask, [_to_px(sub, ext, scale)], 1, cv2.LINE_8, _SUB)
            if holes:
                cv2.fillPoly(mask, [_to_px(sub, h, scale) for h in holes], 0, cv2.LINE_8, _SUB)
            view[mask.astype(bool)] = value
    return arr


def _to_px(grid, coords, scale):
    # fillPoly treats integer vertex (i, j) as the centre of pixel (i, j): shift by half a pixel
    col, row = grid.to_pixel(coords[:, 0], coords[:, 1])
    return np.round(np.stack([col - 0.5, row - 0.5], axis=1) * scale).astype(np.int32)
