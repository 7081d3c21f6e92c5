"""Real data: the six IGN LiDAR HD tiles, moved by a known affine, registered back onto the
IGN ortho at 0.2 m, through core.pipeline.register and qgis_process: right or refused.

The ortho (50 m a side) holds one marking, the corner of a zebra crossing (4 × 4 m, lower
left), and the intensity raster shows it at the noise level (LiDAR HD: ~9 ground points/m²,
0.36 per 0.2 m cell), so no marking is found in it. A run must then either end within 0.2 m
of the truth everywhere over the ortho, or refuse and name what is missing — never write a
transform that is wrong.
"""
import json

import numpy as np
import pytest

from semantic_registration.core.apply import apply_to_las
from semantic_registration.core.errors import RefusedError
from semantic_registration.core.pipeline import RegisterParams, register
from semantic_registration.core.raster_io import raster_grid
from semantic_registration.core.transform import Affine, read_transform_json

CELL = 0.2
SHIFT, ROTATION = 1.5, 2.0     # m, degrees: the known misalignment
TOLERANCE = 0.2                # m, the largest error allowed anywhere over the ortho


@pytest.fixture(scope="module")
def moved(realdata, tmp_path_factory):
    """(ortho, moved tiles, misalignment): every tile moved by the same similarity about the
    ortho's centre."""
    ortho = realdata / "test_data_rgb.tif"
    g = raster_grid(ortho)
    x0, y0, x1, y1 = g.bounds
    angle = np.radians(35.0)
    mis = Affine.similarity(1.0, ROTATION, SHIFT * np.cos(angle), SHIFT * np.sin(angle),
                            about=((x0 + x1) / 2, (y0 + y1) / 2))
    folder = tmp_path_factory.mktemp("moved")
    tiles = []
    for tile in sorted((realdata / "laz").glob("*.laz")):
        out = folder / tile.name
        apply_to_las(tile, out, mis)
        tiles.append(out)
    assert len(tiles) == 6
    return ortho, tiles, mis


def _worst_error(found, mis, ortho):
    """Largest distance, over a grid of points covering the ortho, between an original point
    and where `found` sends its moved copy."""
    x0, y0, x1, y1 = raster_grid(ortho).bounds
    xs, ys = np.meshgrid(np.linspace(x0, x1, 21), np.linspace(y0, y1, 21))
    back = found.apply(*mis.apply(xs, ys))
    return float(np.hypot(back[0] - xs, back[1] - ys).max())


def _right_or_refused(found, refusal, mis, ortho):
    if found is None:
        assert "too few road markings" in refusal and "target semantic raster" in refusal
        assert "ground points per m²" in refusal
    else:
        assert _worst_error(found, mis, ortho) <= TOLERANCE


def test_ign_tiles_are_registered_back_or_refused(moved, tmp_path):
    ortho, tiles, mis = moved
    folder = tmp_path / "run"
    try:
        paths, _ = register(ortho, tiles, folder, RegisterParams(cell_size=CELL, max_offset=4.0))
    except RefusedError as exc:
        assert not (folder / "transform.json").exists()
        return _right_or_refused(None, str(exc), mis, ortho)
    found, crs, _ = read_transform_json(paths["transform"])
    assert crs == "EPSG:2154"
    _right_or_refused(found, "", mis, ortho)


def test_ign_tiles_through_qgis_process_right_or_refused(moved, qgis_process, tmp_path):
    ortho, tiles, mis = moved
    folder = tmp_path / "run"
    code, doc, out, err = qgis_process(
        "--json", "run", "semreg:register", "--", f"ORTHO={ortho}",
        *[f"POINTCLOUDS={t}" for t in tiles], f"CELL_SIZE={CELL}", "MAX_OFFSET=4",
        f"OUTPUT_FOLDER={folder}")
    if code:
        assert not (folder / "transform.json").exists()
        return _right_or_refused(None, err, mis, ortho)
    manifest = json.loads((folder / "run_manifest.json").read_text())
    assert manifest["parameters"]["cell_size"] == CELL
    _right_or_refused(read_transform_json(doc["results"]["TRANSFORM"])[0], "", mis, ortho)
