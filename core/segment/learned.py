"""The shipped segmentation network: a small U-Net (models/markings_unet.onnx) on one window.

The network works at its own ground cell (metadata `cell`, 5 cm): a window is resampled to
it, labelled, and its class scores resampled back to the raster's cell before the argmax, so
a raster of 2–10 cm cells gives outlines finer than the network's pixels. Its input is
sensor-neutral: per band log(value / the raster's level), where the level is the median
brightness of the whole raster's valid pixels (so an 8- or 16-bit intensity scale, a gain
or an exposure shift is one constant), then the valid mask and a sensor flag (1 for an
intensity raster). `tools/train_segmenter.py` trains it on the randomized generator's scenes
through the same `model_input`, so training and use see the same numbers.
"""
import json
import math
import os

import cv2
import numpy as np

from ..classes import CLASSES
from ..errors import InputError, ModelError
from ..match.onnx_models import load_session, shipped_file
from .source import decimated

SHIPPED = "markings-unet"   # its entry in models/manifest.json
KIND = "semreg-markings-unet"
INPUT, OUTPUT = "image", "logits"
CHANNELS = 5               # three bands (an intensity raster's one, thrice), valid, sensor
LOG_CLIP = (-3.0, 3.0)
STRIDE = 16                # the network halves its grid four times
HALO_M = 6.0               # m of context around a window's core: the network's reach
MIN_AREA = 0.02            # m²: smaller pieces are specks (as the classical method's)
CORE = 1024                # network cells a side of a window's core (14 score planes each)
EXPECTED = (f"metadata semreg_model={KIND}, one input '{INPUT}' [N, {CHANNELS}, H, W] and "
            f"one output '{OUTPUT}' [N, {len(CLASSES) + 1}, H, W] (a model written by "
            f"tools/train_segmenter.py)")


def raster_level(source):
    """Median brightness of the raster's valid pixels, from a decimated read."""
    planes, valid = decimated(source)
    planes = planes.astype(np.float32)
    bright = planes.mean(axis=0)[valid.all(axis=0) & (planes.min(axis=0) > 0)]
    if bright.size == 0:
        raise InputError(f"raster {source.path} holds no valid pixel brighter than 0")
    return float(np.median(bright))


def model_input(planes, valid, level, sensor):
    """float32 (CHANNELS, rows, cols): the network's input for a window at any cell."""
    planes = planes[:3] if planes.shape[0] >= 3 else np.repeat(planes[:1], 3, axis=0)
    x = np.log(np.maximum(planes, 0.0) + 1.0) - np.float32(np.log(level + 1.0))
    x = np.clip(x, *LOG_CLIP).astype(np.float32)
    x[:, ~valid] = 0.0
    flag = np.full(valid.shape, 1.0 if sensor == "intensity" else 0.0, np.float32)
    return np.concatenate([x, valid[None].astype(np.float32), flag[None]])


def resample(image, shape):
    """(channels, rows, cols) resized to `shape` (rows, cols): area-averaged when shrinking,
    bilinear when growing."""
    rows, cols = shape
    if image.shape[1:] == (rows, cols):
        return image
    shrink = rows * cols < image.shape[1] * image.shape[2]
    how = cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
    # cv2 resizes at most 512 channels at once, and keeps a lone channel 2-D
    return np.stack([cv2.resize(c, (cols, rows), interpolation=how) for c in image])


class MarkingsModel:
    """The ONNX session, created once, and the settings its metadata carries."""

    def __init__(self, path=None):
        self.path = os.fspath(path) if path else shipped_file(SHIPPED, "segmentation")
        self.session = load_session(self.path, "segmentation")
        meta = self.session.get_modelmeta().custom_metadata_map
        if meta.get("semreg_model") != KIND:
            raise ModelError(f"model {self.path} is not a markings network; expected "
                             f"{EXPECTED}")
        _check_io(self.path, self.session)
        names = json.loads(meta.get("classes", "[]"))
        if names != [c.name for c in CLASSES]:
            raise ModelError(f"model {self.path} labels the classes {names}; this plugin's "
                             f"are {[c.name for c in CLASSES]}")
        try:
            self.cell = float(meta["cell"])
        except (KeyError, ValueError):
            raise ModelError(f"model {self.path} does not say its cell in its metadata "
                             f"('cell', metres); expected {EXPECTED}") from None

    def scores(self, image):
        """Softmax class scores (classes + 1, rows, cols) of one input image."""
        _, rows, cols = image.shape
        pr, pc = -rows % STRIDE, -cols % STRIDE
        blob = np.pad(image, ((0, 0), (0, pr), (0, pc)))[None]
        logits = self.session.run([OUTPUT], {INPUT: np.ascontiguousarray(blob)})[0][0]
        logits = logits[:, :rows, :cols]
        e = np.exp(logits - logits.max(axis=0, keepdims=True))
        return e / e.sum(axis=0, keepdims=True)


class LearnedSegmenter:
    """Callable on a window: (planes, valid) → (classes, instances, table)."""

    def __init__(self, source, model=None):
        self.model = MarkingsModel(model)
        self.sensor = source.sensor
        self.level = raster_level(source)
        self.scale = (source.grid.dx / self.model.cell, source.grid.dy / self.model.cell)
        cell = min(source.grid.dx, source.grid.dy)
        self.min_px = MIN_AREA / (source.grid.dx * source.grid.dy)
        self.halo = int(math.ceil(HALO_M / cell))
        self.core = max(STRIDE, int(CORE * min(1.0, self.model.cell / cell)))

    def __call__(self, planes, valid):
        rows, cols = valid.shape
        image = model_input(planes, valid, self.level, self.sensor)
        small = (max(1, round(rows * self.scale[1])), max(1, round(cols * self.scale[0])))
        scores = resample(self.model.scores(resample(image, small)), (rows, cols))
        classes = np.argmax(scores, axis=0).astype(np.uint8)
        classes[~valid] = 0
        return (classes, *_instances(classes, scores.max(axis=0), self.min_px))


def _instances(classes, confidence, min_px):
    """(instance ids, {id: (class id, mean score)}): the connected pieces of each class;
    pieces under `min_px` pixels are cleared from `classes` (specks, not markings)."""
    instances = np.zeros(classes.shape, np.int32)
    table = {}
    for c in np.unique(classes[classes > 0]):
        n, labels, stats, _ = cv2.connectedComponentsWithStats(
            (classes == c).astype(np.uint8), connectivity=8, ltype=cv2.CV_32S)
        small = stats[:, cv2.CC_STAT_AREA] < min_px
        small[0] = False
        classes[small[labels]] = 0
        labels[small[labels]] = 0
        inside = labels > 0
        sums = np.bincount(labels[inside], weights=confidence[inside], minlength=n)
        keep = [k for k in range(1, n) if not small[k]]
        ids = np.zeros(n, np.int32)
        ids[keep] = np.arange(len(table) + 1, len(table) + 1 + len(keep))
        instances[inside] = ids[labels[inside]]
        for k in keep:
            table[int(ids[k])] = (int(c), round(float(sums[k] / stats[k, cv2.CC_STAT_AREA]), 3))
    return instances, table


def _check_io(path, session):
    inputs, outputs = session.get_inputs(), session.get_outputs()
    ok = (len(inputs) == 1 and inputs[0].name == INPUT and len(inputs[0].shape) == 4
          and inputs[0].shape[1] == CHANNELS and len(outputs) == 1
          and outputs[0].name == OUTPUT and outputs[0].shape[1] == len(CLASSES) + 1)
    if not ok:
        got = [(i.name, i.shape) for i in inputs], [(o.name, o.shape) for o in outputs]
        raise ModelError(f"model {path} has inputs and outputs {got}; expected {EXPECTED}")
