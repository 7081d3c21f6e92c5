"""Stage 1: LAS/LAZ point cloud(s) → ground intensity GeoTIFF on a grid (snapped to a
reference raster when one is given).

A run makes three passes, each with bounded memory:
1. read every file in chunks, drop unusable points, spill the rest into per-tile files
   (in parts, on worker processes beside this one: core/rasterize/reading.py);
2. per tile (core + halo): ground filter, binning, TIN fill of narrow gaps, max filter.
   Tiles are independent, so they run on a thread per core (OpenCV's triangulation and
   numpy's array loops release the GIL: 10 M points took 10.2–11.1 s on one thread,
   7.8–8.5 s on two), and at most one tile more than the threads is held, so memory grows
   with the threads, not with the drive. Each tile's core goes into the GeoTIFF (band 1
   intensity, band 2 ground points per cell) as soon as it is done, while the next tiles
   run; a stretch needs every tile observed first, so its tiles wait on disk for pass 3;
3. (a stretch only) write the stretched tiles into the GeoTIFF.
A cancel or an error anywhere leaves no output (RasterWriter writes under a temporary name).
"""
import dataclasses
import os
import tempfile
import threading
import time
from dataclasses import dataclass

import numpy as np

from .. import threads
from ..atomic import check_not_input
from ..errors import InputError
from ..progress import NO_PROGRESS
from ..raster_io import RasterWriter, raster_grid
from .enhance import Encoding, max_filter as apply_max_filter, tag_max_filter
from .extent import data_bounds, output_grid
from .fill import tin_fill
from .grid_accumulate import STATISTICS, accumulator
from .ground import METHODS, CsfTile, csf_params as make_csf_params
from .lasio import resolve_crs, scan
from .reading import moved_bounds, spill
from .reproject import Reprojection
from .tiles import TileLayout, TileStore

TILE_CELLS = 2048      # core tile edge: ~40 m at 2 cm, ~400 m at 20 cm
BAND_NAMES = ["intensity", "point_count"]
EDGE = 1e-3            # cells: above float32 rounding over a tile


def rasterize_pointcloud(paths, output, *, reference=None, cell_size=None, extent=None,
                         crs=None, ground="csf", csf_params=None, statistic="mean", max_gap=5,
                         gap_unit="cells", normalize="none", max_filter=3,
                         chunk_size=1_000_000, tile_cells=TILE_CELLS, temp_dir=None,
                         reproject=False, progress=NO_PROGRESS):
    """Rasterize the ground points' intensity of one or many LAS/LAZ files to `output`.

    reference: raster whose pixel grid (and cell size, unless `cell_size` is given) the
        output snaps to, over its overlap with the point clouds.
    cell_size / extent: the grid without a reference (extent default: the data bounds).
    crs: overrides the files' CRS ('EPSG:n' or WKT); needed when they carry none.
    reproject: when the reference raster is in another CRS than the point clouds, move the
        points into its CRS with PROJ as they are read (core/rasterize/reproject.py) instead of
        refusing; the output grid, and `extent`, are then in the reference's CRS.
    ground: 'csf' (cloth simulation filter, `csf_params` overrides CsfParams), 'classification'
        (ASPRS class 2) or 'none'.
    statistic: 'mean', 'max' or 'median' intensity of the ground points in a cell.
    max_gap: widest gap filled by TIN interpolation, in `gap_unit` ('cells' or 'm');
        wider holes stay nodata.
    normalize: 'none' (float32, nodata -9999) or a 2–98 % stretch to 'uint8' / 'uint16'
        (nodata 0; counts clipped to the type's maximum).
    max_filter: size in pixels of the maximum filter (0 or 1: none).
    chunk_size: points read (and held) at a time; tile_cells: core tile edge in cells;
        temp_dir: where the per-tile spill files go (default: the system's temp folder;
        they take ~14 bytes per point).
    Returns a summary dict: points_read, points_used (after noise / class filters),
    ground_points, cells, cells_with_data, filled_cells, nodata_cells, tiles, files,
    files_skipped (outside the grid), reading_processes (this one and its workers), grid,
    stretch (normalize only) and timings (s).
    """
    t_start = time.perf_counter()
    settings = _settings(ground, csf_params, statistic, max_gap, gap_unit, max_filter,
                         chunk_size)
    encoding = Encoding(normalize)
    infos = scan(paths)
    check_not_input(output, [i.path for i in infos] + [reference])
    points_crs = resolve_crs(infos, crs)
    moving = _into_reference(infos, points_crs, reference) if reproject else None
    grid = output_grid(moved_bounds(data_bounds(infos), moving),
                       moving.target_wkt if moving else points_crs, reference, cell_size, extent)
    settings = dataclasses.replace(settings, gap=_gap_cells(max_gap, gap_unit, grid))
    # a tile's raster halo: the gap closing looks max_gap cells out, the TIN corners of a
    # gap lie up to max_gap + 1 beyond it, the max filter its radius; plus a margin
    layout = TileLayout.make(grid, tile_cells,
                             halo=2 * settings.gap + max_filter // 2 + 3,
                             reach=settings.csf.overlap if ground == "csf" else 0.0)
    summary = {"output": os.fspath(output), "files": [i.path for i in infos],
               "grid": _grid_dict(grid), "tile_cells": layout.size,
               "timings": {"scan": time.perf_counter() - t_start}}

    with tempfile.TemporaryDirectory(prefix="semreg-rasterize-", dir=temp_dir) as folder:
        store = TileStore(layout, folder)
        t = time.perf_counter()
        summary.update(spill(infos, store, settings.ground == "classification",
                             settings.chunk_size, moving, progress.sub(0.0, 0.5)))
        summary["timings"]["read"] = time.perf_counter() - t
        job = _TileJob(store, settings, encoding, folder)
        with RasterWriter(output, grid, bands=2, dtype=encoding.dtype, nodata=encoding.nodata,
                          band_names=BAND_NAMES) as writer:
            tag_max_filter(writer.ds, settings.max_filter)
            job.run(writer, progress.sub(0.5, 0.95))
            if job.ground_points == 0:
                raise InputError(f"no ground point of {', '.join(summary['files'])} falls "
                                 "on the output grid; check the extent or reference and the "
                                 "ground settings")
            if encoding.stretched:
                job.write_stretched(writer, progress.sub(0.95, 1.0))
    summary.update(job.summary())
    summary["timings"].update(job.timings)
    if encoding.stretched:
        summary["stretch"] = encoding.limits
    summary["timings"]["total"] = time.perf_counter() - t_start
    progress.set(1.0)
    return summary


@dataclass(frozen=True)
class _Settings:
    ground: str
    csf: object          # CsfParams
    statistic: str
    max_filter: int
    chunk_size: int
    gap: int = 0         # cells


def _settings(ground, csf_params, statistic, max_gap, gap_unit, max_filter, chunk_size):
    """Check the options that need no input file, before any is opened."""
    if gap_unit not in ("cells", "m"):
        raise InputError(f"gap_unit {gap_unit!r} must be 'cells' or 'm'")
    if max_gap is None or not max_gap >= 0:
        raise InputError(f"max_gap {max_gap!r} must be >= 0")
    if ground not in METHODS:
        raise InputError(f"ground {ground!r} is not one of {list(METHODS)}")
    if statistic not in STATISTICS:
        raise InputError(f"statistic {statistic!r} is not one of {list(STATISTICS)}")
    if not (isinstance(max_filter, int) and max_filter >= 0
            and (max_filter <= 1 or max_filter % 2)):
        raise InputError(f"max_filter {max_filter!r} must be 0, 1 or an odd number of pixels")
    if not (isinstance(chunk_size, int) and chunk_size > 0):
        raise InputError(f"chunk_size {chunk_size!r} must be a positive number of points")
    return _Settings(ground, make_csf_params(csf_params), statistic, max_filter, chunk_size)


def _gap_cells(max_gap, unit, grid):
    return int(round(max_gap if unit == "cells" else max_gap / min(grid.dx, grid.dy)))


def _grid_dict(grid):
    return {"x0": grid.x0, "y0": grid.y0, "dx": grid.dx, "dy": grid.dy, "width": grid.width,
            "height": grid.height, "geotransform": list(grid.geotransform)}


def _into_reference(infos, points_crs, reference):
    """The Reprojection of the points into the reference raster's CRS, or None when there
    is nothing to move (no reference, no CRS on it, or the same CRS)."""
    ref_crs = raster_grid(reference).crs_wkt if reference is not None else ""
    if not ref_crs:
        return None
    moving = Reprojection(points_crs, ref_crs, data_bounds(infos))
    return None if moving.identity else moving


class _TileJob:
    """Passes 2 and 3 over the tiles that hold points, with their running totals."""

    def __init__(self, store, settings, encoding, folder):
        self.store, self.layout, self.settings = store, store.layout, settings
        self.encoding, self.folder = encoding, folder
        self.tiles = sorted(store.counts)
        self.ground_points = self.data_cells = self.filled_cells = 0
        # summed over threads, but writing, which runs on the calling thread
        self.timings = {"ground": 0.0, "binning": 0.0, "fill": 0.0, "write": 0.0}
        self.observing = threading.Lock()

    def run(self, writer, progress):
        """Pass 2: every tile's core raster, written to `writer` as it comes (kept on disk,
        for a stretch)."""
        progress.step(0.0)
        shared = _Binned(progress, sum(self.store.counts.values()))
        # more threads cost memory (a tile each) and gain little on two cores
        for tile, values, counts, result in threads.in_order(
                lambda t: self._tile(t, shared), self.tiles, threads.THREADS, "semreg-tile"):
            self._count(result)
            t = time.perf_counter()
            if self.encoding.stretched:
                np.save(self._path(tile, "values"), values)
                np.save(self._path(tile, "counts"), counts)
            else:
                self._write(writer, tile, values, counts)
            self.timings["write"] += time.perf_counter() - t

    def _tile(self, tile, progress):
        """A tile's core raster, its counts and timings; its points are no longer needed."""
        values, cell_counts, result = self._raster(tile, progress)
        self.store.remove(tile)
        return tile, values, cell_counts, result

    def _count(self, result):
        for key in ("ground_points", "data_cells", "filled_cells"):
            setattr(self, key, getattr(self, key) + result[key])
        for key, seconds in result["timings"].items():
            self.timings[key] += seconds

    def write_stretched(self, writer, progress):
        """Pass 3, for a stretch: the tiles kept on disk, now that all are observed (GDAL
        fills the tiles without points)."""
        t = time.perf_counter()
        for k, tile in enumerate(self.tiles):
            self._write(writer, tile, np.load(self._path(tile, "values")),
                        np.load(self._path(tile, "counts")))
            progress.step((k + 1) / len(self.tiles))
        self.timings["write"] += time.perf_counter() - t

    def _write(self, writer, tile, values, counts):
        col0, row0, _, _ = self.layout.core(tile)
        writer.write(np.stack(self.encoding.encode(values, counts)), col0, row0)
        writer.ds.FlushCache()   # the tile's blocks compressed now, while others still run

    def summary(self):
        grid = self.layout.grid
        cells = grid.width * grid.height
        return {"ground_points": self.ground_points, "tiles": len(self.tiles),
                "cells": cells, "cells_with_data": self.data_cells,
                "filled_cells": self.filled_cells,
                "nodata_cells": cells - self.data_cells - self.filled_cells}

    def _raster(self, tile, progress):
        """(values, counts) of a tile's core cells, filled and max-filtered, and what it
        adds to the run's totals."""
        col0, row0, cols, rows = self.layout.core(tile)
        h = self.layout.halo
        timings = {"ground": 0.0, "binning": 0.0}
        t = time.perf_counter()
        cloth = self._cloth(tile, cols, rows) if self.settings.ground == "csf" else None
        timings["ground"] += time.perf_counter() - t
        values, counts = self._bin(tile, cloth, (rows + 2 * h, cols + 2 * h), timings,
                                   progress)
        t = time.perf_counter()
        has = counts > 0
        values, filled = tin_fill(values, has, self.settings.gap, origin=(row0 - h, col0 - h))
        timings["fill"] = time.perf_counter() - t
        core = np.s_[h:h + rows, h:h + cols]
        with self.observing:
            self.encoding.observe(values[core])
        result = {"ground_points": int(counts[core].sum()),
                  "data_cells": int(np.count_nonzero(has[core])),
                  "filled_cells": int(np.count_nonzero(filled[core])), "timings": timings}
        return apply_max_filter(values, self.settings.max_filter)[core], counts[core], result

    def _cloth(self, tile, cols, rows):
        """The tile's ground filter, fitted to all its points (core and reach)."""
        g, reach = self.layout.grid, self.layout.reach
        csf = CsfTile(-reach, -reach, cols * g.dx + reach, rows * g.dy + reach,
                      self.settings.csf)
        for rec in self.store.read(tile, self.settings.chunk_size):
            csf.add(rec["x"], rec["y"], rec["z"])
        csf.fit()
        return csf

    def _bin(self, tile, cloth, shape, timings, progress):
        """Accumulate the tile's ground points over its window (core + halo)."""
        g, h = self.layout.grid, self.layout.halo
        acc = accumulator(self.settings.statistic, shape)
        for rec in self.store.read(tile, self.settings.chunk_size):
            progress.advance(len(rec))
            t = time.perf_counter()
            x, y = rec["x"].astype(np.float64), rec["y"].astype(np.float64)
            intensity = rec["intensity"]
            if cloth is not None:
                keep = np.flatnonzero(cloth.is_ground(x, y, rec["z"]))
                x, y, intensity = x[keep], y[keep], intensity[keep]
            timings["ground"] += time.perf_counter() - t
            t = time.perf_counter()
            # float32 storage puts a point lying exactly on a cell edge (LAS coordinates are
            # quantized) a hair either side of it; EDGE sends it to the cell it starts
            col = np.floor(x / g.dx + EDGE).astype(np.int64) + h
            row = np.floor(y / g.dy + EDGE).astype(np.int64) + h
            inside = np.flatnonzero((col >= 0) & (col < shape[1]) & (row >= 0)
                                    & (row < shape[0]))
            acc.add(row[inside] * shape[1] + col[inside], intensity[inside])
            timings["binning"] += time.perf_counter() - t
        return acc.result()

    def _path(self, tile, what):
        return os.path.join(self.folder, f"{what}_{tile}.npy")


class _Binned:
    """Progress of pass 2 over all tile threads, by points taken up: reported under a lock,
    so it only grows whichever thread reports."""

    def __init__(self, progress, total):
        self.progress, self.total, self.done = progress, total, 0
        self.lock = threading.Lock()

    def advance(self, points):
        """Check for cancel, then count `points` more as taken up and report."""
        with self.lock:
            self.done += points
            self.progress.step(self.done / self.total)
