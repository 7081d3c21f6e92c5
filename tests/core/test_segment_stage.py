"""Stage 2 outputs and their contract: grid, colour table, polygon fields, errors, cancel."""
import os

import numpy as np
import pytest
import shapely
from osgeo import gdal

from semantic_registration.core.classes import CLASSES, class_id
from semantic_registration.core.errors import Cancelled, InputError
from semantic_registration.core.progress import Progress
from semantic_registration.core.raster_io import (Grid, RasterWriter, crs_wkt, open_raster,
                                                  raster_grid, same_crs)
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.vector_io import read_layer

WKT = crs_wkt("EPSG:2154")


@pytest.fixture
def crossing(tmp_path):
    """A 0.05 m ortho of asphalt with six zebra stripes (0.5 × 3 m, 1 m pitch) and a
    0.15 m edge line 20 m long beside them."""
    grid = Grid(700000.0, 6600000.0, 0.05, 0.05, 600, 300, WKT)
    img = np.full((3, 300, 600), 95, np.uint8) + np.random.default_rng(0).integers(
        0, 6, (3, 300, 600), dtype=np.uint8)
    for k in range(6):
        img[:, 60:120, 100 + 20 * k:110 + 20 * k] = 230
    img[:, 200:203, 100:500] = 230
    img[:, 230:233, 100:500] = 230         # a second edge line, 1.5 m off
    path = tmp_path / "ortho.tif"
    with RasterWriter(path, grid, bands=3) as out:
        out.write(img)
    return str(path)


def test_outputs_follow_the_contract(crossing, tmp_path):
    out, polygons = tmp_path / "sem.tif", tmp_path / "m.gpkg"
    summary = segment_markings(crossing, str(out), str(polygons))
    assert summary["sensor"] == "ortho" and summary["method"] == "classical"
    assert raster_grid(str(out)) == raster_grid(crossing)
    ds = open_raster(str(out))
    band = ds.GetRasterBand(1)
    assert band.DataType == gdal.GDT_Byte and ds.RasterCount == 1
    table = band.GetRasterColorTable()
    assert table.GetColorEntry(0)[:3] == (0, 0, 0)
    for c in CLASSES:
        assert table.GetColorEntry(c.id) == (*c.color, 255)
    assert band.GetCategoryNames()[1:] == [c.label for c in CLASSES]   # from the sidecar
    sem = band.ReadAsArray()
    stripes = sem[60:120, 100:220]
    assert (stripes == class_id("pedestrian_crossing")).sum() == 6 * 60 * 10
    assert (sem[200:203, 100:500] == class_id("edge_line")).mean() > 0.95
    rows, wkt = read_layer(str(polygons))
    assert same_crs(wkt, WKT)
    assert {a["class_name"] for _, a in rows} == {"pedestrian_crossing", "edge_line"}
    for geom, attrs in rows:
        assert set(attrs) == {"class_id", "class_name", "score", "area"}
        assert 0 < attrs["score"] <= 1
        assert shapely.from_wkb(geom).is_valid
        assert attrs["area"] == pytest.approx(shapely.from_wkb(geom).area, rel=1e-3)
    zebra = next(shapely.from_wkb(g) for g, a in rows if a["class_name"] == "pedestrian_crossing")
    assert len(zebra.geoms) == 6 and zebra.area == pytest.approx(6 * 0.5 * 3.0, rel=0.02)
    assert summary["by_class"] == {"edge_line": 2, "pedestrian_crossing": 1}


def test_bad_requests(crossing, tmp_path):
    with pytest.raises(InputError, match="method 'unet'"):
        segment_markings(crossing, str(tmp_path / "a.tif"), method="unet")
    with pytest.raises(InputError, match="also an input"):
        segment_markings(crossing, crossing)
    with pytest.raises(InputError, match="sensor 'radar'"):
        segment_markings(crossing, str(tmp_path / "a.tif"), sensor="radar")
    with pytest.raises(InputError, match="does not exist"):
        segment_markings(str(tmp_path / "none.tif"), str(tmp_path / "a.tif"))
    with pytest.raises(InputError, match="leaves no core"):
        segment_markings(crossing, str(tmp_path / "a.tif"), tile=100, overlap=100)
    grey = tmp_path / "grey.tif"
    with RasterWriter(grey, raster_grid(crossing)) as out:
        out.write(np.zeros((300, 600), np.uint8))
    with pytest.raises(InputError, match="1 band"):
        segment_markings(str(grey), str(tmp_path / "a.tif"), sensor="ortho")


def test_cancel_leaves_no_output(crossing, tmp_path):
    out, polygons = tmp_path / "sem.tif", tmp_path / "m.gpkg"
    calls = []

    def cancelled():
        calls.append(1)
        return len(calls) > 2

    with pytest.raises(Cancelled):
        segment_markings(crossing, str(out), str(polygons), tile=200, overlap=40,
                         progress=Progress(is_cancelled=cancelled))
    assert not out.exists() and not polygons.exists()
    assert [f for f in os.listdir(tmp_path) if f.startswith(".")] == []
