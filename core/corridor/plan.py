"""Cut a drive into segments along its path: by GPS time when the points have it, else by
distance along the drive's main axis.

One streamed pass over the tiles collects, per short time bin, the points' mean position (the
vehicle's path, near enough), and per tile the range of the parameter it covers. Segments are
then intervals of the parameter about `segment_length` metres of path long; each lists only
the tiles that hold its points, so a segment's task reads nothing else.
"""
import os
from dataclasses import asdict, dataclass, field
from functools import partial

import laspy
import numpy as np

from ..errors import InputError
from ..progress import NO_PROGRESS

TIME_BIN = 0.5          # seconds of drive per bin of the path
CHUNK = 1_000_000
# the plan's pass needs x, y and GPS time: a LAS 1.4 LAZ's other layers are not decoded
PLAN_LAYERS = (laspy.DecompressionSelection.XY_RETURNS_CHANNEL
               | laspy.DecompressionSelection.GPS_TIME)


@dataclass
class Segment:
    index: int
    lo: float           # parameter range [lo, hi)
    hi: float
    tiles: list         # the files holding its points


@dataclass
class Plan:
    parameter: str      # "gps_time" or "distance"
    path: list          # the axis line [[x0, y0], [x1, y1]] for "distance", else None
    segments: list = field(default_factory=list)
    tile_ranges: dict = field(default_factory=dict)   # file → [lo, hi] of the parameter
    # the drive's path as [[parameter, x, y], ...]: the points' mean position per time bin,
    # or the axis line's two ends; where on the ground each value of the parameter lies
    track: list = None

    def to_dict(self):
        return asdict(self)

    @classmethod
    def from_dict(cls, doc):
        return cls(doc["parameter"], doc["path"], [Segment(**s) for s in doc["segments"]],
                   doc["tile_ranges"], doc.get("track"))


def plan_segments(pointclouds, segment_length, progress=NO_PROGRESS, reprojection=None):
    """The Plan of a drive given as LAS/LAZ tiles; its track and axis are in the CRS
    `reprojection` (core/rasterize/reproject.py) takes the points to, else in the tiles' own."""
    if not segment_length > 0:
        raise InputError(f"segment length {segment_length!r} must be a positive number of "
                         "metres")
    timed = [_has_gps_time(p) for p in pointclouds]
    chunks = partial(_chunks, pointclouds, reprojection)
    if all(timed):
        return _by_time(chunks, pointclouds, segment_length, progress)
    if any(timed):
        plain = [p for p, t in zip(pointclouds, timed) if not t]
        raise InputError(f"{plain[0]} has no GPS time but other tiles do; give tiles of one "
                         "point format (all with GPS time, or none)")
    return _by_axis(chunks, pointclouds, segment_length, progress)


def _has_gps_time(path):
    try:
        with laspy.open(os.fspath(path)) as reader:
            return "gps_time" in reader.header.point_format.dimension_names
    except (laspy.LaspyException, OSError, ValueError) as exc:
        raise InputError(f"point cloud {path} cannot be read ({exc}); give LAS/LAZ files")\
            from None


def _chunks(pointclouds, reprojection, progress):
    """(file, chunk, x, y) over all tiles, x and y reprojected, with progress by points
    read."""
    counts = []
    for p in pointclouds:
        with laspy.open(os.fspath(p)) as reader:
            counts.append(reader.header.point_count)
    total, done = max(sum(counts), 1), 0
    for p in pointclouds:
        with laspy.open(os.fspath(p), decompression_selection=PLAN_LAYERS) as reader:
            for pts in reader.chunk_iterator(CHUNK):
                x, y = (reprojection.xy(pts.x, pts.y) if reprojection else
                        (np.asarray(pts.x), np.asarray(pts.y)))
                yield p, pts, x, y
                done += len(pts)
                progress.step(done / total)


def _by_time(chunks, pointclouds, segment_length, progress):
    bins, ranges = [], {}
    for path, pts, x, y in chunks(progress):
        t = np.asarray(pts.gps_time, float)
        if not len(t):
            continue
        _widen(ranges, path, t.min(), t.max())
        k = np.floor(t / TIME_BIN).astype(np.int64)
        keys, inv = np.unique(k, return_inverse=True)
        bins.append((keys, np.bincount(inv, x), np.bincount(inv, y), np.bincount(inv, t),
                     np.bincount(inv)))
    if not bins:
        raise InputError(f"the point clouds {', '.join(map(str, pointclouds))} hold no points")
    keys, means = _merge(bins)
    xy = means[:, :2]
    step = np.hypot(*np.diff(xy, axis=0).T)
    driven = np.concatenate([[0.0], np.cumsum(step)])
    times = (keys + 0.5) * TIME_BIN
    cuts = _cuts(driven, segment_length)
    edges = [keys[0] * TIME_BIN] + [float(np.interp(c, driven, times)) for c in cuts] \
        + [(keys[-1] + 1) * TIME_BIN]
    # the mean time of a bin's points, not its middle: a bin the drive only enters holds its
    # first points, and their mean position belongs to their own time
    track = [[float(t), float(x), float(y)] for x, y, t in means]
    return Plan("gps_time", None, _segments(edges, ranges), ranges, track)


def _merge(bins):
    """Sum the per-chunk bins by key: (sorted keys, mean x, y and time per key)."""
    keys = np.concatenate([b[0] for b in bins])
    uniq, inv = np.unique(keys, return_inverse=True)
    sums = [np.bincount(inv, np.concatenate([b[i] for b in bins])) for i in (1, 2, 3, 4)]
    return uniq, np.column_stack([sums[0] / sums[3], sums[1] / sums[3], sums[2] / sums[3]])


def _cuts(driven, segment_length):
    """Path distances where segments join; the last segment is at least half a length."""
    total = driven[-1]
    n = max(1, int(round(total / segment_length)))
    return [total * k / n for k in range(1, n)]


def _by_axis(chunks, pointclouds, segment_length, progress):
    """No GPS time: the main axis of the points' footprint, cut into equal stretches."""
    moments = np.zeros(6)
    for _, _, x, y in chunks(progress.sub(0.0, 0.5)):
        moments += (len(x), x.sum(), y.sum(), (x * x).sum(), (x * y).sum(), (y * y).sum())
    if not moments[0]:
        raise InputError(f"the point clouds {', '.join(map(str, pointclouds))} hold no points")
    n, sx, sy, sxx, sxy, syy = moments
    mx, my = sx / n, sy / n
    cov = np.array([[sxx / n - mx * mx, sxy / n - mx * my], [sxy / n - mx * my, syy / n - my * my]])
    axis = np.linalg.eigh(cov)[1][:, -1]
    ranges = {}
    for path, _, x, y in chunks(progress.sub(0.5, 1.0)):
        d = (x - mx) * axis[0] + (y - my) * axis[1]
        if len(d):
            _widen(ranges, path, d.min(), d.max())
    lo = min(r[0] for r in ranges.values())
    hi = max(r[1] for r in ranges.values())
    start = (mx + lo * axis[0], my + lo * axis[1])
    line = [list(start), [mx + hi * axis[0], my + hi * axis[1]]]
    ranges = {p: [r[0] - lo, r[1] - lo] for p, r in ranges.items()}
    n_seg = max(1, int(round((hi - lo) / segment_length)))
    edges = list(np.linspace(0.0, hi - lo, n_seg + 1))
    edges[-1] = np.nextafter(edges[-1], np.inf)   # the farthest point belongs to the last one
    track = [[0.0, *line[0]], [float(hi - lo), *line[1]]]
    return Plan("distance", line, _segments(edges, ranges), ranges, track)


def _widen(ranges, path, lo, hi):
    r = ranges.setdefault(path, [float(lo), float(hi)])
    r[0], r[1] = min(r[0], float(lo)), max(r[1], float(hi))


def _segments(edges, ranges):
    out = []
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        tiles = [p for p, (a, b) in ranges.items() if a < hi and b >= lo]
        out.append(Segment(i, float(lo), float(hi), tiles))
    return out
