"""Exact run-time rewrites of the shipped XFeat detector graph (build-time tool).

The exported graph spends a third of a 1024² detection in two data-movement patterns that
onnxruntime's CPU kernels run slowly; both are replaced by single ops with the same result:

* XFeat's ``_unfold2d(x, 8)`` (the 8×8 blocks of the grey image as 64 channels for the keypoint
  head) is exported as Gather, Transpose, Gather, Transpose, Reshape, Transpose, Reshape. Its
  six-dimensional Transpose alone took 20-34 ms. It becomes ``SpaceToDepth(blocksize 8)``
  (channel a·8 + b = row a, column b of the block, as in the unfold).
* The heatmap, ``softmax(logits, 1)[:, :64]`` then an 8×8 pixel shuffle through two Transposes
  and Reshapes, becomes Transpose to NHWC, Softmax over the last axis of a [pixels, 65] view,
  Slice of the 64 cells, Transpose back and ``DepthToSpace(blocksize 8, DCR)``. onnxruntime's
  Softmax over axis 1 of [1, 65, h, w] took 12-13 ms, over the last axis of the view 1 ms (the
  Reshape keeps the transpose optimiser from folding the Transposes back into an axis-1
  Softmax).

The weights, their float16 storage and every other node stay as exported, so the licences
are unchanged. ``rewrite`` fails (and writes nothing) when a pattern is not found as expected;
a file already rewritten is left as it is. The result is checked against the input file on
synthetic marking images of several sizes with onnxruntime: keypoints, scores and
descriptors must be bit-identical, or nothing is written.

Run it where ``onnx`` is installed (the export venv, or a scratch venv with onnx and the
plugin's onnxruntime version), from the repository root:
  python tools/optimize_models.py                 # rewrites models/xfeat_detector.onnx
  python tools/optimize_models.py --check-only    # reports what it would do
``tools/export_models.py build`` applies the same rewrite to the file it exports, so a fresh
build gives these bytes directly.
"""

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np
import onnx
from onnx import helper, numpy_helper

REPO = Path(__file__).resolve().parents[1]
XFEAT_DETECTOR = REPO / "models" / "xfeat_detector.onnx"
BLOCK = 8            # XFeat's unfold window and heatmap cell (8 × 8 pixels)
CELLS = BLOCK * BLOCK
UNFOLD = ["Reshape", "Transpose", "Reshape", "Transpose", "Gather", "Transpose", "Gather"]
HEATMAP = ["Reshape", "Transpose", "Reshape", "Transpose", "Slice", "Softmax"]
CHECK_SIZES = [(1024, 1024), (992, 1024), (320, 256), (64, 64), (96, 160)]
REWRITES = ["XFeat unfold2d(8) as SpaceToDepth",
            "heatmap softmax over the last axis and DepthToSpace pixel shuffle"]


class RewriteError(RuntimeError):
    pass


def _perm(node):
    return [list(a.ints) for a in node.attribute if a.name == "perm"][0]


def _axis(node):
    return [a.i for a in node.attribute if a.name == "axis"][0]


def _chain(graph, end, ops):
    """Nodes producing `end` back along their first input, checked against the op types."""
    producer = {o: n for n in graph.node for o in n.output}
    nodes = []
    name = end
    for op in ops:
        node = producer.get(name)
        if node is None or node.op_type != op:
            return None
        nodes.append(node)
        name = node.input[0]
    return nodes


def _intermediates(nodes):
    """Outputs of a chain's nodes but the last (the chain's result)."""
    return {o for node in nodes[1:] for o in node.output}


def _find(graph, ops, check):
    """Every chain of `ops` (last op first) ending at a node output and passing `check`."""
    found = []
    for node in graph.node:
        if node.op_type != ops[0]:
            continue
        nodes = _chain(graph, node.output[0], ops)
        if nodes and check(nodes):
            found.append(nodes)
    return found


def _replace(graph, nodes, new):
    """Put `new` where the first of `nodes` stood and drop `nodes`."""
    at = min(list(graph.node).index(n) for n in nodes)
    for node in nodes:
        graph.node.remove(node)
    for offset, node in enumerate(new):
        graph.node.insert(at + offset, node)


def _prune(graph):
    """Drop nodes whose outputs nobody reads, then initializers nobody reads."""
    outputs = {o.name for o in graph.output}
    while True:
        read = {i for n in graph.node for i in n.input} | outputs
        dead = [n for n in graph.node if not any(o in read for o in n.output)]
        if not dead:
            break
        for node in dead:
            graph.node.remove(node)
    read = {i for n in graph.node for i in n.input}
    for init in [i for i in graph.initializer if i.name not in read]:
        graph.initializer.remove(init)


def _is_unfold(nodes):
    _, t3, _, t2, _, t1, _ = nodes
    return (_perm(t1), _perm(t2), _perm(t3)) == ([0, 1, 2, 4, 3], [0, 1, 2, 3, 5, 4],
                                                 [0, 1, 4, 2, 3])


def _is_heatmap(nodes):
    _, t2, _, t1, _, softmax = nodes
    return _axis(softmax) == 1 and (_perm(t1), _perm(t2)) == ([0, 2, 3, 1], [0, 1, 3, 2, 4])


def _const(graph, name, values):
    graph.initializer.append(numpy_helper.from_array(np.array(values, np.int64), name))
    return name


def rewrite(model):
    """Apply both rewrites to an XFeat detector ModelProto in place; returns how many were
    made (0: already rewritten)."""
    graph = model.graph
    unfolds = _find(graph, UNFOLD, _is_unfold)
    heatmaps = _find(graph, HEATMAP, _is_heatmap)
    done = sum(n.name in ("xfeat_unfold_space_to_depth", "xfeat_heatmap_depth_to_space")
               for n in graph.node)
    if done == 2 and not unfolds and not heatmaps:
        return 0
    if len(unfolds) != 1 or len(heatmaps) != 1 or done:
        raise RewriteError(f"expected one unfold and one heatmap pattern of the XFeat export, "
                           f"found {len(unfolds)} and {len(heatmaps)} ({done} rewritten nodes)")
    nodes = unfolds[0]
    _replace(graph, nodes, [helper.make_node("SpaceToDepth", [nodes[-1].input[0]],
                                             [nodes[0].output[0]], blocksize=BLOCK,
                                             name="xfeat_unfold_space_to_depth")])
    nodes = heatmaps[0]
    logits, heat = nodes[-1].input[0], nodes[0].output[0]
    p = "xfeat_heatmap_"
    zero, cells, three = (_const(graph, p + k, v) for k, v in
                          (("zero", [0]), ("cells", [CELLS]), ("three", [3])))
    one, rows = _const(graph, p + "one", [1]), _const(graph, p + "rows", [-1, CELLS + 1])
    _replace(graph, nodes, [
        helper.make_node("Transpose", [logits], [p + "nhwc"], perm=[0, 2, 3, 1]),
        helper.make_node("Reshape", [p + "nhwc", rows], [p + "rows_in"]),
        helper.make_node("Softmax", [p + "rows_in"], [p + "rows_soft"], axis=-1),
        helper.make_node("Slice", [p + "rows_soft", zero, cells, one], [p + "rows_cells"]),
        helper.make_node("Shape", [p + "nhwc"], [p + "shape_in"]),
        helper.make_node("Slice", [p + "shape_in", zero, three, zero], [p + "shape_nhw"]),
        helper.make_node("Concat", [p + "shape_nhw", cells], [p + "shape_out"], axis=0),
        helper.make_node("Reshape", [p + "rows_cells", p + "shape_out"], [p + "cells_nhwc"]),
        helper.make_node("Transpose", [p + "cells_nhwc"], [p + "cells_nchw"], perm=[0, 3, 1, 2]),
        helper.make_node("DepthToSpace", [p + "cells_nchw"], [heat], blocksize=BLOCK,
                         mode="DCR", name="xfeat_heatmap_depth_to_space"),
    ])
    _prune(graph)
    # what else read the chains (Shape nodes for the Gather indices) must have gone with them
    gone = _intermediates(unfolds[0]) | _intermediates(heatmaps[0])
    still = sorted({i for n in graph.node for i in n.input} & gone)
    if still:
        raise RewriteError(f"tensors of a replaced pattern are still read: {', '.join(still)}")
    onnx.checker.check_model(model, full_check=True)
    return 2


# ----------------------------------------------------------------------------- check


def marking_image(height, width, seed):
    """A grey marking-like image: bars, stripes and blocks at a few grey levels on black,
    softened by a 3×3 box blur, plus a little noise on a third of the images."""
    rng = np.random.default_rng(seed)
    image = np.zeros((height, width), np.float32)
    for _ in range(12 + height * width // 40000):
        grey = rng.choice([150.0, 185.0, 220.0, 255.0])
        y, x = rng.integers(0, height), rng.integers(0, width)
        if rng.random() < 0.5:   # a zebra of stripes
            for k in range(rng.integers(2, 7)):
                x0 = x + k * 24
                image[y:y + rng.integers(30, 200), x0:x0 + 12] = grey
        else:                    # a bar or a block
            image[y:y + rng.integers(4, 120), x:x + rng.integers(4, 160)] = grey
    padded = np.pad(image, 1, mode="edge")
    image = sum(padded[dy:dy + height, dx:dx + width] for dy in range(3) for dx in range(3)) / 9
    if seed % 3 == 2:
        image += rng.normal(0, 6, image.shape)
    return np.clip(image, 0, 255).astype(np.uint8)


def _session(model_bytes, threads):
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.add_session_config_entry("session.set_denormal_as_zero", "1")
    return ort.InferenceSession(model_bytes, options, providers=["CPUExecutionProvider"])


def check_identical(before, after):
    """Run both serialized models on the check images with 1 and 2 threads; returns the
    number of runs compared, raises RewriteError on the first difference."""
    runs = 0
    for threads in (1, 2):
        old, new = _session(before, threads), _session(after, threads)
        for seed, (height, width) in enumerate(CHECK_SIZES):
            grey = marking_image(height, width, seed).astype(np.float32) / 255.0
            feed = {"image": np.repeat(grey[None, None], 3, axis=1)}
            for name, a, b in zip(("keypoints", "scores", "descriptors"), old.run(None, feed),
                                  new.run(None, feed)):
                if a.shape != b.shape or not np.array_equal(a, b):
                    raise RewriteError(f"{name} differ on a {width}×{height} image "
                                       f"({threads} threads)")
            runs += 1
    return runs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=XFEAT_DETECTOR,
                        help="XFeat detector file (default: models/xfeat_detector.onnx)")
    parser.add_argument("--out", type=Path, help="where to write (default: in place)")
    parser.add_argument("--check-only", action="store_true",
                        help="rewrite and check, write nothing")
    args = parser.parse_args()
    before = args.model.read_bytes()
    model = onnx.load_model_from_string(before)
    try:
        made = rewrite(model)
        if made == 0:
            print(f"{args.model}: already rewritten, left as it is")
            return
        after = model.SerializeToString()
        runs = check_identical(before, after)
    except RewriteError as exc:
        sys.exit(f"{args.model}: {exc}; nothing written")
    print(f"{args.model}: {made} rewrites ({'; '.join(REWRITES)}); outputs bit-identical on "
          f"{runs} runs; {len(before)} -> {len(after)} bytes, sha256 "
          f"{hashlib.sha256(after).hexdigest()}")
    if not args.check_only:
        (args.out or args.model).write_bytes(after)


if __name__ == "__main__":
    main()
