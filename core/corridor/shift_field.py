"""The corridor correction as a shift-field GeoTIFF: per place, the shift (dx, dy) in metres.

The JSON corrects a point by its own GPS time; a raster has only places. A cell takes the
parameter of the nearest point of the drive's track (core/corridor/correction.py), and its
shift is the correction there applied to the cell's centre: corrected minus original, in the
point cloud's coordinates before correction (which are the ortho's CRS). Cells farther than
`buffer` from the track hold nodata. Written window by window under a temporary name.
"""
import numpy as np

from ..errors import InputError
from ..progress import NO_PROGRESS
from ..raster_io import GTIFF_OPTIONS, Grid, RasterWriter, crs_wkt

BANDS = ["dx", "dy"]
NODATA = -9999.0
WINDOW = 512                  # cells per side written at a time
# floating-point differencing: DEFLATE packs smooth float fields much better with it
OPTIONS = [o if not o.startswith("PREDICTOR=") else "PREDICTOR=3" for o in GTIFF_OPTIONS]


def check_settings(cell, buffer):
    """Refuse a cell or buffer that is not a positive length (before a run does its work)."""
    if not (isinstance(cell, (int, float)) and cell > 0 and isinstance(buffer, (int, float))
            and buffer > 0):
        raise InputError(f"the shift field's cell ({cell!r}) and buffer ({buffer!r}) must be "
                         "positive lengths in metres")


def shift_grid(corridor, cell, buffer):
    """The grid of the shift field: the track's bounds grown by `buffer`, edges on multiples
    of `cell`, in the correction's CRS."""
    check_settings(cell, buffer)
    if corridor.track is None:
        raise InputError("the corridor correction has no track; run semreg:registercorridor "
                         "again to write one")
    xy = corridor.track[:, 1:]
    lo, hi = xy.min(axis=0) - buffer, xy.max(axis=0) + buffer
    return Grid.covering((lo[0], lo[1], hi[0], hi[1]), cell, crs_wkt(corridor.crs))


def shifts(corridor, x, y, buffer):
    """(dx, dy) of the correction at places (x, y); NaN farther than `buffer` from the track."""
    t, distance = corridor.parameter_at(x, y)
    cx, cy = corridor.apply(x.ravel(), y.ravel(), t.ravel())
    dx, dy = cx.reshape(x.shape) - x, cy.reshape(y.shape) - y
    outside = distance > buffer
    dx[outside] = dy[outside] = np.nan
    return dx, dy


def write_shift_field(path, corridor, cell=1.0, buffer=30.0, progress=NO_PROGRESS):
    """Write the correction's shift field to `path` (GeoTIFF, float32 bands dx and dy)."""
    grid = shift_grid(corridor, cell, buffer)
    windows = list(grid.windows(WINDOW))
    with RasterWriter(path, grid, bands=2, dtype=np.float32, nodata=NODATA, band_names=BANDS,
                      options=OPTIONS) as writer:
        writer.ds.SetMetadata({"direction": "pointcloud_to_reference",
                               "meaning": "corrected minus original position of a point "
                                          "at the cell's centre"})
        for band in (1, 2):
            writer.ds.GetRasterBand(band).SetUnitType("m")
        for k, (col0, row0, cols, rows) in enumerate(windows):
            x, y = grid.to_map(np.arange(cols) + col0 + 0.5, np.arange(rows) + row0 + 0.5)
            dx, dy = shifts(corridor, *np.meshgrid(x, y), buffer)
            writer.write(np.nan_to_num(np.stack([dx, dy]), nan=NODATA).astype(np.float32),
                         col0, row0)
            progress.step((k + 1) / len(windows))
    return path
