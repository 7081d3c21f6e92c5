"""Writes yolo11n_seg.onnx: a real Ultralytics YOLO11n-seg, built from its architecture file
(yolo11n-seg.yaml, no pretrained weights), trained for a few CPU minutes on synthetic ortho
tiles and exported to ONNX, for the onnx-method tests.

Licence: Ultralytics is AGPL-3.0. It is used here only at build time, in a throwaway virtual
environment, to produce this test artefact; the plugin never imports it and no Ultralytics
code is copied into the plugin (core/segment/yolo_decode.py is our own decoder of the
published output layout). This script is never imported by the plugin or its tests.

Two steps, in two environments (WORK is any scratch folder):

  1. tiles, in the plugin's environment (GDAL, the engine):
       .venv/bin/python tests/data/make_yolo11n_seg.py tiles WORK
     six synthetic scenes (core/synthetic, 0.04 m ortho, seeds 100–105) cut into 320 px
     tiles with YOLO-seg labels by core/segment/training.py (as semreg:exporttrainingtiles),
     class index = plugin class id − 1, so the model needs no class map.
  2. train and export, in a throwaway environment:
       python3 -m venv /tmp/yoloenv
       /tmp/yoloenv/bin/pip install torch ultralytics onnx onnxslim onnxruntime
       /tmp/yoloenv/bin/python tests/data/make_yolo11n_seg.py train WORK [MINUTES]
     trains at 320 px for MINUTES (default 20) of wall time on the CPU, exports at 640 px
     (the network is fully convolutional: same ground resolution, larger window), opset
     17, nms=False, then stores the weights as float16 with a Cast to float32 in front of
     each (half the file; onnxruntime folds the casts when it loads the model, so it
     computes in float32 and the I/O stays float32). Made with ultralytics 8.4.190,
     torch 2.14.1 and torchvision 0.29.1 from PyPI, on the CPU (a CPU-only torch wheel
     needs the torchvision built for it, or torchvision's nms op fails to load).

Output: input `images` [1, 3, 640, 640]; output0 [1, 4 + 13 + 32, 8400]; output1
[1, 32, 160, 160]; metadata `names` is the Python-literal dict {0: 'straight_arrow', ...}.
The committed file came from 21 epochs in 20 minutes on 2 shared cores (val box mAP50 0.12):
it finds pedestrian and bicycle crossings and motorcycle waiting zones, not yet arrows or
lines. Training is time-limited and threaded, so a rerun gives similar, not identical, weights.
Ultralytics is kept offline (YOLO_OFFLINE, plots off, a local font) so nothing is
downloaded.
"""
import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "yolo11n_seg.onnx"
SEEDS = range(100, 106)
CELL = 0.04           # m: the ortho GSD of the test scenes
TRAIN_TILE = 320
EXPORT_SIZE = 640
OPSET = 17
DESCRIPTION = ("Ultralytics YOLO11n-seg from yolo11n-seg.yaml, trained for minutes on "
               "synthetic tiles; a semantic_registration test artefact")
FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"


def make_tiles(work):
    from semantic_registration.core.segment.training import export_training_tiles
    from semantic_registration.core.synthetic.scene import SceneParams, generate_scene

    for seed in SEEDS:
        paths = generate_scene(work / "scenes" / f"s{seed}",
                               SceneParams(seed=seed, length=80.0, cell=CELL, density=20.0))
        summary = export_training_tiles(paths["ortho"], paths["markings"], "class_name",
                                        work / f"tiles{seed}", tile=TRAIN_TILE, overlap=64,
                                        split=0.15, seed=seed)
        print(seed, summary)


def _dataset_yaml(work):
    """One dataset over every scene's tiles (names copied from the first export)."""
    dirs = sorted(work.glob("tiles*"))
    names = (dirs[0] / "dataset.yaml").read_text().split("names:\n", 1)[1]
    lists = {s: "".join(f"  - {d / 'images' / s}\n" for d in dirs) for s in ("train", "val")}
    path = work / "all.yaml"
    path.write_text(f"train:\n{lists['train']}val:\n{lists['val']}names:\n{names}")
    return path


def train_and_export(work, minutes):
    config = work / "ultralytics_config"
    config.mkdir(exist_ok=True)
    shutil.copy(FONT, config / "Arial.ttf")        # else Ultralytics downloads one
    os.environ.update(YOLO_OFFLINE="1", YOLO_CONFIG_DIR=str(config))
    import torch
    from ultralytics import YOLO

    torch.manual_seed(0)
    torch.set_num_threads(2)
    model = YOLO("yolo11n-seg.yaml")               # the architecture only: random weights
    model.train(data=str(_dataset_yaml(work)), imgsz=TRAIN_TILE, time=minutes / 60,
                epochs=1000, batch=16, workers=2, device="cpu", amp=False, plots=False,
                pretrained=False, optimizer="AdamW", lr0=0.002, fliplr=0.0, seed=0,
                deterministic=False,
                project=str(work / "runs"), name="train", exist_ok=True, verbose=False)
    best = work / "runs" / "train" / "weights" / "best.pt"
    exported = YOLO(str(best)).export(format="onnx", imgsz=EXPORT_SIZE, opset=OPSET,
                                      simplify=True, dynamic=False, nms=False)
    _store_half(Path(exported), OUT)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


def _store_half(src, dst):
    """The model with its float32 weights stored as float16, each cast back to float32."""
    import numpy as np
    import onnx
    from onnx import helper, numpy_helper

    model = onnx.load(str(src))
    graph = model.graph
    casts = []
    for init in graph.initializer:
        if init.data_type != onnx.TensorProto.FLOAT or np.prod(init.dims) < 16:
            continue
        half = numpy_helper.from_array(numpy_helper.to_array(init).astype(np.float16),
                                       init.name + "_f16")
        casts.append(helper.make_node("Cast", [half.name], [init.name],
                                      to=onnx.TensorProto.FLOAT))
        init.CopyFrom(half)
    nodes = casts + list(graph.node)
    del graph.node[:]
    graph.node.extend(nodes)
    for entry in model.metadata_props:     # not the scratch path of the training data
        if entry.key == "description":
            entry.value = DESCRIPTION
    onnx.checker.check_model(model)
    onnx.save(model, str(dst))


def main():
    step, work = sys.argv[1], Path(sys.argv[2]).resolve()
    if step == "tiles":
        make_tiles(work)
    elif step == "train":
        train_and_export(work, float(sys.argv[3]) if len(sys.argv) > 3 else 20.0)
    else:
        sys.exit(f"unknown step {step!r}: use 'tiles' or 'train'")


if __name__ == "__main__":
    main()
