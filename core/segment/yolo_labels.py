"""Polygons → YOLO segmentation label lines ("class x1 y1 x2 y2 …", coordinates in 0..1).

The format has no holes, so each hole is joined to the outer ring by a zero-width cut at the
nearest vertices: an outline (a waiting-zone box) stays an outline.
"""
import numpy as np
from shapely.geometry import box as shapely_box

MIN_AREA_PX = 1.0


def label_lines(items, grid, size):
    """Label lines of (geometry, class index) items clipped to `grid` (a tile padded to
    `size` px a side)."""
    x0, y0, x1, y1 = grid.bounds
    frame = shapely_box(x0, y0, x1, y1)
    min_area = MIN_AREA_PX * grid.dx * grid.dy
    lines = []
    for geom, index in items:
        clipped = geom.intersection(frame)
        for poly in getattr(clipped, "geoms", [clipped]):
            if poly.geom_type != "Polygon" or poly.area < min_area:
                continue
            ring = _bridged(np.asarray(poly.exterior.coords)[:-1],
                            [np.asarray(r.coords)[:-1] for r in poly.interiors])
            col, row = grid.to_pixel(ring[:, 0], ring[:, 1])
            xy = np.clip(np.column_stack([col, row]) / size, 0.0, 1.0)
            lines.append(f"{index} " + " ".join(f"{v:.6f}" for v in xy.ravel()))
    return lines


def _bridged(outer, holes):
    """One ring: the outer ring with each hole spliced in at the closest pair of vertices."""
    ring = outer
    for hole in holes:
        d = ((ring[:, None, :] - hole[None, :, :]) ** 2).sum(axis=2)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        ring = np.concatenate([ring[:i + 1], np.roll(hole, -j, axis=0), hole[j:j + 1],
                               ring[i:]])
    return ring
