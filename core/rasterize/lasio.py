"""LAS/LAZ inputs: header checks and CRS (cheap, first), then points streamed in chunks.

Every problem with a file is an InputError naming the file and what to do about it.
Checks that need the points themselves (intensity all zero, no ground class) run while the
file streams, so they cost no extra read; they fire before any output exists.
"""
import os
from dataclasses import dataclass

import laspy
import numpy as np

from ..errors import CrsError, InputError
from ..raster_io import crs_wkt
from .crs import equivalent, horizontal_wkt

# laspy raises LaspyException on bad headers, lazrs a RuntimeError on broken compressed
# data; truncated plain LAS ends in numpy's ValueError.
READ_ERRORS = (laspy.errors.LaspyException, RuntimeError, OSError, ValueError, EOFError)
GROUND_CLASS = 2
_LAYERS = laspy.DecompressionSelection
# what rasterizing decodes of a LAS 1.4 LAZ (point formats 6-10 store fields in layers): the
# rest (GPS time, scan angle, user data, point source, colours, extra bytes) is skipped, so
# decoding takes about 0.75 of the time; other files are read whole as ever
RASTER_LAYERS = (_LAYERS.XY_RETURNS_CHANNEL | _LAYERS.Z | _LAYERS.INTENSITY
                 | _LAYERS.CLASSIFICATION | _LAYERS.FLAGS)


@dataclass(frozen=True)
class LasInfo:
    path: str
    point_count: int
    bounds: tuple        # xmin, ymin, xmax, ymax from the header
    crs_wkt: str         # horizontal CRS from the VLRs; '' when the file has none


@dataclass
class Points:
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    intensity: np.ndarray
    classification: np.ndarray
    withheld: np.ndarray

    def __len__(self):
        return len(self.x)


def scan(paths):
    """Header facts of every input file (no points read)."""
    paths = [os.fspath(p) for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)]
    if not paths:
        raise InputError("no point cloud given; pass one or more LAS/LAZ files")
    return [scan_file(p) for p in paths]


def scan_file(path):
    if not os.path.isfile(path):
        raise InputError(f"point cloud {path} does not exist")
    try:
        with laspy.open(path) as reader:
            header = reader.header
    except READ_ERRORS as exc:
        raise _unreadable(path, exc) from None
    if header.point_count == 0:
        raise InputError(f"point cloud {path} has no points; remove it from the inputs")
    if "intensity" not in header.point_format.dimension_names:
        raise _no_intensity(path)
    mins, maxs = header.mins, header.maxs
    return LasInfo(path, int(header.point_count),
                   (float(mins[0]), float(mins[1]), float(maxs[0]), float(maxs[1])),
                   header_crs(path, header))


def header_crs(path, header):
    """The horizontal WKT of a LAS header's CRS; '' when it carries none."""
    try:
        crs = header.parse_crs()  # WKT VLR first, then GeoTIFF keys
    except Exception as exc:  # pyproj refuses a malformed WKT or GeoKey set in many ways
        raise CrsError(f"point cloud {path} carries a CRS that cannot be parsed ({exc}); "
                       "give the CRS parameter to override it") from None
    return horizontal_wkt(crs.to_wkt()) if crs is not None else ""


def resolve_crs(infos, override=None):
    """The one CRS of all inputs: the override if given, else the files' own (all alike)."""
    if override:
        return crs_wkt(override)
    missing = [i.path for i in infos if not i.crs_wkt]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise CrsError(f"point cloud {missing[0]}{more} has no CRS (no WKT or GeoTIFF-keys "
                       "VLR); give the CRS parameter, e.g. EPSG:2154")
    first = infos[0]
    for info in infos[1:]:
        if not equivalent(first.crs_wkt, info.crs_wkt, info.bounds, tolerance=1e-3):
            raise CrsError(f"point clouds {first.path} and {info.path} are in different CRSs; "
                           "reproject them to one CRS first (or give the CRS parameter if the "
                           "files are mislabelled)")
    return first.crs_wkt


@dataclass
class Tally:
    """What the checks on a file's points count while it streams (in one or many parts)."""
    max_intensity: int = 0
    min_intensity: int = None
    ground: int = 0

    def add(self, points):
        if len(points):
            self.merge(Tally(int(points.intensity.max()), int(points.intensity.min()),
                             int(np.count_nonzero(points.classification == GROUND_CLASS))))

    def merge(self, other):
        self.max_intensity = max(self.max_intensity, other.max_intensity)
        if other.min_intensity is not None:
            self.min_intensity = other.min_intensity if self.min_intensity is None else \
                min(self.min_intensity, other.min_intensity)
        self.ground += other.ground

    def check(self, path, need_ground_class=False):
        """Refuse a file whose points cannot be rasterized, once all of them are counted."""
        if self.max_intensity == 0:
            raise _no_intensity(path)
        if self.min_intensity == self.max_intensity:
            raise InputError(f"point cloud {path} has one intensity value "
                             f"({self.max_intensity}) for every point: no road marking can "
                             "show in it; export it with the sensor's intensity, or register "
                             "with control points picked by hand")
        if need_ground_class and self.ground == 0:
            raise InputError(f"point cloud {path} has no ground-classified points (class 2); "
                             "classify it first or use ground='csf'")


def stream_points(path, chunk_size, tally, start=0, count=None, laz_backend=None):
    """Yield points start .. start + count (default: to the end) of one file in chunks,
    counting them into `tally`; a LAZ file seeks to `start` through its chunk table."""
    try:
        with laspy.open(path, decompression_selection=RASTER_LAYERS,
                        laz_backend=laz_backend) as reader:
            left = reader.header.point_count - start if count is None else count
            if start:
                reader.seek(start)
            while left > 0:
                chunk = reader.read_points(min(chunk_size, left))
                if not len(chunk):
                    break
                left -= len(chunk)
                points = Points(np.asarray(chunk.x), np.asarray(chunk.y), np.asarray(chunk.z),
                                np.asarray(chunk.intensity), np.asarray(chunk.classification),
                                np.asarray(chunk.withheld, dtype=bool))
                tally.add(points)
                yield points
    except READ_ERRORS as exc:
        raise _unreadable(path, exc) from None


def _unreadable(path, exc):
    try:
        with open(path, "rb") as fh:
            signed = fh.read(4) == b"LASF"
    except OSError:
        signed = False
    if not signed:
        return InputError(f"{path} is not a LAS/LAZ point cloud (such a file starts with "
                          "'LASF'); give the drive's .las or .laz files")
    return InputError(f"point cloud {path} cannot be read as LAS/LAZ ({exc}); it may be "
                      "truncated or corrupt: copy it again from its source")


def _no_intensity(path):
    return InputError(f"point cloud {path} has no intensity (the values are all zero or the "
                      "field is missing); export it with intensity or leave it out")
