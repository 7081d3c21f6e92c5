"""Accuracy of the full run: `semreg:register` through qgis_process on synthetic scenes.

    .venv/bin/python bench/bench_accuracy.py [--seeds 1,2,3,12,20] [--length 80] [--cache DIR]

Each seed is a fresh 2 cm scene misaligned by up to 1 m shift, 5° rotation and 0.5 % scale
(the issue's worst case; the draw per seed is printed; seeds 12 and 20 draw nearly 5°),
registered with the defaults and its control points, the registered LAZ written. Printed per
seed: kept matches, the model chosen, the refinement's windows, check-point RMSE, the
transform against the truth over the raster (RMS, max) and the registered LAZ against the
truth applied to the original points; then the worst of each over the seeds, check points
and registered points against the 2 cm goal. Scenes are cached (the registration
is always rerun).
"""
import argparse
import json
import os
import subprocess
import sys
import time

from register_call import command, register_params
from semantic_registration.core.synthetic.evaluate import run_errors

CACHE = "/tmp/semreg-bench-accuracy"
GOAL = 0.02
MISALIGNMENT = {"SHIFT_MAX": 1.0, "ROTATION_MAX": 5.0, "SCALE_MAX_PPM": 5000}


def process(alg, **params):
    done = subprocess.run(command(alg, params), capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"{alg} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout)["results"]


def scene(folder, seed, length):
    if not os.path.exists(os.path.join(folder, "truth_transform.json")):
        process("semreg:syntheticscene", SEED=seed, LENGTH=length, OUTPUT_FOLDER=folder,
                **MISALIGNMENT)
    return folder


def register(scene_folder, run_folder):
    t = time.perf_counter()
    process("semreg:register", **register_params(scene_folder, run_folder))
    return time.perf_counter() - t


def describe(scene_folder, run_folder):
    with open(f"{scene_folder}/truth_transform.json", encoding="utf-8") as fh:
        truth = json.load(fh)["decomposition"]
    with open(f"{run_folder}/transform.json", encoding="utf-8") as fh:
        doc = json.load(fh)
    return (f"rot {truth['rotation_deg']:+.2f}° scale {truth['scale_x']:.4f}",
            doc["model"], doc["refinement"].get("aligned", 0), doc["residuals"]["n"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1,2,3,12,20")
    ap.add_argument("--length", type=float, default=80.0)
    ap.add_argument("--cache", default=CACHE)
    a = ap.parse_args()
    worst = {"check": 0.0, "transform_max": 0.0, "laz_max": 0.0}
    print(f"{'seed':>4} {'misalignment':<28} {'model':<10} {'refine':>6} {'kept':>5} "
          f"{'check':>7} {'T rms':>7} {'T max':>7} {'LAZ rms':>8} {'LAZ max':>8} {'s':>5}")
    for seed in (int(s) for s in a.seeds.split(",")):
        folder = scene(os.path.join(a.cache, f"seed{seed}"), seed, a.length)
        run = os.path.join(a.cache, f"run{seed}")
        seconds = register(folder, run)
        e = run_errors(folder, run)
        what, model, windows, kept = describe(folder, run)
        check = e["check"]["rmse_2d"]
        print(f"{seed:>4} {what:<28} {model:<10} {windows:>6} {kept:>5} {check * 100:6.2f}c "
              f"{e['transform_rms'] * 100:6.2f}c {e['transform_max'] * 100:6.2f}c "
              f"{e['laz_rms'] * 100:7.2f}c {e['laz_max'] * 100:7.2f}c {seconds:5.0f}")
        worst = {"check": max(worst["check"], check),
                 "transform_max": max(worst["transform_max"], e["transform_max"]),
                 "laz_max": max(worst["laz_max"], e["laz_max"])}
    print("(c = cm; check: check-point RMSE 2D, whose picking noise alone gives about 1 cm)")
    for k, v in worst.items():
        # the goal is on the check points and the registered points; the transform's error
        # over the whole raster, far corners without points included, is shown beside them
        verdict = f"goal ≤ {GOAL * 100:.0f} cm: {'met' if v <= GOAL else 'NOT met'}" \
            if k != "transform_max" else "(over the whole raster, corners without points)"
        print(f"worst {k}: {v * 100:.2f} cm — {verdict}")


if __name__ == "__main__":
    main()
