"""Write the tiny ONNX files the matching tests use as "custom" models (run once; the files
are kept in tests/data):

  mnn_dense_matcher.onnx   a kp-matcher/1 file in the dense (SuperGlue-style) output form:
                           mutual nearest neighbours of the descriptors (dot product), above
                           a similarity of 0.8; inputs kpts0, kpts1, desc0, desc1.
  wrong_io.onnx            an identity graph with the wrong names (input `img`, output `out`),
                           for the error message test.

    .venv/bin/python tests/data/make_match_models.py
"""
from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

HERE = Path(__file__).resolve().parent
OPSET = 17
MIN_SIMILARITY = 0.8


def _const(name, value):
    return helper.make_node("Constant", [], [name], value=numpy_helper.from_array(value, name))


def _save(graph, path, metadata):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="semreg tests")
    model.ir_version = 8
    for key, value in metadata.items():
        model.metadata_props.add(key=key, value=value)
    onnx.checker.check_model(model)
    onnx.save(model, path)


def mnn_dense_matcher(path):
    f = TensorProto.FLOAT
    inputs = [helper.make_tensor_value_info("kpts0", f, [1, "M", 2]),
              helper.make_tensor_value_info("kpts1", f, [1, "N", 2]),
              helper.make_tensor_value_info("desc0", f, [1, "M", "D"]),
              helper.make_tensor_value_info("desc1", f, [1, "N", "D"])]
    outputs = [helper.make_tensor_value_info("matches0", TensorProto.INT64, [1, "M"]),
               helper.make_tensor_value_info("matching_scores0", f, [1, "M"])]
    nodes = [
        _const("axis0", np.array([0], np.int64)),
        _const("zero", np.array(0, np.int64)),
        _const("one", np.array(1, np.int64)),
        _const("none", np.array(-1, np.int64)),
        _const("nothing", np.array(0.0, np.float32)),
        _const("threshold", np.array(MIN_SIMILARITY, np.float32)),
        helper.make_node("Squeeze", ["desc0", "axis0"], ["d0"]),
        helper.make_node("Squeeze", ["desc1", "axis0"], ["d1"]),
        helper.make_node("Transpose", ["d1"], ["d1t"], perm=[1, 0]),
        helper.make_node("MatMul", ["d0", "d1t"], ["sim"]),                   # [M, N]
        helper.make_node("ArgMax", ["sim"], ["best1"], axis=1, keepdims=0),   # [M]
        helper.make_node("ReduceMax", ["sim"], ["top1"], axes=[1], keepdims=0),
        helper.make_node("ArgMax", ["sim"], ["best0"], axis=0, keepdims=0),   # [N]
        helper.make_node("Gather", ["best0", "best1"], ["back"]),             # best0[best1]
        helper.make_node("Shape", ["best1"], ["m_shape"]),
        helper.make_node("Squeeze", ["m_shape", "axis0"], ["m"]),
        helper.make_node("Range", ["zero", "m", "one"], ["index"]),
        helper.make_node("Equal", ["back", "index"], ["mutual"]),
        helper.make_node("Greater", ["top1", "threshold"], ["similar"]),
        helper.make_node("And", ["mutual", "similar"], ["good"]),
        helper.make_node("Where", ["good", "best1", "none"], ["chosen"]),
        helper.make_node("Where", ["good", "top1", "nothing"], ["score"]),
        helper.make_node("Unsqueeze", ["chosen", "axis0"], ["matches0"]),
        helper.make_node("Unsqueeze", ["score", "axis0"], ["matching_scores0"]),
    ]
    graph = helper.make_graph(nodes, "mnn_dense_matcher", inputs, outputs)
    _save(graph, path, {"kp_interface": '"kp-matcher/1"', "kpts_normalization": '"lightglue"'})


def wrong_io(path):
    f = TensorProto.FLOAT
    graph = helper.make_graph(
        [helper.make_node("Identity", ["img"], ["out"])], "wrong_io",
        [helper.make_tensor_value_info("img", f, [1, 3, "H", "W"])],
        [helper.make_tensor_value_info("out", f, [1, 3, "H", "W"])])
    _save(graph, path, {})


if __name__ == "__main__":
    mnn_dense_matcher(HERE / "mnn_dense_matcher.onnx")
    wrong_io(HERE / "wrong_io.onnx")
