"""A corridor scene: a long winding drive with a drifting trajectory, delivered as tiles.

The street is the demo's layout made long (junctions every `junction_every` metres), with bare
sections where the road carries no paint at all (fresh asphalt: neither sensor sees a
marking). It is drawn and scanned straight by the usual layout and simulator, then bent along
a winding path (bend.py: a turn every `bend_every` metres). Every point is moved by the bend
and then by the trajectory's error at its GPS time (drift.py), and written to the LAZ tile its
erroneous x falls in. The ortho is rendered straight once and resampled through the bend into
tiles on a grid of `tile_length` (tiles the road misses are left out, as a corridor flight's
mosaic has none there), with a VRT over them. The truth is the correction along the drive, as
a corridor JSON with a knot every TRUTH_STEP seconds (its linear interpolation is within a
fraction of a millimetre).

Files: laz/drive_NNN.laz, ortho/ortho_NNN.tif, ortho.vrt, truth_corridor.json,
markings_truth.gpkg, corridor_scene.json.
"""
import contextlib
import copy
import dataclasses
import math
import os
from dataclasses import asdict, dataclass

import laspy
import numpy as np
from osgeo import gdal
from shapely.geometry import box

from ..atomic import atomic_path, write_json
from ..corridor.correction import Corridor, write_corridor_json
from ..progress import NO_PROGRESS
from ..raster_io import Grid, RasterWriter, crs_wkt as to_wkt
from ..transform import Affine
from .bend import Bend, least_radius, resample
from .drift import Drift
from .layout import make_layout
from .lidar import simulate_drive
from .ortho import render_ortho
from .scene import _write_markings

TRUTH_STEP = 0.25       # seconds between the truth's knots
CHUNK = 1_000_000


@dataclass
class CorridorParams:
    seed: int = 0
    length: float = 1000.0          # metres of road driven
    cell: float = 0.04              # ortho GSD
    density: float = 300.0          # MLS points per m² beside the vehicle
    crs: str = "EPSG:3826"
    origin: tuple = (250000.0, 2650000.0)
    junction_every: float = 150.0
    tile_length: float = 100.0      # metres of x per LAZ tile; ortho tiles are this square
    bend_every: float = 300.0       # metres of road per turn of 10-30 degrees (0: straight)
    bare: tuple = ((0.3, 0.4),)     # fractions of the length with no paint
    error_max: float = 1.2          # metres: the drift's wandering shift stays under this
    heading_max_deg: float = 0.05
    outage: tuple = (0.6, 150.0, 0.3)  # start (fraction), length (m), change of the shift (m)


def generate_corridor(folder, params=None, progress=NO_PROGRESS):
    """Write a corridor scene into `folder`; returns {key: path or list of paths}."""
    params = params or CorridorParams()
    os.makedirs(folder, exist_ok=True)
    wkt = to_wkt(params.crs)
    layout = make_layout(params.seed, params.length, tuple(params.origin),
                         intersection_every=params.junction_every)
    _strip_bare(layout, params)
    bend = Bend(layout.bounds[0], layout.road_y, params.length, params.seed, params.bend_every)
    drift = Drift(bend.geometry(layout.trajectory, 0.5), params.seed, params.error_max,
                  params.heading_max_deg, params.outage)
    paths = {"markings": os.path.join(folder, "markings_truth.gpkg"),
             "vrt": os.path.join(folder, "ortho.vrt"),
             "truth": os.path.join(folder, "truth_corridor.json"),
             "scene": os.path.join(folder, "corridor_scene.json")}
    _write_markings(paths["markings"], [dataclasses.replace(m, geometry=bend.geometry(
        m.geometry)) for m in layout.markings], wkt)
    paths["ortho_tiles"] = _ortho_tiles(layout, bend, folder, params, wkt,
                                        progress.sub(0.0, 0.4))
    with _scratch(os.path.join(folder, ".true_drive.laz")) as true_drive:
        drive = simulate_drive(layout, true_drive, Affine(), wkt, params.density, params.seed,
                               progress.sub(0.4, 0.85))
        paths["laz"] = _drifted_tiles(true_drive, folder, layout, bend, drift, params,
                                      progress.sub(0.85, 1.0))
    truth = _truth(drift, drive["duration_s"], params.crs)
    write_corridor_json(paths["truth"], truth)
    write_json(paths["scene"], {"params": asdict(params), "drive": drive, "turns": [
        {"at_m": c, "degrees": math.degrees(a), "least_radius_m": least_radius(a, w)}
        for c, a, w in bend.turns],
                                "error_m": _error_summary(drift, drive["duration_s"])},
               default=float)
    progress.set(1.0)
    return paths


@contextlib.contextmanager
def _scratch(path):
    """A working file that is removed when the block ends, however it ends."""
    try:
        yield path
    finally:
        if os.path.exists(path):
            os.remove(path)


def _strip_bare(layout, params):
    """No paint in the bare sections, for either sensor."""
    x0, y0, _, y1 = layout.bounds
    for lo, hi in params.bare:
        cut = box(x0 + lo * params.length, y0, x0 + hi * params.length, y1)
        layout.markings = _without(layout.markings, cut)
        layout.other_paint = _without(layout.other_paint, cut)


def _without(markings, cut):
    kept = []
    for m in markings:
        geom = m.geometry.difference(cut)
        if geom.area >= 0.02:
            kept.append(dataclasses.replace(m, geometry=geom) if geom.area < m.geometry.area
                        else m)
    return kept


def _ortho_tiles(layout, bend, folder, params, wkt, progress):
    """The ortho rendered straight once, resampled through the bend into square tiles of
    tile_length metres (those the scene misses are not written), and a VRT over them."""
    os.makedirs(os.path.join(folder, "ortho"), exist_ok=True)
    tiles = []
    with _scratch(os.path.join(folder, ".ortho_full.tif")) as full:
        straight = render_ortho(layout, full, params.cell, wkt, params.seed,
                                progress.sub(0.0, 0.8))
        source = gdal.Open(full)
        grid = Grid.covering(bend.bounds(layout.bounds), params.cell, wkt, snap_to=straight)
        step = max(1, round(params.tile_length / params.cell))
        windows = list(grid.windows(step))
        for k, window in enumerate(windows):
            progress.step(0.8 + 0.2 * k / len(windows))
            tile = grid.window(*window)
            image = resample(bend, source, straight, tile)
            if image is None or not image.any():
                continue
            out = os.path.join(folder, "ortho", f"ortho_{len(tiles):03d}.tif")
            with RasterWriter(out, tile, bands=3, nodata=0) as writer:
                writer.write(image)
            tiles.append(out)
        source = None
    with atomic_path(os.path.join(folder, "ortho.vrt")) as tmp:
        gdal.BuildVRT(tmp, tiles).FlushCache()     # GDAL names the tiles relative to it
    return tiles


def _drifted_tiles(true_drive, folder, layout, bend, drift, params, progress):
    """The true drive bent, moved by the drift at each point's GPS time, split into x
    tiles."""
    os.makedirs(os.path.join(folder, "laz"), exist_ok=True)
    x0 = layout.bounds[0]
    n = max(1, math.ceil(params.length / params.tile_length))
    paths = [os.path.join(folder, "laz", f"drive_{k:03d}.laz") for k in range(n)]
    with laspy.open(true_drive) as reader, _TileWriters(paths, reader.header) as writers:
        total, done = max(reader.header.point_count, 1), 0
        for pts in reader.chunk_iterator(CHUNK):
            x, y = drift.error(*bend.forward(pts.x, pts.y), pts.gps_time)
            pts.x, pts.y = x, y
            k = np.clip(((x - x0) // params.tile_length).astype(int), 0, n - 1)
            writers.write(pts, k)
            done += len(pts)
            progress.step(done / total)
    return [p for p in paths if os.path.exists(p)]


class _TileWriters:
    """One LAZ writer per tile, opened on its first point, each written atomically."""

    def __init__(self, paths, header):
        self.paths, self.header = paths, header
        self.open = {}

    def write(self, pts, tile):
        for k in np.unique(tile):
            if k not in self.open:
                ctx = atomic_path(self.paths[k])
                tmp = ctx.__enter__()
                self.open[k] = (ctx, laspy.open(tmp, mode="w", header=copy.deepcopy(self.header),
                                                do_compress=True))
            self.open[k][1].write_points(pts[tile == k])

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        for ctx, writer in self.open.values():
            writer.close()
            ctx.__exit__(exc_type, exc, tb)
        return False


def _truth(drift, duration, crs):
    times = np.arange(0.0, duration + TRUTH_STEP, TRUTH_STEP)
    coefs = []
    for t in times:
        c = drift.correction(t)
        coefs.append([c.a, c.b, c.c, c.d, c.e, c.f])
    return Corridor(times, coefs, crs, extra={"source": "synthetic corridor truth"})


def _error_summary(drift, duration):
    """How far the drift moves the vehicle's position: RMS and max over the drive, metres."""
    s = np.hypot(*drift.shift(np.arange(0.0, duration, 0.1)).T)
    return {"rms": float(np.sqrt(np.mean(s ** 2))), "max": float(s.max()),
            "min": float(s.min())}
