"""Training-data export: tiles, YOLO-seg labels (holes spliced in), dataset.yaml, errors."""
import os

import cv2
import numpy as np
import pytest
from shapely.geometry import Polygon, box

from semantic_registration.core.classes import CLASSES
from semantic_registration.core.errors import InputError
from semantic_registration.core.raster_io import Grid, RasterWriter, crs_wkt
from semantic_registration.core.segment import export_training_tiles
from semantic_registration.core.vector_io import write_layer

X0, Y0, CELL = 1000.0, 2000.0, 0.05
WKT = crs_wkt("EPSG:3826")


@pytest.fixture
def inputs(tmp_path):
    """A 1300 × 700 px RGB raster and three digitised markings, classes by name and id."""
    grid = Grid(X0, Y0, CELL, CELL, 1300, 700, WKT)
    rgb = np.zeros((3, 700, 1300), np.uint8)
    rgb[0] = np.arange(1300) % 256
    raster = tmp_path / "ortho.tif"
    with RasterWriter(raster, grid, bands=3) as out:
        out.write(rgb)
    ring = box(X0 + 5, Y0 - 15, X0 + 15, Y0 - 5).difference(box(X0 + 7, Y0 - 13, X0 + 13, Y0 - 7))
    markings = [(box(X0 + 1, Y0 - 3, X0 + 4, Y0 - 1), "stop_line"),
                (ring, "9"),                                 # motorcycle_waiting_zone by id
                (box(X0 + 20, Y0 - 30, X0 + 40, Y0 - 29), 7)]  # dashed_lane, across tiles
    polygons = tmp_path / "markings.gpkg"
    write_layer(polygons, "m", "Polygon", [("cls", str)],
                [(g, {"cls": str(c)}) for g, c in markings], WKT)
    return str(raster), str(polygons)


def _labels(folder):
    out = {}
    for subset in ("train", "val"):
        for name in os.listdir(os.path.join(folder, "labels", subset)):
            with open(os.path.join(folder, "labels", subset, name)) as fh:
                out[(subset, name[:-4])] = [line.split() for line in fh]
    return out


def _area(values):
    xy = np.array(values, float).reshape(-1, 2)
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))


def test_tiles_labels_and_dataset(inputs, tmp_path):
    raster, polygons = inputs
    out = tmp_path / "ds"
    summary = export_training_tiles(raster, polygons, "cls", str(out), tile=640, overlap=64,
                                    split=0.5, seed=1)
    assert summary["tiles"] == 6 and summary["train"] + summary["val"] == 6
    assert 0 < summary["val"] < 6
    labels = _labels(out)
    assert len(labels) == 6
    for (subset, name), lines in labels.items():
        image = cv2.imread(str(out / "images" / subset / f"{name}.png"))
        assert image.shape == (640, 640, 3)
    first = labels[next(k for k in labels if k[1].endswith("r000000_c000000"))]
    by_class = {int(line[0]): line[1:] for line in first}
    assert set(by_class) == {9, 8, 6}             # stop_line, waiting zone, dashed lane
    stop = np.array(by_class[9], float).reshape(-1, 2)
    assert stop.min(axis=0) == pytest.approx([20 / 640, 20 / 640])
    assert stop.max(axis=0) == pytest.approx([80 / 640, 60 / 640])
    # the ring's hole is spliced in: the ring's area, not the outer box's
    assert _area(by_class[8]) == pytest.approx((10 * 10 - 6 * 6) / (CELL * 640) ** 2)
    dashes = [line for lines in labels.values() for line in lines if line[0] == "6"]
    assert len(dashes) == 4 and summary["labels"] == 6     # the dash lies in four tiles
    yaml = (out / "dataset.yaml").read_text()
    assert f"path: {out}" in yaml and "train: images/train" in yaml
    assert [line.strip() for line in yaml.splitlines()[-13:]] == \
        [f"{c.id - 1}: {c.name}" for c in CLASSES]


def test_intensity_rasters_are_stretched(tmp_path):
    grid = Grid(X0, Y0, CELL, CELL, 200, 100, WKT)
    values = np.tile(np.linspace(1000, 50000, 200, dtype=np.float32), (100, 1))
    values[:, :20] = -9999
    raster = tmp_path / "intensity.tif"
    with RasterWriter(raster, grid, dtype=np.float32, nodata=-9999) as out:
        out.write(values)
    polygons = tmp_path / "none.gpkg"
    write_layer(polygons, "m", "Polygon", [("cls", str)], [], WKT)
    export_training_tiles(str(raster), str(polygons), "cls", str(tmp_path / "ds"), tile=256,
                          overlap=0, split=0.0, image_format="jpg")
    image = cv2.imread(str(tmp_path / "ds" / "images" / "train" / "intensity_r000000_c000000.jpg"))
    grey = image[:100, :200, 1].astype(int)
    assert np.abs(image[:100, :200, 0].astype(int) - grey).max() <= 2     # grey
    assert grey[:, :20].max() <= 2 and grey[:, 195:].min() >= 250         # nodata black
    assert np.all(np.diff(grey[50, 30:190]) >= -3)                       # a monotone ramp


def test_bad_inputs(inputs, tmp_path):
    raster, polygons = inputs
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x")
    with pytest.raises(InputError, match="not empty"):
        export_training_tiles(raster, polygons, "cls", str(full))
    with pytest.raises(InputError, match="no field 'kind'"):
        export_training_tiles(raster, polygons, "kind", str(tmp_path / "a"))
    bad = tmp_path / "bad.gpkg"
    write_layer(bad, "m", "Polygon", [("cls", str)],
                [(Polygon([(X0, Y0 - 1), (X0 + 1, Y0 - 1), (X0, Y0)]), {"cls": "zebra"})], WKT)
    with pytest.raises(InputError, match="'zebra' is neither a class name"):
        export_training_tiles(raster, str(bad), "cls", str(tmp_path / "b"))
    assert not (tmp_path / "b").exists()
