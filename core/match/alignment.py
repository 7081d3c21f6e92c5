"""Coarse alignment of the target to the reference, and the consistency gate it allows.

Learned matchers collapse past about 15° of rotation (the paper's Table 7). So, on a few
windows rich in markings, the target is tried at rotations over ±max_rotation in steps of
`step` (only at 0° for rotation-invariant methods). Per angle, each window's matches
consistent with one similarity (RANSAC) are pooled over the windows, and the angle is scored
by the pooled matches that one similarity explains across all the windows: a window locked
onto a repeated pattern on its own then adds nothing. The best angle's similarity target →
reference refines the angle and its shift takes out most of the offset, so every window is
then matched with the target pre-aligned by it.

Repeated markings (crossing stripes, dashes) make matches that are off by one period yet well
inside the prior offset. Once the coarse alignment is known, the true matches of a window all
leave the same small residual from it; the gate keeps the matches within `tolerance` of the
residual most matches of the window agree on (a vote, per window, so a slow drift of the point
cloud along a drive is no trouble).
"""
import math

import cv2
import numpy as np

from ..transform import Affine
from .pairing import Pairs
from .views import rotation_about

MIN_INLIERS = 20          # consistent matches for the search to be believed
MIN_WINDOW_INLIERS = 8    # fewer in a window are taken for chance agreement
MAX_SCALE_ERROR = 0.1     # both rasters are georeferenced: a fit scaling more is a false one
INLIER_CELLS = 4.0        # RANSAC threshold of the search, in cells


def candidate_angles(max_rotation, step):
    """Evenly spaced angles over ±max_rotation, no more than `step` apart, 0 included."""
    n = max(1, math.ceil(max_rotation / step - 1e-9))
    return np.linspace(-max_rotation, max_rotation, 2 * n + 1)


def coarse_alignment(matcher, windows, angles, cell, progress):
    """(similarity target → reference or None, {angle: matches consistent across windows})."""
    tried = {float(a): [] for a in angles}
    total = len(angles) * len(windows)
    done = 0
    for window in windows:
        for angle in angles:
            pairs = matcher.match(window, rotation_about(window.centre, angle),
                                  keep_reference=True)
            _, inliers = _fit_similarity(pairs, INLIER_CELLS * cell)
            if inliers.sum() >= MIN_WINDOW_INLIERS:
                tried[float(angle)].append(pairs.subset(inliers))
            done += 1
            progress.step(done / total)
    fits = {a: _fit_similarity(Pairs.concat(parts), INLIER_CELLS * cell)
            for a, parts in tried.items()}
    counts = {a: int(inliers.sum()) for a, (_, inliers) in fits.items()}
    best = max(counts, key=counts.get)
    found = fits[best][0]
    if counts[best] < MIN_INLIERS or found is None or \
            abs(found.decompose()["scale_x"] - 1.0) > MAX_SCALE_ERROR:
        return None, counts
    return found, counts


def _fit_similarity(pairs, threshold):
    """(similarity target → reference in map coordinates, inlier mask), by RANSAC."""
    nothing = (None, np.zeros(len(pairs), bool))
    if len(pairs) < 3:
        return nothing
    ox, oy = pairs.dst.mean(axis=0)
    cv2.setRNGSeed(0)
    mat, mask = cv2.estimateAffinePartial2D(pairs.src - (ox, oy), pairs.dst - (ox, oy),
                                            method=cv2.RANSAC, ransacReprojThreshold=threshold,
                                            maxIters=2000, confidence=0.999)
    if mat is None:
        return nothing
    # fitted about the origin o: S(x) = L(x − o) + o
    local = Affine.from_matrix(mat).compose(Affine(e=-ox, f=-oy))
    return Affine(e=ox, f=oy).compose(local), mask.ravel().astype(bool)


def consistent(pairs, alignment, tolerance):
    """Mask of the pairs whose residual from `alignment` lies within `tolerance` of the
    residual shared by most of them."""
    if len(pairs) == 0:
        return np.zeros(0, bool)
    x, y = alignment.apply(pairs.src[:, 0], pairs.src[:, 1])
    residual = pairs.dst - np.column_stack([x, y])
    # vote in bins of the tolerance; the fullest bin's median is the shared residual
    cells = np.floor(residual / tolerance).astype(np.int64)
    _, bin_of, votes = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    mode = np.median(residual[bin_of.ravel() == np.argmax(votes)], axis=0)
    return np.hypot(*(residual - mode).T) <= tolerance
