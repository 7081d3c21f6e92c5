"""Synthetic raster pairs with known truth for the matching tests and bench/bench_match.py.

The semantic rasters are the truth markings burned on each raster's grid: as they are on the
ortho side, moved by the point cloud's misalignment (and kept only where the drive has data) on
the intensity side. Matching is then measured on its own, free of segmentation errors.
"""
import os

import numpy as np
from shapely import affinity, wkb

from semantic_registration.core.geom_raster import burn
from semantic_registration.core.raster_io import (RasterWriter, open_raster, raster_grid,
                                                  read_window)
from semantic_registration.core.rasterize.stage import rasterize_pointcloud
from semantic_registration.core.synthetic.scene import generate_scene
from semantic_registration.core.transform import read_transform_json
from semantic_registration.core.vector_io import read_layer


def make_pair(folder, params, target_cell=None):
    """Scene + intensity raster (+ truth semantic rasters) in `folder`; returns a dict of
    paths and the truth Affine (point cloud → ortho) under 'truth'."""
    paths = dict(generate_scene(folder, params))
    paths["intensity"] = os.path.join(folder, "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"],
                         cell_size=target_cell)
    truth = read_transform_json(paths["truth"])[0]
    paths["ortho_semantic"] = os.path.join(folder, "ortho_semantic.tif")
    paths["intensity_semantic"] = os.path.join(folder, "intensity_semantic.tif")
    burn_markings(paths["markings"], paths["ortho"], paths["ortho_semantic"])
    burn_markings(paths["markings"], paths["intensity"], paths["intensity_semantic"],
                  moved_by=truth.inverse(), only_data=True)
    paths["truth_affine"] = truth
    return paths


def burn_markings(markings, raster, out, moved_by=None, only_data=False):
    """The truth marking polygons (optionally moved by an Affine) as a class raster on the grid
    of `raster`; with only_data, cells where `raster` has no data stay 0."""
    grid = raster_grid(raster)
    rows, _ = read_layer(markings)
    items = []
    for geom, attrs in rows:
        shape = wkb.loads(geom)
        if moved_by is not None:
            m = moved_by
            shape = affinity.affine_transform(shape, [m.a, m.b, m.c, m.d, m.e, m.f])
        items.append((shape, int(attrs["class_id"])))
    classes = burn(grid, items)
    if only_data:
        ds = open_raster(raster)
        band = read_window(ds, 0, 0, grid.width, grid.height, bands=[1])
        nodata = ds.GetRasterBand(1).GetNoDataValue()
        classes[~np.isfinite(band) | (band == nodata)] = 0
    with RasterWriter(out, grid, nodata=None) as writer:
        writer.write(classes)


def errors(matches, truth):
    """Distance (map units) of each match's reference end from where the truth puts its
    target end."""
    x, y = truth.apply(matches.src[:, 0], matches.src[:, 1])
    return np.hypot(x - matches.dst[:, 0], y - matches.dst[:, 1])
