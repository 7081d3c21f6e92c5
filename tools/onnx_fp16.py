"""Half-size ONNX files: large float32 weights stored as float16, each cast back to float32 in
the graph (onnxruntime folds the casts when it loads the model, so it computes in float32).
Shared by the build-time tools export_models.py and train_segmenter.py."""
import numpy as np
import onnx
from onnx import numpy_helper

FP16_MIN_ELEMENTS = 1024  # smaller tensors (biases, norm statistics) stay float32


def store_weights_fp16(model):
    """Store large float32 initializers as float16, each followed by a Cast back to float32."""
    graph = model.graph
    casts = []
    for index, init in enumerate(graph.initializer):
        if init.data_type != onnx.TensorProto.FLOAT:
            continue
        values = numpy_helper.to_array(init)
        if values.size < FP16_MIN_ELEMENTS or np.abs(values).max() >= 65504:
            continue
        name = init.name
        half = numpy_helper.from_array(values.astype(np.float16), name + "_fp16")
        graph.initializer[index].CopyFrom(half)
        casts.append(onnx.helper.make_node("Cast", [half.name], [name], to=onnx.TensorProto.FLOAT))
    for node in reversed(casts):
        graph.node.insert(0, node)
    return model
