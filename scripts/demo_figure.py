"""Ortho and ground-intensity raster side by side, as one PNG (README's demo figure).

usage: demo_figure.py ORTHO INTENSITY OUT.png [WIDTH_PX]
Both rasters are read decimated by GDAL (bounded memory) over the ortho's extent.
"""
import sys

import cv2
import numpy as np
from osgeo import gdal

gdal.UseExceptions()


def decimated(path, bounds, width):
    """A raster resampled onto `width` columns over `bounds`, as uint8 RGB."""
    xmin, ymin, xmax, ymax = bounds
    height = int(round(width * (ymax - ymin) / (xmax - xmin)))
    ds = gdal.Warp("", path, format="MEM", outputBounds=bounds, width=width, height=height,
                   resampleAlg="average")
    bands = [ds.GetRasterBand(1 + i).ReadAsArray().astype(np.float32)
             for i in range(min(ds.RasterCount, 3))]
    if len(bands) == 3:
        return np.dstack(bands).clip(0, 255).astype(np.uint8)
    band = ds.GetRasterBand(1)
    grey, nodata = bands[0], band.GetNoDataValue()
    valid = grey != nodata if nodata is not None else np.ones(grey.shape, bool)
    lo, hi = np.percentile(grey[valid], [1, 99]) if valid.any() else (0, 1)
    grey = ((grey - lo) / max(hi - lo, 1e-6) * 255).clip(0, 255).astype(np.uint8)
    grey[~valid] = 0
    return np.dstack([grey] * 3)


def main(ortho, intensity, out, width=900):
    info = gdal.Info(ortho, format="json")["cornerCoordinates"]
    bounds = (info["lowerLeft"][0], info["lowerLeft"][1], info["upperRight"][0],
              info["upperRight"][1])
    left, right = decimated(ortho, bounds, width), decimated(intensity, bounds, width)
    gap = np.full((left.shape[0], 12, 3), 255, np.uint8)
    cv2.imwrite(out, cv2.cvtColor(np.hstack([left, gap, right]), cv2.COLOR_RGB2BGR))
    print(f"demo: figure written to {out}")


if __name__ == "__main__":
    main(*sys.argv[1:4], *(int(a) for a in sys.argv[4:5]))
