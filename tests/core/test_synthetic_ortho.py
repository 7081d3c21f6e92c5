import os

import numpy as np
import pytest
from osgeo import gdal
from shapely.geometry import Point
from shapely.ops import unary_union

from semantic_registration.core.errors import Cancelled, InputError
from semantic_registration.core.geom_raster import burn
from semantic_registration.core.progress import Progress
from semantic_registration.core.raster_io import Grid, crs_wkt, same_crs
from semantic_registration.core.synthetic.layout import make_layout
from semantic_registration.core.synthetic.ortho import covered_area, render_ortho, shadow_area

CELL = 0.05


@pytest.fixture(scope="module")
def layout():
    return make_layout(2, length=40)


@pytest.fixture(scope="module")
def ortho(layout, tmp_path_factory):
    """(path, grid, (3, rows, cols) array) of one rendering at 5 cm."""
    path = tmp_path_factory.mktemp("ortho") / "ortho.tif"
    grid = render_ortho(layout, path, cell=CELL, crs_wkt=crs_wkt("EPSG:3826"), seed=2)
    return path, grid, gdal.Open(str(path)).ReadAsArray()


def _luminance(rgb):
    return 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]


def _mask(grid, geoms):
    return burn(grid, [(g, 1) for g in geoms if not g.is_empty]).astype(bool)


def test_output_is_rgb_uint8_geotiff_on_the_grid(layout, ortho):
    path, grid, _ = ortho
    ds = gdal.Open(str(path))
    assert (ds.RasterCount, ds.RasterXSize, ds.RasterYSize) == (3, grid.width, grid.height)
    assert all(ds.GetRasterBand(b).DataType == gdal.GDT_Byte for b in (1, 2, 3))
    assert ds.GetGeoTransform() == grid.geotransform
    assert grid == Grid.covering(layout.bounds, CELL, grid.crs_wkt)
    assert same_crs(ds.GetProjection(), crs_wkt("EPSG:3826"))
    assert ds.GetRasterBand(1).GetColorInterpretation() == gdal.GCI_RedBand
    assert ds.GetMetadata("IMAGE_STRUCTURE").get("COMPRESSION") == "DEFLATE"


def test_sunlit_paint_is_bright_and_keeps_its_colour(layout, ortho):
    _, grid, rgb = ortho
    rgb = rgb.astype(float)
    hidden = unary_union([shadow_area(layout, 2), covered_area(layout, 2)]).buffer(0.2)
    visible = ~_mask(grid, [hidden])
    # half a pixel in from the paint's edge, where the optical blur mixes in asphalt
    paint = {c: _mask(grid, [m.geometry.buffer(-CELL / 2) for m in layout.markings if m.color == c])
             & visible for c in ("white", "yellow")}
    asphalt = (_mask(grid, [layout.carriageway])
               & ~_mask(grid, [m.geometry.buffer(0.3) for m in layout.markings]) & visible)
    lum = _luminance(rgb)
    assert paint["white"].sum() > 2000 and asphalt.sum() > 20000
    assert lum[paint["white"]].mean() >= 1.8 * lum[asphalt].mean()
    red, green, blue = (rgb[b][paint["yellow"]].mean() for b in range(3))
    assert red > 1.5 * blue and green > 1.3 * blue


def test_red_kerb_line_stays_red_in_the_buildings_shadow(tmp_path):
    # the no-parking line runs along the shaded kerb, away from intersections: a longer road
    layout = make_layout(4, length=80)
    grid = render_ortho(layout, tmp_path / "red.tif", cell=CELL, seed=4)
    rgb = gdal.Open(str(tmp_path / "red.tif")).ReadAsArray().astype(float)
    red = (_mask(grid, [m.geometry.buffer(-0.03) for m in layout.markings if m.color == "red"])
           & ~_mask(grid, [covered_area(layout, 4).buffer(0.2)]))
    assert red.sum() > 150   # one row of pixel centres along the 12 cm line
    r, g, b = (rgb[k][red].mean() for k in range(3))
    assert r > 1.4 * g and r > 1.4 * b


def test_shadows_cross_markings_and_darken_the_paint(layout, ortho):
    _, grid, rgb = ortho
    covered = _mask(grid, [covered_area(layout, 2).buffer(0.2)])
    shade = shadow_area(layout, 2)
    deep = _mask(grid, [shade.buffer(-0.2)]) & ~covered
    sunny = ~_mask(grid, [shade.buffer(0.2)]) & ~covered
    white = _mask(grid, [m.geometry.buffer(-CELL) for m in layout.markings if m.color == "white"])
    lum = _luminance(rgb.astype(float))
    assert (white & deep).sum() > 500            # shadows do fall across white paint
    assert lum[white & deep].mean() < 0.6 * lum[white & sunny].mean()


def test_dark_cars_hide_the_paint_under_them(layout, ortho):
    _, grid, rgb = ortho
    lum = _luminance(rgb.astype(float))
    white = _mask(grid, [m.geometry.buffer(-CELL) for m in layout.markings if m.color == "white"])
    dark_cars = _mask(grid, [c.footprint().buffer(-0.3) for c in layout.ortho_cars
                             if sum(c.color) < 300])
    sunny = white & ~_mask(grid, [shadow_area(layout, 2).buffer(0.2),
                                  covered_area(layout, 2).buffer(0.2)])
    assert (white & dark_cars).sum() > 200
    assert lum[white & dark_cars].mean() < 0.6 * lum[sunny].mean()


def test_tree_crowns_are_green_over_the_sidewalk(layout, ortho):
    _, grid, rgb = ortho
    # the crown is opaque this far in, whatever its ragged outline does (_crown_profile >= 0.6)
    cores = _mask(grid, [Point(t.x, t.y).buffer(0.6 * t.crown_r - 0.4) for t in layout.trees])
    red, green, blue = (rgb[b][cores].astype(float).mean() for b in range(3))
    assert green > 1.15 * red and green > 1.3 * blue and green < 160


def test_tiles_join_without_seams(layout, tmp_path):
    one = render_ortho(layout, tmp_path / "one.tif", cell=CELL, seed=2, tile=4096)
    many = render_ortho(layout, tmp_path / "many.tif", cell=CELL, seed=2, tile=300)
    assert one == many
    a = gdal.Open(str(tmp_path / "one.tif")).ReadAsArray()
    b = gdal.Open(str(tmp_path / "many.tif")).ReadAsArray()
    assert np.array_equal(a, b)


def test_seed_decides_the_image(layout, ortho, tmp_path):
    _, _, first = ortho
    render_ortho(layout, tmp_path / "again.tif", cell=CELL, crs_wkt=crs_wkt("EPSG:3826"), seed=2)
    render_ortho(layout, tmp_path / "other.tif", cell=CELL, crs_wkt=crs_wkt("EPSG:3826"), seed=3)
    assert np.array_equal(gdal.Open(str(tmp_path / "again.tif")).ReadAsArray(), first)
    other = gdal.Open(str(tmp_path / "other.tif")).ReadAsArray()
    assert np.mean(other != first) > 0.5


def test_cancel_raises_and_leaves_no_file(layout, tmp_path):
    path = tmp_path / "cancelled.tif"
    with pytest.raises(Cancelled):
        render_ortho(layout, path, cell=CELL, progress=Progress(is_cancelled=lambda: True))
    assert not path.exists() and os.listdir(tmp_path) == []


def test_progress_reaches_the_end_once_per_tile(layout, tmp_path):
    seen = []
    grid = render_ortho(layout, tmp_path / "p.tif", cell=0.1, tile=128,
                        progress=Progress(seen.append))
    tiles = -(-grid.width // 128) * -(-grid.height // 128)
    assert seen == sorted(seen) and seen[-1] == 100.0 and len(seen) == tiles + 1


def test_bad_cell_is_an_input_error(layout, tmp_path):
    with pytest.raises(InputError, match="cell size"):
        render_ortho(layout, tmp_path / "x.tif", cell=0.0)
