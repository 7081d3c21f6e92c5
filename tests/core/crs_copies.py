"""Point clouds delivered in another CRS, for tests: a copy of a LAS/LAZ file reprojected
with pyproj (independent of the plugin's own PROJ calls through osgeo.osr)."""
import laspy
import numpy as np
import pyproj


def reprojected(tile, folder, epsg):
    """A copy of `tile` in EPSG:`epsg` inside `folder` (same file name), every other
    attribute as it was; returns its path."""
    las = laspy.read(str(tile))
    to = pyproj.Transformer.from_crs(las.header.parse_crs(), pyproj.CRS.from_epsg(epsg),
                                     always_xy=True)
    x, y = to.transform(np.asarray(las.x), np.asarray(las.y))
    las.change_scaling(offsets=[np.floor(x.min()), np.floor(y.min()), las.header.offsets[2]])
    las.x, las.y = x, y
    las.header.add_crs(pyproj.CRS.from_epsg(epsg))
    out = folder / str(tile).split("/")[-1]
    las.write(str(out))
    return str(out)
