"""Writes tiny_yoloseg.onnx: a hand-built graph with the I/O signature and metadata of an
Ultralytics YOLOv8/YOLO11-seg ONNX export, whose outputs follow from its input by rule, so
tests can check decoded instances against what the outputs imply.

    python tests/data/make_tiny_yoloseg.py        (needs the `onnx` package)

Input `images` [1, 3, 640, 640]. Labels {0: 'zebra', 1: 'stop', 2: 'other'}.
output1 [1, 32, 160, 160]: prototype k < 3 is 8 × (4×4 average of channel k − 0.5), so a
    mask built on it is "channel k brighter than 0.5"; the other 29 prototypes are zero.
output0 [1, 39, 8400]: four live anchors, every other one all zeros.
    anchor 0: class 'zebra', box = the whole image, score = sigmoid(20 (max R − 0.5)),
              mask coefficients e0 → mask = red pixels;
    anchor 1: class 'stop', box = rows 0–480 of the image, score from G, mask = green ∩ box;
    anchor 2: a copy of anchor 0 scoring 0.9 × as much (NMS must drop it);
    anchor 3: class 'other', whole image, score and mask from B.
"""
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

SIZE = 640
ANCHORS = 8400            # (640/8)² + (640/16)² + (640/32)²
NAMES = {0: "zebra", 1: "stop", 2: "other"}
NC = len(NAMES)
LIVE = 4
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "tiny_yoloseg.onnx")

BOXES = np.array([[320, 320, 640, 640], [320, 240, 640, 480], [320, 320, 640, 640],
                  [320, 320, 640, 640]], np.float32)          # cx, cy, w, h per live anchor
SCORE_WEIGHTS = np.zeros((3, NC * LIVE), np.float32)          # channel score → (class, anchor)
for anchor, (channel, cls, gain) in enumerate([(0, 0, 1.0), (1, 1, 1.0), (0, 0, 0.9),
                                               (2, 2, 1.0)]):
    SCORE_WEIGHTS[channel, cls * LIVE + anchor] = gain
COEFFS = np.zeros((32, LIVE), np.float32)
COEFFS[0, 0] = COEFFS[1, 1] = COEFFS[0, 2] = COEFFS[2, 3] = 1.0


def build(input_name="images", channels=3, size=SIZE, output_names=("output0", "output1"),
          protos=True):
    """The model; the keyword arguments make broken variants for the error tests."""
    const = [numpy_helper.from_array(a, n) for a, n in [
        (np.array([0.5], np.float32), "half"), (np.array([20.0], np.float32), "gain"),
        (np.array([8.0], np.float32), "proto_gain"), (SCORE_WEIGHTS, "score_w"),
        (np.array([1, NC, LIVE], np.int64), "score_shape"),
        (BOXES.T[None].copy(), "boxes"), (COEFFS[None], "coeffs"),
        (np.array([1, 32 - 3, size // 4, size // 4], np.int64), "zero_shape"),
        (np.array([0, 0, 0, 0, 0, ANCHORS - LIVE], np.int64), "anchor_pad")]]
    nodes = [
        # scores: sigmoid(20 (max of each channel − 0.5)), spread to their (class, anchor)
        helper.make_node("ReduceMax", ["images_in"], ["chan_max"], axes=[2, 3], keepdims=0),
        helper.make_node("Sub", ["chan_max", "half"], ["chan_c"]),
        helper.make_node("Mul", ["chan_c", "gain"], ["chan_g"]),
        helper.make_node("Sigmoid", ["chan_g"], ["chan_s"]),
        helper.make_node("MatMul", ["chan_s", "score_w"], ["score_flat"]),
        helper.make_node("Reshape", ["score_flat", "score_shape"], ["scores"]),
        helper.make_node("Concat", ["boxes", "scores", "coeffs"], ["live"], axis=1),
        helper.make_node("Pad", ["live", "anchor_pad"], [output_names[0]]),
        # prototypes: 8 × (4×4 mean of each channel − 0.5), then 29 zero planes
        helper.make_node("AveragePool", ["images_in"], ["pooled"], kernel_shape=[4, 4],
                         strides=[4, 4]),
        helper.make_node("Sub", ["pooled", "half"], ["pooled_c"]),
        helper.make_node("Mul", ["pooled_c", "proto_gain"], ["pooled_g"]),
        helper.make_node("ConstantOfShape", ["zero_shape"], ["zero_protos"],
                         value=numpy_helper.from_array(np.zeros(1, np.float32))),
        helper.make_node("Concat", ["pooled_g", "zero_protos"], [output_names[1]], axis=1),
        # a grey (1-channel) variant is spread to three channels so the graph still loads
        helper.make_node("Concat", [input_name] * 3, ["images_in"], axis=1) if channels == 1
        else helper.make_node("Identity", [input_name], ["images_in"]),
    ]
    outputs = [helper.make_tensor_value_info(output_names[0], TensorProto.FLOAT,
                                             [1, 4 + NC + 32, ANCHORS])]
    if protos:
        outputs.append(helper.make_tensor_value_info(output_names[1], TensorProto.FLOAT,
                                                     [1, 32, size // 4, size // 4]))
    graph = helper.make_graph(
        nodes[-1:] + nodes[:-1], "tiny_yoloseg",
        [helper.make_tensor_value_info(input_name, TensorProto.FLOAT,
                                       [1, channels, size, size])], outputs, const)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                              producer_name="semantic_registration tests")
    model.ir_version = 8
    for key, value in {"description": "tiny rule-based YOLO-seg stand-in for tests",
                       "author": "semantic_registration", "task": "segment", "stride": "32",
                       "batch": "1", "imgsz": str([size, size]), "names": str(NAMES)}.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    return model


def main():
    model = build()
    onnx.checker.check_model(model)
    onnx.save(model, OUT)
    print(f"wrote {OUT} ({os.path.getsize(OUT)} bytes)")


if __name__ == "__main__":
    main()
