"""The randomized generator: every layout builds, draws are per-seed deterministic and vary
across seeds within the standards' ranges, and the affine misalignment round-trips."""
import json
from dataclasses import asdict
from pathlib import Path

import laspy
import numpy as np
import pytest
from osgeo import gdal
from shapely import wkb

from semantic_registration.core import standards
from semantic_registration.core.classes import class_id
from semantic_registration.core.synthetic.layout import make_layout
from semantic_registration.core.synthetic.scene import (SceneParams, generate_scene, misalignment,
                                                        random_scene_params)
from semantic_registration.core.synthetic.style import LAYOUTS, Style, draw_style
from semantic_registration.core.transform import read_transform_json
from semantic_registration.core.vector_io import read_layer

# classes each layout must draw (at least), and unclassed paint it must add
EXPECTED = {
    "four_way": ({"pedestrian_crossing", "stop_line", "edge_line"}, set()),
    "t_junction": ({"pedestrian_crossing", "stop_line", "edge_line"}, {"give_way"}),
    "straight": ({"pedestrian_crossing", "stop_line", "straight_arrow", "edge_line"}, set()),
    "highway": ({"dashed_lane", "edge_line", "straight_arrow"}, {"hatched_area"}),
    "narrow": ({"stop_line"}, set()),
    "parking_lot": ({"pedestrian_crossing"}, {"parking_stall"}),
    "curve": ({"edge_line", "dashed_lane"}, set()),
    "roundabout": ({"edge_line", "pedestrian_crossing"}, {"give_way"}),
}
ARROW_CLASSES = {"straight_arrow", "straight_left_arrow", "straight_right_arrow",
                 "left_right_arrow"}


def _small(seed, layout, **kw):
    return random_scene_params(seed, layout=layout, length=34.0, width=34.0, cell=0.05,
                               density=200.0, **kw)


@pytest.fixture(scope="module", params=LAYOUTS)
def built(request, tmp_path_factory):
    params = _small(11, request.param)
    folder = tmp_path_factory.mktemp(request.param)
    return request.param, params, generate_scene(str(folder), params)


def _names(path):
    rows, _ = read_layer(path)
    return [(wkb.loads(g), a) for g, a in rows]


def test_every_layout_builds_with_its_markings_and_files(built):
    name, params, paths = built
    classes, others = EXPECTED[name]
    marks = _names(paths["markings"])
    drawn = {a["class_name"] for _, a in marks}
    assert classes <= drawn, (name, drawn)
    if name not in ("highway", "narrow"):
        assert drawn & ARROW_CLASSES, (name, drawn)   # every layout but these has arrows
    kinds = {a["kind"] for _, a in _names(paths["other_paint"])}
    assert others <= kinds
    assert all(a["class_id"] == class_id(a["class_name"]) for _, a in marks)
    ds = gdal.Open(paths["ortho"])
    assert (ds.RasterXSize, ds.RasterYSize) == (680, 680)     # 34 m at 5 cm
    las = laspy.read(paths["pointcloud"])
    assert len(las.points) > 10_000 and np.any(las.truth_class == 2)


def test_truth_of_every_layout_brings_the_cloud_onto_the_scene(built):
    _, params, paths = built
    truth, _, doc = read_transform_json(paths["truth"])
    scene = json.loads(Path(paths["scene"]).read_text())
    mis = scene["misalignment"]
    x, y = 250017.0, 2650017.0
    mx, my = mis["a"] * x + mis["b"] * y + mis["e"], mis["c"] * x + mis["d"] * y + mis["f"]
    assert np.allclose(truth.apply(mx, my), (x, y), atol=1e-6)
    assert scene["style"]["layout"] == built[0] and scene["params"]["randomize"] is True
    # the cloud's ground, brought back by the truth, covers the scene's road
    las = laspy.read(paths["pointcloud"])
    tx, ty = truth.apply(np.asarray(las.x), np.asarray(las.y))
    x0, y0 = params.origin
    inside = (tx >= x0) & (tx <= x0 + params.length) & (ty >= y0) & (ty <= y0 + params.width)
    assert inside.mean() > 0.999
    # randomized scenes carry a real affine: x and y scales differ, some shear
    dec = doc["decomposition"]
    assert dec["scale_x"] != pytest.approx(dec["scale_y"], abs=1e-9)


def test_same_seed_same_scene_other_seed_other_scene():
    a = make_layout(4, 40.0, style=draw_style(4), depth=40.0)
    b = make_layout(4, 40.0, style=draw_style(4), depth=40.0)
    assert draw_style(4) == draw_style(4)
    assert [m.geometry.wkb for m in a.paint] == [m.geometry.wkb for m in b.paint]
    assert [c.footprint().wkb for c in a.lidar_cars] == [c.footprint().wkb for c in b.lidar_cars]
    styles = [draw_style(s).markings for s in range(12)]
    assert len({round(s.line_w, 4) for s in styles}) == 12
    assert len({round(s.dash, 4) for s in styles}) == 12
    assert len({s.family for s in styles}) == 3 and len({s.crossing for s in styles}) >= 3
    assert len({draw_style(s).layout for s in range(40)}) == len(LAYOUTS)


def test_drawn_sizes_stay_within_the_standards_envelope():
    env = standards.ENVELOPE
    for seed in range(60):
        st = draw_style(seed).markings
        assert st.line_w in env["line_width"] and st.edge_w in env["line_width"]
        assert st.dash in env["dash_length"] and st.gap in env["dash_gap"]
        assert st.stop_w in env["stop_width"] and st.arrow.length in env["arrow_length"]
        assert st.crossing in standards.CHOICES["crossing"]
        assert st.arrow.head in standards.CHOICES["arrow_head"]
    assert (env["line_width"].lo, env["line_width"].hi) == (0.10, 0.30)
    assert (env["dash_length"].lo, env["dash_length"].hi) == (1.0, 6.0)
    assert (env["dash_gap"].lo, env["dash_gap"].hi) == (2.0, 12.0)
    assert (env["arrow_length"].lo, env["arrow_length"].hi) == (1.5, 7.5)


def test_drawn_dashes_and_widths_are_what_the_style_says():
    style = draw_style(5, "straight")
    lay = make_layout(5, 60.0, style=style, depth=40.0)
    dashes = [m.geometry for m in lay.markings
              if m.kind == "dashed_lane" and m.geometry.bounds[0] > lay.origin[0]
              and m.geometry.bounds[2] < lay.origin[0] + lay.width]
    assert dashes
    for g in dashes:
        x0, y0, x1, y1 = g.bounds
        assert x1 - x0 == pytest.approx(style.markings.dash)
        assert y1 - y0 == pytest.approx(style.markings.line_w)


def test_default_params_keep_the_demo_style():
    assert SceneParams().style() == Style() and SceneParams(layout="four_way").style() == Style()
    demo = make_layout(7, 80.0)
    again = make_layout(7, 80.0, style=SceneParams(seed=7).style())
    assert [m.geometry.wkb for m in demo.markings] == [m.geometry.wkb for m in again.markings]
    assert not demo.other_paint and not demo.ortho_people
    assert SceneParams(layout="highway").style().layout == "highway"


def test_affine_misalignment_with_two_scales_and_shear_round_trips(tmp_path):
    params = SceneParams.test(seed=2, scale_xy=(1.004, 0.997), shear=0.003, rotation_deg=12.0,
                              shift=(1.5, -2.0))
    centre = (250020.0, 2650032.0)
    dec = misalignment(params, centre).decompose()
    assert dec["scale_x"] == pytest.approx(1.004) and dec["scale_y"] == pytest.approx(0.997)
    assert dec["shear"] * dec["scale_y"] == pytest.approx(0.003 * 0.997 / 0.997, rel=1e-6) or \
        dec["shear"] == pytest.approx(0.003 / 0.997, rel=1e-6)
    assert dec["rotation_deg"] == pytest.approx(12.0)
    paths = generate_scene(str(tmp_path), params)
    truth, _, doc = read_transform_json(paths["truth"])
    mis = misalignment(params, centre)
    pts = np.array([[250001.0, 2650001.0], [250039.0, 2650063.0], [250020.0, 2650032.0]])
    back = np.column_stack(truth.apply(*mis.apply(*pts.T)))
    assert np.allclose(back, pts, atol=1e-7)
    inv = doc["decomposition"]
    assert inv["scale_x"] != pytest.approx(inv["scale_y"], abs=1e-4)
    assert mis.apply(*centre) == pytest.approx((centre[0] + 1.5, centre[1] - 2.0))


def test_large_rotation_and_shift_stay_within_the_asked_bounds():
    for seed in range(30):
        p = random_scene_params(seed, rotation_max=30.0, shift_max=3.0)
        m = misalignment(p, (250020.0, 2650020.0))
        d = m.decompose()
        assert abs(d["rotation_deg"]) <= 30.0
        shift = np.hypot(*(np.array(m.apply(250020.0, 2650020.0)) - (250020.0, 2650020.0)))
        assert 1.5 - 1e-9 <= shift <= 3.0 + 1e-9
        assert abs(d["scale_x"] - d["scale_y"]) <= 2 * p.scale_max_ppm * 1e-6 + 2e-3


def test_a_thirty_degree_scene_builds_and_its_truth_holds(tmp_path):
    params = _small(3, "four_way", rotation_deg=30.0, shift=(2.1, -2.1))
    paths = generate_scene(str(tmp_path), params)
    truth, _, _ = read_transform_json(paths["truth"])
    assert truth.decompose()["rotation_deg"] == pytest.approx(-30.0, abs=0.2)
    las = laspy.read(paths["pointcloud"])
    tx, ty = truth.apply(np.asarray(las.x), np.asarray(las.y))
    assert tx.min() >= params.origin[0] - 1e-3 and ty.max() <= params.origin[1] + 34.0 + 1e-3


def test_sensor_styles_reach_the_files(tmp_path):
    """8-bit intensity, JPEG and a second pass show in what is written."""
    style = draw_style(1)
    seed = next(s for s in range(200) if draw_style(s).lidar.intensity_bits == 8
                and draw_style(s).lidar.passes == 2)
    paths = generate_scene(str(tmp_path), _small(seed, "straight"))
    las = laspy.read(paths["pointcloud"])
    assert las.intensity.max() <= 255 and las.intensity.max() > 100
    scene = json.loads(Path(paths["scene"]).read_text())
    assert scene["pointcloud"]["passes"] == 2
    assert asdict(style) != asdict(draw_style(seed))


def test_a_styled_ortho_joins_its_tiles_without_seams(tmp_path):
    """JPEG, blur, exposure and another sun still give one image whatever the tiling."""
    from dataclasses import replace

    from semantic_registration.core.synthetic.ortho import render_ortho

    style = draw_style(2, "four_way")
    style = replace(style, ortho=replace(style.ortho, jpeg_quality=60, blur_px=1.2, gain=1.1,
                                         sun_azimuth=300.0, sun_elevation=30.0))
    lay = make_layout(2, 30.0, style=style, depth=30.0)
    one = render_ortho(lay, tmp_path / "one.tif", cell=0.05, seed=2, tile=4096)
    many = render_ortho(lay, tmp_path / "many.tif", cell=0.05, seed=2, tile=300)
    assert one == many
    a = gdal.Open(str(tmp_path / "one.tif")).ReadAsArray()
    b = gdal.Open(str(tmp_path / "many.tif")).ReadAsArray()
    assert np.array_equal(a, b)
    plain = render_ortho(lay, tmp_path / "plain.tif", cell=0.05, seed=2)
    assert plain == one
    styled = gdal.Open(str(tmp_path / "plain.tif")).ReadAsArray()
    assert np.array_equal(styled, a)      # the style lives in the layout, not the call


def test_a_worn_marking_keeps_its_whole_truth_but_loses_paint():
    from dataclasses import replace

    from semantic_registration.core.raster_io import Grid
    from semantic_registration.core.synthetic.paint import paint_rasters

    style = draw_style(6, "straight")
    style = replace(style, markings=replace(style.markings, missing=1.0, contrast_min=0.3))
    lay = make_layout(6, 40.0, style=style, depth=40.0)
    worn = [m for m in lay.markings if m.missing is not None]
    assert len(worn) > 0.8 * len(lay.markings)
    assert all(m.painted.area < m.geometry.area for m in worn)
    m = max(worn, key=lambda m: m.geometry.area - m.painted.area)
    gone = m.geometry.difference(m.painted)
    grid = Grid.covering(m.geometry.bounds, 0.02)
    cover, colour = paint_rasters(lay, grid)
    from semantic_registration.core.geom_raster import burn
    hole = burn(grid, [(gone.buffer(-0.03), 1)]).astype(bool)
    kept = burn(grid, [(m.painted.buffer(-0.03), 1)]).astype(bool)
    assert hole.any() and kept.any()
    assert not colour[hole].any()             # no paint where the piece is gone
    assert cover[kept].max() <= 1.0 and cover[kept].mean() > 0.05
    assert all(0.3 <= x.contrast <= 1.0 for x in lay.markings)


def test_unclassed_paint_is_in_both_sensors_and_out_of_the_truth(tmp_path):
    params = _small(2, "parking_lot")
    paths = generate_scene(str(tmp_path), params)
    stalls = [g for g, a in _names(paths["other_paint"]) if a["kind"] == "parking_stall"]
    assert stalls and all(a["class_id"] == 0 for _, a in _names(paths["other_paint"]))
    truth = _names(paths["markings"])
    assert not any(g.intersects(stalls[0].buffer(-0.01)) and a["kind"] == "parking_stall"
                   for g, a in truth)
    # the LiDAR sees the stall lines: brighter ground points on them than beside them
    las = laspy.read(paths["pointcloud"])
    truth_t, _, _ = read_transform_json(paths["truth"])
    x, y = truth_t.apply(np.asarray(las.x), np.asarray(las.y))
    ground = np.asarray(las.truth_class) == 2
    import shapely
    on = shapely.contains_xy(stalls[0], x, y) & ground
    near = shapely.contains_xy(stalls[0].buffer(0.4).difference(stalls[0].buffer(0.1)), x, y)
    near &= ground
    assert on.sum() > 20 and np.median(las.intensity[on]) > 1.5 * np.median(las.intensity[near])
