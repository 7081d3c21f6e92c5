"""Stage 3: keypoint matches between the reference (ortho) and target (point-cloud) rasters.

Both rasters are resampled, window by window, to one common cell over their overlap, so a
difference in resolution vanishes. First the alignment target → reference is decided by all
the markings of the overlap at once (overlap.py: rotation within ±max_rotation, shift within
the prior), so a repeated pattern in one window cannot outvote the rest; then each window pair
is the same map window in both rasters, the target seen through that alignment (the learned
matchers are not rotation invariant). Windows without markings are skipped when matching on
the semantic images. Matches come out in map coordinates with the class at each end; a match
farther than `max_offset` from where the alignment puts it, or off the residual its window's
matches agree on (the consistency gate), is dropped.
"""
import time

import numpy as np

from ..errors import InputError, RefusedError
from ..matches import Matches
from ..progress import NO_PROGRESS
from .gate import consistent
from .methods import METHODS, make_method
from .overlap import align_overlap
from .pairing import Pairs, WindowMatcher
from .render import Side
from .sources import RasterSource, check_same_crs
from .views import IDENTITY, common_grid, plan_windows

MATCH_ON = ("semantic", "original")
MIN_DATA_SHARE = 0.05     # a side matched on its original raster needs this much data
CONSISTENCY_CELLS = 4.0   # default tolerance of the consistency gate, in common cells


def match_features(reference, target, *, reference_semantic=None, target_semantic=None,
                   method="xfeat_lighterglue", match_on="semantic", cell_size=None,
                   window=1024, overlap=128, max_offset=3.0, max_rotation=30.0,
                   alignment=None, consistency=None, min_marking_share=0.002, min_score=0.1,
                   max_keypoints=None, detector_model=None, matcher_model=None, threads=None,
                   progress=NO_PROGRESS):
    """Match the target raster (point-cloud intensity) to the reference raster (ortho).

    reference_semantic / target_semantic: class rasters (uint8, 0 = background) of each side,
        e.g. from semreg:segmentmarkings. Needed to match on 'semantic' images and for the
        alignment; with 'original' they still give each match its classes.
    method: one of METHODS; custom_onnx takes detector_model and matcher_model (contract in
        core/match/onnx_models.py).
    match_on: 'semantic' (class images, drawn alike for both sensors) or 'original'.
    cell_size: the common cell (map units); default the coarser of the two rasters'.
    window / overlap: window size and least overlap, in common cells.
    max_offset: the largest error the point cloud can have at the centre of its data (map
        units); max_rotation: the largest rotation (degrees) about it. Both bound the
        alignment's search; a match farther than max_offset from where the alignment puts it
        is dropped. None or 0 (only without semantic rasters, where no alignment is searched):
        no limit.
    alignment: an overlap.Alignment found before (the full run finds it as its own stage);
        None: found here from the semantic rasters. Without them (or, matching the original
        rasters, without markings) the target is matched as it lies.
    consistency: tolerance (map units) of the gate that keeps, per window, the matches that
        agree with the window's common residual from the alignment (removes matches off by
        one repeat of a pattern); default 4 cells; 0 turns it off.
    min_marking_share: matching on semantic images, a window is skipped when a side's
        semantic raster marks less than this share of its cells.
    min_score: matches below this score (matcher confidence, or SIFT's ratio margin) are
        dropped.
    max_keypoints: strongest keypoints kept per image (None: the method's default, 1536 for
        the learned methods, 4096 for SIFT); fewer is faster (the learned matchers' cost grows
        with the square).
    threads: onnxruntime intra-op threads (None: the stages' own count, core/threads.py).
    Returns (Matches, summary): the summary holds the common cell and grid, windows planned,
    matched and skipped, the alignment (target → reference, counter-clockwise positive) and
    its search, matches dropped by reason, mean keypoints per image, and seconds (total,
    alignment, per window pair, and render / detect / match).
    """
    started = time.perf_counter()
    _check_args(method, match_on, reference_semantic, target_semantic, cell_size, max_rotation)
    ref = RasterSource(reference, "reference", "image")
    tgt = RasterSource(target, "target", "image")
    ref_sem = _classes(reference_semantic, "reference semantic")
    tgt_sem = _classes(target_semantic, "target semantic")
    check_same_crs([s for s in (ref, tgt, ref_sem, tgt_sem) if s])
    cell = cell_size or max(ref.grid.dx, ref.grid.dy, tgt.grid.dx, tgt.grid.dy)
    grid = common_grid(ref.grid, tgt.grid, cell, names=(reference, target))
    windows = plan_windows(grid, window, overlap)
    crisp = all(s and abs(max(s.grid.dx, s.grid.dy) - cell) <= 0.05 * cell
                for s in (ref_sem, tgt_sem))
    sides = (Side(ref, ref_sem, match_on, cell, crisp), Side(tgt, tgt_sem, match_on, cell, crisp))
    active = [w for w in windows if _has_content(sides, w, min_marking_share)]
    engine = make_method(method, detector_model, matcher_model, threads, max_keypoints)
    alignment, note = _alignment(alignment, reference_semantic, target_semantic, target,
                                 match_on, max_offset, max_rotation, cell,
                                 progress.sub(0.0, 0.2))
    found = alignment.transform if alignment else IDENTITY
    tolerance = CONSISTENCY_CELLS * cell if consistency is None else consistency
    gate = alignment is not None and tolerance > 0
    matcher = WindowMatcher(engine, *sides, min_score, max_offset)
    t_windows = time.perf_counter()
    loop = progress.sub(0.2, 1.0)
    parts = []
    inconsistent = 0
    to_target = found.inverse()
    for k, w in enumerate(active):
        pairs = matcher.match(w, to_target)
        if gate:
            keep = consistent(pairs, found, tolerance, alignment.search.tolerance)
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
        "aligned": alignment is not None, "alignment_note": note,
        "rotation_deg": found.decompose()["rotation_deg"],
        "alignment": found.to_dict(crs="", note="coarse target → reference similarity"),
        "overlap_search": alignment.summary() if alignment else None,
        "consistency": tolerance if gate else 0.0,
        "matches": len(matches), "dropped": {**matcher.dropped, "inconsistent": inconsistent},
        "keypoints_mean": np.mean(matcher.keypoints, axis=0).tolist() if matcher.keypoints
        else [0, 0],
        "seconds": {"total": done - started, "alignment": t_windows - started,
                    "per_window": (done - t_windows) / max(len(active), 1),
                    **matcher.seconds}}
    return matches, summary


def _alignment(given, reference_semantic, target_semantic, target, match_on, max_offset,
               max_rotation, cell, progress):
    """(Alignment or None, why there is none)."""
    if given is not None:
        return given, ""
    if not (reference_semantic and target_semantic):
        return None, "no semantic rasters: the target is matched as it lies"
    try:
        return align_overlap(reference_semantic, target_semantic, target,
                             max_offset=max_offset, max_rotation=max_rotation, cell=cell,
                             progress=progress), ""
    except RefusedError as exc:
        if match_on == "semantic":
            raise
        return None, f"{exc}: the original rasters are matched as they lie"


def _check_args(method, match_on, reference_semantic, target_semantic, cell_size, max_rotation):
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
    if not 0 <= max_rotation <= 90:
        raise InputError(f"a rotation search of ±{max_rotation}° is not possible; give a "
                         "largest rotation from 0 to 90°")


def _classes(path, what):
    return RasterSource(path, what, "classes") if path else None


def _has_content(sides, window, min_marking_share):
    return all(side.content_share(window.grid.bounds) >=
               (min_marking_share if side.match_on == "semantic" else MIN_DATA_SHARE)
               for side in sides)
