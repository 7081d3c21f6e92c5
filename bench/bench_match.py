"""Benchmark of stage 3 (match) on synthetic scenes with known truth.

    .venv/bin/python bench/bench_match.py [--part methods|grid|all] [--cache DIR]

Part "methods": 2 cm scenes (40 m of road around an intersection), every method × {semantic,
original}: matches, share correct (error ≤ 5 cm and ≤ 10 cm once the target end is mapped by
the truth transform), correct matches per matched window (1024² cells = 20 × 20 m) and time
per window pair. The semantic rasters are the truth markings burned on each grid (see
tests/core/match_scenes.py), so matching is measured on its own; one more row uses the
classical segmentation of core/segment instead. Every row runs with the defaults (the
whole-overlap alignment over ±30° and 3 m first); "raw" rows have the consistency gate off.

Part "grid": the paper's Table 7 — rotation 0, 5, 10, 15, 20, 30° × scale 1.0 … 0.6 (the
target raster's cell is the reference's / scale) on 4 cm test scenes; share of the default
method's matches within 10 cm (and within two common cells), each cell a fresh scene, with
the default prior (3 m at the centre of the data, ±30°), which covers every rotation.

The bench lowers its own priority (nice 10): the machine's two cores are shared. Timings are
wall-clock under whatever else runs; the load average is printed with them.
"""
import argparse
import json
import math
import os
import time

import numpy as np

from semantic_registration.core.match import match_features
from semantic_registration.core.match.methods import make_method
from semantic_registration.core.match.render import Side
from semantic_registration.core.match.sources import RasterSource
from semantic_registration.core.match.views import View, common_grid, plan_windows
from semantic_registration.core.segment import segment_markings
from semantic_registration.core.synthetic.scene import SceneParams
from semantic_registration.core.transform import read_transform_json
from semantic_registration.tests.core.match_scenes import errors, make_pair

CACHE = "/tmp/semreg-bench-match"
ROTATIONS = (0, 5, 10, 15, 20, 30)
SCALES = (1.0, 0.9, 0.8, 0.7, 0.6)
METHOD_ROWS = [  # (label, keyword arguments)
    ("xfeat_lighterglue (default)", {}),
    ("xfeat_lighterglue raw", {"consistency": 0}),
    ("aliked_lightglue", {"method": "aliked_lightglue"}),
    ("sift_flann", {"method": "sift_flann"}),
    ("sift_flann raw", {"method": "sift_flann", "consistency": 0}),
    ("rootsift_flann", {"method": "rootsift_flann"}),
]
SLOW = ("aliked_lightglue",)     # run on the first scene only (seconds per window)
REPEATS = 3


def main():
    args = _args()
    os.nice(10)
    os.makedirs(args.cache, exist_ok=True)
    print(f"load average at start: {_load()}")
    results = {}
    if args.part in ("methods", "all"):
        results["methods"] = _methods_part(args.cache)
    if args.part in ("grid", "all"):
        results["grid"] = _grid_part(args.cache)
    print(f"load average at end: {_load()}")
    with open(os.path.join(args.cache, "results.json"), "w") as fh:
        json.dump(results, fh, indent=1, default=float)


def _args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("methods", "grid", "all"), default="all")
    parser.add_argument("--cache", default=CACHE, help="folder for the generated scenes")
    return parser.parse_args()


def _load():
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


# ---------------------------------------------------------------- inputs

def _scene(cache, name, params, target_cell=None):
    """A cached scene pair (make_pair) under cache/name."""
    folder = os.path.join(cache, name)
    done = os.path.join(folder, "pair.json")
    if os.path.exists(done):
        with open(done) as fh:
            paths = json.load(fh)
        paths["truth_affine"] = read_transform_json(paths["truth"])[0]
        return paths
    paths = make_pair(folder, params, target_cell)
    with open(done, "w") as fh:
        json.dump({k: v for k, v in paths.items() if k != "truth_affine"}, fh)
    return paths


def _segmented(paths):
    """Classical segmentation of both rasters (cached beside the scene)."""
    out = {}
    for key in ("ortho", "intensity"):
        out[key] = paths[key].replace(".tif", "_classical.tif")
        if not os.path.exists(out[key]):
            segment_markings(paths[key], out[key])
    return out


def _run(paths, semantic=None, **kw):
    semantic = semantic or {"ortho": paths["ortho_semantic"],
                            "intensity": paths["intensity_semantic"]}
    m, s = match_features(paths["ortho"], paths["intensity"],
                          reference_semantic=semantic["ortho"],
                          target_semantic=semantic["intensity"], **kw)
    err = errors(m, paths["truth_affine"])
    cell = s["cell_size"]
    windows = max(s["windows_matched"], 1)
    return {"matches": len(m), "ok5": _share(err <= 0.05), "ok10": _share(err <= 0.10),
            "ok2cells": _share(err <= 2 * cell), "correct_per_window": int(
                (err <= 0.10).sum()) / windows, "windows": s["windows_matched"],
            "s_per_window": s["seconds"]["per_window"], "s_total": s["seconds"]["total"],
            "rotation_deg": s["rotation_deg"], "cell": cell, "dropped": s["dropped"]}


def _share(mask):
    return float(mask.mean()) if mask.size else 0.0


# ---------------------------------------------------------------- part 1: methods

def _methods_part(cache):
    scenes = [_scene(cache, f"cm2_seed{seed}", SceneParams(seed=seed, length=40.0, cell=0.02,
                                                            density=1500.0))
              for seed in (1, 2)]
    rows = []
    for label, kw in METHOD_ROWS:
        for match_on in ("semantic", "original"):
            if match_on == "original" and ("raw" in label or "default" in label):
                continue
            used = scenes[:1] if kw.get("method") in SLOW else scenes
            runs = [_run(p, match_on=match_on, **kw) for p in used]
            rows.append((label, match_on, len(used), _mean(runs)))
            _print_row(rows[-1])
    segmented = [_run(p, semantic=_segmented(p)) for p in scenes]
    rows.append(("xfeat_lighterglue, classical segmentation", "semantic", len(scenes),
                 _mean(segmented)))
    _print_methods(rows)
    timing = {name: _pair_seconds(scenes[0], name) for name in
              ("xfeat_lighterglue", "aliked_lightglue", "sift_flann")}
    print("\nOne 1024² window pair (semantic), detect both + match, fastest and median of "
          f"{REPEATS} runs (s): " + ", ".join(f"{k} {v[0]:.2f} / {v[1]:.2f}"
                                               for k, v in timing.items()))
    return {"rows": [{"method": r[0], "match_on": r[1], "scenes": r[2], **r[3]} for r in rows],
            "pair_seconds": timing}


def _pair_seconds(paths, name):
    """(fastest, median) seconds of detect + detect + match on the richest window pair: the
    fastest run is the best estimate of an unloaded machine."""
    ref = RasterSource(paths["ortho"], "reference", "image")
    tgt = RasterSource(paths["intensity"], "target", "image")
    sides = [Side(ref, RasterSource(paths["ortho_semantic"], "r", "classes"), "semantic", 0.02),
             Side(tgt, RasterSource(paths["intensity_semantic"], "t", "classes"), "semantic",
                  0.02)]
    windows = plan_windows(common_grid(ref.grid, tgt.grid, 0.02), 1024, 128)
    best = max(windows, key=lambda w: min(s.content_share(w.grid.bounds) for s in sides))
    images = [s.render(View(best.grid))[0] for s in sides]
    method = make_method(name)
    seconds = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        method.pair(method.detect(images[1]), method.detect(images[0]))
        seconds.append(time.perf_counter() - t)
    return min(seconds), float(np.median(seconds))


def _mean(runs):
    keys = ("matches", "ok5", "ok10", "correct_per_window", "windows", "s_per_window",
            "rotation_deg")
    return {k: float(np.mean([r[k] for r in runs])) for k in keys}


def _print_row(row):
    label, on, n, r = row
    print(f"  {label} / {on}: {r['matches']:.0f} matches, {r['ok10']:.0%} ≤ 10 cm, "
          f"{r['s_per_window']:.2f} s per window pair", flush=True)


def _print_methods(rows):
    print("\nMatching, 2 cm scenes (truth semantic rasters unless said), mean over scenes\n")
    print("| method | matched on | scenes | matches | ≤ 5 cm | ≤ 10 cm | correct / window "
          "| s / window pair |")
    print("|---|---|---|---|---|---|---|---|")
    for label, on, n, r in rows:
        print(f"| {label} | {on} | {n} | {r['matches']:.0f} | {r['ok5']:.0%} | {r['ok10']:.0%} "
              f"| {r['correct_per_window']:.0f} | {r['s_per_window']:.2f} |")


# ---------------------------------------------------------------- part 2: Table 7 grid

def _grid_part(cache):
    cells = {}
    for rot in ROTATIONS:
        for scale in SCALES:
            params = SceneParams.test(seed=3, rotation_deg=float(rot), shift=(0.5, -0.3),
                                      scale=1.0)
            paths = _scene(cache, f"grid_r{rot}_s{scale}", params, target_cell=0.04 / scale)
            r = _run(paths)
            cells[(rot, scale)] = r
            print(f"  rotation {rot}°, scale {scale}: {r['matches']} matches, "
                  f"{r['ok10']:.0%} ≤ 10 cm, rotation found {r['rotation_deg']:.1f}°, "
                  f"{r['s_total']:.0f} s", flush=True)
    _print_grid(cells, "ok10", "share of matches within 10 cm")
    _print_grid(cells, "ok2cells", "share within two common cells")
    _print_grid(cells, "matches", "matches")
    return [{"rotation": k[0], "scale": k[1], **v} for k, v in cells.items()]


def _print_grid(cells, key, title):
    print(f"\nTable 7 grid, xfeat_lighterglue default on semantic images: {title}\n")
    print("| rotation \\ scale | " + " | ".join(f"{s:.1f}" for s in SCALES) + " |")
    print("|---|" + "---|" * len(SCALES))
    for rot in ROTATIONS:
        vals = [cells[(rot, s)][key] for s in SCALES]
        text = [f"{v:.0%}" if key != "matches" else f"{v:.0f}" for v in vals]
        print(f"| {rot}° | " + " | ".join(text) + " |")


if __name__ == "__main__":
    t0 = time.time()
    main()
    print(f"\nbench took {math.ceil(time.time() - t0)} s")
