"""Last touches on the raster: the maximum filter, and the output encoding (float32 as
measured, or a percentile stretch to 8 or 16 bit for the segmentation models)."""
import cv2
import numpy as np

from ..errors import InputError

NORMALIZE = ("none", "uint8", "uint16")
PERCENTILES = (2.0, 98.0)   # the cut QGIS's own cumulative stretch uses
FLOAT_NODATA = -9999.0
MAX_FILTER_TAG = "SEMREG_MAX_FILTER"   # dataset metadata: the filter's size in pixels


def max_filter(values, size):
    """Maximum over size×size windows (makes thin markings crisp, per the paper).

    Empty cells stay empty: the filter sharpens what was measured, it does not grow it.
    """
    if size <= 1:
        return values
    has = np.isfinite(values)
    # OpenCV's rectangle dilation: scipy's maximum_filter, many times faster
    out = cv2.dilate(np.where(has, values, -np.inf).astype(np.float32),
                     np.ones((size, size), np.uint8), borderType=cv2.BORDER_REPLICATE)
    out[~has] = np.nan
    return out


def tag_max_filter(ds, size):
    """Record the maximum filter's size on the GDAL dataset `ds`: it fattens every bright mark
    by size // 2 cells a side, which a segmenter has to undo to measure paint in metres."""
    ds.SetMetadataItem(MAX_FILTER_TAG, str(int(size)))


def max_filter_of(ds):
    """The maximum filter's size recorded on `ds` (0: none recorded)."""
    value = ds.GetMetadataItem(MAX_FILTER_TAG)
    return int(value) if value and value.isdigit() else 0


class Encoding:
    """How intensities and counts are stored: float32, or stretched integers with 0 = nodata.

    A stretch needs the percentiles of the whole raster, so tiles are `observe`d first and
    `encode`d once all are known.
    """

    def __init__(self, normalize):
        if normalize not in NORMALIZE:
            raise InputError(f"normalize {normalize!r} is not one of {list(NORMALIZE)}")
        self.normalize = normalize
        self.dtype = np.float32 if normalize == "none" else np.dtype(normalize).type
        self.nodata = FLOAT_NODATA if normalize == "none" else 0
        self.histogram = np.zeros(65536, np.int64)
        self._limits = None

    @property
    def stretched(self):
        return self.normalize != "none"

    def observe(self, values):
        if self.stretched:
            v = values[np.isfinite(values)]
            self.histogram += np.bincount(np.clip(v, 0, 65535).astype(np.int64),
                                          minlength=65536)

    @property
    def limits(self):
        """(low, high) intensity of the stretch: the PERCENTILES of the observed cells."""
        if self._limits is None:
            cum = np.cumsum(self.histogram)
            lo, hi = (int(np.searchsorted(cum, cum[-1] * p / 100.0)) for p in PERCENTILES)
            self._limits = (float(lo), float(max(hi, lo + 1)))
        return self._limits

    def encode(self, values, counts):
        """(intensity band, count band) ready to write."""
        empty = ~np.isfinite(values)
        if not self.stretched:
            return np.where(empty, FLOAT_NODATA, values).astype(np.float32), \
                counts.astype(np.float32)
        top = np.iinfo(self.dtype).max
        lo, hi = self.limits
        scaled = 1 + np.clip((values - lo) / (hi - lo), 0, 1) * (top - 1)
        band = np.where(empty, 0, np.rint(scaled)).astype(self.dtype)
        return band, np.minimum(counts, top).astype(self.dtype)
