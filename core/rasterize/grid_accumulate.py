"""Binning ground points into cells: mean, max or median intensity, and a count per cell.

Accumulators take points chunk by chunk (flat cell index + intensity) and give, at the end,
float32 values (NaN where no point fell) and uint32 counts.
"""
import numpy as np

from ..errors import InputError

STATISTICS = ("mean", "max", "median")


def accumulator(statistic, shape):
    kinds = {"mean": MeanCells, "max": MaxCells, "median": MedianCells}
    if statistic not in kinds:
        raise InputError(f"statistic {statistic!r} is not one of {list(STATISTICS)}")
    return kinds[statistic](shape)


class _Cells:
    def __init__(self, shape):
        self.shape = shape
        self.size = int(shape[0] * shape[1])
        self.counts = np.zeros(self.size, np.int64)

    def add(self, cells, intensity):
        self.counts += np.bincount(cells, minlength=self.size)
        self._add(cells, intensity)

    def result(self):
        values = np.full(self.size, np.nan, np.float32)
        has = self.counts > 0
        if has.any():
            values[has] = self._values(has)
        return values.reshape(self.shape), self.counts.astype(np.uint32).reshape(self.shape)


class MeanCells(_Cells):
    def __init__(self, shape):
        super().__init__(shape)
        self.sums = np.zeros(self.size)

    def _add(self, cells, intensity):
        self.sums += np.bincount(cells, weights=intensity, minlength=self.size)

    def _values(self, has):
        return self.sums[has] / self.counts[has]


class MaxCells(_Cells):
    def __init__(self, shape):
        super().__init__(shape)
        self.max = np.zeros(self.size, np.uint16)

    def _add(self, cells, intensity):
        np.maximum.at(self.max, cells, intensity)

    def _values(self, has):
        return self.max[has]


class MedianCells(_Cells):
    """Keeps every (cell, intensity) pair of the tile as one int64 key: 8 bytes a point."""

    def __init__(self, shape):
        super().__init__(shape)
        self.keys = []

    def _add(self, cells, intensity):
        self.keys.append((cells.astype(np.int64) << 16) | intensity.astype(np.int64))

    def _values(self, has):
        keys = np.sort(np.concatenate(self.keys))  # by cell, then by intensity
        values = (keys & 0xFFFF).astype(np.float64)
        starts = np.flatnonzero(np.r_[True, (keys[1:] >> 16) != (keys[:-1] >> 16)])
        n = self.counts[has]  # cells come out in the same ascending order
        return (values[starts + (n - 1) // 2] + values[starts + n // 2]) / 2
