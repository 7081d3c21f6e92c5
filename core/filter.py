"""Stage 4: drop wrong matches — semantic constraint, prior, then RANSAC on the transform.

Order matters: the cheap, certain tests come first, so RANSAC sees fewer outliers.
- `semantic`: the two ends carry different classes (the paper's constraint);
- `poor_class`: a class marked as a poor anchor (long lines), when asked;
- `prior`: the ends are farther apart than the point cloud's error (offset and rotation)
  can put them (DESIGN.md);
- `ransac`: off the consensus transform by more than the threshold.
"""
from collections import Counter
from dataclasses import dataclass

import cv2
import numpy as np

from .classes import BY_ID, CLASSES
from .errors import RefusedError
from .estimate import AUTO, MODELS, fit_transform

POOR_ANCHORS = tuple(c.id for c in CLASSES if not c.anchor)


@dataclass
class FilterResult:
    kept: np.ndarray          # bool (n,)
    reason: list              # per match: "" when kept
    residual: np.ndarray      # distance to the consensus transform (map units), nan if none
    transform: object         # core.transform.Affine fitted on the kept matches, or None
    counts: dict


def filter_matches(m, *, semantic=True, drop_classes=(), max_offset=None, max_rotation=0.0,
                   centre=None, threshold=0.1, model="affine", confidence=0.999,
                   max_iters=10000, seed=0):
    """Classify every match as kept or rejected with its reason.

    max_offset / max_rotation: the prior, the point cloud's largest shift at `centre` (the
    centre of its data; default the centre of the matches' bounding box) and its largest
    rotation (degrees) about it: a match longer than that allows at its distance from the
    centre is rejected (`prior`).
    model: of the RANSAC and the consensus fit; `auto` takes the affine here, the most
    tolerant, so that no true match is lost before the model is chosen.
    """
    model = "affine" if model == AUTO else model
    n = len(m)
    reason = np.array([""] * n, dtype=object)
    if semantic:
        reason[(m.src_class != m.dst_class) & (reason == "")] = "semantic"
    if drop_classes:
        poor = np.isin(m.src_class, drop_classes) | np.isin(m.dst_class, drop_classes)
        reason[poor & (reason == "")] = "poor_class"
    if max_offset is not None:
        far = np.hypot(*(m.dst - m.src).T) > allowed_length(m.src, max_offset, max_rotation,
                                                            centre)
        reason[far & (reason == "")] = "prior"
    alive = np.flatnonzero(reason == "")
    residual = np.full(n, np.nan)
    transform = None
    if len(alive) >= MODELS[model]:
        inlier = _ransac(m.src[alive], m.dst[alive], model, threshold, confidence, max_iters,
                         seed)
        reason[alive[~inlier]] = "ransac"
        kept_idx = alive[inlier]
        if len(kept_idx) >= MODELS[model]:
            transform = fit_transform(m.src[kept_idx], m.dst[kept_idx], model).transform
            pred = np.column_stack(transform.apply(m.src[:, 0], m.src[:, 1]))
            residual = np.hypot(*(pred - m.dst).T)
    else:
        reason[alive] = "ransac"
    kept = reason == ""
    return FilterResult(kept, reason.tolist(), residual, transform, _counts(m, kept, reason))


def allowed_length(src, max_offset, max_rotation, centre=None):
    """Longest match the prior allows at each point: the offset, plus what a rotation about
    the centre moves a point at its distance."""
    if len(src) == 0:
        return np.zeros(0)
    if centre is None:
        centre = (src.min(axis=0) + src.max(axis=0)) / 2
    r = np.hypot(*(src - np.asarray(centre)).T)
    return max_offset + r * 2 * np.sin(np.radians(min(max_rotation, 180.0)) / 2)


def _ransac(src, dst, model, threshold, confidence, max_iters, seed):
    """Inlier mask of a robust fit, in coordinates centred on the source centroid."""
    o = src.mean(axis=0)
    s = (src - o).astype(np.float64)
    d = (dst - o).astype(np.float64)
    if model == "translation":
        shift = np.median(d - s, axis=0)
        return np.hypot(*(s + shift - d).T) <= threshold
    cv2.setRNGSeed(seed)
    estimate = cv2.estimateAffine2D if model == "affine" else cv2.estimateAffinePartial2D
    mat, mask = estimate(s, d, method=cv2.RANSAC, ransacReprojThreshold=threshold,
                         maxIters=max_iters, confidence=confidence, refineIters=10)
    if mat is None:
        return np.zeros(len(src), bool)
    return mask.ravel().astype(bool)


def _counts(m, kept, reason):
    by_reason = Counter(r for r in reason if r)
    classes = Counter(int(c) for c in m.dst_class[kept])
    return {"total": int(len(m)), "kept": int(kept.sum()), "rejected": int((~kept).sum()),
            "by_reason": dict(by_reason),
            "kept_by_class": {BY_ID[c].name if c in BY_ID else str(c): v
                              for c, v in sorted(classes.items())}}


ADVICE = {
    "semantic": "the classes at the two ends disagree: compare the two semantic rasters "
                "(a segmentation model trained for each sensor may help)",
    "poor_class": "turn off the poor-anchor filter (DROP_POOR)",
    "prior": "the matches are longer than the prior allows: raise MAX_OFFSET or MAX_ROTATION "
             "if the point cloud may be that far off",
    "ransac": "the matches agree on no one transform: raise the RANSAC threshold (THRESHOLD "
              "in semreg:filtermatches, RANSAC_THRESHOLD in semreg:register), or check for a "
              "trajectory that drifts within the area",
}


def require_matches(result, minimum):
    """Raise RefusedError, naming the main cause and what to try, when too few matches
    survived to estimate a transform."""
    c = result.counts
    if c["kept"] >= minimum:
        return
    by_reason = c["by_reason"]
    if not by_reason:
        cause = ("too few matches were found: the two rasters show few features the matcher "
                 "can pair; check that both show the same markings (the semantic rasters), or "
                 "match the original rasters (MATCH_ON=original)")
    else:
        cause = ADVICE[max(by_reason, key=by_reason.get)]
    raise RefusedError(
        f"only {c['kept']} of {c['total']} matches survived filtering (rejected: "
        f"{by_reason}); at least {minimum} are needed. Most likely {cause}; or add control "
        "points by hand")
