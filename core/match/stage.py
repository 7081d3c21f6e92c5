"""Stage 3: keypoint matches between the reference (ortho) and target (point-cloud) rasters.

Both rasters are resampled, window by window, to one common cell over their overlap, so a
difference in resolution vanishes. Windows without markings on either side are skipped. A
coarse alignment on a few windows rich in markings (with a rotation search for the learned
methods, which are not rotation invariant) gives one similarity target → reference; then each
window pair is the same map window in both rasters, the target seen through that similarity.
Matches come out in map coordinates with the class at each end; a match longer than the prior
`max_offset` (the point cloud's error is bounded), or off the residual the window's matches
agree on (the consistency gate), is dropped.
"""
import time

import numpy as np

from ..errors import InputError
from ..matches import Matches
from ..progress import NO_PROGRESS
from .alignment import candidate_angles, coarse_alignment, consistent
from .methods import METHODS, make_method
from .pairing import Pairs, WindowMatcher
from .render import Side
from .sources import RasterSource, check_same_crs
from .views import IDENTITY, common_grid, plan_windows

MATCH_ON = ("semantic", "original")
MIN_DATA_SHARE = 0.05     # a side without a semantic raster needs this much data in a window
CONSISTENCY_CELLS = 4.0   # default tolerance of the consistency gate, in common cells


def match_features(reference, target, *, reference_semantic=None, target_semantic=None,
                   method="xfeat_lighterglue", match_on="semantic", cell_size=None,
                   window=1024, overlap=128, max_offset=3.0, max_rotation=30.0,
                   rotation_step=10.0, search_windows=3, consistency=None,
                   min_marking_share=0.002, min_score=0.1, max_keypoints=None,
                   detector_model=None, matcher_model=None, threads=2, progress=NO_PROGRESS):
    """Match the target raster (point-cloud intensity) to the reference raster (ortho).

    reference_semantic / target_semantic: class rasters (uint8, 0 = background) of each side,
        e.g. from semreg:segmentmarkings. Needed to match on 'semantic' images; with
        'original' they still give each match its classes and let empty windows be skipped.
    method: one of METHODS; custom_onnx takes detector_model and matcher_model (contract in
        core/match/onnx_models.py).
    match_on: 'semantic' (class images, drawn alike for both sensors) or 'original'.
    cell_size: the common cell (map units); default the coarser of the two rasters'.
    window / overlap: window size and least overlap, in common cells.
    max_offset: the largest error the point cloud can have (map units); longer matches are
        dropped. None or 0: no limit.
    max_rotation / rotation_step: the rotation search range and step (degrees) for methods
        that are not rotation invariant; 0: the coarse alignment tries 0° only.
    search_windows: how many windows rich in markings (spread out) the coarse alignment uses.
    consistency: tolerance (map units) of the gate that keeps, per window, the matches that
        agree with the window's common residual from the coarse alignment (removes matches off
        by one repeat of a pattern); default 4 cells; 0 turns it off.
    min_marking_share: a window is skipped when a side's semantic raster marks less than this
        share of its cells.
    min_score: matches below this score (matcher confidence, or SIFT's ratio margin) are
        dropped.
    max_keypoints: strongest keypoints kept per image (None: the method's default, 1536 for
        the learned methods, 4096 for SIFT); fewer is faster (the learned matchers' cost grows
        with the square).
    threads: onnxruntime intra-op threads.
    Returns (Matches, summary): the summary holds the common cell and grid, windows planned,
    matched and skipped, the rotation search (consistent matches per angle), rotation_deg and
    the alignment found (target → reference, counter-clockwise positive), matches dropped by
    reason, mean keypoints per image, and seconds (total, alignment, per window pair, and
    render / detect / match of the final pass).
    """
    started = time.perf_counter()
    _check_args(method, match_on, reference_semantic, target_semantic, cell_size, max_rotation,
                rotation_step)
    ref = RasterSource(reference, "reference", "image")
    tgt = RasterSource(target, "target", "image")
    ref_sem = _classes(reference_semantic, "reference semantic")
    tgt_sem = _classes(target_semantic, "target semantic")
    check_same_crs([s for s in (ref, tgt, ref_sem, tgt_sem) if s])
    cell = cell_size or max(ref.grid.dx, ref.grid.dy, tgt.grid.dx, tgt.grid.dy)
    grid = common_grid(ref.grid, tgt.grid, cell, names=(reference, target))
    windows = plan_windows(grid, window, overlap)
    sides = (Side(ref, ref_sem, match_on, cell), Side(tgt, tgt_sem, match_on, cell))
    shares = [_shares(sides, w) for w in windows]
    active = [w for w in windows if _has_content(sides, shares[w.index], min_marking_share)]
    engine = make_method(method, detector_model, matcher_model, threads, max_keypoints)
    matcher = WindowMatcher(engine, *sides, min_score, max_offset)

    angles = candidate_angles(max_rotation, rotation_step) \
        if max_rotation > 0 and not engine.rotation_invariant else [0.0]
    found, search = coarse_alignment(matcher, _spread_richest(active, shares, search_windows),
                                     angles, cell, progress.sub(0.0, 0.3))
    alignment = found or IDENTITY
    matcher.reset_counts()
    tolerance = CONSISTENCY_CELLS * cell if consistency is None else consistency
    gate = bool(found) and tolerance > 0
    t_windows = time.perf_counter()
    loop = progress.sub(0.3, 1.0)
    parts = []
    inconsistent = 0
    to_target = alignment.inverse()
    for k, w in enumerate(active):
        pairs = matcher.match(w, to_target)
        if gate:
            keep = consistent(pairs, alignment, tolerance)
            inconsistent += int((~keep).sum())
            pairs = pairs.subset(keep)
        parts.append(pairs.subset(w.owns(pairs.dst)))
        loop.step((k + 1) / len(active))
    pairs = Pairs.concat(parts)
    matches = Matches(pairs.src, pairs.dst, pairs.score.astype(float), pairs.src_class,
                      pairs.dst_class, [engine.name] * len(pairs))
    done = time.perf_counter()
    summary = {
        "method": engine.name, "match_on": match_on, "cell_size": cell,
        "grid": {"x0": grid.x0, "y0": grid.y0, "width": grid.width, "height": grid.height},
        "window": window, "overlap": overlap, "windows": len(windows),
        "windows_matched": len(active), "windows_skipped": len(windows) - len(active),
        "rotation_search": {f"{a:g}": n for a, n in search.items()},
        "aligned": bool(found), "rotation_deg": alignment.decompose()["rotation_deg"],
        "alignment": alignment.to_dict(crs="", note="coarse target → reference similarity"),
        "consistency": tolerance if gate else 0.0,
        "matches": len(matches), "dropped": {**matcher.dropped, "inconsistent": inconsistent},
        "keypoints_mean": np.mean(matcher.keypoints, axis=0).tolist() if matcher.keypoints
        else [0, 0],
        "seconds": {"total": done - started, "alignment": t_windows - started,
                    "per_window": (done - t_windows) / max(len(active), 1),
                    **matcher.seconds}}   # counts and seconds by part: the final pass only
    return matches, summary


def _check_args(method, match_on, reference_semantic, target_semantic, cell_size, max_rotation,
                rotation_step):
    if method not in METHODS:
        raise InputError(f"unknown matching method {method!r}; choose one of "
                         f"{', '.join(METHODS)}")
    if match_on not in MATCH_ON:
        raise InputError(f"match_on must be one of {', '.join(MATCH_ON)}, not {match_on!r}")
    if match_on == "semantic" and not (reference_semantic and target_semantic):
        raise InputError("matching on semantic images needs both semantic rasters; make them "
                         "with semreg:segmentmarkings, or match on the original rasters")
    if cell_size is not None and cell_size <= 0:
        raise InputError(f"cell size {cell_size} must be positive")
    if max_rotation < 0 or (max_rotation > 0 and rotation_step <= 0):
        raise InputError(f"rotation search ±{max_rotation}° in steps of {rotation_step}° is "
                         "not possible; give a range ≥ 0 and a positive step")


def _classes(path, what):
    return RasterSource(path, what, "classes") if path else None


def _spread_richest(windows, shares, count):
    """Up to `count` windows, richest in markings first, each at least a window away from
    those already chosen while others remain (one spot says little about a whole drive)."""
    ranked = sorted(windows, key=lambda w: -min(shares[w.index]))
    chosen = []
    for w in ranked:
        if len(chosen) == count:
            break
        span = max(w.grid.width * w.grid.dx, w.grid.height * w.grid.dy)
        if all(np.hypot(w.centre[0] - c.centre[0], w.centre[1] - c.centre[1]) >= span
               for c in chosen):
            chosen.append(w)
    chosen += [w for w in ranked if w not in chosen][:count - len(chosen)]
    return chosen


def _shares(sides, window):
    return tuple(s.content_share(window.grid.bounds) for s in sides)


def _has_content(sides, shares, min_marking_share):
    return all(share >= (min_marking_share if side.semantic else MIN_DATA_SHARE)
               for side, share in zip(sides, shares))
