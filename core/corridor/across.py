"""Across-the-road windows of the segments the chain could not register.

A segment refused because its crossings or dashes fit a repeat away along the road as well,
or because long lines gave too few matches, still shows where its lines lie across the road,
and that is not ambiguous: lane lines lie metres apart. So each of its paint windows is
aligned (match/refine.window_pairs, the dense alignment every window gets) under the
correction its trusted neighbours give at its centre, and only the part of each window's
information across the track is kept. Along the road the segment still follows its
neighbours, and it stays flagged; across it, its own lines hold the correction, where the
neighbours could only carry theirs on (at a drive's end, for as long as the segment).
"""
import os

import numpy as np

from ..match.refine import window_pairs
from ..progress import NO_PROGRESS
from ..transform import Affine
from .correction import track_parameter
from .guide import GUIDE_REACH, trusted_segments

RASTERS = ("ortho_semantic", "intensity_semantic", "intensity")
STEP = 0.5      # of the track's parameter, either side of a window: the track's direction


def across_windows(results, corridor, track, progress=NO_PROGRESS):
    """{segment index: windows (src, dst, information across the track)} of the segments
    `corridor` does not trust that have a trusted one within GUIDE_REACH (its correction is
    then within the windows' reach) and a first try that got as far as its semantic rasters."""
    trusted, track = trusted_segments(corridor), np.asarray(track, float)
    todo = [r for r in results if r["index"] not in trusted and r.get("centre") is not None
            and _rasters(r) and any(abs(r["index"] - j) <= GUIDE_REACH for j in trusted)]
    out = {}
    for k, result in enumerate(todo):
        sub = progress.sub(k / len(todo), (k + 1) / len(todo))
        ortho, intensity, coverage = _rasters(result)
        coefs = corridor.coefficients([result["centre"]])[0]
        pairs = window_pairs(ortho, intensity, Affine(*map(float, coefs)), coverage=coverage,
                             progress=sub)
        if len(pairs.src):
            info = across(pairs.information, _normals(track, pairs.src))
            out[result["index"]] = {"src": pairs.src.tolist(), "dst": pairs.dst.tolist(),
                                    "information": info.tolist()}
    return out


def _rasters(result):
    """The first try's semantic rasters and point-cloud raster, when all are there (a second
    try's are of points it moved first)."""
    folder = result.get("first_try", {}).get("folder") or result["folder"]
    paths = [os.path.join(folder, "run", f"{name}.tif") for name in RASTERS]
    return paths if all(os.path.isfile(p) for p in paths) else None


def _normals(track, xy):
    """Unit vectors across the track at the places xy (where the track passes nearest)."""
    t, _ = track_parameter(track, xy[:, 0], xy[:, 1])
    ahead = [np.column_stack([np.interp(t + s, track[:, 0], track[:, k]) for k in (1, 2)])
             for s in (STEP, -STEP)]
    u = ahead[0] - ahead[1]
    u /= np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-9)[:, None]
    return np.column_stack([-u[:, 1], u[:, 0]])


def across(information, normals):
    """Each (2, 2) information reduced to its part along `normals`: n nᵀ · nᵀ I n."""
    strength = np.einsum("mi,mij,mj->m", normals, information, normals)
    return strength[:, None, None] * np.einsum("mi,mj->mij", normals, normals)
