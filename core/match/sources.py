"""The input rasters, read box by box (never whole) at about the cell size matching needs."""
import math

import numpy as np
from osgeo import gdal

from ..errors import CrsError, InputError
from ..raster_io import Grid, open_raster, raster_grid, same_crs

RESAMPLE = {"nearest": gdal.GRIORA_NearestNeighbour, "average": gdal.GRIORA_Average,
            "mode": gdal.GRIORA_Mode}
STATS_PIXELS = 1024     # long side of the decimated read that gives the stretch limits


class RasterSource:
    """One input raster. `kind` is 'image' (RGB → first three bands, else band 1) or
    'classes' (band 1, uint8 class ids, 0 = background)."""

    def __init__(self, path, what, kind):
        self.path, self.what, self.kind = str(path), what, kind
        self.ds = open_raster(self.path)
        self.grid = raster_grid(self.ds)
        count = self.ds.RasterCount
        if count == 0:
            raise InputError(f"{what} raster {path} has no bands")
        self.bands = [1, 2, 3] if kind == "image" and count >= 3 else [1]
        self.nodata = self.ds.GetRasterBand(1).GetNoDataValue()
        self.is_byte = self.ds.GetRasterBand(1).DataType == gdal.GDT_Byte

    def read(self, bounds, cell, resample):
        """(array, box grid) of the raster pixels covering map `bounds`, decimated by a whole
        factor to about `cell`; None when the bounds miss the raster.

        The array is (rows, cols) for one band, (bands, rows, cols) otherwise.
        """
        g = self.grid
        c0, r0 = g.to_pixel(bounds[0], bounds[3])
        c1, r1 = g.to_pixel(bounds[2], bounds[1])
        c0, r0 = max(math.floor(c0), 0), max(math.floor(r0), 0)
        c1, r1 = min(math.ceil(c1), g.width), min(math.ceil(r1), g.height)
        if c1 <= c0 or r1 <= r0:
            return None
        step = max(1, int(cell / min(g.dx, g.dy) + 1e-6))
        bw, bh = max(1, (c1 - c0) // step), max(1, (r1 - r0) // step)
        planes = [self.ds.GetRasterBand(b).ReadAsArray(c0, r0, c1 - c0, r1 - r0, buf_xsize=bw,
                                                       buf_ysize=bh,
                                                       resample_alg=RESAMPLE[resample])
                  for b in self.bands]
        x0, y0 = g.to_map(c0, r0)
        box = Grid(float(x0), float(y0), g.dx * (c1 - c0) / bw, g.dy * (r1 - r0) / bh, bw, bh,
                   g.crs_wkt)
        return (planes[0] if len(planes) == 1 else np.stack(planes)), box

    def marked_blocks(self, block=8, strip_pixels=1 << 24):
        """(bool array, its Grid): per `block` × `block` pixels of a classes raster, whether
        any of them holds a class. Read in strips of whole rows (about `strip_pixels` each),
        so memory stays bounded however large the raster."""
        g = self.grid
        cols, rows = -(-g.width // block), -(-g.height // block)
        out = np.zeros((rows, cols), bool)
        band = self.ds.GetRasterBand(self.bands[0])
        step = max(1, strip_pixels // (g.width * block)) * block
        for r0 in range(0, g.height, step):
            n = min(step, g.height - r0)
            array = band.ReadAsArray(0, r0, g.width, n)
            padded = np.zeros((-(-n // block) * block, cols * block), bool)
            padded[:n, :g.width] = self.valid(array) & (array > 0)
            out[r0 // block:r0 // block + len(padded) // block] = padded.reshape(
                -1, block, cols, block).any(axis=(1, 3))
        return out, Grid(g.x0, g.y0, g.dx * block, g.dy * block, cols, rows, g.crs_wkt)

    def valid(self, array):
        """Mask of the cells that hold data."""
        first = array if array.ndim == 2 else array[0]
        ok = np.isfinite(first) if first.dtype.kind == "f" else np.ones(first.shape, bool)
        if self.nodata is not None:
            ok &= first != self.nodata
        return ok

    def stretch_limits(self):
        """2 and 98 % of the valid values (first band), from a decimated read of the whole
        raster, so every window is stretched alike."""
        g = self.grid
        step = max(1, math.ceil(max(g.width, g.height) / STATS_PIXELS))
        band = self.ds.GetRasterBand(self.bands[0])
        sample = band.ReadAsArray(0, 0, g.width, g.height, buf_xsize=max(1, g.width // step),
                                  buf_ysize=max(1, g.height // step))
        values = sample[self.valid(sample)].astype(np.float64)
        if values.size == 0:
            raise InputError(f"{self.what} raster {self.path} holds no valid cells")
        lo, hi = np.percentile(values, [2, 98])
        return float(lo), float(max(hi, lo + 1e-6))


def check_same_crs(sources):
    """All sources share one CRS (rasters without one are taken to be in it)."""
    known = [s for s in sources if s.grid.crs_wkt]
    for s in known[1:]:
        if not same_crs(known[0].grid.crs_wkt, s.grid.crs_wkt):
            raise CrsError(f"{s.what} raster {s.path} is not in the CRS of the {known[0].what} "
                           f"raster {known[0].path}; reproject one of them first")
