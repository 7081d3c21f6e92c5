"""Point clouds in another CRS than the ortho: their points moved into the ortho's CRS on the
fly, with PROJ (osgeo.osr), chunk by chunk.

Only x and y change: the correction is 2D, and a vertical datum change would need a geoid
the files rarely name. When both CRSs put points in the same place (the same CRS spelled two
ways) nothing is transformed at all.
"""
import copy

import laspy
import numpy as np
import pyproj
from osgeo import osr

from ..errors import CrsError
from ..raster_io import crs_wkt
from .crs import equivalent
from .extent import data_bounds
from .lasio import header_crs, resolve_crs, scan

EDGE_POINTS = 21        # per edge of a box: a projected box's edges are curves
SAME = 1e-3             # map units: CRSs this close over the data are one CRS


def to_ortho(pointclouds, ortho_wkt, override=None):
    """The Reprojection of these LAS/LAZ files into the ortho's CRS: their one CRS (or the
    override) to the ortho's. A file without a CRS, or files in different CRSs, are refused
    with what to do (core/rasterize/lasio.py)."""
    infos = scan(pointclouds)
    return Reprojection(resolve_crs(infos, override), ortho_wkt, data_bounds(infos))


def into_crs(path, header, crs):
    """The Reprojection of one open LAS/LAZ file (its `header`) into `crs` (EPSG:n or WKT),
    where a transform or correction lives; nothing to do when the file names no CRS (it is
    taken to be in that one already)."""
    target = crs_wkt(crs)
    box = (header.mins[0], header.mins[1], header.maxs[0], header.maxs[1])
    return Reprojection(header_crs(path, header) or target, target, box)


class Reprojection:
    """x, y from `source_wkt` to `target_wkt`; `identity` when there is nothing to do."""

    def __init__(self, source_wkt, target_wkt, bounds):
        self.source_wkt, self.target_wkt = source_wkt, target_wkt
        self.source_bounds = tuple(map(float, bounds))      # the data's, in the source CRS
        self.identity = equivalent(source_wkt, target_wkt, bounds, SAME)
        self._to_target = None if self.identity else _transformation(source_wkt, target_wkt)

    def __reduce__(self):
        # OSR's transformation does not pickle: a reading process (core/rasterize/reading.py)
        # makes its own
        return Reprojection, (self.source_wkt, self.target_wkt, self.source_bounds)

    def xy(self, x, y):
        """(x, y) arrays in the target CRS."""
        if self.identity:
            return np.asarray(x, float), np.asarray(y, float)
        x, y = np.asarray(x, float), np.asarray(y, float)
        if not x.size:
            return x, y
        out = np.asarray(self._to_target.TransformPoints(np.column_stack([x, y])), float)
        return out[:, 0], out[:, 1]

    def bounds(self, bounds):
        """The target-CRS box holding the source box `bounds` (its edges sampled)."""
        if self.identity:
            return tuple(bounds)
        xmin, ymin, xmax, ymax = bounds
        s = np.linspace(0.0, 1.0, EDGE_POINTS)
        x = np.concatenate([xmin + s * (xmax - xmin), np.full_like(s, xmax),
                            xmax - s * (xmax - xmin), np.full_like(s, xmin)])
        y = np.concatenate([np.full_like(s, ymin), ymin + s * (ymax - ymin),
                            np.full_like(s, ymax), ymax - s * (ymax - ymin)])
        tx, ty = self.xy(x, y)
        return (float(tx.min()), float(ty.min()), float(tx.max()), float(ty.max()))

    def header_for(self, header):
        """A LAS header for these points once moved: a copy of `header`, in the target CRS
        (its CRS, offsets and scales) when they move."""
        if self.identity:
            return copy.deepcopy(header)
        box = (header.mins[0], header.mins[1], header.maxs[0], header.maxs[1])
        return header_in(header, self.target_wkt, self.bounds(box))

    def to_dict(self):
        """What a task needs to rebuild it (JSON-plain)."""
        return {"source_wkt": self.source_wkt, "target_wkt": self.target_wkt,
                "source_bounds": self.source_bounds, "identity": self.identity}

    @classmethod
    def from_dict(cls, doc):
        self = cls.__new__(cls)
        self.source_wkt, self.target_wkt = doc["source_wkt"], doc["target_wkt"]
        self.source_bounds, self.identity = tuple(doc["source_bounds"]), doc["identity"]
        self._to_target = None if self.identity else _transformation(self.source_wkt,
                                                                      self.target_wkt)
        return self


def _transformation(source_wkt, target_wkt):
    source, target = osr.SpatialReference(), osr.SpatialReference()
    for srs, wkt in ((source, source_wkt), (target, target_wkt)):
        srs.ImportFromWkt(wkt)
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)   # x = easting, as in LAS
    try:
        return osr.CoordinateTransformation(source, target)
    except RuntimeError as exc:
        raise CrsError(f"PROJ has no transformation from the point cloud's CRS to the ortho's "
                       f"({exc}); reproject the point cloud first (e.g. pdal translate with "
                       "filters.reprojection)") from None


def header_in(header, target_wkt, bounds):
    """A copy of a LAS header for points in `target_wkt` over `bounds` (target units): its CRS
    VLR replaced, x/y offsets moved to the data (int32 coordinates must reach them) and scales
    of a millimetre (a tenth of a micro-degree in a geographic CRS)."""
    out = copy.deepcopy(header)
    srs = osr.SpatialReference()
    srs.ImportFromWkt(target_wkt)
    scale = 1e-7 if srs.IsGeographic() else 1e-3
    out.scales = np.array([scale, scale, header.scales[2]])
    out.offsets = np.array([np.floor(bounds[0]), np.floor(bounds[1]), header.offsets[2]])
    out.add_crs(pyproj.CRS.from_wkt(target_wkt))
    return out


def moved_points(points, header, x, y):
    """`points` (a laspy record) with new x, y, stored with `header`'s scales and offsets;
    every other attribute as it was."""
    out = laspy.ScaleAwarePointRecord(points.array.copy(), points.point_format, header.scales,
                                      header.offsets)
    out.x, out.y = x, y
    return out
