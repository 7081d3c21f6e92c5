"""One segment's task: its points and ortho window, the existing chain, its verdict.

A plain function of a plain dict, so a Dask worker, a loop or a notebook runs it the same way.
A registered segment's result carries its paint windows as well, for the joint adjustment.
It writes `segment.json` in the segment's folder last (atomically): a segment is finished when
that file is there. A refusal (too few markings, a failed verification, no points) is an
outcome, not an error; anything else raises, for the engine to retry.
"""
import json
import os
import resource
import time

import numpy as np

from ..atomic import write_json
from ..errors import Cancelled, SemregError
from ..match.refine import window_pairs
from ..pipeline import RegisterParams, register
from ..rasterize.reproject import Reprojection
from ..transform import read_transform_json
from .correction import KEYS
from .extract import cut_ortho, extract_points
from .guide import guide_affine
from .plan import Segment

RESULT = "segment.json"


def segment_spec(segment, plan, ortho, folder, params, margin, reprojection):
    """The task's input: everything it needs, JSON-plain."""
    return {"segment": segment.__dict__, "parameter": plan.parameter, "path": plan.path,
            "ortho": os.fspath(ortho),
            "folder": os.path.join(folder, f"segment_{segment.index:03d}"),
            "params": params, "margin": margin, "reprojection": reprojection.to_dict()}


def run_segment(spec):
    """Register one segment; returns its result (also written to <folder>/segment.json)."""
    start = time.perf_counter()
    segment = Segment(**spec["segment"])
    folder = spec["folder"]
    os.makedirs(folder, exist_ok=True)
    laz, window = os.path.join(folder, "points.laz"), os.path.join(folder, "ortho_window.tif")
    result = {"index": segment.index, "lo": segment.lo, "hi": segment.hi, "folder": folder}
    if spec.get("guide"):
        result["guide"] = spec["guide"]
    move = guide_affine(spec)
    try:
        extract = extract_points(segment, spec["parameter"], spec["path"], laz,
                                 Reprojection.from_dict(spec["reprojection"]), move)
        result.update(points=extract.points, bounds=extract.bounds, centre=extract.centre)
        cut_ortho(spec["ortho"], extract.bounds, spec["margin"], window)
        result.update(_register(window, laz, os.path.join(folder, "run"), spec["params"], move))
    except Cancelled:
        raise
    except SemregError as exc:      # the data's answer (no points, too few markings …)
        result.update(status="refused", verdict=_verdict(folder), reason=str(exc))
    finally:
        for scratch in (laz, window):     # products stay; the copies of the inputs go
            if os.path.exists(scratch):
                os.remove(scratch)
    result["seconds"] = round(time.perf_counter() - start, 2)
    # the worker process's high-water mark so far (kB on Linux)
    result["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    write_json(os.path.join(folder, RESULT), result)
    return result


def _register(window, laz, folder, params, move=None):
    """The chain on the segment's files. With `move` (a guided second try: core/corridor/
    guide.py) the points were moved by it first; the transform and windows returned are
    then from the drive's own coordinates, while the run's transform.json stays the chain's,
    from the moved points."""
    paths, manifest = register(window, [laz], folder, RegisterParams(**params))
    affine, _, doc = read_transform_json(paths["transform"])
    windows = _windows(paths, affine, move)
    if move is not None:
        affine = affine.compose(move)
    return {"status": "ok", "verdict": manifest["verification"]["verdict"],
            "transform": {k: getattr(affine, k) for k in KEYS}, "model": doc.get("model"),
            "kept": manifest["stages"]["filter"]["kept"],
            "rmse_2d": doc.get("residuals", {}).get("rmse_2d"),
            "timings_s": manifest["timings_s"], "windows": windows}


def _windows(paths, affine, move):
    """The paint windows that align under the segment's transform, for the joint adjustment
    of all segments (core/corridor/joint.py): target points (in the drive's coordinates),
    reference points, information."""
    pairs = window_pairs(paths["ortho_semantic"], paths["intensity_semantic"], affine,
                         coverage=paths["intensity"])
    src = pairs.src if move is None else np.column_stack(move.inverse().apply(*pairs.src.T))
    return {"src": src.tolist(), "dst": pairs.dst.tolist(),
            "information": pairs.information.tolist()}


def _verdict(folder):
    """The verification's verdict when the chain got that far, else 'refused'."""
    path = os.path.join(folder, "run", "verification.json")
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)["verdict"]
    except (OSError, ValueError, KeyError):
        return "refused"


def read_result(folder):
    """A finished segment's result, or None (not run, or killed before it finished)."""
    try:
        with open(os.path.join(folder, RESULT), encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None
