"""Build the shipped markings network, models/markings_unet.onnx (build-time tool; the plugin
never imports torch).

A small U-Net, our own architecture and weights (trained from scratch on our own synthetic
scenes; Apache-2.0 like the plugin). Two steps, in two environments (WORK is any scratch
folder):

  1. scenes, in the plugin's environment (GDAL and the generator):
       .venv/bin/python tools/train_segmenter.py scenes WORK [--first 5000] [--count 160]
     randomized scenes (core/synthetic: layouts, marking families, wear, surfaces,
     occluders, sensors drawn per seed) at a cell drawn per seed from CELLS and a point
     density drawn log-uniformly in DENSITY, the intensity rasterized by the plugin's own
     stage; each sensor's raster goes through core/segment/learned.model_input and is
     resampled to the network's cell, the truth burnt on that grid (core/synthetic/truth:
     the bench's truth). Pixels the truth cannot speak for are 255, ignored by the loss:
     off the raster's data, under the ortho's roofs, cars and crowns where paint lies, and
     paint of no class. Seeds 5000 and up: no bench draws them.
  2. train and export, in a throwaway environment:
       python3 -m venv /tmp/torchenv
       /tmp/torchenv/bin/pip install torch==2.14.1 onnx numpy
       /tmp/torchenv/bin/python tools/train_segmenter.py train WORK [--minutes 45]
     random 256 px crops of both sensors, flipped, turned and rescaled (0.8–1.25) and shifted
     in level (±0.4 in log units) so a cell, a gain or an exposure the scenes did not draw is
     still met; cross-entropy weighted by the classes' rarity; AdamW with a cosine schedule
     over the time given. Exported at opset 17 with dynamic height and width and the
     metadata core/segment/learned.py checks (kind, cell, classes).
"""
import argparse
import glob
import json
import math
import os
import shutil
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CELL = 0.05                          # m: the network's ground cell
CELLS = (0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.10)
DENSITY = (300.0, 6000.0)            # points per m², drawn log-uniformly
IGNORE = 255
N_CLASSES = 14                       # background and the plugin's 13
CROP = 256
LR = 1e-2                            # peak learning rate (2e-3 left this small net at
                                     # background and crossings for 700 steps)
CHECKPOINT = "checkpoint.pt"
CHECKPOINT_S = 600.0                 # seconds between checkpoints
WIDTHS = (8, 16, 32, 64, 96)         # channels per level of the U-Net


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="step", required=True)
    s = sub.add_parser("scenes")
    s.add_argument("work")
    s.add_argument("--first", type=int, default=5000)
    s.add_argument("--count", type=int, default=160)
    t = sub.add_parser("train")
    t.add_argument("work")
    t.add_argument("--minutes", type=float, default=45.0)
    t.add_argument("--lr", type=float, default=LR, help="peak learning rate")
    t.add_argument("--resume", action="store_true",
                   help="start from the last checkpoint of WORK (a run cut short)")
    e = sub.add_parser("export", help="export the last checkpoint of a train step")
    e.add_argument("work")
    f = sub.add_parser("finish", help="half-size weights, metadata and manifest entry of an "
                                      "exported network (an export of an older version)")
    f.add_argument("onnx")
    for p in (t, e):
        p.add_argument("--out", default=os.path.join(HERE, "..", "models",
                                                     "markings_unet.onnx"))
    args = ap.parse_args()
    if args.step == "scenes":
        make_scenes(args.work, range(args.first, args.first + args.count))
    elif args.step == "train":
        train(args.work, args.minutes, args.out, args.lr, args.resume)
    elif args.step == "finish":
        finish(args.onnx, args.onnx)
    else:
        import torch
        net = _unet()
        net.load_state_dict(torch.load(os.path.join(args.work, CHECKPOINT)))
        _export(net, args.out)


# ---------------------------------------------------------------- step 1: scenes

def make_scenes(work, seeds):
    os.makedirs(os.path.join(work, "arrays"), exist_ok=True)
    for seed in seeds:
        out = os.path.join(work, "arrays", f"s{seed}.npz")
        if os.path.exists(out):
            continue
        start = time.perf_counter()
        arrays = _scene_arrays(work, seed)
        np.savez_compressed(out + ".part.npz", **arrays)
        os.replace(out + ".part.npz", out)
        print(f"seed {seed}: {time.perf_counter() - start:.1f} s", flush=True)


def _scene_arrays(work, seed):
    from semantic_registration.core.rasterize import rasterize_pointcloud
    from semantic_registration.core.synthetic.scene import generate_scene, random_scene_params

    rng = np.random.default_rng([seed, 77])
    cell = float(rng.choice(CELLS))
    density = float(math.exp(rng.uniform(*np.log(DENSITY))))
    folder = os.path.join(work, "scene")
    shutil.rmtree(folder, ignore_errors=True)
    paths = generate_scene(folder, random_scene_params(seed, cell=cell, density=density))
    intensity = os.path.join(folder, "intensity.tif")
    rasterize_pointcloud([paths["pointcloud"]], intensity, reference=paths["ortho"])
    out = {"cell": np.float32(cell)}
    for sensor, raster in (("ortho", paths["ortho"]), ("intensity", intensity)):
        out[f"x_{sensor}"], out[f"y_{sensor}"] = _sensor_arrays(folder, raster, sensor)
    shutil.rmtree(folder)
    return out


def _sensor_arrays(folder, raster, sensor):
    """(float16 input at CELL, uint8 labels at CELL) of one sensor's raster."""
    from semantic_registration.core.raster_io import Grid
    from semantic_registration.core.segment.learned import model_input, raster_level, resample
    from semantic_registration.core.segment.source import open_source
    from semantic_registration.core.synthetic.truth import UNCLASSED, truth_raster

    source = open_source(raster, sensor)
    g = source.grid
    planes, valid = source.read(0, 0, g.width, g.height)
    image = model_input(planes, valid, raster_level(source), sensor)
    # the grid the resampled image lies on: the raster's extent in about CELL-sized cells
    # (as learned.LearnedSegmenter resamples a window), not one snapped to multiples of CELL
    width, height = max(1, round(g.width * g.dx / CELL)), max(1, round(g.height * g.dy / CELL))
    grid = Grid(g.x0, g.y0, g.width * g.dx / width, g.height * g.dy / height, width, height,
                g.crs_wkt)
    image = resample(image, (height, width))
    truth, hidden, _, _ = truth_raster(folder, grid, sensor)
    labels = truth.astype(np.uint8)
    labels[labels == UNCLASSED] = IGNORE
    if hidden is not None:
        labels[hidden & (labels > 0)] = IGNORE
    labels[image[3] < 0.5] = IGNORE
    return image.astype(np.float16), labels


# ---------------------------------------------------------------- step 2: train

def train(work, minutes, out, lr=None, resume=False):
    import torch

    torch.manual_seed(0)
    torch.set_num_threads(os.cpu_count() or 2)
    data = _load(work)
    holding = _holding(data)
    weights = _class_weights(data)
    print("class weights", np.round(weights, 2).tolist(), flush=True)
    net = _unet()
    if resume:
        net.load_state_dict(torch.load(os.path.join(work, CHECKPOINT)))
    net = net.to(memory_format=torch.channels_last)   # faster convolutions on the CPU
    lr = lr or LR
    print(f"{sum(p.numel() for p in net.parameters()) / 1e6:.2f} M parameters", flush=True)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    loss_fn = torch.nn.CrossEntropyLoss(weight=torch.tensor(weights, dtype=torch.float32),
                                        ignore_index=IGNORE)
    rng = np.random.default_rng(0)
    budget, start, step, saved = minutes * 60.0, time.perf_counter(), 0, 0.0
    while (elapsed := time.perf_counter() - start) < budget:
        for group in opt.param_groups:
            group["lr"] = lr * 0.5 * (1 + math.cos(math.pi * elapsed / budget))
        x, y = _batch(data, holding, rng, 12)
        net.train()
        x = torch.from_numpy(x).contiguous(memory_format=torch.channels_last)
        loss = loss_fn(net(x), torch.from_numpy(y).long())
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        if step % 25 == 0:
            print(f"step {step} {elapsed / 60:.1f} min loss {loss.item():.3f}", flush=True)
        if elapsed >= saved + CHECKPOINT_S:
            torch.save(net.state_dict(), os.path.join(work, CHECKPOINT))
            saved = elapsed
    torch.save(net.state_dict(), os.path.join(work, CHECKPOINT))
    _export(net, out)


def _load(work):
    """[(input, labels, {class: flat indices of a sample of its pixels})] of every raster."""
    data = []
    for path in sorted(glob.glob(os.path.join(work, "arrays", "s*.npz"))):
        z = np.load(path)
        for sensor in ("ortho", "intensity"):
            y = z[f"y_{sensor}"]
            flat = y.ravel()
            where = {int(c): np.flatnonzero(flat == c)[::7] for c in np.unique(flat)
                     if 0 < c < N_CLASSES}
            data.append((z[f"x_{sensor}"], y, where))
    print(f"{len(data)} rasters", flush=True)
    return data


def _class_weights(data):
    counts = np.zeros(N_CLASSES)
    for _, y, _ in data:
        counts += np.bincount(y[y != IGNORE].ravel(), minlength=N_CLASSES)[:N_CLASSES]
    freq = counts / counts.sum()
    # rarer classes count more, by the fourth root of their rarity, within 1–5 (the crops
    # already favour them: _batch)
    return np.clip((freq[0] / np.maximum(freq, 1e-9)) ** 0.25, 1.0, 5.0)


def _holding(data):
    """{class: the rasters of `data` holding it}."""
    return {c: [d for d in data if c in d[2]]
            for c in sorted({c for _, _, where in data for c in where})}


def _batch(data, holding, rng, n):
    """n crops: half centred on a class drawn evenly among those present (rare arrows are
    seen as often as lane lines), a fifth on any marking, the rest anywhere. `holding`:
    _holding(data)."""
    present = list(holding)
    xs, ys = [], []
    while len(xs) < n:
        u = rng.random()
        if u < 0.5:
            c = present[rng.integers(len(present))]
            x, y, where = holding[c][rng.integers(len(holding[c]))]
            centre = where[c][rng.integers(len(where[c]))]
        else:
            x, y, where = data[rng.integers(len(data))]
            marked = list(where)
            if u < 0.7 and marked:
                c = marked[rng.integers(len(marked))]
                centre = where[c][rng.integers(len(where[c]))]
            else:
                centre = None
        crop = _crop(x, y, rng, centre)
        if crop is not None:
            xs.append(crop[0])
            ys.append(crop[1])
    return np.stack(xs), np.stack(ys)


def _crop(x, y, rng, centre=None):
    """A CROP² piece (about the flat index `centre` if given), rescaled, flipped, turned and
    shifted in level; None if it holds little to learn from."""
    import cv2

    scale = math.exp(rng.uniform(math.log(0.8), math.log(1.25)))
    size = int(round(CROP / scale))
    h, w = y.shape
    if h < size or w < size:
        return None
    if centre is None:
        r, c = rng.integers(0, h - size + 1), rng.integers(0, w - size + 1)
    else:
        jitter = rng.integers(-size // 3, size // 3 + 1, 2)
        r = int(np.clip(centre // w - size // 2 + jitter[0], 0, h - size))
        c = int(np.clip(centre % w - size // 2 + jitter[1], 0, w - size))
    xc = x[:, r:r + size, c:c + size].astype(np.float32)
    yc = y[r:r + size, c:c + size]
    if (yc == IGNORE).mean() > 0.7:
        return None
    if size != CROP:
        xc = np.stack([cv2.resize(ch, (CROP, CROP), interpolation=cv2.INTER_LINEAR)
                       for ch in xc])
        yc = cv2.resize(yc, (CROP, CROP), interpolation=cv2.INTER_NEAREST)
    k = int(rng.integers(4))
    xc, yc = np.rot90(xc, k, axes=(1, 2)), np.rot90(yc, k)
    if rng.random() < 0.5:
        xc, yc = xc[:, :, ::-1], yc[:, ::-1]
    xc = np.ascontiguousarray(xc)
    valid = xc[3] > 0.5
    xc[:3] = np.where(valid, np.clip(xc[:3] + rng.uniform(-0.4, 0.4), -3, 3), 0)
    return xc, np.ascontiguousarray(yc)


def _unet():
    import torch
    from torch import nn

    def block(a, b):
        return nn.Sequential(nn.Conv2d(a, b, 3, padding=1, bias=False), nn.BatchNorm2d(b),
                             nn.ReLU(inplace=True),
                             nn.Conv2d(b, b, 3, padding=1, bias=False), nn.BatchNorm2d(b),
                             nn.ReLU(inplace=True))

    class UNet(nn.Module):
        def __init__(self):
            super().__init__()
            w = WIDTHS
            self.down = nn.ModuleList([block(5, w[0])] + [block(w[i], w[i + 1])
                                                          for i in range(len(w) - 1)])
            self.up = nn.ModuleList([nn.ConvTranspose2d(w[i + 1], w[i], 2, stride=2)
                                     for i in range(len(w) - 1)])
            self.merge = nn.ModuleList([block(2 * w[i], w[i]) for i in range(len(w) - 1)])
            self.head = nn.Conv2d(w[0], N_CLASSES, 1)

        def forward(self, x):
            skips = []
            for i, d in enumerate(self.down):
                x = d(x if i == 0 else torch.nn.functional.max_pool2d(x, 2))
                skips.append(x)
            for i in reversed(range(len(self.up))):
                x = self.merge[i](torch.cat([self.up[i](x), skips[i]], dim=1))
            return self.head(x)

    return UNet()


def _export(net, out):
    import torch

    net = net.to(memory_format=torch.contiguous_format).eval()
    tmp = out + ".part.onnx"
    torch.onnx.export(net, torch.zeros(1, 5, CROP, CROP), tmp, input_names=["image"],
                      output_names=["logits"], opset_version=17, dynamo=False,
                      dynamic_axes={"image": {0: "n", 2: "h", 3: "w"},
                                    "logits": {0: "n", 2: "h", 3: "w"}})
    finish(tmp, out)


def finish(raw, out):
    """The exported graph `raw` → `out`: weights stored as float16 (the plugin's ZIP must stay
    under the repository's 25 MB), the metadata core/segment/learned.py checks, and the entry
    in models/manifest.json."""
    import onnx
    from onnx_fp16 import store_weights_fp16   # tools/, next to this script

    model = onnx.load(raw)
    if not any(n.op_type == "Cast" for n in model.graph.node):
        store_weights_fp16(model)
    names = ["straight_arrow", "straight_left_arrow", "straight_right_arrow",
             "left_right_arrow", "pedestrian_crossing", "bicycle_crossing", "dashed_lane",
             "edge_line", "motorcycle_waiting_zone", "stop_line",
             "directional_restriction_line", "no_parking_line", "speed_limit_text"]
    meta = {"semreg_model": "semreg-markings-unet", "cell": str(CELL),
            "classes": json.dumps(names), "licence": "Apache-2.0",
            "made_by": "tools/train_segmenter.py"}
    kept = [p for p in model.metadata_props if p.key not in meta]
    del model.metadata_props[:]
    model.metadata_props.extend(kept)
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    tmp = out + ".part.onnx"
    onnx.save(model, tmp)
    os.replace(tmp, out)
    if raw not in (tmp, out) and os.path.exists(raw):
        os.remove(raw)
    _record(out)
    print(f"wrote {out}", flush=True)


def _record(path):
    """The network's entry in models/manifest.json (the plugin checks the file's sha256)."""
    import hashlib

    manifest = os.path.join(os.path.dirname(path), "manifest.json")
    if not os.path.exists(manifest):        # a trial written elsewhere
        return
    doc = json.load(open(manifest))
    entry = {"name": "markings-unet", "role": "segmenter", "file": os.path.basename(path),
             "sha256": hashlib.sha256(open(path, "rb").read()).hexdigest(),
             "bytes": os.path.getsize(path), "licence": "Apache-2.0",
             "licence_files": ["LICENSES/Apache-2.0-markings-unet.txt"], "opset": 17,
             "inputs": [{"name": "image", "dtype": "float32", "shape": ["n", 5, "h", "w"]}],
             "outputs": [{"name": "logits", "dtype": "float32",
                          "shape": ["n", N_CLASSES, "h", "w"]}],
             "normalisation": "core/segment/learned.py model_input at the metadata's cell "
                              "(0.05 m); h and w multiples of 16",
             "weights_storage": "float16 initializers cast to float32",
             "made_by": "tools/train_segmenter.py"}
    doc["models"] = [m for m in doc["models"] if m["name"] != entry["name"]] + [entry]
    with open(manifest + ".part", "w") as fh:
        json.dump(doc, fh, indent=2, ensure_ascii=False)
        fh.write("\n")
    os.replace(manifest + ".part", manifest)


if __name__ == "__main__":
    main()
