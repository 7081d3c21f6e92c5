"""A YOLOv8/YOLO11-seg ONNX export opened once and checked against the layout we decode.

Expected (an Ultralytics `export(format="onnx", nms=False)`): one input `images`
[1, 3, H, W] float32 RGB in 0..1; outputs `output0` [1, 4 + nc + 32, N] (box centre x, y,
width, height in input pixels, nc class scores, 32 mask coefficients per anchor) and
`output1` [1, 32, H/4, W/4] (mask prototypes). Metadata `names` (a Python-literal dict
{id: name}) and `imgsz` are read when present.
"""
import ast
import os

import numpy as np

from ..errors import InputError, ModelError
from ..match.onnx_models import load_session

INPUT = "images"
OUTPUTS = ("output0", "output1")
N_COEFFS = 32
DEFAULT_IMGSZ = 640
EXPECTED = ("one input 'images' [1, 3, H, W] and outputs 'output0' [1, 4 + classes + 32, N] "
            "and 'output1' [1, 32, H/4, W/4] (a YOLOv8/YOLO11-seg ONNX export, nms=False)")


class YoloSegModel:
    """The session (created once, reused for every tile), class names and input size."""

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise InputError(f"model {self.path} does not exist")
        self.session = load_session(self.path, "segmentation")
        meta = self.session.get_modelmeta().custom_metadata_map
        inp = _check_input(self.path, self.session.get_inputs())
        out0, out1 = _check_outputs(self.path, self.session.get_outputs())
        self.names = _names(self.path, meta, out0)
        self.fixed = all(isinstance(d, int) for d in inp.shape[2:])
        self.imgsz = int(inp.shape[2]) if self.fixed else _imgsz(meta)
        if self.fixed and inp.shape[2] != inp.shape[3]:
            raise ModelError(f"model {self.path} takes {inp.shape[2]}×{inp.shape[3]} images; "
                             f"only square inputs are supported")
        n_out = out0.shape[1]
        if isinstance(n_out, int) and n_out != 4 + len(self.names) + N_COEFFS:
            raise ModelError(f"model {self.path}: output0 has {n_out} rows but its "
                             f"{len(self.names)} class names need 4 + {len(self.names)} + 32; "
                             f"expected {EXPECTED}")

    def run(self, image):
        """Raw (output0 [4 + nc + 32, N], output1 [32, h, w]) of one RGB uint8 image."""
        blob = (image.astype(np.float32) / np.float32(255.0)).transpose(2, 0, 1)[None]
        out0, out1 = self.session.run(list(OUTPUTS), {INPUT: np.ascontiguousarray(blob)})
        return out0[0], out1[0]


def _describe(args):
    return ", ".join(f"'{a.name}' {list(a.shape)}" for a in args) or "none"


def _check_input(path, inputs):
    if len(inputs) != 1 or inputs[0].name != INPUT or len(inputs[0].shape) != 4 \
            or inputs[0].shape[1] != 3:
        raise ModelError(f"model {path} has inputs {_describe(inputs)}; expected {EXPECTED}")
    return inputs[0]


def _check_outputs(path, outputs):
    by_name = {o.name: o for o in outputs}
    if not all(n in by_name for n in OUTPUTS):
        raise ModelError(f"model {path} has outputs {_describe(outputs)}; expected {EXPECTED}")
    out0, out1 = by_name[OUTPUTS[0]], by_name[OUTPUTS[1]]
    if len(out0.shape) == 3 and out0.shape[2] == 6 + N_COEFFS:
        raise ModelError(f"model {path} was exported with NMS inside (output0 "
                         f"{list(out0.shape)}); export it again with nms=False")
    if len(out0.shape) != 3 or len(out1.shape) != 4 or out1.shape[1] != N_COEFFS:
        raise ModelError(f"model {path} has outputs {_describe(outputs)}; expected {EXPECTED}")
    return out0, out1


def _names(path, meta, out0):
    """{class index: label} from the metadata, or numbered labels from output0's shape."""
    text = meta.get("names")
    if text:
        try:
            names = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            raise ModelError(f"model {path}: metadata 'names' is not a Python dict literal "
                             f"({text[:80]!r})") from None
        if isinstance(names, (list, tuple)):
            names = dict(enumerate(names))
        if isinstance(names, dict) and names:
            return {int(k): str(v) for k, v in names.items()}
        raise ModelError(f"model {path}: metadata 'names' holds no class names")
    n = out0.shape[1]
    if not isinstance(n, int) or n <= 4 + N_COEFFS:
        raise ModelError(f"model {path} has no 'names' metadata and output0 {list(out0.shape)} "
                         f"does not give the number of classes; expected {EXPECTED}")
    return {i: str(i) for i in range(n - 4 - N_COEFFS)}


def _imgsz(meta):
    try:
        size = ast.literal_eval(meta.get("imgsz", ""))
    except (ValueError, SyntaxError):
        return DEFAULT_IMGSZ
    size = size[0] if isinstance(size, (list, tuple)) and size else size
    return int(size) if isinstance(size, int) and size > 0 else DEFAULT_IMGSZ
