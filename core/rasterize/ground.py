"""Ground selection: which points are bare ground (the road surface and its markings).

`csf` is the cloth simulation filter (Zhang et al. 2016; the paper's choice). The cloth only
ever rests on the lowest points, so each tile feeds CSF the lowest point of every small
cell (a few tens of thousands of points however dense the cloud), exports the cloth and
classifies all its points against it in numpy: point count costs numpy time, not CSF
memory. CSF runs on one thread, which makes it repeatable.
"""
import contextlib
import ctypes
import dataclasses
import functools
import glob
import math
import os
import sys
import threading
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .lasio import GROUND_CLASS

METHODS = ("csf", "classification", "none")
NOISE_CLASSES = (7, 18)   # ASPRS low and high noise


@dataclass(frozen=True)
class CsfParams:
    """Cloth simulation settings; the defaults suit roads (flat, kerbs, parked cars)."""
    cloth_resolution: float = 0.5   # m between cloth nodes
    rigidness: int = 3              # 1 steep slopes … 3 flat terrain
    class_threshold: float = 0.2    # m from the cloth still counted as ground (kerbs are 0.15)
    slope_smooth: bool = True       # CSF's post-processing of steep cloth steps
    iterations: int = 500
    time_step: float = 0.65
    overlap: float = 5.0            # m of neighbouring tiles each tile's cloth also covers


def csf_params(options=None):
    """CsfParams from a dict of overrides; unknown or bad values are an InputError."""
    options = dict(options or {})
    names = {f.name for f in dataclasses.fields(CsfParams)}
    unknown = sorted(set(options) - names)
    if unknown:
        raise InputError(f"unknown CSF parameter(s) {unknown}; known: {sorted(names)}")
    params = CsfParams(**options)
    if params.cloth_resolution <= 0 or params.class_threshold <= 0 or params.overlap < 0 \
            or params.rigidness not in (1, 2, 3) or params.iterations < 1:
        raise InputError(f"CSF parameters {params} are out of range: resolution and threshold "
                         "must be > 0, overlap >= 0, rigidness 1, 2 or 3, iterations >= 1")
    return params


def usable(points):
    """Points that may count at all: not withheld, not flagged as noise."""
    keep = ~points.withheld
    for cls in NOISE_CLASSES:
        keep &= points.classification != cls
    return keep


def is_ground_class(points):
    return points.classification == GROUND_CLASS


class CsfTile:
    """CSF over one tile's area: `add` points chunk by chunk, `fit` the cloth, then ask
    `is_ground` of the same points, chunk by chunk again.

    The cloth's height is taken once per decimation cell (its centre), not per point: the
    cloth bends over metres, so within a cell it moves by millimetres.
    """

    def __init__(self, x0, y0, x1, y1, params):
        self.params = params
        self.lowest = LowestPoints(x0, y0, x1, y1, params.cloth_resolution / 2)
        self.surface = None

    def add(self, x, y, z):
        self.lowest.add(x, y, z)

    def fit(self):
        cloth = Cloth.simulate(self.lowest.points(), self.params)
        self.surface = cloth.at(*self.lowest.centres()).astype(np.float32)

    def is_ground(self, x, y, z):
        """Points within class_threshold of the cloth."""
        return np.abs(z - self.surface[self.lowest.index(x, y)]) <= self.params.class_threshold


class LowestPoints:
    """The lowest z in each cell of a regular grid, accumulated chunk by chunk."""

    def __init__(self, x0, y0, x1, y1, cell):
        self.x0, self.y0, self.cell = x0, y0, cell
        self.cols = int(math.ceil((x1 - x0) / cell)) + 1
        self.rows = int(math.ceil((y1 - y0) / cell)) + 1
        self.z = np.full(self.rows * self.cols, np.inf)

    def index(self, x, y):
        """Flat cell index of points (points off the grid go to its edge cells)."""
        return (_bounded((y - self.y0) / self.cell, self.rows) * self.cols
                + _bounded((x - self.x0) / self.cell, self.cols))

    def add(self, x, y, z):
        cells = self.index(x, y)
        # np.minimum.at is slow; the points of a scan line come in order and several in a
        # row share a cell, so each such run is reduced first (numpy's reduceat is fast)
        starts = np.flatnonzero(np.r_[True, cells[1:] != cells[:-1]])
        np.minimum.at(self.z, cells[starts], np.minimum.reduceat(z, starts))

    def centres(self):
        """x, y of every cell's centre, in flat-index order."""
        row, col = np.divmod(np.arange(self.rows * self.cols), self.cols)
        return self.x0 + (col + 0.5) * self.cell, self.y0 + (row + 0.5) * self.cell

    def points(self):
        """(n, 3) cell centres with their lowest z, for the cells that hold points."""
        cells = np.flatnonzero(np.isfinite(self.z))
        x, y = self.centres()
        return np.column_stack([x[cells], y[cells], self.z[cells]])


@dataclass
class Cloth:
    """The simulated cloth: heights on a regular node grid, bilinear in between."""
    x0: float
    y0: float
    step: float
    height: np.ndarray       # (rows, cols)

    @classmethod
    def simulate(cls, xyz, params):
        import CSF  # needed for ground='csf' only

        csf = CSF.CSF()
        csf.params.cloth_resolution = params.cloth_resolution
        csf.params.rigidness = params.rigidness
        csf.params.bSloopSmooth = params.slope_smooth
        csf.params.interations = params.iterations   # sic, CSF's spelling
        csf.params.time_step = params.time_step
        csf.setPointCloud(np.ascontiguousarray(xyz, dtype=np.float64))
        _one_thread(CSF)
        with _quiet_stdout():  # CSF prints every step of every run
            nodes = np.asarray(csf.do_cloth_export()).reshape(-1, 3)
        cols = int(np.argmax(nodes[:, 1] != nodes[0, 1])) or len(nodes)
        height = nodes[:, 2].reshape(-1, cols)
        return cls(nodes[0, 0], nodes[0, 1], params.cloth_resolution, height)

    def at(self, x, y):
        """Cloth height under points (CSF's cloth has a margin: at least 3×3 nodes)."""
        rows, cols = self.height.shape
        fx = np.clip((x - self.x0) / self.step, 0, cols - 1)
        fy = np.clip((y - self.y0) / self.step, 0, rows - 1)
        ix = np.minimum(fx.astype(np.int64), cols - 2)
        iy = np.minimum(fy.astype(np.int64), rows - 2)
        tx, ty = fx - ix, fy - iy
        h = self.height
        return ((1 - ty) * ((1 - tx) * h[iy, ix] + tx * h[iy, ix + 1])
                + ty * ((1 - tx) * h[iy + 1, ix] + tx * h[iy + 1, ix + 1]))


def _one_thread(csf_module):
    """Run CSF on one OpenMP thread: its threads race, so the cloth (and the ground set)
    changes from run to run; on one thread it is repeatable, and as fast on tile cloths."""
    runtime = _openmp_runtime(os.path.dirname(csf_module.__file__))
    if runtime is not None:
        runtime.omp_set_num_threads(1)   # for the calling thread, which runs the cloth


@functools.lru_cache(maxsize=None)
def _openmp_runtime(site):
    """The OpenMP runtime bundled with the cloth-simulation-filter wheel (None if absent)."""
    found = glob.glob(os.path.join(site, "cloth_simulation_filter.libs", "libgomp*"))
    return ctypes.CDLL(found[0]) if found else None


def _bounded(position, count):
    """Cell numbers 0..count-1 of positions in cells (np.clip is slower on big arrays)."""
    cell = position.astype(np.int64)
    np.maximum(cell, 0, out=cell)
    return np.minimum(cell, count - 1, out=cell)


_SILENCE = {"lock": threading.Lock(), "depth": 0, "saved": None}


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C++ writes to file descriptor 1 (Python's sys.stdout is not enough).

    The descriptor is the process's, and tiles run CSF on several threads: the first thread
    in redirects it, the last one out restores it.
    """
    with _SILENCE["lock"]:
        if _SILENCE["depth"] == 0:
            _SILENCE["saved"] = _silence_fd1()
        _SILENCE["depth"] += 1
    try:
        yield
    finally:
        with _SILENCE["lock"]:
            _SILENCE["depth"] -= 1
            saved = _SILENCE["saved"]
            if _SILENCE["depth"] == 0 and saved is not None:
                os.dup2(saved, 1)
                os.close(saved)


def _silence_fd1():
    """A copy of descriptor 1 after pointing it at /dev/null; None when there is no stdout
    at all (some GUI launches): nothing to silence then."""
    if sys.stdout is not None:
        sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        return None
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
    return saved
