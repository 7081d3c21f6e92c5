"""Raster grids and GeoTIFF I/O by window, with GDAL (no QGIS).

A `Grid` is a north-up pixel grid: origin at the top-left corner, square-or-not cells, size in
pixels. Pixel (col, row) covers [x0 + col·dx, x0 + (col+1)·dx) × (y0 − (row+1)·dy, y0 − row·dy];
its centre is at +0.5 — the pixel-corner convention of GDAL geotransforms.
"""
import math
import os
from dataclasses import dataclass

import numpy as np
from osgeo import gdal, osr

from .atomic import atomic_path
from .errors import CrsError, InputError

gdal.UseExceptions()

# DEFLATE at its fastest level: a third of the default level's time for 14 % more bytes (the
# 52 M-point drive's intensity raster: 2.0 -> 0.7 s, 21 -> 24 MB)
GTIFF_OPTIONS = ["TILED=YES", "BLOCKXSIZE=512", "BLOCKYSIZE=512", "COMPRESS=DEFLATE",
                 "PREDICTOR=2", "ZLEVEL=1", "BIGTIFF=IF_SAFER", "NUM_THREADS=2"]


@dataclass(frozen=True)
class Grid:
    x0: float        # left edge
    y0: float        # top edge
    dx: float        # cell width
    dy: float        # cell height (positive; rows run south)
    width: int
    height: int
    crs_wkt: str = ""

    @classmethod
    def covering(cls, bounds, cell, crs_wkt="", snap_to=None):
        """The smallest grid of `cell` size covering bounds (xmin, ymin, xmax, ymax).

        With `snap_to` (another Grid of the same cell size) the edges fall on its pixel edges.
        """
        xmin, ymin, xmax, ymax = bounds
        ax, ay = (snap_to.x0, snap_to.y0) if snap_to else (0.0, 0.0)
        left = ax + math.floor((xmin - ax) / cell + 1e-9) * cell
        top = ay - math.floor((ay - ymax) / cell + 1e-9) * cell
        width = max(1, math.ceil((xmax - left) / cell - 1e-9))
        height = max(1, math.ceil((top - ymin) / cell - 1e-9))
        return cls(left, top, cell, cell, width, height, crs_wkt)

    @property
    def geotransform(self):
        return (self.x0, self.dx, 0.0, self.y0, 0.0, -self.dy)

    @property
    def bounds(self):
        return (self.x0, self.y0 - self.height * self.dy, self.x0 + self.width * self.dx, self.y0)

    def to_pixel(self, x, y):
        """Fractional pixel coordinates (col, row) of map points (corner convention)."""
        return (np.asarray(x) - self.x0) / self.dx, (self.y0 - np.asarray(y)) / self.dy

    def to_map(self, col, row):
        """Map coordinates of fractional pixel positions (corner convention)."""
        return self.x0 + np.asarray(col) * self.dx, self.y0 - np.asarray(row) * self.dy

    def pixel_window(self, bounds):
        """(col0, row0, cols, rows) of the pixels covering map `bounds`, clipped to the
        grid; None when they miss it."""
        xmin, ymin, xmax, ymax = bounds
        col0 = max(0, math.floor((xmin - self.x0) / self.dx))
        col1 = min(self.width, math.ceil((xmax - self.x0) / self.dx))
        row0 = max(0, math.floor((self.y0 - ymax) / self.dy))
        row1 = min(self.height, math.ceil((self.y0 - ymin) / self.dy))
        if col1 <= col0 or row1 <= row0:
            return None
        return (col0, row0, col1 - col0, row1 - row0)

    def window(self, col0, row0, cols, rows):
        """The sub-grid of a pixel window."""
        x, y = self.to_map(col0, row0)
        return Grid(float(x), float(y), self.dx, self.dy, cols, rows, self.crs_wkt)

    def windows(self, size, overlap=0):
        """(col0, row0, cols, rows) tiles of at most `size` px covering the grid, row by row."""
        step = size - overlap
        for row0 in range(0, self.height, step):
            for col0 in range(0, self.width, step):
                yield (col0, row0, min(size, self.width - col0), min(size, self.height - row0))
                if col0 + size >= self.width:
                    break
            if row0 + size >= self.height:
                break


def crs_wkt(crs):
    """WKT of a CRS given as 'EPSG:n', WKT or PROJ string; '' stays ''."""
    if not crs:
        return ""
    srs = osr.SpatialReference()
    try:
        srs.SetFromUserInput(crs)
    except RuntimeError:
        raise CrsError(f"CRS {crs!r} is not understood; give it as EPSG:code or WKT") from None
    return srs.ExportToWkt()


def same_crs(wkt_a, wkt_b):
    a, b = osr.SpatialReference(), osr.SpatialReference()
    a.ImportFromWkt(wkt_a)
    b.ImportFromWkt(wkt_b)
    return bool(a.IsSame(b))


def open_raster(path):
    """Open a raster for reading; a clear error when it is missing or unreadable."""
    if not os.path.exists(path):
        raise InputError(f"raster {path} does not exist")
    try:
        return gdal.Open(os.fspath(path), gdal.GA_ReadOnly)
    except RuntimeError as exc:
        raise InputError(f"raster {path} cannot be read by GDAL ({exc})") from None


def raster_grid(path_or_ds):
    """The Grid of a north-up raster."""
    ds = open_raster(path_or_ds) if isinstance(path_or_ds, (str, os.PathLike)) else path_or_ds
    gt = ds.GetGeoTransform()
    if gt[2] != 0 or gt[4] != 0:
        raise InputError(f"raster {ds.GetDescription()} is rotated; warp it north-up first")
    return Grid(gt[0], gt[3], gt[1], -gt[5], ds.RasterXSize, ds.RasterYSize,
                ds.GetProjection() or "")


class RasterWriter:
    """A GeoTIFF written window by window under a temporary name, renamed on close().

    Use as a context manager: an exception (or a cancel) inside the block removes the file.
    """

    def __init__(self, path, grid, bands=1, dtype=np.uint8, nodata=None, color_table=None,
                 band_names=None, options=GTIFF_OPTIONS):
        self.path, self.grid = os.fspath(path), grid
        self._atomic = atomic_path(self.path)
        tmp = self._atomic.__enter__()
        gdal_type = gdal.GetDataTypeByName(np.dtype(dtype).name) if np.dtype(dtype) != np.uint8 \
            else gdal.GDT_Byte
        self.ds = gdal.GetDriverByName("GTiff").Create(tmp, grid.width, grid.height, bands,
                                                       gdal_type, options=list(options))
        self.ds.SetGeoTransform(grid.geotransform)
        if grid.crs_wkt:
            self.ds.SetProjection(grid.crs_wkt)
        for i in range(bands):
            band = self.ds.GetRasterBand(i + 1)
            if nodata is not None:
                band.SetNoDataValue(nodata)
            if band_names:
                band.SetDescription(band_names[i])
        if color_table is not None:
            self.ds.GetRasterBand(1).SetRasterColorTable(color_table)
            self.ds.GetRasterBand(1).SetRasterColorInterpretation(gdal.GCI_PaletteIndex)
        if bands == 3 and dtype == np.uint8 and color_table is None:
            for i, ci in enumerate((gdal.GCI_RedBand, gdal.GCI_GreenBand, gdal.GCI_BlueBand)):
                self.ds.GetRasterBand(i + 1).SetColorInterpretation(ci)

    def write(self, array, col0=0, row0=0, band=None):
        """Write a (rows, cols) array to `band` (1-based), or a (bands, rows, cols) array."""
        if array.ndim == 2:
            self.ds.GetRasterBand(band or 1).WriteArray(array, col0, row0)
        else:
            for i, plane in enumerate(array):
                self.ds.GetRasterBand(i + 1).WriteArray(plane, col0, row0)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.ds.FlushCache()
        self.ds = None
        self._atomic.__exit__(exc_type, exc, tb)
        return False


def read_window(ds, col0, row0, cols, rows, bands=None):
    """Read a window as (bands, rows, cols) (or (rows, cols) for one band)."""
    bands = bands or list(range(1, ds.RasterCount + 1))
    planes = [ds.GetRasterBand(b).ReadAsArray(col0, row0, cols, rows) for b in bands]
    return planes[0] if len(planes) == 1 else np.stack(planes)
