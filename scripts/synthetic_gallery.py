"""A figure of drawn synthetic scenes: per scene the ortho and the LiDAR intensity (max per cell).

usage: synthetic_gallery.py OUT.png [SEED ...]
Each seed draws a randomized scene (core.synthetic.scene.random_scene_params) at 4 cm and low
density into a temporary folder; the label names its layout and marking family.
"""
import sys
import tempfile

import cv2
import laspy
import numpy as np
from osgeo import gdal

from semantic_registration.core.synthetic.scene import generate_scene, random_scene_params
from semantic_registration.core.transform import read_transform_json

gdal.UseExceptions()
TILE = 360


def _ortho(path):
    rgb = gdal.Open(path).ReadAsArray().transpose(1, 2, 0)
    return cv2.resize(np.ascontiguousarray(rgb), (TILE, TILE), interpolation=cv2.INTER_AREA)


def _intensity(paths, grid_shape):
    """Points brought back onto the ortho by the truth, binned at the tile's resolution."""
    las = laspy.read(paths["pointcloud"])
    truth, _, _ = read_transform_json(paths["truth"])
    ds = gdal.Open(paths["ortho"])
    x0, dx, _, y0, _, dy = ds.GetGeoTransform()
    w, h = ds.RasterXSize * dx, ds.RasterYSize * -dy
    x, y = truth.apply(np.asarray(las.x), np.asarray(las.y))
    ground = np.asarray(las.truth_class) == 2
    col = ((x - x0) / w * TILE).astype(int)
    row = ((y0 - y) / h * TILE).astype(int)
    ok = ground & (col >= 0) & (col < TILE) & (row >= 0) & (row < TILE)
    img = np.zeros((TILE, TILE), np.float64)
    np.maximum.at(img, (row[ok], col[ok]), np.asarray(las.intensity, float)[ok])
    hi = np.percentile(img[img > 0], 99) if (img > 0).any() else 1.0
    grey = (img / hi * 255).clip(0, 255).astype(np.uint8)
    return cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB)


def _label(img, text):
    out = img.copy()
    cv2.rectangle(out, (0, 0), (TILE, 22), (0, 0, 0), -1)
    cv2.putText(out, text, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                cv2.LINE_AA)
    return out


def main(out, seeds):
    rows = []
    for seed in seeds:
        params = random_scene_params(seed, cell=0.04, density=500.0)
        style = params.style()
        with tempfile.TemporaryDirectory() as folder:
            paths = generate_scene(folder, params)
            ortho = _ortho(paths["ortho"])
            inten = _intensity(paths, ortho.shape)
        name = f"seed {seed}: {style.layout}, {style.markings.family}"
        rows.append((_label(ortho, name), _label(inten, "LiDAR intensity")))
    cols = 2
    pairs = [np.hstack(p) for p in rows]
    while len(pairs) % cols:
        pairs.append(np.zeros_like(pairs[0]))
    grid = np.vstack([np.hstack(pairs[i:i + cols]) for i in range(0, len(pairs), cols)])
    cv2.imwrite(out, grid[..., ::-1])


if __name__ == "__main__":
    main(sys.argv[1], [int(s) for s in sys.argv[2:]] or list(range(1, 9)))
