"""Spatial tiles of the output grid, and the on-disk store that points are spilled into.

Memory stays bounded whatever the drive's length: the reading pass sorts each chunk of
points into the tiles it touches and appends them to one small file per tile; later each
tile is processed alone, its points read back in chunks. A point near a tile's edge is also
written to the neighbouring tiles whose `reach` (the overlap every tile sees around its
core: for the ground filter and for the raster halo) covers it.
"""
import math
import os
from dataclasses import dataclass

import numpy as np

from ..raster_io import Grid

# Coordinates are stored relative to the tile's top-left corner: float32 keeps them to a few
# micrometres over a tile, at half the size of float64.
RECORD = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<u2")])


@dataclass(frozen=True)
class TileLayout:
    grid: Grid
    size: int            # core tile edge, cells
    halo: int            # raster halo around the core, cells
    reach: float         # how far around its core a tile sees points, map units

    @classmethod
    def make(cls, grid, size, halo, reach):
        """A layout whose tiles are at least three reaches wide: a point then lands in at
        most 2×2 tiles, and the ground filter sees enough around each core (with a 5 m
        reach, 10 m cores already lose ground under trees; 15 m ones do not)."""
        reach = max(reach, halo * max(grid.dx, grid.dy))
        size = max(size, math.ceil(3 * reach / grid.dx), math.ceil(3 * reach / grid.dy))
        return cls(grid, size, halo, reach)

    @property
    def nx(self):
        return math.ceil(self.grid.width / self.size)

    @property
    def ny(self):
        return math.ceil(self.grid.height / self.size)

    def tile_xy(self, tile):
        return tile % self.nx, tile // self.nx

    def core(self, tile):
        """(col0, row0, cols, rows) of a tile's own cells in the grid."""
        tx, ty = self.tile_xy(tile)
        col0, row0 = tx * self.size, ty * self.size
        return (col0, row0, min(self.size, self.grid.width - col0),
                min(self.size, self.grid.height - row0))

    def origin(self, tile):
        """Map coordinates of a tile's top-left corner (the origin of its stored points)."""
        col0, row0, _, _ = self.core(tile)
        x, y = self.grid.to_map(col0, row0)
        return float(x), float(y)

    def assign(self, x, y):
        """(point index, tile id) pairs: every tile whose core + reach holds each point."""
        g = self.grid
        col, row = g.to_pixel(x, y)
        # whole cells are precise enough here: the reach is a margin, one cell more is fine
        rx, ry = math.ceil(self.reach / g.dx) + 1, math.ceil(self.reach / g.dy) + 1
        inside = np.flatnonzero((col >= -rx) & (col < g.width + rx)
                                & (row >= -ry) & (row < g.height + ry))
        col = np.floor(col[inside]).astype(np.int64)
        row = np.floor(row[inside]).astype(np.int64)
        x_lo, x_hi = self._span(col, rx, self.nx)
        y_lo, y_hi = self._span(row, ry, self.ny)
        two_x, two_y = x_hi != x_lo, y_hi != y_lo
        if not (two_x.any() or two_y.any()):       # the common case: no point near an edge
            return inside, y_lo * self.nx + x_lo
        both = two_x & two_y
        index = np.concatenate([inside, inside[two_x], inside[two_y], inside[both]])
        tx = np.concatenate([x_lo, x_hi[two_x], x_lo[two_y], x_hi[both]])
        ty = np.concatenate([y_lo, y_lo[two_x], y_hi[two_y], y_hi[both]])
        return index, ty * self.nx + tx

    def _span(self, pos, reach, count):
        lo = np.maximum((pos - reach) // self.size, 0)
        hi = np.minimum((pos + reach) // self.size, count - 1)
        return lo, hi


class TileStore:
    """Points spilled to append-only files per tile, under a temporary folder: one per tile
    and `part` (each reading job writes its own, so jobs in other processes share no file),
    read back in the order the parts were merged."""

    def __init__(self, layout, folder, part=0):
        self.layout, self.folder, self.part = layout, folder, part
        self.counts = {}
        self.parts = {}          # tile → the parts holding its points

    def merge(self, other):
        """Take in the tiles another store (a reading job's, same folder) wrote."""
        for tile, n in other.counts.items():
            self.counts[tile] = self.counts.get(tile, 0) + n
            self.parts.setdefault(tile, []).extend(other.parts[tile])

    def add(self, x, y, z, intensity):
        """Append points (map coordinates) to the tiles they belong to."""
        index, tile = self.layout.assign(x, y)
        present = np.flatnonzero(np.bincount(tile))
        if len(present) == 0:
            return
        if len(present) == 1:      # a chunk of a drive mostly lies in one tile: no sort
            self._append(int(present[0]), x, y, z, intensity, index)
            return
        order = np.argsort(tile, kind="stable")
        index, tile = index[order], tile[order]
        starts = np.flatnonzero(np.r_[True, tile[1:] != tile[:-1]])
        ends = np.r_[starts[1:], len(tile)]
        for s, e in zip(starts, ends):
            self._append(int(tile[s]), x, y, z, intensity, index[s:e])

    def _append(self, tile, x, y, z, intensity, index):
        ox, oy = self.layout.origin(tile)
        rec = np.empty(len(index), RECORD)
        if len(index) == len(x):   # every point of the chunk (indices are unique): no gather
            index = slice(None)
        rec["x"] = x[index] - ox
        rec["y"] = oy - y[index]   # rows run south, like the grid's
        rec["z"] = z[index]
        rec["intensity"] = intensity[index]
        with open(self._path(tile, self.part), "ab") as f:
            rec.tofile(f)
        if tile not in self.counts:
            self.counts[tile], self.parts[tile] = 0, [self.part]
        self.counts[tile] += len(rec)

    def read(self, tile, chunk_size):
        """Yield a tile's points as RECORD arrays of at most `chunk_size`."""
        for part in self.parts[tile]:
            with open(self._path(tile, part), "rb") as f:
                while len(rec := np.fromfile(f, RECORD, count=chunk_size)):
                    yield rec

    def remove(self, tile):
        for part in self.parts[tile]:
            os.remove(self._path(tile, part))

    def _path(self, tile, part):
        return os.path.join(self.folder, f"tile_{tile}.{part}.bin")
