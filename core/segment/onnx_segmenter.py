"""The ONNX segmenter: a YOLO-seg model on one window (a tile of the model's input size).

Windows smaller than the input (at the raster's far edges) are centred on a canvas of grey
114, as YOLO's letterbox pads; detections whose centre falls in the padding are dropped. Masks
are painted in ascending score, so where two overlap the more confident one wins.
"""
import numpy as np

from ..errors import InputError
from .class_map import resolve_class_map
from .onnx_model import YoloSegModel
from .source import byte_stretch, to_rgb8
from .yolo_decode import decode

PAD = 114
STRIDE = 32


class OnnxSegmenter:
    """Callable on a window: (planes, valid) → (classes, instances, table)."""

    def __init__(self, model, class_map, source, conf=0.25, iou=0.5):
        self.model = YoloSegModel(model)
        self.labels = resolve_class_map(self.model.names, class_map, self.model.path)
        self.stretch = byte_stretch(source)
        self.conf, self.iou = conf, iou
        self.imgsz, self.fixed = self.model.imgsz, self.model.fixed

    def canvas_size(self, tile):
        """Input edge for windows of `tile` px: the model's own, or (dynamic) a stride multiple."""
        if self.fixed:
            if tile > self.imgsz:
                raise InputError(f"tile {tile} px is larger than the input of model "
                                 f"{self.model.path} ({self.imgsz} px)")
            return self.imgsz
        return -(-tile // STRIDE) * STRIDE

    def __call__(self, planes, valid):
        rows, cols = valid.shape
        size = self.canvas_size(max(rows, cols))
        top, left = (size - rows) // 2, (size - cols) // 2
        content = (left, top, left + cols, top + rows)
        canvas = np.full((size, size, 3), PAD, np.uint8)
        canvas[top:top + rows, left:left + cols] = to_rgb8(planes, valid, self.stretch)
        out0, out1 = self.model.run(canvas)
        found = [d for d in decode(out0, out1, self.conf, self.iou, (size, size))
                 if d.label in self.labels and _centre_inside(d.box, content)]
        classes = np.zeros((size, size), np.uint8)
        instances = np.zeros((size, size), np.int32)
        table = {}
        for k, d in enumerate(reversed(found), start=1):
            c0, r0, c1, r1 = d.box
            table[k] = (self.labels[d.label], round(d.score, 3))
            classes[r0:r1, c0:c1][d.mask] = self.labels[d.label]
            instances[r0:r1, c0:c1][d.mask] = k
        classes = classes[top:top + rows, left:left + cols]
        instances = instances[top:top + rows, left:left + cols]
        classes[~valid] = 0
        instances[~valid] = 0
        return classes, instances, table


def _centre_inside(box, content):
    c0, r0, c1, r1 = box
    x0, y0, x1, y1 = content
    return x0 <= (c0 + c1) / 2 < x1 and y0 <= (r0 + r1) / 2 < y1
