"""Across-the-road windows of the segments the chain could not register.

A segment refused because its crossings or dashes fit a repeat away along the road as well,
or because long lines gave too few matches, still shows where its lines lie across the road,
and that is not ambiguous: lane lines lie metres apart. So each of its paint windows is
aligned (match/refine.window_pairs, the dense alignment every window gets) under the
correction its trusted neighbours give at its centre, and only the part of each window's
information across the track is kept. Along the road the segment still follows its
neighbours, and it stays flagged; across it, its own lines hold the correction, where the
neighbours could only carry theirs on (at a drive's end, for as long as the segment).

That holds while the neighbours' correction is within a few centimetres of the truth: where
it is farther off (an outage ramping across the segment), some windows find their line and
others lock onto the next one or stay where they were put. Windows that found their lines
agree on one smooth change across the road, a line in time: on the bench drives within
0.1–0.4 cm of it (MAD), on the CLI test's sparse drive (200 points/m², 5 cm cells) 1.3 cm;
split between lines, 2.7 cm (under a correction 3.6 cm off, in an outage ramp) and 6.7 cm
(5–23 cm off). So a segment's windows are used only when at least MIN_WINDOWS of them agree
within AGREE, and then only those within KEEP of their line.
"""
import os

import numpy as np
from scipy.stats import theilslopes

from ..match.refine import window_pairs
from ..progress import NO_PROGRESS
from ..transform import Affine
from .correction import track_parameter, track_points
from .guide import GUIDE_REACH, trusted_segments

RASTERS = ("ortho_semantic", "intensity_semantic", "intensity")
STEP = 0.5      # of the track's parameter, either side of a window: the track's direction
MIN_WINDOWS = 6     # fewer cannot show that they agree (a lone window was 6–10 cm off)
AGREE = 0.02        # m: the windows' scatter (MAD) about their line across the road
KEEP = 0.03         # m: windows farther than this from it are left out


def across_windows(results, corridor, track, progress=NO_PROGRESS):
    """{segment index: windows (src, dst, information across the track)} of the segments
    `corridor` does not trust that have a trusted one within GUIDE_REACH (its correction is
    then within the windows' reach) and a first try that got as far as its semantic rasters."""
    trusted, track = trusted_segments(corridor), np.asarray(track, float)
    todo = [(r, _rasters(r)) for r in results if r["index"] not in trusted
            and r.get("centre") is not None
            and any(abs(r["index"] - j) <= GUIDE_REACH for j in trusted)]
    todo = [(r, paths) for r, paths in todo if paths]
    out = {}
    for k, (result, (ortho, intensity, coverage)) in enumerate(todo):
        sub = progress.sub(k / len(todo), (k + 1) / len(todo))
        guide = Affine(*map(float, corridor.coefficients([result["centre"]])[0]))
        pairs = window_pairs(ortho, intensity, guide, coverage=coverage, progress=sub)
        t, normals = _along(track, pairs.src)
        moved = np.einsum("mi,mi->m", pairs.dst - np.column_stack(guide.apply(*pairs.src.T)),
                          normals)
        keep = agreeing(moved, t)
        if len(keep):
            info = across(pairs.information[keep], normals[keep])
            out[result["index"]] = {"src": pairs.src[keep].tolist(),
                                    "dst": pairs.dst[keep].tolist(),
                                    "information": info.tolist()}
    return out


def agreeing(moved, t):
    """Indices of the windows whose shifts across the road (`moved`, at parameter values t)
    lie within KEEP of one robust line in t, when at least MIN_WINDOWS of them scatter about
    it by no more than AGREE (MAD); else none."""
    if len(moved) < MIN_WINDOWS:
        return np.zeros(0, int)
    slope = theilslopes(moved, t)[0] if np.ptp(t) > 0 else 0.0
    residual = moved - slope * t
    residual -= np.median(residual)
    if 1.4826 * np.median(np.abs(residual)) > AGREE:
        return np.zeros(0, int)
    keep = np.flatnonzero(np.abs(residual) <= KEEP)
    return keep if len(keep) >= MIN_WINDOWS else np.zeros(0, int)


def _rasters(result):
    """The first try's semantic rasters and point-cloud raster, when all are there (a second
    try's are of points it moved first)."""
    folder = result.get("first_try", {}).get("folder") or result["folder"]
    paths = [os.path.join(folder, "run", f"{name}.tif") for name in RASTERS]
    return paths if all(os.path.isfile(p) for p in paths) else None


def _along(track, xy):
    """(parameter, unit vector across the track) at the places xy, where the track passes
    nearest."""
    t, _ = track_parameter(track, xy[:, 0], xy[:, 1])
    u = track_points(track, t + STEP) - track_points(track, t - STEP)
    u /= np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-9)[:, None]
    return t, np.column_stack([-u[:, 1], u[:, 0]])


def across(information, normals):
    """Each (2, 2) information reduced to its part along `normals`: n nᵀ · nᵀ I n."""
    strength = np.einsum("mi,mij,mj->m", normals, information, normals)
    return strength[:, None, None] * np.einsum("mi,mj->mij", normals, normals)
