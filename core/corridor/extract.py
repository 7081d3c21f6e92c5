"""What one segment's task reads: its points (streamed from the tiles it touches) and the
ortho window under them (read by window, so only the ortho tiles under it are opened)."""
import copy
import os
from dataclasses import dataclass

import laspy
import numpy as np
from osgeo import gdal

from ..atomic import atomic_path
from ..errors import InputError
from ..raster_io import GTIFF_OPTIONS, raster_grid
from ..rasterize.reproject import moved_points
from .correction import distance_along

CHUNK = 1_000_000

gdal.UseExceptions()


@dataclass
class Extract:
    points: int
    bounds: tuple       # xmin, ymin, xmax, ymax of the segment's points
    centre: float       # mean parameter value of its points (where its knot goes)


def extract_points(segment, parameter, path, out, reprojection=None, move=None):
    """Write the points of `segment` (parameter in [lo, hi)) to `out`; returns an Extract.
    With a `reprojection` that moves them (core/rasterize/reproject.py), `out` holds them in
    its target CRS (the ortho's), and the bounds are there. An Affine `move` then moves them
    within that CRS (after their parameter is taken, so the segment keeps its points)."""
    moving = reprojection is not None and not reprojection.identity
    writer, n, total = None, 0, 0.0
    lo_xy, hi_xy = np.full(2, np.inf), np.full(2, -np.inf)
    with atomic_path(out) as tmp:
        try:
            for tile in segment.tiles:
                with laspy.open(os.fspath(tile)) as reader:
                    header = reprojection.header_for(reader.header) if moving else \
                        copy.deepcopy(reader.header)
                    for pts in reader.chunk_iterator(CHUNK):
                        x, y = reprojection.xy(pts.x, pts.y) if moving else \
                            (np.asarray(pts.x), np.asarray(pts.y))
                        t = np.asarray(pts.gps_time) if parameter == "gps_time" else \
                            distance_along(path, x, y)
                        keep = (t >= segment.lo) & (t < segment.hi)
                        if not keep.any():
                            continue
                        if writer is None:
                            writer = laspy.open(tmp, mode="w", header=header,
                                                do_compress=out.lower().endswith(".laz"))
                        kept, kx, ky = pts[keep], x[keep], y[keep]
                        if move is not None:
                            kx, ky = move.apply(kx, ky)
                        if moving or move is not None:
                            kept = moved_points(kept, writer.header, kx, ky)
                        writer.write_points(kept)
                        n += int(keep.sum())
                        total += float(t[keep].sum())
                        lo_xy = np.minimum(lo_xy, (kx.min(), ky.min()))
                        hi_xy = np.maximum(hi_xy, (kx.max(), ky.max()))
        finally:
            if writer is not None:
                writer.close()
        if writer is None:
            raise InputError(f"segment {segment.index} has no points")
    return Extract(n, (*map(float, lo_xy), *map(float, hi_xy)), total / n)


def cut_ortho(ortho, bounds, margin, out):
    """The ortho's pixels over `bounds` grown by `margin`, on the ortho's own grid."""
    ds = gdal.Open(os.fspath(ortho))
    xmin, ymin, xmax, ymax = bounds
    window = raster_grid(ds).pixel_window((xmin - margin, ymin - margin, xmax + margin,
                                           ymax + margin))
    if window is None:
        raise InputError(f"the ortho {ortho} does not cover the segment's points "
                         f"({xmin:.1f}, {ymin:.1f} – {xmax:.1f}, {ymax:.1f})")
    with atomic_path(out) as tmp:
        gdal.Translate(tmp, ds, srcWin=list(window), creationOptions=GTIFF_OPTIONS)
    ds = None
