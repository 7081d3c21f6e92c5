"""The corridor scene's curves: the bend keeps the road in shape and inverts exactly, the ortho
is resampled to where the bend puts things, and the truth brings the drifted, bent cloud back
onto the bent markings."""
import json
import math

import laspy
import numpy as np
import pytest
import shapely
from osgeo import gdal
from shapely.geometry import LineString

from semantic_registration.core.corridor.correction import read_corridor_json
from semantic_registration.core.geom_raster import burn
from semantic_registration.core.raster_io import Grid, RasterWriter
from semantic_registration.core.synthetic.bend import STEP, Bend, resample
from semantic_registration.core.vector_io import read_layer

X0, ROAD_Y = 250000.0, 2650032.0


def _band_points(length, n=20000, half=32.0):
    rng = np.random.default_rng(3)
    return X0 + rng.uniform(-5.0, length + 5.0, n), ROAD_Y + rng.uniform(-half, half, n)


def test_the_bend_inverts_exactly_and_starts_straight():
    bend = Bend(X0, ROAD_Y, 1000.0, seed=4)
    x, y = _band_points(1000.0)
    bx, by = bend.forward(x, y)
    back = bend.inverse(bx, by)
    assert np.abs(back[0] - x).max() < 1e-6 and np.abs(back[1] - y).max() < 1e-6
    before = x - X0 < bend.turns[0][0] - bend.turns[0][2] - STEP    # its last table step
    assert before.sum() > 1000
    assert np.abs(bx[before] - x[before]).max() < 1e-9
    assert np.abs(by[before] - y[before]).max() < 1e-9
    assert np.abs(by - y).max() > 20.0          # the road really winds away from its start


def test_the_turns_are_a_real_roads():
    for seed in range(6):
        bend = Bend(X0, ROAD_Y, 1000.0, seed)
        assert len(bend.turns) == 3
        assert all(10.0 <= abs(math.degrees(change)) <= 30.0 for _, change, _ in bend.turns)
        assert np.degrees(np.abs(bend.theta)).max() <= 40.0     # x still grows along the drive
        assert np.abs(bend.kappa).max() <= 1 / 150.0 * 1.01     # no radius under 150 m
    assert Bend(X0, ROAD_Y, 120.0, seed=0).straight            # shorter than a turn's spacing


def test_the_bend_keeps_markings_in_shape_on_the_carriageway():
    bend = Bend(X0, ROAD_Y, 1000.0, seed=1)
    rng = np.random.default_rng(0)
    for s, n in zip(rng.uniform(0, 1000, 200), rng.uniform(-7.0, 7.0, 200)):
        dash = LineString([(X0 + s, ROAD_Y + n), (X0 + s + 4.0, ROAD_Y + n)])
        assert bend.geometry(dash).length == pytest.approx(4.0, rel=0.03)
        across = bend.forward(np.array([X0 + s, X0 + s]), np.array([ROAD_Y + n, ROAD_Y]))
        assert math.hypot(across[0][1] - across[0][0], across[1][1] - across[1][0]) == \
            pytest.approx(abs(n), abs=1e-9)


def test_the_ortho_is_resampled_to_where_the_bend_puts_things(tmp_path):
    """Bright squares on a dark straight scene land, in the bent raster, where forward() sends
    their centres."""
    cell, length = 0.1, 60.0
    straight = Grid(X0, ROAD_Y + 20.0, cell, cell, int(length / cell), int(40.0 / cell))
    image = np.zeros((3, straight.height, straight.width), np.uint8)
    centres = [(X0 + 12.0, ROAD_Y - 3.0), (X0 + 30.0, ROAD_Y + 5.0), (X0 + 48.0, ROAD_Y - 8.0)]
    for cx, cy in centres:
        c, r = (int(v) for v in straight.to_pixel(cx, cy))
        image[:, r - 3:r + 3, c - 3:c + 3] = 200
    with RasterWriter(tmp_path / "straight.tif", straight, bands=3) as out:
        out.write(image)
    bend = Bend(X0, ROAD_Y, length, seed=2, every=20.0)
    assert not bend.straight
    bent = Grid.covering(bend.bounds(straight.bounds), cell, snap_to=straight)
    result = resample(bend, gdal.Open(str(tmp_path / "straight.tif")), straight, bent)
    assert result.shape == (3, bent.height, bent.width)
    for cx, cy in centres:
        ex, ey = bend.forward(np.array([cx]), np.array([cy]))
        c, r = (int(v[0]) for v in bent.to_pixel(ex, ey))
        spot = result[0, r - 6:r + 6, c - 6:c + 6].astype(float)
        rows, cols = np.nonzero(spot > 100)
        assert len(rows) > 20
        found = bent.to_map(c - 6 + cols.mean() + 0.5, r - 6 + rows.mean() + 0.5)
        assert math.hypot(found[0] - ex[0], found[1] - ey[0]) < 0.5 * cell


@pytest.fixture(scope="module")
def winding(tmp_path_factory):
    from semantic_registration.core.synthetic.corridor import CorridorParams, generate_corridor

    folder = tmp_path_factory.mktemp("winding")
    params = CorridorParams(seed=3, length=200.0, cell=0.05, density=80.0, tile_length=50.0,
                            bend_every=90.0, junction_every=90.0, bare=())
    return folder, generate_corridor(str(folder), params)


@pytest.mark.slow
def test_the_truth_brings_the_bent_drifted_cloud_onto_the_bent_markings(winding):
    folder, paths = winding
    scene = json.loads((folder / "corridor_scene.json").read_text())
    assert len(scene["turns"]) == 2
    markings = _markings(paths)
    truth = read_corridor_json(paths["truth"])
    on_paint, moved = [], []
    for tile in paths["laz"]:
        las = laspy.read(tile)
        bright = np.asarray(las.intensity) > np.percentile(las.intensity, 99)
        x, y, t = (np.asarray(v)[bright] for v in (las.x, las.y, las.gps_time))
        tx, ty = truth.apply(x, y, t)
        on_paint.append(shapely.contains_xy(markings.buffer(0.05), tx, ty))
        moved.append(shapely.contains_xy(markings.buffer(0.05), x, y))
    assert np.concatenate(on_paint).mean() > 0.8
    assert np.concatenate(moved).mean() < 0.5       # as delivered, the drift moved them off


@pytest.mark.slow
def test_the_bent_ortho_shows_the_bent_markings_and_only_tiles_on_the_road(winding):
    _, paths = winding
    vrt = gdal.Open(paths["vrt"])
    gt = vrt.GetGeoTransform()
    grid = Grid(gt[0], gt[3], gt[1], -gt[5], vrt.RasterXSize, vrt.RasterYSize)
    grey = vrt.ReadAsArray().mean(axis=0)
    markings = _markings(paths)
    inside = burn(grid, [(markings.buffer(-0.05), 1)]) > 0
    around = burn(grid, [(markings.buffer(0.4).difference(markings.buffer(0.15)), 1)]) > 0
    assert inside.sum() > 10000
    assert np.median(grey[inside]) > np.median(grey[around]) + 40
    step = round(50.0 / 0.05)
    assert len(paths["ortho_tiles"]) < math.ceil(grid.width / step) * math.ceil(
        grid.height / step)            # tiles the winding road misses are not written


def _markings(paths):
    rows, _ = read_layer(paths["markings"])
    return shapely.union_all([shapely.from_wkb(geom) for geom, _ in rows])
