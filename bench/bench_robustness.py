"""Robustness of the full run: right or refused, over randomized scenes.

    .venv/bin/python bench/bench_robustness.py [--scenes 40] [--first-seed 1000]
        [--jobs 2] [--cache DIR] [--json FILE] [--plot FILE] [--segmentation learned]

Each scene is drawn by the randomized generator (layout, marking standard, wear, surface,
occluders, sensors; core/synthetic/scene.random_scene_params) from its seed, 40 × 40 m at
2 cm, misaligned by an affine with rotation drawn in ±30° and a shift up to 3 m; the draw of
every scene is printed. Each is registered with `semreg:register` through qgis_process with
the defaults and the prior a user would give (MAX_OFFSET=3, MAX_ROTATION=30, the defaults),
with its control points. Per scene: exit code, verdict, check-point RMSE of the transform
against the truth (the one written, or for a refused run the one it refused; a scene
without control points is checked on a grid over its point cloud), and why.

Goals (issue 12): check RMSE ≤ 2 cm in ≥ 95 % of scenes; no scene that misses by more than
10 cm ends with verdict `ok` or exit 0. Printed at the end: per rotation band and per layout,
the success rate, median and 90th-percentile check RMSE, and the verdicts; then the goals.
Scenes are cached; the registration is always rerun.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import laspy
import numpy as np
from register_call import command, register_params
from semantic_registration.processing.alg_register import SEGMENTATION
from semantic_registration.core.controlpoints import read_gpkg
from semantic_registration.core.synthetic.scene import generate_scene, random_scene_params
from semantic_registration.core.transform import Affine, read_transform_json

CACHE = "/tmp/semreg-bench-robustness"
GOAL, MISS = 0.02, 0.10
BANDS = ((0, 5), (5, 15), (15, 30.01))
# the shift is drawn up to 3 m at the scene's centre; turned by up to 30°, it moves the centre
# of the point cloud's data (where MAX_OFFSET applies) by up to 3.4 m: a user's prior holds
# what the data may be off by, with a margin
PRIOR = {"MAX_OFFSET": 3.5, "MAX_ROTATION": 30.0}


def scene(cache, seed):
    folder = os.path.join(cache, f"scene{seed}")
    if not os.path.exists(os.path.join(folder, "scene.json")):
        generate_scene(folder, random_scene_params(seed, rotation_max=30.0, shift_max=3.0))
    return folder


def register(scene_folder, run_folder, segmentation):
    """(exit code, stderr's last line, seconds) of semreg:register on the scene."""
    t = time.perf_counter()
    params = {**register_params(scene_folder, run_folder), **PRIOR,
              "WRITE_REGISTERED": "false", "SEGMENTATION": SEGMENTATION.index(segmentation)}
    done = subprocess.run(command("semreg:register", params), capture_output=True, text=True)
    why = [ln for ln in done.stderr.splitlines() if ln.strip()]
    return done.returncode, (why[-1] if why else ""), time.perf_counter() - t


def check_rmse(scene_folder, transform, truth):
    """RMSE 2D of the check points (and control points: all are truth) under `transform`;
    a scene whose markings left no control point (its corners worn or hidden) is checked on
    a 9 × 9 grid over the point cloud's extent against the truth instead."""
    points, _ = read_gpkg(os.path.join(scene_folder, "control_points.gpkg"))
    if points:
        src = np.array([(p.src_x, p.src_y) for p in points])
        dst = np.array([(p.dst_x, p.dst_y) for p in points])
    else:
        with laspy.open(os.path.join(scene_folder, "pointcloud.laz")) as reader:
            (x0, y0, _), (x1, y1, _) = reader.header.mins, reader.header.maxs
        gx, gy = np.meshgrid(np.linspace(x0, x1, 9), np.linspace(y0, y1, 9))
        src = np.column_stack([gx.ravel(), gy.ravel()])
        dst = np.column_stack(truth.apply(*src.T))
    d = np.hypot(*(np.column_stack(transform.apply(*src.T)) - dst).T)
    return float(np.sqrt(np.mean(np.square(d))))


def outcome(scene_folder, run_folder, code, why, seconds):
    """One scene's record: the draw, the verdict and the error of what the run produced."""
    with open(os.path.join(scene_folder, "scene.json"), encoding="utf-8") as fh:
        drawn = json.load(fh)
    truth_affine, _, truth = read_transform_json(os.path.join(scene_folder,
                                                              "truth_transform.json"))
    rec = {"seed": drawn["params"]["seed"], "layout": drawn["style"]["layout"],
           "family": drawn["style"]["markings"]["family"],
           "crossing": drawn["style"]["markings"]["crossing"],
           "rotation_deg": truth["decomposition"]["rotation_deg"],
           "exit": code, "seconds": round(seconds, 1), "why": why[:300]}
    verification = os.path.join(run_folder, "verification.json")
    if os.path.exists(verification):
        with open(verification, encoding="utf-8") as fh:
            v = json.load(fh)
        found = Affine(*(v["transform"][k] for k in "abcdef"))
        rec.update(verdict=v["verdict"], reasons=v["reasons"],
                   check=check_rmse(scene_folder, found, truth_affine))
    else:
        rec["verdict"] = "refused before a transform"
    return rec


def run_one(cache, seed, segmentation):
    folder = scene(cache, seed)
    run = os.path.join(cache, f"run{seed}_{segmentation}")
    return outcome(folder, run, *register(folder, run, segmentation))


def table(records, key, label):
    """Success rate, median and 90th percentile of the check RMSE, verdicts, per group."""
    print(f"\n{label:<18} {'scenes':>6} {'≤2 cm':>6} {'median':>8} {'p90':>8}  verdicts")
    for name in sorted({key(r) for r in records}):
        group = [r for r in records if key(r) == name]
        errs = [r["check"] for r in group if "check" in r and r["exit"] == 0]
        good = sum(1 for r in group if r["exit"] == 0 and r.get("check", 1) <= GOAL)
        verdicts = {}
        for r in group:
            verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
        med = f"{np.median(errs) * 100:6.2f}cm" if errs else "     –  "
        p90 = f"{np.percentile(errs, 90) * 100:6.2f}cm" if errs else "     –  "
        print(f"{str(name):<18} {len(group):>6} {good / len(group):>6.0%} {med:>8} {p90:>8}  "
              + ", ".join(f"{k} {v}" for k, v in sorted(verdicts.items())))


def band(r):
    a = abs(r["rotation_deg"])
    lo, hi = next((lo, hi) for lo, hi in BANDS if lo <= a < hi)
    return f"{lo:g}–{min(hi, 30):g}°"


def plot(records, path):
    """Check RMSE (log scale) against the truth's rotation, coloured by verdict (PNG)."""
    import cv2

    w, h, pad = 760, 420, 50
    img = np.full((h, w, 3), 255, np.uint8)
    colours = {"ok": (60, 140, 40), "doubtful": (0, 140, 255), "failed": (40, 40, 200)}

    def xy(rot, err):
        lx = (math.log10(max(err, 1e-3)) + 3) / 4          # 1 mm .. 10 m
        return (int(pad + abs(rot) / 30 * (w - 2 * pad)), int(h - pad - lx * (h - 2 * pad)))

    for err, name in ((GOAL, "2 cm"), (MISS, "10 cm")):
        y = xy(0, err)[1]
        cv2.line(img, (pad, y), (w - pad, y), (180, 180, 180), 1)
        cv2.putText(img, name, (w - pad + 4, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (90, 90, 90))
    cv2.rectangle(img, (pad, pad), (w - pad, h - pad), (0, 0, 0), 1)
    for r in records:
        if "check" in r:
            filled = -1 if r["exit"] == 0 else 1
            cv2.circle(img, xy(r["rotation_deg"], r["check"]), 5,
                       colours.get(r["verdict"], (0, 0, 0)), filled)
    cv2.putText(img, "check RMSE (log, 1 mm - 10 m) against |rotation| (0-30 deg); filled: "
                "exit 0, ring: refused", (pad, pad - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                (0, 0, 0))
    cv2.putText(img, "green ok, orange doubtful, red failed", (pad, h - 15),
                cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0))
    cv2.imwrite(path, img)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cache", default=CACHE)
    ap.add_argument("--json")
    ap.add_argument("--plot")
    ap.add_argument("--segmentation", default="classical", choices=SEGMENTATION,
                    help="semreg:register's SEGMENTATION (learned: the shipped network)")
    a = ap.parse_args()
    seeds = range(a.first_seed, a.first_seed + a.scenes)
    for seed in seeds:          # generation streams on one core; registrations run in jobs
        scene(a.cache, seed)
    print(f"{'seed':>5} {'layout':<12} {'family':<15} {'rot':>7} {'exit':>4} {'verdict':<28} "
          f"{'check':>8} {'s':>4}  why")
    records = []
    with ThreadPoolExecutor(a.jobs) as pool:
        for r in pool.map(lambda s: run_one(a.cache, s, a.segmentation), seeds):
            records.append(r)
            check = f"{r['check'] * 100:7.2f}c" if "check" in r else "      – "
            print(f"{r['seed']:>5} {r['layout']:<12} {r['family']:<15} "
                  f"{r['rotation_deg']:+7.2f} {r['exit']:>4} "
                  f"{r['verdict']:<28} {check} {r['seconds']:4.0f}  {r['why'][:110]}",
                  flush=True)
    table(records, band, "rotation band")
    table(records, lambda r: r["layout"], "layout")
    table(records, lambda r: r["family"], "marking family")
    n = len(records)
    good = sum(1 for r in records if r["exit"] == 0 and r.get("check", 1) <= GOAL)
    wrong = [r for r in records if r.get("check", 0) > MISS and
             (r["exit"] == 0 or r["verdict"] == "ok")]
    print(f"\nwithin 2 cm: {good} of {n} ({good / n:.0%}; goal 95 %)")
    print(f"missed by > 10 cm yet exit 0 or verdict ok: {len(wrong)} (goal 0)"
          + "".join(f"\n  seed {r['seed']}: {r['check']:.2f} m, {r['verdict']}" for r in wrong))
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(records, fh, indent=1)
    if a.plot:
        plot(records, a.plot)
    return 0 if not wrong else 1


if __name__ == "__main__":
    sys.exit(main())
