"""Decoding of raw YOLO-seg outputs into instances (our own implementation of the published
layout): confidence filter, per-class NMS, masks from prototypes cropped to their box."""
from dataclasses import dataclass

import cv2
import numpy as np

from .onnx_model import N_COEFFS

MAX_DET = 300


@dataclass
class Detection:
    label: int            # the model's class index
    score: float
    box: tuple            # (col0, row0, col1, row1) in input pixels, integers, clipped
    mask: np.ndarray      # bool (row1 - row0, col1 - col0)


def decode(out0, out1, conf, iou, size):
    """Detections of one image of `size` (rows, cols) from output0 [4+nc+32, N] and
    output1 [32, h, w], best first."""
    preds = out0.T
    nc = preds.shape[1] - 4 - N_COEFFS
    scores = preds[:, 4:4 + nc]
    labels = scores.argmax(axis=1)
    best = scores[np.arange(len(preds)), labels]
    keep = np.nonzero(best >= conf)[0]
    if keep.size == 0:
        return []
    cx, cy, w, h = preds[keep, :4].T
    boxes = np.column_stack([cx - w / 2, cy - h / 2, w, h])
    chosen = cv2.dnn.NMSBoxesBatched(boxes.tolist(), best[keep].tolist(),
                                     labels[keep].tolist(), conf, iou)
    chosen = keep[np.asarray(chosen, int).ravel()]
    chosen = chosen[np.argsort(-best[chosen], kind="stable")][:MAX_DET]
    coeffs = preds[chosen, 4 + nc:]
    protos = out1.reshape(N_COEFFS, -1)
    logits = (coeffs @ protos).reshape(len(chosen), *out1.shape[1:])
    out = []
    for k, i in enumerate(chosen):
        box = _pixel_box(preds[i, :4], size)
        if box is None:
            continue
        out.append(Detection(int(labels[i]), float(best[i]), box, _mask(logits[k], box, size)))
    return out


def _pixel_box(xywh, size):
    cx, cy, w, h = (float(v) for v in xywh)
    c0, r0 = max(0, int(np.floor(cx - w / 2))), max(0, int(np.floor(cy - h / 2)))
    c1, r1 = min(size[1], int(np.ceil(cx + w / 2))), min(size[0], int(np.ceil(cy + h / 2)))
    return (c0, r0, c1, r1) if c1 > c0 and r1 > r0 else None


def _mask(logits, box, size):
    """Mask logits sampled bilinearly at the box's pixel centres (half-pixel convention, as a
    resize of the prototypes to the input size would); sigmoid > 0.5 is logit > 0."""
    c0, r0, c1, r1 = box
    ph, pw = logits.shape
    map_x = ((np.arange(c0, c1, dtype=np.float32) + 0.5) * (pw / size[1]) - 0.5)
    map_y = ((np.arange(r0, r1, dtype=np.float32) + 0.5) * (ph / size[0]) - 0.5)
    mx, my = np.meshgrid(map_x, map_y)
    sampled = cv2.remap(logits.astype(np.float32), mx, my, cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE)
    return sampled > 0
