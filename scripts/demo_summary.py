"""Prints how far the demo's registration is from the scene's truth.

usage: demo_summary.py SCENE_FOLDER RUN_FOLDER
"""
import json
import sys
from pathlib import Path

from semantic_registration.core.synthetic.evaluate import run_errors


def main(scene, run):
    v = json.loads((Path(run) / "transform.json").read_text())["verification"]
    print(f"demo: verification {v['verdict']} (markings agree {v['agreement']['overall']:.2f}; "
          f"kept matches on {v['support']['markings']} distinct markings)"
          + "".join(f"\n  {r}" for r in v["reasons"]))
    e = run_errors(scene, run)
    check = e["check"]
    print(f"demo: check-point RMSE {check['rmse_2d'] * 100:.1f} cm over {check['n']} points "
          f"({check['share_under_5cm'] * 100:.0f} % under 5 cm)")
    print(f"demo: transform vs truth over the scene: RMS {e['transform_rms'] * 100:.1f} cm, "
          f"max {e['transform_max'] * 100:.1f} cm")
    if "laz_rms" in e:
        print(f"demo: registered LAZ vs truth: RMS {e['laz_rms'] * 100:.1f} cm, "
              f"max {e['laz_max'] * 100:.1f} cm")


if __name__ == "__main__":
    main(*sys.argv[1:3])
