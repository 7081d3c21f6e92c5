"""Prints how far the demo's registration is from the scene's truth.

usage: demo_summary.py SCENE_FOLDER RUN_FOLDER
"""
import json
import sys
from pathlib import Path

import numpy as np

from semantic_registration.core.transform import read_transform_json


def main(scene, run):
    scene, run = Path(scene), Path(run)
    est, _, _ = read_transform_json(run / "transform.json")
    truth, _, _ = read_transform_json(scene / "truth_transform.json")
    report = json.loads((run / "report.json").read_text())["summary"]
    g = json.loads((run / "run_manifest.json").read_text())["stages"]["rasterize"]["grid"]
    gx, gy = np.meshgrid(np.linspace(g["x0"], g["x0"] + g["width"] * g["dx"], 25),
                         np.linspace(g["y0"] - g["height"] * g["dy"], g["y0"], 25))
    d = np.hypot(*(np.array(est.apply(gx, gy)) - np.array(truth.apply(gx, gy))))
    check = report["check"]
    print(f"demo: check-point RMSE {check['rmse_2d'] * 100:.1f} cm over {check['n']} points "
          f"({check['share_under_5cm'] * 100:.0f} % under 5 cm)")
    print(f"demo: transform vs truth over the scene: RMS {np.sqrt(np.mean(d ** 2)) * 100:.1f} cm,"
          f" max {d.max() * 100:.1f} cm")


if __name__ == "__main__":
    main(*sys.argv[1:3])
