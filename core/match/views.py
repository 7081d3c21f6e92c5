"""Where the two rasters meet: the common grid over their overlap, its windows, and views.

A *view* is what one raster shows of a window: the window's pixels on the common grid, each
mapped by an affine into that raster's own map frame (identity for the reference; for the target
the inverse of the coarse target → reference alignment, which pre-rotates it). Warping a raster
into a view and mapping keypoints back out use the same mapping, so the two always agree.
"""
import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError, OverlapError
from ..raster_io import Grid
from ..transform import Affine

IDENTITY = Affine()


def common_grid(reference, target, cell, names=("reference", "target")):
    """The grid of `cell` over the overlap of two grids.

    It is snapped to the reference's pixels when the cell is the reference's, so the reference
    is then read without resampling.
    """
    a, b = reference.bounds, target.bounds
    box = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    if box[2] - box[0] < 2 * cell or box[3] - box[1] < 2 * cell:
        raise OverlapError(f"rasters {names[0]} and {names[1]} do not overlap (bounds {a} and "
                           f"{b}); check that both are in the same CRS and area")
    snap = reference if math.isclose(reference.dx, cell, rel_tol=1e-9) and \
        math.isclose(reference.dy, cell, rel_tol=1e-9) else None
    return Grid.covering(box, cell, reference.crs_wkt, snap_to=snap)


@dataclass(frozen=True)
class Window:
    index: int
    grid: Grid      # the window's cells on the common grid
    core: tuple     # (xmin, ymin, xmax, ymax): the map area whose matches this window keeps

    @property
    def centre(self):
        x0, y0, x1, y1 = self.grid.bounds
        return (x0 + x1) / 2, (y0 + y1) / 2

    def owns(self, xy):
        """Mask of the points (n, 2) inside the core, so overlapping windows do not repeat
        a match."""
        x0, y0, x1, y1 = self.core
        return (xy[:, 0] >= x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] <= y1)


def plan_windows(grid, size, overlap):
    """Windows of at most `size` cells over `grid`, overlapping by at least `overlap`.

    Windows keep their full size: the last one along an axis is moved back inside the grid
    rather than cut, so each window pair gives the matcher a full image.
    """
    if size < 64:
        raise InputError(f"window size {size} px is too small; use at least 64 px")
    if not 0 <= overlap < size / 2:
        raise InputError(f"window overlap {overlap} px must be at least 0 and less than half "
                         f"the window ({size} px)")
    cols = _spans(grid.width, size, overlap)
    rows = _spans(grid.height, size, overlap)
    windows = []
    for r0, rn, rlo, rhi in rows:
        for c0, cn, clo, chi in cols:
            x0, y1 = grid.to_map(clo, rlo)
            x1, y0 = grid.to_map(chi, rhi)
            windows.append(Window(len(windows), grid.window(c0, r0, cn, rn),
                                  (float(x0), float(y0), float(x1), float(y1))))
    return windows


def _spans(n, size, overlap):
    """(start, length, owned from, owned to) of the windows along an axis of n cells."""
    length = min(size, n)
    count = 1 if n <= length else math.ceil((n - overlap) / (length - overlap))
    starts = np.round(np.linspace(0, n - length, count)).astype(int)
    centres = starts + length / 2
    cuts = [-math.inf, *((centres[:-1] + centres[1:]) / 2), math.inf]
    return [(int(s), length, cuts[i], cuts[i + 1]) for i, s in enumerate(starts)]


@dataclass(frozen=True)
class View:
    grid: Grid                      # the window; its size is the image size
    to_raster: Affine = IDENTITY    # window map coordinates → the raster's map coordinates

    def to_map(self, col, row):
        """Raster map coordinates of image positions (OpenCV convention: integer = centre)."""
        x, y = self.grid.to_map(np.asarray(col, float) + 0.5, np.asarray(row, float) + 0.5)
        return self.to_raster.apply(x, y)

    def footprint(self, margin=0.0):
        """Map bounds (xmin, ymin, xmax, ymax) of the raster area the view shows."""
        w, h = self.grid.width, self.grid.height
        x, y = self.to_map([-0.5, w - 0.5, w - 0.5, -0.5], [-0.5, -0.5, h - 0.5, h - 0.5])
        return (x.min() - margin, y.min() - margin, x.max() + margin, y.max() + margin)

    def pixel_matrix(self, box):
        """2×3 matrix: image pixel → pixel of the `box` grid (both integer = pixel centre)."""
        u = np.array([0.0, 1.0, 0.0])
        v = np.array([0.0, 0.0, 1.0])
        col, row = box.to_pixel(*self.to_map(u, v))
        col, row = col - 0.5, row - 0.5
        return np.array([[col[1] - col[0], col[2] - col[0], col[0]],
                         [row[1] - row[0], row[2] - row[0], row[0]]])

    def warp(self, array, box, interpolation=cv2.INTER_LINEAR):
        """Resample `array` (float32 on the `box` grid) into the view; outside stays 0."""
        return cv2.warpAffine(array, self.pixel_matrix(box), (self.grid.width, self.grid.height),
                              flags=interpolation | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def rotation_about(centre, angle_deg):
    """Window → raster affine of a view whose content is rotated by `angle_deg` (counter-
    clockwise in the map) about `centre`: the raster point shown at p is R(−angle)(p − c) + c."""
    return Affine.similarity(1.0, -angle_deg, about=centre)
