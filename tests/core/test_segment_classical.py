"""Stage 2, classical method: per-class IoU against the synthetic truth on both sensors,
background false positives, window seams, and the zebra crossing of the IGN Montpellier ortho.

IoU is counted where the sensor sees the ground: off roofs, cars and crowns in the ortho,
on cells with data in the intensity raster (whose truth is moved into point-cloud
coordinates by the scene's misalignment)."""
import json
import math

import cv2
import numpy as np

import pytest
import shapely
from shapely import affinity

from semantic_registration.core.classes import class_id
from semantic_registration.core.geom_raster import burn
from semantic_registration.core.raster_io import Grid, open_raster, raster_grid
from semantic_registration.core.rasterize import rasterize_pointcloud
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.segment.classical import FLECK_REACH
from semantic_registration.core.segment.colour import not_paint, paint_hue
from semantic_registration.core.rasterize.enhance import max_filter
from semantic_registration.core.segment.extract import (log_contrast, paint_mask, se_pixels,
                                                        undo_max_filter)
from semantic_registration.core.segment.source import open_source
from semantic_registration.core.synthetic.layout import DEPTH, make_layout
from semantic_registration.core.synthetic.ortho import covered_area
from semantic_registration.core.synthetic.scene import (SceneParams, generate_scene,
                                                        random_scene_params)
from semantic_registration.core.vector_io import read_layer


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """A 40 m test scene at 4 cm with a denser drive than the session's, and its intensity."""
    folder = tmp_path_factory.mktemp("segment_scene")
    paths = generate_scene(str(folder), SceneParams.test(seed=5, density=1200))
    paths["intensity"] = str(folder / "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"])
    return paths


def _evaluate(scene, sensor, tmp_path, **kw):
    """({class name: IoU}, false-positive share, predicted classes) of one run."""
    raster = scene[sensor]
    out = str(tmp_path / f"{sensor}.tif")
    segment_markings(raster, out, **kw)
    pred = open_raster(out).ReadAsArray()
    grid = raster_grid(raster)
    _, valid = open_source(raster).read(0, 0, grid.width, grid.height)
    with open(scene["scene"], encoding="utf-8") as fh:
        doc = json.load(fh)
    rows, _ = read_layer(scene["markings"])
    items = [(shapely.from_wkb(g), a["class_id"]) for g, a in rows]
    seen = valid
    if sensor == "intensity":
        m = doc["misalignment"]
        items = [(affinity.affine_transform(g, [m[k] for k in "abcdef"]), c) for g, c in items]
    else:
        p = {k: tuple(v) if isinstance(v, list) else v for k, v in doc["params"].items()}
        params = SceneParams(**p)
        layout = make_layout(params.seed, params.length, params.origin, style=params.style(),
                             depth=params.width or DEPTH)
        seen = valid & (burn(grid, [(covered_area(layout, p["seed"]), 1)]) == 0)
    truth = burn(grid, items)
    iou = {}
    for name in ("pedestrian_crossing", "bicycle_crossing", "straight_right_arrow",
                 "left_right_arrow", "stop_line", "motorcycle_waiting_zone",
                 "speed_limit_text"):
        c = class_id(name)
        t, q = (truth == c) & seen, (pred == c) & seen
        iou[name] = (t & q).sum() / max((t | q).sum(), 1)
    # marks within 6 cm of a true one are its outline drawn fat (the IoU counts them): a false
    # positive lies farther out, on asphalt, kerbs or shadows
    reach = 2 * int(np.ceil(0.06 / grid.dx)) + 1
    near = cv2.dilate((truth > 0).astype(np.uint8), np.ones((reach, reach), np.uint8)) > 0
    fp = ((pred > 0) & ~near & valid).sum() / ((truth > 0) & seen).sum()
    return iou, fp, pred


def test_ortho_classes_match_the_truth(scene, tmp_path):
    iou, fp, _ = _evaluate(scene, "ortho", tmp_path)
    assert iou["pedestrian_crossing"] > 0.9 and iou["bicycle_crossing"] > 0.9
    assert iou["straight_right_arrow"] > 0.9 and iou["left_right_arrow"] > 0.9
    assert iou["stop_line"] > 0.7 and iou["motorcycle_waiting_zone"] > 0.6
    assert fp < 0.1


def test_intensity_classes_match_the_truth(scene, tmp_path):
    iou, fp, _ = _evaluate(scene, "intensity", tmp_path)
    assert iou["pedestrian_crossing"] > 0.7 and iou["bicycle_crossing"] > 0.65
    assert iou["motorcycle_waiting_zone"] > 0.4
    assert fp < 0.15


@pytest.fixture(scope="module")
def worn_scene(tmp_path_factory):
    """A randomized four-way junction (seed 3: east Asian continental crossings, paint worn to
    a quarter of its contrast on bright asphalt) and its intensity raster."""
    folder = tmp_path_factory.mktemp("worn_scene")
    paths = generate_scene(str(folder), SceneParams.test(seed=3, randomize=True,
                                                         layout="four_way", density=1200))
    paths["intensity"] = str(folder / "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"])
    return paths


def test_worn_crossings_of_a_randomized_scene_are_found_on_both_sensors(worn_scene, tmp_path):
    """The ortho's crossings stand 0.2-0.35 above the asphalt in log contrast, under the
    0.45 fresh paint needs (none was found before the levels followed the grain)."""
    assert _evaluate(worn_scene, "ortho", tmp_path)[0]["pedestrian_crossing"] > 0.35
    assert _evaluate(worn_scene, "intensity", tmp_path)[0]["pedestrian_crossing"] > 0.8


@pytest.fixture(scope="module")
def narrow_scene(tmp_path_factory):
    """A randomized narrow street at 2 cm (seed 3003: a 2.6 m "80" in a 2.8 m lane, 4 m
    before a stop line across half the road; no other paint) and its intensity raster."""
    folder = tmp_path_factory.mktemp("narrow_scene")
    paths = generate_scene(str(folder), SceneParams.test(seed=3003, randomize=True,
                                                         layout="narrow", cell=0.02,
                                                         density=500))
    paths["intensity"] = str(folder / "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"])
    return paths


def test_a_narrow_street_s_stop_line_and_speed_limit_are_found_in_intensity(narrow_scene,
                                                                            tmp_path):
    """The stop line is shorter than a lane and has no lane line running into it: the
    number in its lane is its road context (nothing was found before: too few markings to
    register on)."""
    iou = _evaluate(narrow_scene, "intensity", tmp_path)[0]
    assert iou["stop_line"] > 0.8 and iou["speed_limit_text"] > 0.4


@pytest.mark.parametrize("seed", [1004, 1039])
def test_a_narrow_street_s_stop_line_and_speed_limit_are_found_in_the_ortho(seed, tmp_path):
    """Randomized narrow streets whose number and stop line are the only paint: in 1004 the
    stop line is clear but the number's worn digits, half under a crown, stand under the
    floor characters need; in 1039 the digits are clear (no two make a row: one is broken
    by a shadow) but the worn stop line is fainter than paint alone must be. Each vouches for
    the other (nothing was found before: too few markings to register on)."""
    paths = generate_scene(str(tmp_path / "scene"), random_scene_params(
        seed, layout="narrow", rotation_max=30.0, shift_max=3.0))
    iou = _evaluate(paths, "ortho", tmp_path)[0]
    assert iou["stop_line"] > 0.8 and iou["speed_limit_text"] > 0.25


def test_window_seams_do_not_change_the_result(scene, tmp_path):
    """Small windows (many seams through the crossings) give the result of one big window,
    and a crossing cut by seams still comes out as one polygon."""
    whole = tmp_path / "whole.gpkg"
    tiled = tmp_path / "tiled.gpkg"
    segment_markings(scene["ortho"], str(tmp_path / "whole.tif"), str(whole))
    summary = segment_markings(scene["ortho"], str(tmp_path / "tiled.tif"), str(tiled),
                               tile=700, overlap=400)
    assert summary["windows"] >= 6
    a = open_raster(str(tmp_path / "whole.tif")).ReadAsArray()
    b = open_raster(str(tmp_path / "tiled.tif")).ReadAsArray()
    painted = (a > 0) | (b > 0)
    assert (a[painted] == b[painted]).mean() > 0.98
    crossings = [[r for r in read_layer(path)[0] if r[1]["class_name"] == "pedestrian_crossing"]
                 for path in (whole, tiled)]
    assert len(crossings[1]) == len(crossings[0]) >= 3


def test_ign_zebra_crossing_is_found(realdata, tmp_path):
    """The zebra crossing in the lower-left corner of the 0.2 m IGN ortho."""
    out = tmp_path / "ign.tif"
    segment_markings(str(realdata / "test_data_rgb.tif"), str(out))
    pred = open_raster(str(out)).ReadAsArray()
    corner = pred[200:, :60]
    assert (corner == class_id("pedestrian_crossing")).sum() >= 60
    elsewhere = pred.copy()
    elsewhere[200:, :60] = 0
    assert (elsewhere == class_id("pedestrian_crossing")).sum() < 30


def _shaded_road(size=300):
    """A 6 m square of asphalt at 2 cm crossed by a 1.2 m wide shadow (a trunk's: lit by the
    blue sky only)."""
    planes = np.empty((3, size, size), np.float32)
    planes[:] = np.array([100.0, 102.0, 106.0])[:, None, None]
    shade = np.zeros((size, size), bool)
    shade[:, 100:160] = True
    return planes, shade


def _shade(planes, shade):
    planes[:, shade] *= np.array([0.39, 0.43, 0.51], np.float32)[:, None]


def test_sun_flecks_are_no_paint_but_paint_in_and_beside_shade_is():
    """A neutral fleck of sun in a shadow passes the top-hat like paint; its tint, warmer
    than the shaded road around it (not the sunlit road farther off), tells it apart. A
    line crossing the shadow stays paint in it and in the sun, right up to its hard edges
    (warm against the shade too, but brighter than any sunlit road)."""
    rng = np.random.default_rng(1)
    planes, shade = _shaded_road()
    planes[:, 200:206, 20:280] = np.array([230.0, 230.0, 226.0])[:, None, None]
    _shade(planes, shade)
    yy, xx = np.mgrid[:300, :300]
    fleck = (yy - 80) ** 2 + (xx - 130) ** 2 <= 10 ** 2
    planes[:, fleck] = np.array([100.0, 102.0, 106.0])[:, None]
    planes += rng.normal(0, 1.5, planes.shape).astype(np.float32)
    valid = np.ones((300, 300), bool)
    hue = paint_hue(planes)
    reach = int(round(FLECK_REACH / 0.02))
    mask = paint_mask(planes, valid, 0.02, lambda road: not_paint(planes, hue, reach, road),
                      open_edges=True)[0]
    assert mask[fleck].mean() < 0.1
    line = np.zeros((300, 300), bool)
    line[201:205, 30:270] = True
    assert mask[line & shade].mean() > 0.9
    assert mask[201:205, 30:100].mean() > 0.95 and mask[201:205, 160:270].mean() > 0.95


def test_worn_paint_on_fine_asphalt_is_found_against_the_grain():
    """Paint worn to a third of its contrast (a log ratio of 0.38, under the 0.45 fresh paint
    seeds need) is found where the asphalt's grain is fine, and the grain itself is not."""
    rng = np.random.default_rng(2)
    planes = np.full((3, 200, 300), 100.0, np.float32)
    planes[:, 95:103, 20:280] *= np.float32(np.exp(0.38))          # a 0.16 m line, 5.2 m
    planes += rng.normal(0, 2.0, planes.shape).astype(np.float32)
    valid = np.ones((200, 300), bool)

    def mask(relative):
        return paint_mask(planes, valid, 0.02, lambda road: np.zeros_like(road),
                          relative=relative)[0]
    assert mask(False)[96:102, 30:270].mean() < 0.5
    found = mask(True)
    assert found[96:102, 30:270].mean() > 0.95
    assert found[:80].mean() < 0.001 and found[120:].mean() < 0.001


def test_a_strip_along_the_raster_edge_is_its_own_background():
    """A roof strip behind a dark groove, narrower than the top-hat's square, at the raster's
    edge: seen as a bright band unless beyond the edge counts as nodata (open_edges)."""
    bright = np.full((200, 200), 150.0, np.float32)
    bright[:, 175:181] = 60.0                 # the groove; the strip is the last 19 columns
    valid = np.ones(bright.shape, bool)
    se = se_pixels(0.02)
    assert se // 2 > 19
    closed = log_contrast(bright, valid, se, 0.02)
    opened = log_contrast(bright, valid, se, 0.02, open_edges=True)
    assert closed[:, 185:].mean() > 0.6
    assert np.abs(opened[:, 185:]).max() < 0.05
    assert np.abs(opened[:, :170] - closed[:, :170]).max() < 1e-6   # inside: as before


def test_a_worn_arrow_along_a_shadow_edge_is_kept_by_its_shape():
    """A worn arrow whose lower half lies in shade: against the sunlit road beside it the
    paint is only 1.3 times as bright, under the contrast a white part needs, but its shape
    is an arrow's (with a lane line for context) and it is kept."""
    from semantic_registration.core.segment.classical import ClassicalSegmenter

    size = (250, 450)                                    # 5 × 9 m at 2 cm
    planes = np.full((3,) + size, 100.0, np.float32)
    planes[:, 125:, :] = 60.0                            # the shade's edge along the arrow
    paint = np.zeros(size, np.uint8)
    shaft, head = [(50, 118), (315, 132)], [(315, 102), (315, 148), (400, 125)]
    cv2.rectangle(paint, *shaft, 1, -1)
    cv2.fillPoly(paint, [np.array(head, np.int32)], 1)
    planes[:, paint > 0] = 130.0
    planes[:, 40:48, 20:430] = 200.0                     # the lane line, 1.5 m off
    planes += np.random.default_rng(3).normal(0, 1.0, planes.shape).astype(np.float32)
    classes, _, _ = ClassicalSegmenter((0.02, 0.02))(planes, np.ones(size, bool))
    assert (classes[paint > 0] == class_id("straight_arrow")).mean() > 0.9


def _road_with_arrow(size=(250, 450)):
    """5 × 9 m of sunlit road at 2 cm with a lane line 1.5 m off an arrow's axis; the
    arrow's shaft and head masks (pointing east, 5 m long)."""
    planes = np.full((3,) + size, 100.0, np.float32)
    planes[:, 40:48, 20:430] = 220.0
    shaft, head = np.zeros(size, np.uint8), np.zeros(size, np.uint8)
    cv2.rectangle(shaft, (150, 118), (400, 132), 1, -1)
    cv2.fillPoly(head, [np.array([(400, 102), (400, 148), (475, 125)], np.int32)], 1)
    return planes, shaft > 0, head > 0


def _segment(planes, seed=3):
    from semantic_registration.core.segment.classical import ClassicalSegmenter

    planes = planes + np.random.default_rng(seed).normal(0, 1.0, planes.shape).astype(np.float32)
    return ClassicalSegmenter((0.02, 0.02))(planes, np.ones(planes.shape[1:], bool))[0]


def test_an_arrow_broken_at_its_head_by_a_shadow_edge_is_joined():
    """A shadow's soft edge leaves a gap of a few pixels between shaft and head: a bar and a
    triangle, no arrow each, one arrow together."""
    planes, shaft, head = _road_with_arrow((250, 500))
    planes[:, shaft | head] = 220.0
    planes[:, :, 397:401] = 100.0                        # the gap, 8 cm
    classes = _segment(planes)
    assert (classes[shaft | head] == class_id("straight_arrow")).mean() > 0.9


def test_a_white_car_at_an_arrow_s_tail_is_no_part_of_it():
    """A white car parked on an arrow's tail: its roof and bonnet are too wide to be paint,
    the strips between its windows pass the top-hat; cut off, the arrow keeps its class."""
    planes, shaft, head = _road_with_arrow((250, 500))
    planes[:, shaft | head] = 220.0
    planes[:, 80:170, 0:152] = 235.0                     # the car, 1.8 m wide, its bonnet 1 m
    planes[:, 90:160, 0:10] = 40.0                       # rear window
    planes[:, 90:160, 90:102] = 40.0                     # windscreen
    classes = _segment(planes)
    assert (classes[(shaft & (np.arange(500) > 165)) | head]
            == class_id("straight_arrow")).mean() > 0.9


@pytest.fixture(scope="module")
def coarse_scene(tmp_path_factory):
    """The test scene at 10 cm cells, as MLS users often rasterize (3 px maximum filter)."""
    folder = tmp_path_factory.mktemp("segment_coarse")
    paths = generate_scene(str(folder), SceneParams.test(seed=5, cell=0.10, density=1200))
    paths["intensity"] = str(folder / "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], paths["intensity"], reference=paths["ortho"])
    return paths


def test_crossings_hold_at_10_cm_cells(coarse_scene, tmp_path):
    """At 10 cm the maximum filter fattens a stripe by a whole line width and partly covered
    pixels another: both are undone, so stripes keep their painted width."""
    ortho, _, _ = _evaluate(coarse_scene, "ortho", tmp_path)
    intensity, fp, _ = _evaluate(coarse_scene, "intensity", tmp_path)
    # before: ortho crossings 0.81, stop line 0.26; intensity crossing 0.42
    assert ortho["pedestrian_crossing"] > 0.9 and ortho["bicycle_crossing"] > 0.9
    assert ortho["stop_line"] > 0.45
    assert intensity["pedestrian_crossing"] > 0.55
    assert fp < 0.15


def test_the_rasterizer_s_maximum_filter_is_recorded_and_undone(scene):
    """The intensity raster says which maximum filter made it; eroding by it gives a bar its
    width back (a 4-cell bar grown to 6 by a 3 px filter)."""
    assert open_source(scene["intensity"]).max_filter == 3
    assert open_source(scene["ortho"]).max_filter == 0
    plane = np.full((1, 20, 30), 10.0, np.float32)
    plane[0, 8:12, 5:25] = 100.0
    valid = np.ones((20, 30), bool)
    valid[:, 27:] = False                       # nodata neither erodes nor is eroded
    grown = max_filter(plane[0], 3)[None]
    restored = undo_max_filter(grown, valid, 3)
    assert ((grown[0] > 50).sum(axis=0)[10], (restored[0] > 50).sum(axis=0)[10]) == (6, 4)
    assert np.array_equal(restored[0, :, 27:], grown[0, :, 27:])


def test_partly_covered_pixels_do_not_fatten_a_line():
    """A 15 cm line on 10 cm cells, drawn at sub-pixel offsets: the mask is as wide as the
    paint (1 or 2 cells), not every cell the paint touches (2 or 3)."""
    cell = 0.10
    for offset in (0.0, 0.03, 0.05, 0.08):
        rows = np.arange(40) * cell
        cover = np.clip(np.minimum(rows + cell, 2.0 + offset + 0.15)
                        - np.maximum(rows, 2.0 + offset), 0, cell) / cell
        road = np.random.default_rng(1).normal(60.0, 1.0, (40, 80)).astype(np.float32)
        planes = (road + 140.0 * cover[:, None])[None].astype(np.float32)
        mask = paint_mask(planes, np.ones((40, 80), bool), cell,
                          lambda road: np.zeros_like(road))[0]
        width = mask[:, 40].sum()
        assert width * cell == pytest.approx(0.15, abs=0.051), offset


def _drawn(geoms, cell, size):
    """Intensity-like planes (1 band, noisy road at 60, paint at 200) with `geoms` (shapely,
    metres, y up from the bottom edge) burnt by pixel centres; and the paint mask."""
    grid = _grid(cell, size)
    paint = burn(grid, [(g, 1) for g in geoms]) > 0
    planes = np.where(paint, 200.0, 60.0)[None].astype(np.float32)
    planes += np.random.default_rng(0).normal(0, 2.0, planes.shape).astype(np.float32)
    return planes, paint


def _grid(cell, size):
    """The grid of `size` (width, height) metres at `cell`, its origin at the bottom left."""
    return Grid(0.0, size[1], cell, cell, int(round(size[0] / cell)), int(round(size[1] / cell)))


@pytest.mark.parametrize("cell", [0.02, 0.05, 0.10])
def test_a_turn_arrow_whose_branch_touches_the_lane_line_is_found(cell):
    """The branch of a straight+left arrow reaches the lane line beside it (drawn so, or
    merged at coarse cells): the line, longer than any arrow, is split off and the arrow
    keeps its class and its whole shaft (a split by width would cut heads from shafts)."""
    from semantic_registration.core.segment.classical import ClassicalSegmenter
    from semantic_registration.core.synthetic.shapes import straight_left_arrow

    arrow = affinity.translate(straight_left_arrow(5.0), 10.0, 2.0)
    line = shapely.box(1.0, 3.43, 24.0, 3.58)       # just touches the branch's tip
    assert arrow.intersects(line)
    planes, paint = _drawn([arrow, line], cell, (25.0, 5.0))
    classes = ClassicalSegmenter((cell, cell), "intensity")(planes,
                                                            np.ones(paint.shape, bool))[0]
    truth = burn(_grid(cell, (25.0, 5.0)), [(arrow, 1)]) > 0
    found = classes == class_id("straight_left_arrow")
    assert (found & truth).sum() / (found | truth).sum() > 0.75


@pytest.mark.parametrize("gap", [0.12, 0.18])
def test_a_worn_arrow_in_two_pieces_is_one_arrow(gap):
    """Paint worn off across the shaft leaves a tail bar and a head with a stub of shaft:
    neither is an arrow, together they are one, and both pieces take its class."""
    planes, shaft, head = _road_with_arrow((250, 500))
    planes[:, shaft | head] = 220.0
    cut = int(round(gap / 0.02))
    planes[:, :, 300:300 + cut] = 100.0
    classes = _segment(planes)
    paint = (shaft | head) & ~((np.arange(500) >= 300) & (np.arange(500) < 300 + cut))
    assert (classes[paint] == class_id("straight_arrow")).mean() > 0.9


def _arc(centre, radius, width, a0=-math.pi, a1=math.pi):
    """A band `width` m wide along the circle of `radius` about `centre`, between angles a0
    and a1 (radians)."""
    ring = shapely.Point(centre).buffer(radius + width / 2, 512).difference(
        shapely.Point(centre).buffer(radius - width / 2, 512))
    far = 4 * radius
    wedge = shapely.Polygon([centre] + [(centre[0] + far * math.cos(a), centre[1] +
                                         far * math.sin(a)) for a in np.linspace(a0, a1, 16)])
    return ring.intersection(wedge)


@pytest.mark.parametrize("cell", [0.02, 0.05])
def test_the_lines_of_a_curved_road_are_found_whole(cell):
    """A curved road's edge line (60 m radius), its double centre line (200 m) and a dashed
    lane line between: each continuous line bends more across the window than a line's
    rectangle allows, so it is cut into straight pieces that keep its class, and the
    dashes stay dashes."""
    from semantic_registration.core.segment.classical import ClassicalSegmenter

    size, inside = (24.0, 8.0), shapely.box(0.5, 0.0, 23.5, 8.0)
    edge = _arc((12.0, -58.5), 60.0, 0.15).intersection(inside)
    double = [_arc((12.0, -193.5), 200.0 + off, 0.15).intersection(inside)
              for off in (-0.135, 0.135)]
    step = 1.0 / 62.5               # 1 m of the dashes' circle: 3 m dashes, 5 m gaps
    dashes = [_arc((12.0, -58.5), 62.5, 0.15, math.pi / 2 + a, math.pi / 2 + a + 3 * step)
              for a in np.arange(-11, 9, 8) * step]
    planes, paint = _drawn([edge, *double, *dashes], cell, size)
    classes = ClassicalSegmenter((cell, cell), "intensity")(planes,
                                                            np.ones(paint.shape, bool))[0]
    grid = _grid(cell, size)
    for geoms, name in (([edge], "edge_line"), (double, "directional_restriction_line"),
                        (dashes, "dashed_lane")):
        truth = burn(grid, [(g, 1) for g in geoms]) > 0
        assert (classes[truth] == class_id(name)).mean() > 0.9, name
