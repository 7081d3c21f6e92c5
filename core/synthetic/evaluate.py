"""How far a registration run is from its synthetic scene's truth.

Three views of the same question: the check points of the run's report; the estimated
transform against the truth over the whole raster the point cloud covers; and, when the run
wrote registered point clouds, their coordinates against the truth applied to the originals.
"""
import json
from pathlib import Path

import laspy
import numpy as np

from ..transform import read_transform_json

GRID_STEPS = 25           # probe points per side of the covered area
LAZ_SAMPLE = 200_000      # points compared per registered file, evenly spread over all
CHUNK = 1_000_000


def run_errors(scene, run):
    """{check: report summary of the check points, transform_rms/_max: m over the covered
    area, laz_rms/_max: m (only with registered files)}."""
    scene, run = Path(scene), Path(run)
    est, _, doc = read_transform_json(run / "transform.json")
    truth = read_transform_json(scene / "truth_transform.json")[0]
    manifest = json.loads((run / "run_manifest.json").read_text())
    report = json.loads((run / "report.json").read_text())["summary"]
    g = manifest["stages"]["rasterize"]["grid"]
    gx, gy = np.meshgrid(np.linspace(g["x0"], g["x0"] + g["width"] * g["dx"], GRID_STEPS),
                         np.linspace(g["y0"] - g["height"] * g["dy"], g["y0"], GRID_STEPS))
    d = np.hypot(*(np.array(est.apply(gx, gy)) - np.array(truth.apply(gx, gy))))
    out = {"check": report["check"], "transform_rms": float(np.sqrt(np.mean(d ** 2))),
           "transform_max": float(d.max())}
    registered = manifest["outputs"].get("registered") or []
    if registered:
        gaps = [_laz_gaps(src, dst, truth) for src, dst in
                zip(doc["inputs"]["pointclouds"], registered)]
        gaps = np.concatenate(gaps)
        out.update(laz_rms=float(np.sqrt(np.mean(gaps ** 2))), laz_max=float(gaps.max()))
    return out


def _laz_gaps(original, registered, truth):
    """2D distance of registered points from the truth applied to their originals: every
    k-th point of the whole file, so the whole drive is compared, not one end of it."""
    gaps = []
    with laspy.open(original) as a, laspy.open(registered) as b:
        step = max(1, a.header.point_count // LAZ_SAMPLE)
        for pa, pb in zip(a.chunk_iterator(CHUNK), b.chunk_iterator(CHUNK)):
            pa, pb = pa[::step], pb[::step]
            tx, ty = truth.apply(np.asarray(pa.x), np.asarray(pa.y))
            gaps.append(np.hypot(np.asarray(pb.x) - tx, np.asarray(pb.y) - ty))
    return np.concatenate(gaps)
