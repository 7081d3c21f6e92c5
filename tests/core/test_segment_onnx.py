"""Stage 2, onnx method, on tests/data/tiny_yoloseg.onnx: a hand-built graph with the
YOLO-seg I/O whose outputs follow from the input by rule (see make_tiny_yoloseg.py): class
'zebra' = red pixels over the whole tile, 'stop' = green pixels in tile rows 0–480,
'other' = blue, plus a duplicate 'zebra' anchor that NMS must remove."""
import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import onnx
import pytest
import shapely

from semantic_registration.core.classes import class_id
from semantic_registration.core.errors import InputError, ModelError
from semantic_registration.core.raster_io import Grid, RasterWriter, crs_wkt, open_raster
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.segment.class_map import resolve_class_map
from semantic_registration.core.segment.onnx_model import YoloSegModel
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
