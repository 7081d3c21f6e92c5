"""The input raster as the segmenters see it: which sensor, its valid pixels, 8-bit views.

An ortho is bands 1–3 (RGB; a 4th alpha band masks); an intensity raster is band 1 of the
rasterizer's GeoTIFF (nodata -9999; band 2, the point count, is not needed). Values are read
window by window; only the 8-bit stretch of a non-byte raster looks at the whole raster, and
then through a decimated read of bounded size.
"""
from dataclasses import dataclass

import numpy as np
from osgeo import gdal

from ..errors import InputError
from ..raster_io import open_raster, raster_grid, read_window
from ..rasterize.enhance import max_filter_of

SENSORS = ("auto", "ortho", "intensity")
STRETCH_SAMPLES = 1024      # a decimated read for statistics is at most this many px a side
STRETCH_PERCENTILES = (2.0, 98.0)


@dataclass
class Source:
    path: str
    ds: object
    grid: object
    sensor: str          # "ortho" or "intensity"
    bands: list          # 1-based band numbers read
    nodata: list         # per band read, or None
    alpha: int           # 1-based alpha band, or 0
    max_filter: int = 0  # px of the maximum filter the rasterizer ran (intensity; 0: none)

    def read(self, col0, row0, cols, rows):
        """(planes float32 (bands, rows, cols), valid bool (rows, cols)) of a window."""
        planes = read_window(self.ds, col0, row0, cols, rows, self.bands).astype(np.float32)
        planes = planes.reshape(len(self.bands), rows, cols)
        valid = np.all(np.isfinite(planes), axis=0)
        for plane, nodata in zip(planes, self.nodata):
            if nodata is not None:
                valid &= plane != np.float32(nodata)
        if self.alpha:
            valid &= read_window(self.ds, col0, row0, cols, rows, [self.alpha]) > 0
        return planes, valid


def open_source(path, sensor="auto"):
    """Open `path` for segmentation as an 'ortho' or 'intensity' raster ('auto': by bands)."""
    if sensor not in SENSORS:
        raise InputError(f"sensor {sensor!r} is not one of {', '.join(SENSORS)}")
    ds = open_raster(path)
    n = ds.RasterCount
    if sensor == "auto":
        sensor = "ortho" if n >= 3 else "intensity"
    if sensor == "ortho" and n < 3:
        raise InputError(f"raster {path} has {n} band(s); an ortho needs three (RGB)")
    bands = [1, 2, 3] if sensor == "ortho" else [1]
    alpha = next((b for b in range(1, n + 1)
                  if ds.GetRasterBand(b).GetColorInterpretation() == gdal.GCI_AlphaBand), 0)
    nodata = [ds.GetRasterBand(b).GetNoDataValue() for b in bands]
    return Source(str(path), ds, raster_grid(ds), sensor, bands, nodata, alpha,
                  max_filter_of(ds) if sensor == "intensity" else 0)


def byte_stretch(source):
    """Per band (lo, hi) mapping values to 0..255, or None for a byte raster (kept as is)."""
    first = source.ds.GetRasterBand(source.bands[0])
    if first.DataType == gdal.GDT_Byte:
        return None
    out = []
    planes, valid = decimated(source)
    for b, plane, ok in zip(source.bands, planes, valid):
        sample = plane[ok]
        if sample.size == 0:
            raise InputError(f"raster {source.path} band {b} holds no valid value")
        lo, hi = np.percentile(sample, STRETCH_PERCENTILES)
        out.append((float(lo), float(max(hi, lo + 1e-6))))
    return out


def decimated(source):
    """(planes in the raster's type, per-band valid masks) of a read of the whole raster
    decimated to at most STRETCH_SAMPLES px a side: what statistics of a raster look at."""
    g = source.grid
    f = max(1, int(np.ceil(max(g.width, g.height) / STRETCH_SAMPLES)))
    cols, rows = max(1, g.width // f), max(1, g.height // f)
    planes = np.stack([source.ds.GetRasterBand(b).ReadAsArray(buf_xsize=cols, buf_ysize=rows)
                       for b in source.bands])
    valid = np.isfinite(planes)
    for ok, plane, nodata in zip(valid, planes, source.nodata):
        if nodata is not None:
            ok &= plane != nodata
    return planes, valid


def to_rgb8(planes, valid, stretch):
    """An 8-bit RGB image (rows, cols, 3) of a window; invalid pixels are black.

    One band (intensity) becomes grey; `stretch` comes from byte_stretch().
    """
    if stretch is None:
        rgb = planes.astype(np.uint8)
    else:
        rgb = np.empty(planes.shape, np.uint8)
        for i, (plane, (lo, hi)) in enumerate(zip(planes, stretch)):
            rgb[i] = np.clip((plane - lo) * (255.0 / (hi - lo)) + 0.5, 0, 255)
    if rgb.shape[0] == 1:
        rgb = np.repeat(rgb, 3, axis=0)
    rgb = np.ascontiguousarray(rgb.transpose(1, 2, 0))
    rgb[~valid] = 0
    return rgb
