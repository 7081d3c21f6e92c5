"""Stage 2, onnx method, on two models in tests/data.

tiny_yoloseg.onnx: a hand-built graph with the YOLO-seg I/O whose outputs follow from the
input by rule (see make_tiny_yoloseg.py): class 'zebra' = red pixels over the whole tile,
'stop' = green pixels in tile rows 0–480, 'other' = blue, plus a duplicate 'zebra' anchor
that NMS must remove. Exact checks of decoding, NMS, stitching and the class map.

yolo11n_seg.onnx: a real Ultralytics YOLO11n-seg export (see make_yolo11n_seg.py), checked
against what its raw outputs imply, across tile seams, through a class map, and edited into
wrong signatures."""
import ast
import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import onnx
import pytest
import shapely

from semantic_registration.core.classes import BY_ID, CLASSES, class_id
from semantic_registration.core.errors import InputError, ModelError
from semantic_registration.core.raster_io import Grid, RasterWriter, crs_wkt, open_raster
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.segment.class_map import resolve_class_map
from semantic_registration.core.segment.onnx_model import YoloSegModel
from semantic_registration.core.segment.onnx_segmenter import OnnxSegmenter
from semantic_registration.core.segment.source import open_source
from semantic_registration.core.segment.yolo_decode import decode
from semantic_registration.core.vector_io import read_layer

DATA = Path(__file__).resolve().parents[1] / "data"
MODEL = str(DATA / "tiny_yoloseg.onnx")
NAMES = {0: "zebra", 1: "stop", 2: "other"}


def _builder():
    spec = importlib.util.spec_from_file_location("make_tiny_yoloseg",
                                                  DATA / "make_tiny_yoloseg.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _image(red=(), green=(), blue=(), level=255):
    """A 640 × 640 RGB image, grey 40, with rectangles (r0, r1, c0, c1) in one channel."""
    img = np.full((640, 640, 3), 40, np.uint8)
    for channel, boxes in enumerate((red, green, blue)):
        for r0, r1, c0, c1 in boxes:
            img[r0:r1, c0:c1, channel] = level
    return img


def _implied_mask(img, channel, rows=(0, 640)):
    """The mask the outputs define, computed here independently of the decoder: prototype
    8 × (4×4 mean − 0.5) resized bilinearly to the input (half-pixel centres), > 0, in the box."""
    proto = 8 * (img[..., channel].astype(np.float32).reshape(160, 4, 160, 4).mean((1, 3))
                 / 255 - 0.5)
    mask = cv2.resize(proto, (640, 640), interpolation=cv2.INTER_LINEAR) > 0
    mask[:rows[0]] = mask[rows[1]:] = False
    return mask


def _full_mask(det):
    mask = np.zeros((640, 640), bool)
    c0, r0, c1, r1 = det.box
    mask[r0:r1, c0:c1] = det.mask
    return mask


@pytest.fixture(scope="module")
def model():
    return YoloSegModel(MODEL)


@pytest.fixture
def class_map(tmp_path):
    path = tmp_path / "map.json"
    path.write_text(json.dumps({"zebra": "pedestrian_crossing", "stop": "stop_line",
                                "other": None}))
    return str(path)


def test_the_model_reads_as_a_yolo_seg_export(model):
    assert model.names == NAMES and model.imgsz == 640 and model.fixed


def test_decoded_masks_are_what_the_outputs_imply(model):
    img = _image(red=[(100, 200, 52, 300)], green=[(400, 560, 100, 200)])
    found = decode(*model.run(img), conf=0.25, iou=0.5, size=(640, 640))
    assert sorted(d.label for d in found) == [0, 1]      # NMS removed the duplicate zebra
    zebra, stop = sorted(found, key=lambda d: d.label)
    assert zebra.score == pytest.approx(1 / (1 + np.exp(-10)), abs=1e-4)
    assert np.array_equal(_full_mask(zebra), _implied_mask(img, 0))
    assert np.array_equal(_full_mask(stop), _implied_mask(img, 1, rows=(0, 480)))  # its box
    # bilinear upsampling rounds the rectangle's corners off, and nothing else
    assert (_full_mask(zebra) != (img[..., 0] > 128)).sum() == 4


def test_nms_and_confidence_thresholds(model):
    outputs = model.run(_image(red=[(100, 200, 52, 300)]))
    assert [d.label for d in decode(*outputs, conf=0.25, iou=1.0, size=(640, 640))] == [0, 0]
    dim = model.run(_image(red=[(100, 200, 52, 300)], level=100))   # score sigmoid(-2.2)
    assert decode(*dim, conf=0.25, iou=0.5, size=(640, 640)) == []
    assert len(decode(*dim, conf=0.05, iou=0.5, size=(640, 640))) == 1


@pytest.fixture
def seam_raster(tmp_path):
    """1100 × 900 px: a red bar across tile seams, a green block, a blue block."""
    grid = Grid(1000.0, 2000.0, 0.05, 0.05, 1100, 900, crs_wkt("EPSG:3826"))
    img = np.full((3, 900, 1100), 60, np.uint8)
    img[0, 300:340, 100:1000] = 230
    img[1, 600:700, 200:300] = 230
    img[2, 100:200, 700:800] = 230
    path = tmp_path / "in.tif"
    with RasterWriter(path, grid, bands=3) as out:
        out.write(img)
    return str(path), img


def test_tiles_are_stitched_across_seams(seam_raster, class_map, tmp_path):
    path, img = seam_raster
    summary = segment_markings(path, str(tmp_path / "sem.tif"), str(tmp_path / "m.gpkg"),
                               method="onnx", model=MODEL, class_map=class_map)
    assert summary["windows"] == 6       # 640 px tiles, 160 px overlap: 480 px cores
    sem = open_raster(str(tmp_path / "sem.tif")).ReadAsArray()
    # masks are drawn at stride 4 and each tile sits on its own canvas: edges may move 2 px
    near = np.ones((5, 5), np.uint8)
    for name, channel in (("pedestrian_crossing", 0), ("stop_line", 1)):
        found, painted = sem == class_id(name), (img[channel] > 128).astype(np.uint8)
        assert not (found & ~(cv2.dilate(painted, near) > 0)).any()
        assert found[cv2.erode(painted, near) > 0].all()  # whole, across both seams
    assert not (sem[img[2] > 128]).any()                  # 'other' maps to nothing
    rows, wkt = read_layer(str(tmp_path / "m.gpkg"))
    assert sorted(a["class_name"] for _, a in rows) == ["pedestrian_crossing", "stop_line"]
    poly = next(shapely.from_wkb(g) for g, a in rows if a["class_name"] == "pedestrian_crossing")
    assert len(getattr(poly, "geoms", [poly])) == 1      # one piece, though cut by 2 seams
    assert poly.area == pytest.approx(900 * 40 * 0.05 ** 2, rel=0.02)
    assert poly.bounds == pytest.approx((1005.0, 1983.0, 1050.0, 1985.0), abs=0.11)
    assert "TWD97" in wkt


def test_class_map_by_id_and_default_names(model, tmp_path):
    path = tmp_path / "ids.json"
    path.write_text(json.dumps({"0": 5, "2": "speed_limit_text"}))
    assert resolve_class_map(NAMES, str(path)) == {0: 5, 2: 13}
    assert resolve_class_map({0: "stop_line", 1: "tree"}) == {0: class_id("stop_line")}
    with pytest.raises(ModelError, match="give a class map"):
        resolve_class_map(NAMES, None, MODEL)


@pytest.mark.parametrize("doc, message", [({"zebra": "zebra_crossing"}, "not a class"),
                                          ({"lion": "stop_line"}, "not a label"),
                                          (["zebra"], "JSON object")])
def test_bad_class_maps(doc, message, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=message):
        resolve_class_map(NAMES, str(path), MODEL)


@pytest.mark.parametrize("variant, message", [
    ({"input_name": "input"}, r"inputs 'input' \[1, 3, 640, 640\]; expected one input 'images'"),
    ({"channels": 1}, r"inputs 'images' \[1, 1, 640, 640\]"),
    ({"output_names": ("out0", "out1")}, r"outputs 'out0'.*expected"),
    ({"protos": False}, r"outputs 'output0' \[1, 39, 8400\]; expected")])
def test_models_with_the_wrong_signature_are_refused(variant, message, tmp_path):
    path = tmp_path / "bad.onnx"
    onnx.save(_builder().build(**variant), str(path))
    with pytest.raises(ModelError, match=message) as err:
        YoloSegModel(path)
    assert str(path) in str(err.value)


def test_missing_and_unreadable_models(tmp_path, seam_raster):
    with pytest.raises(InputError, match="does not exist"):
        YoloSegModel(tmp_path / "none.onnx")
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(ModelError, match="cannot be loaded"):
        YoloSegModel(junk)
    with pytest.raises(InputError, match="needs a model"):
        segment_markings(seam_raster[0], str(tmp_path / "o.tif"), method="onnx")


# --- a real Ultralytics YOLO11n-seg export: tests/data/yolo11n_seg.onnx -----------------------
# Built from yolo11n-seg.yaml and trained for minutes on synthetic tiles (make_yolo11n_seg.py);
# its labels are the plugin's class names (index = class id − 1).

YOLO11 = str(DATA / "yolo11n_seg.onnx")
TILE = (180, 480, 640, 640)        # a window of the test scene across its crossroads


@pytest.fixture(scope="module")
def yolo11():
    return YoloSegModel(YOLO11)


@pytest.fixture(scope="module")
def scene_window(test_scene):
    """(source, planes, valid, rgb) of TILE; rgb read with GDAL, apart from the segmenter."""
    source = open_source(test_scene["ortho"])
    planes, valid = source.read(*TILE)
    c0, r0, cols, rows = TILE
    rgb = open_raster(test_scene["ortho"]).ReadAsArray(c0, r0, cols, rows)[:3]
    return source, planes, valid, np.ascontiguousarray(rgb.transpose(1, 2, 0))


def _implied_instances(out0, out1, conf, iou):
    """(label, score, probability 640 × 640, in-box mask) of each instance the raw outputs
    imply, best first, computed here without the decoder: best class score ≥ conf; greedy
    NMS per class on the xywh boxes; the sigmoid of coefficients · prototypes resized
    bilinearly to the input (logits resized, as Ultralytics' own predict does: resizing
    probabilities instead moves the edges of small masks by up to a prototype pixel); a
    pixel is in the box if it overlaps it."""
    preds = out0.T.astype(np.float64)
    nc = preds.shape[1] - 4 - 32
    label, score = preds[:, 4:4 + nc].argmax(1), preds[:, 4:4 + nc].max(1)
    x0, y0 = preds[:, 0] - preds[:, 2] / 2, preds[:, 1] - preds[:, 3] / 2
    x1, y1 = x0 + preds[:, 2], y0 + preds[:, 3]
    area = (x1 - x0) * (y1 - y0)
    kept = []
    for i in np.argsort(-score):
        if score[i] < conf:
            break
        inter = [max(0, min(x1[i], x1[j]) - max(x0[i], x0[j])) *
                 max(0, min(y1[i], y1[j]) - max(y0[i], y0[j])) for j in kept]
        if all(label[j] != label[i] or a / (area[i] + area[j] - a) <= iou
               for j, a in zip(kept, inter)):
            kept.append(i)
    protos = out1.reshape(32, -1).astype(np.float64)
    out = []
    for i in kept:
        logits = (preds[i, 4 + nc:] @ protos).reshape(out1.shape[1:]).astype(np.float32)
        prob = 1 / (1 + np.exp(-cv2.resize(logits, (640, 640), interpolation=cv2.INTER_LINEAR)))
        inside = np.zeros((640, 640), bool)
        inside[max(0, int(np.floor(y0[i]))):int(np.ceil(y1[i])),
               max(0, int(np.floor(x0[i]))):int(np.ceil(x1[i]))] = True
        out.append((int(label[i]), float(score[i]), prob, inside))
    return out


def test_the_yolo11_export_has_the_signature_we_decode(yolo11):
    assert yolo11.names == {c.id - 1: c.name for c in CLASSES}
    assert yolo11.imgsz == 640 and yolo11.fixed
    shapes = {o.name: o.shape for o in yolo11.session.get_outputs()}
    assert shapes == {"output0": [1, 4 + 13 + 32, 8400], "output1": [1, 32, 160, 160]}
    meta = yolo11.session.get_modelmeta().custom_metadata_map
    assert isinstance(ast.literal_eval(meta["names"]), dict) and meta["task"] == "segment"


def test_segmenter_masks_are_what_the_yolo11_outputs_imply(scene_window):
    source, planes, valid, rgb = scene_window
    seg = OnnxSegmenter(YOLO11, None, source)
    classes, instances, table = seg(planes, valid)
    implied = _implied_instances(*seg.model.run(rgb), conf=0.25, iou=0.5)
    assert len(implied) >= 5
    # painted in ascending score: instance k of the table is the k-th weakest
    assert [t[0] for t in table.values()] == [lab + 1 for lab, *_ in reversed(implied)]
    assert [t[1] for t in table.values()] == [round(s, 3) for _, s, *_ in reversed(implied)]
    expected, expected_ids = np.zeros((640, 640), np.uint8), np.zeros((640, 640), np.int32)
    near_half = np.zeros((640, 640), bool)
    for k, (lab, _, prob, inside) in enumerate(reversed(implied), start=1):
        expected[inside & (prob > 0.5)] = lab + 1
        expected_ids[inside & (prob > 0.5)] = k
        near_half |= inside & (np.abs(prob - 0.5) < 0.01)
    differ = (classes != expected) | (instances != expected_ids)
    # the decoder samples with cv2.remap, here cv2.resize: rounding may differ at the 0.5 level
    assert not (differ & ~near_half).any()
    assert differ.sum() <= 0.001 * (expected > 0).sum()


def _seam_band(shape, core, width=24):
    """Pixels within `width` of a seam between `core` px window cores."""
    rows, cols = np.indices(shape)
    return ((cols % core < width) | (cols % core >= core - width)) & (cols >= width) | \
        ((rows % core < width) | (rows % core >= core - width)) & (rows >= width)


def test_yolo11_tiles_are_stitched_across_seams(test_scene, tmp_path):
    """Cores of 480 px (the default) and of 384 px put the seams in different places; a
    wrongly stitched tiling would differ from the other along its own seams."""
    runs = {}
    for core in (480, 384):
        sem, gpkg = str(tmp_path / f"s{core}.tif"), str(tmp_path / f"m{core}.gpkg")
        summary = segment_markings(test_scene["ortho"], sem, gpkg, method="onnx",
                                   model=YOLO11, overlap=640 - core)
        polygons = [(a["class_id"], shapely.from_wkb(g)) for g, a in read_layer(gpkg)[0]]
        runs[core] = (open_raster(sem).ReadAsArray(), polygons, summary["windows"])
    (sem_a, poly_a, n_a), (sem_b, poly_b, n_b) = runs[480], runs[384]
    assert (n_a, n_b) == (12, 15)
    found_a, found_b = sem_a > 0, sem_b > 0
    # the weakly trained model flips a few stripes with the context; the labels agree
    assert (found_a & found_b).sum() > 0.75 * (found_a | found_b).sum()
    assert (sem_a == sem_b)[found_a & found_b].mean() > 0.99
    differ = found_a ^ found_b
    for core in (480, 384):
        band = _seam_band(sem_a.shape, core)
        assert differ[band].mean() < 1.5 * differ.mean()    # no worse along the seams
    x0, dx, _, y0, _, dy = open_raster(test_scene["ortho"]).GetGeoTransform()
    seams = [shapely.LineString([(x0 + c * dx, y0), (x0 + c * dx, y0 + 1600 * dy)])
             for c in (480, 960)] + \
            [shapely.LineString([(x0, y0 + r * dy), (x0 + 1000 * dx, y0 + r * dy)])
             for r in (480, 960, 1440)]
    cut = [(cid, p) for cid, p in poly_a if any(p.intersects(s) for s in seams)]
    assert len(cut) >= 5
    # a marking left in two pieces would match its whole self at IoU 0.5 at best
    for cid, p in cut:
        best = max((q.intersection(p).area / q.union(p).area for c, q in poly_b
                    if c == cid and q.intersects(p)), default=0.0)
        assert best > 0.55, (cid, p.bounds)


def test_yolo11_labels_go_through_the_class_map(scene_window, tmp_path):
    source, planes, valid, _ = scene_window
    default = OnnxSegmenter(YOLO11, None, source)(planes, valid)[0]
    present = [c for c in np.unique(default) if c]
    assert len(present) >= 2
    a, b = (BY_ID[int(c)].name for c in present[:2])
    swap = tmp_path / "swap.json"
    swap.write_text(json.dumps({**{c.name: c.name for c in CLASSES}, a: b, b: a}))
    swapped = OnnxSegmenter(YOLO11, str(swap), source)(planes, valid)[0]
    lut = np.arange(256, dtype=np.uint8)
    lut[[class_id(a), class_id(b)]] = class_id(b), class_id(a)
    assert np.array_equal(swapped, lut[default])
    only = tmp_path / "only.json"                 # labels it does not name are dropped
    only.write_text(json.dumps({a: a}))
    kept = OnnxSegmenter(YOLO11, str(only), source)(planes, valid)[0]
    assert set(np.unique(kept)) == {0, class_id(a)}
    assert kept[default == class_id(a)].all()     # what hid part of it is gone


def _edited_yolo11(tmp_path, edit):
    model = onnx.load(YOLO11)
    edit(model)
    path = tmp_path / "edited.onnx"
    onnx.save(model, str(path))
    return path


def _rename_input(model):
    model.graph.input[0].name = "input"
    for node in model.graph.node:
        node.input[:] = ["input" if n == "images" else n for n in node.input]


def _five_names(model):
    entry = next(e for e in model.metadata_props if e.key == "names")
    entry.value = str({i: f"class{i}" for i in range(5)})


@pytest.mark.parametrize("edit, message", [
    (_rename_input, r"inputs 'input' \[1, 3, 640, 640\]; expected one input 'images'"),
    (lambda m: m.graph.output.pop(), r"outputs 'output0' \[1, 49, 8400\]; expected"),
    (_five_names, r"output0 has 49 rows but its 5 class names need 4 \+ 5 \+ 32")])
def test_an_edited_yolo11_export_is_refused(edit, message, tmp_path):
    path = _edited_yolo11(tmp_path, edit)
    with pytest.raises(ModelError, match=message) as err:
        YoloSegModel(path)
    assert str(path) in str(err.value)
