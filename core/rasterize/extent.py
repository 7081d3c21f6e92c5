"""The output grid: the reference raster's own pixels over the overlap, or a grid of the
asked cell size over the asked extent (default: the point clouds' bounds)."""
import dataclasses
import math

from ..errors import CrsError, InputError, OverlapError
from ..raster_io import Grid, raster_grid
from .crs import equivalent


def data_bounds(infos):
    """Union of the files' header bounds."""
    b = [i.bounds for i in infos]
    return (min(v[0] for v in b), min(v[1] for v in b), max(v[2] for v in b),
            max(v[3] for v in b))


def output_grid(bounds, crs_wkt, reference=None, cell_size=None, extent=None):
    """The Grid to rasterize on (its crs_wkt is the reference's when there is one)."""
    if cell_size is not None and not cell_size > 0:
        raise InputError(f"cell size {cell_size} must be a positive length in map units")
    region = bounds if extent is None else _checked_extent(extent)
    if _intersection(region, bounds) is None:
        raise OverlapError(f"the extent {tuple(region)} does not overlap the point clouds "
                           f"(bounds {bounds}); give an extent over the data")
    if reference is None:
        if cell_size is None:
            raise InputError("give a cell size (map units) or a reference raster to take "
                             "it from")
        return Grid.covering(region, cell_size, crs_wkt)
    ref = raster_grid(reference)
    if ref.crs_wkt and not equivalent(crs_wkt, ref.crs_wkt, bounds,
                                      tolerance=0.01 * min(ref.dx, ref.dy)):
        raise CrsError(f"the point clouds and the reference raster {reference} are in "
                       "different CRSs; reproject one of them (or give the CRS parameter if "
                       "the point clouds are mislabelled)")
    overlap = _intersection(region, ref.bounds)
    if overlap is None:
        raise OverlapError(f"the point clouds (bounds {bounds}) do not overlap the reference "
                           f"raster {reference} (bounds {ref.bounds}); check both inputs")
    if not ref.crs_wkt:
        ref = dataclasses.replace(ref, crs_wkt=crs_wkt)
    if cell_size is None:
        return _pixels_of(ref, overlap)
    return Grid.covering(overlap, cell_size, ref.crs_wkt, snap_to=ref)


def _pixels_of(ref, bounds):
    """The window of the reference's own pixels covering bounds (exact cell size and CRS)."""
    xmin, ymin, xmax, ymax = bounds
    c0, r0 = ref.to_pixel(xmin, ymax)
    c1, r1 = ref.to_pixel(xmax, ymin)
    c0, r0 = max(0, math.floor(c0 + 1e-9)), max(0, math.floor(r0 + 1e-9))
    c1, r1 = min(ref.width, math.ceil(c1 - 1e-9)), min(ref.height, math.ceil(r1 - 1e-9))
    return ref.window(c0, r0, max(1, c1 - c0), max(1, r1 - r0))


def _checked_extent(extent):
    try:
        xmin, ymin, xmax, ymax = (float(v) for v in extent)
    except (TypeError, ValueError):
        raise InputError(f"extent {extent!r} must be (xmin, ymin, xmax, ymax)") from None
    if not (xmax > xmin and ymax > ymin):
        raise InputError(f"extent {extent!r} is empty; give (xmin, ymin, xmax, ymax)")
    return (xmin, ymin, xmax, ymax)


def _intersection(a, b):
    if a is None or b is None:
        return None
    box = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return box if box[2] >= box[0] and box[3] >= box[1] else None
