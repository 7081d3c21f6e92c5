"""The generator's truth is self-consistent: what the tests and benchmarks measure against."""
import json
from pathlib import Path
from collections import Counter

import laspy
import numpy as np
import pytest
from osgeo import gdal
from shapely import wkb

from semantic_registration.core.classes import CLASSES
from semantic_registration.core.controlpoints import read_gpkg, read_points_file
from semantic_registration.core.synthetic.scene import SceneParams, misalignment
from semantic_registration.core.transform import read_transform_json
from semantic_registration.core.vector_io import read_layer


def test_truth_maps_pointcloud_control_points_onto_ortho_ones(test_scene):
    truth, crs, _ = read_transform_json(test_scene["truth"])
    points, _ = read_gpkg(test_scene["control_points"])
    assert 10 <= len(points) <= 20 and crs == "EPSG:3826"
    src = np.array([[p.src_x, p.src_y] for p in points])
    dst = np.array([[p.dst_x, p.dst_y] for p in points])
    err = np.hypot(*(np.column_stack(truth.apply(*src.T)) - dst).T)
    noise = SceneParams.test().picking_noise
    # two independent picks of σ per axis: the 2D error is Rayleigh with σ√2
    assert err.max() < 5 * noise * np.sqrt(2) and np.sqrt(np.mean(err ** 2)) < 3 * noise
    assert err.max() > 0  # the noise really is there


def test_misalignment_is_what_the_truth_undoes(test_scene):
    scene = json.loads(Path(test_scene["scene"]).read_text())
    truth, _, _ = read_transform_json(test_scene["truth"])
    m = scene["misalignment"]
    x, y = 250010.0, 2650020.0
    mx, my = m["a"] * x + m["b"] * y + m["e"], m["c"] * x + m["d"] * y + m["f"]
    assert np.allclose(truth.apply(mx, my), (x, y), atol=1e-6)
    shift = np.hypot(mx - x, my - y)
    assert 0.3 < shift < 1.2  # ~1 m POS error, as asked


def test_misalignment_stays_within_the_requested_bounds():
    for seed in range(20):
        p = SceneParams(seed=seed)
        d = misalignment(p, (250040.0, 2650032.0)).decompose()
        assert abs(d["rotation_deg"]) <= p.rotation_max
        assert abs(d["scale_x"] - 1) <= p.scale_max_ppm * 1e-6 + 1e-12


def test_points_file_matches_the_layer(test_scene):
    layer, _ = read_gpkg(test_scene["control_points"])
    from_file, crs = read_points_file(test_scene["points"])
    assert [(p.src_x, p.dst_y) for p in from_file] == [(p.src_x, p.dst_y) for p in layer]
    assert "TWD97" in crs


def test_every_class_is_in_the_demo_layout():
    from semantic_registration.core.synthetic.layout import make_layout

    present = Counter(m.class_id for m in make_layout(7, 80.0).markings)
    assert set(present) == {c.id for c in CLASSES}


def test_markings_sit_on_bright_paint_in_the_ortho(test_scene):
    ds = gdal.Open(test_scene["ortho"])
    gt = ds.GetGeoTransform()
    rgb = ds.ReadAsArray().astype(float)
    lum = rgb.mean(axis=0)
    rows, _ = read_layer(test_scene["markings"])
    inside, outside = [], []
    for geom, attrs in rows:
        g = wkb.loads(geom)
        c = g.representative_point()
        col, row = int((c.x - gt[0]) / gt[1]), int((c.y - gt[3]) / gt[5])
        inside.append(lum[row, col])
        p = g.convex_hull.buffer(0.5).exterior.interpolate(0.3, normalized=True)
        ocol, orow = int((p.x - gt[0]) / gt[1]), int((p.y - gt[3]) / gt[5])
        if 0 <= orow < lum.shape[0] and 0 <= ocol < lum.shape[1]:
            outside.append(lum[orow, ocol])
    # medians: a few markings lie under cars, trees or shadows, as in a real flight
    assert np.median(inside) > 1.6 * np.median(outside)


def test_point_cloud_is_las14_with_crs_and_no_classification(test_scene):
    las = laspy.read(test_scene["pointcloud"])
    assert (las.header.version.major, las.header.version.minor) == (1, 4)
    assert las.header.parse_crs() is not None or any(
        "WKT" in type(v).__name__ for v in las.header.vlrs)
    assert not np.any(las.classification)
    assert 50_000 < len(las.points) < 1_000_000


def test_fixed_misalignment_overrides_the_draw():
    p = SceneParams(seed=1, shift=(0.4, -0.3), rotation_deg=20.0, scale=1.01)
    m = misalignment(p, (250040.0, 2650032.0))
    d = m.decompose()
    assert d["rotation_deg"] == pytest.approx(20.0) and d["scale_x"] == pytest.approx(1.01)
    assert m.apply(250040.0, 2650032.0) == pytest.approx((250040.4, 2650031.7))
