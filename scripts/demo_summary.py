"""Prints how far the demo's registration is from the scene's truth.

usage: demo_summary.py SCENE_FOLDER RUN_FOLDER
"""
import sys

from semantic_registration.core.synthetic.evaluate import run_errors


def main(scene, run):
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
