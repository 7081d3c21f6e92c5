"""Sub-pixel refinement of a fitted transform by dense alignment of the semantic images.

Keypoints come at whole pixels, and on semantic images seen through a good alignment both
sides' keypoints land on the same pixels wherever the alignment is off by less than about half
a pixel: the matches then lean towards the alignment they were found through (measured on the
demo scene: 80 % of a 0.1 % scale error of the alignment came through into the matches).
Area-based alignment sees sub-pixel shifts. So in each window holding markings on both sides,
ECC (OpenCV's enhanced correlation coefficient) finds the shift between the reference's
semantic image and the target's seen through the fitted transform; the window's centre and
its shifted point make one correspondence, and the transform is fitted again on those. Only
the part of a window the point cloud covers is compared (when its raster is given): a marking
the drive only half saw would otherwise pull the window towards its seen half.

Windows need a fit already within two cells. A fit from few matches on two markings (a
highway's dashes, one arrow) can be off by decimetres at the far end of the data; then, when
the whole-overlap search is at hand, the fit is polished by ECC on all the paint of the
overlap at the search's fine level (overlap.OverlapSearch.polish) and the windows are tried
again, with a longer reach. (Polishing every fit first, or giving every fit that reach, cost
the demo scene's accuracy: 0.3 → 0.8 and 2.1 cm RMS.)
"""
from dataclasses import replace

import cv2
import numpy as np

from ..errors import EstimationError, OverlapError
from ..estimate import fit_transform
from ..progress import NO_PROGRESS
from .render import Side
from .sources import RasterSource, check_same_crs
from .views import View, common_grid, plan_windows

WINDOW = 8.0          # m a side: the transform's error is a plain shift over this size
MIN_WINDOW_CELLS = 128   # at coarse cells a window must still hold a few markings
MAX_SHIFT = 2.0       # px: the fit is already this close; a larger shift is a false lock
MIN_CORRELATION = 0.6
MIN_MARKING_SHARE = 0.01
MIN_WINDOWS = 6       # fewer correspondences: the matches' fit is kept
# a fit polished on the whole overlap (rescued from poor matches) may still be a few cells off
# at the far end of the data: its windows may shift farther, fewer of them suffice, and a
# second round starts where the first ended
RESCUE_SHIFT, RESCUE_WINDOWS, RESCUE_ROUNDS = 6.0, 4, 2
ECC_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-4)


def refine_fit(fit, matches, reference_semantic, target_semantic, *, coverage=None,
               cell=None, window=WINDOW, search=None, progress=NO_PROGRESS):
    """(Fit, summary): `fit` (of `matches`) refined on the semantic rasters.

    The returned fit's transform comes from the window correspondences, in the fit's model
    (chosen on the far more numerous matches), as do its standard errors and sigma0; its
    residuals are those of `matches` under it, so the residual layer and the .points file
    still describe the matches. With fewer than MIN_WINDOWS usable windows
    the matches' fit is returned unchanged and the summary says why. coverage: the target's
    data raster (the intensity raster), whose nodata cells are left out of the comparison.
    search: the run's overlap.OverlapSearch: when the windows do not align under the fit, it
    is polished on the whole overlap and the windows are tried again from there (the
    polished fit stands when they still do not align).
    """
    windows = dict(coverage=coverage, cell=cell, window=window)
    refined, summary = _refit_on_windows(fit, matches, reference_semantic, target_semantic,
                                         windows, progress)
    if summary["applied"] or search is None:
        return refined, summary
    polished = _polished(fit, matches, search)
    if polished is fit:
        return refined, summary
    current, kept = polished, None
    for _ in range(RESCUE_ROUNDS):
        again, tried = _refit_on_windows(current, matches, reference_semantic,
                                         target_semantic, windows, progress, RESCUE_SHIFT,
                                         RESCUE_WINDOWS)
        if not tried["applied"]:
            break
        current, kept = again, tried
    if kept is None:
        tried["note"] = (f"{tried['aligned']} windows aligned (at least {RESCUE_WINDOWS} "
                         "needed): the fit polished on the whole overlap is kept")
        return again, {**tried, "polished": True}
    return current, {**kept, "polished": True}


def _refit_on_windows(fit, matches, reference_semantic, target_semantic, windows, progress,
                      max_shift=MAX_SHIFT, min_windows=MIN_WINDOWS):
    src, dst, summary = window_shifts(reference_semantic, target_semantic, fit.transform,
                                      max_shift=max_shift, progress=progress, **windows)
    if len(src) < min_windows:
        summary["applied"] = False
        summary["note"] = (f"{len(src)} windows aligned (at least {min_windows} needed): the "
                           "transform of the matches is kept")
        if summary["with_markings"] >= min_windows:
            # markings on both sides, yet they do not meet under the fit: it is likely wrong
            return replace(fit, warnings=[*fit.warnings, _disagreement(summary)]), summary
        return fit, summary
    try:
        dense = fit_transform(src, dst, fit.model)
    except EstimationError as exc:
        summary.update(applied=False, note=f"refinement not fitted: {exc}")
        return fit, summary
    t = dense.transform
    residuals = np.column_stack(t.apply(matches.src[:, 0], matches.src[:, 1])) - matches.dst
    summary.update(applied=True, rmse_windows=dense.stats()["rmse_2d"],
                   change=_largest_change(fit.transform, t, src))
    return replace(dense, residuals=residuals, warnings=fit.warnings,
                   selection=fit.selection), summary


def _polished(fit, matches, search):
    """`fit` polished on the whole overlap, in its own model (fitted to where the polished
    affine puts a grid over the target's data), or `fit` as it was when ECC fails or the
    markings agree less under the polished transform."""
    polished = search.polish(fit.transform)
    if polished is None:
        return fit
    x0, y0, x1, y1 = search.data_bounds
    gx, gy = (g.ravel() for g in np.meshgrid(np.linspace(x0, x1, 5), np.linspace(y0, y1, 5)))
    grid = np.column_stack([gx, gy])
    t = fit_transform(grid, np.column_stack(polished.apply(gx, gy)), fit.model).transform
    if search.score(t)["overall"] < search.score(fit.transform)["overall"]:
        return fit
    residuals = np.column_stack(t.apply(*matches.src.T)) - matches.dst
    return replace(fit, transform=t, residuals=residuals)


def window_shifts(reference_semantic, target_semantic, transform, *, coverage=None,
                  cell=None, window=WINDOW, max_shift=MAX_SHIFT, progress=NO_PROGRESS):
    """(src (n, 2), dst (n, 2), summary): per window of the overlap, the reference point at
    its centre and the target point the dense alignment puts there (windows shifted by more
    than `max_shift` cells are not believed)."""
    ref = RasterSource(reference_semantic, "reference semantic", "classes")
    tgt = RasterSource(target_semantic, "target semantic", "classes")
    data = RasterSource(coverage, "target", "image") if coverage else None
    check_same_crs([s for s in (ref, tgt, data) if s])
    cell = cell or max(ref.grid.dx, ref.grid.dy, tgt.grid.dx, tgt.grid.dy)
    sides = (Side(None, ref, "semantic", cell), Side(None, tgt, "semantic", cell))
    try:
        grid = common_grid(ref.grid, tgt.grid, cell, (reference_semantic, target_semantic))
    except OverlapError:
        return np.zeros((0, 2)), np.zeros((0, 2)), {"windows": 0, "aligned": 0}
    windows = plan_windows(grid, max(round(window / cell), MIN_WINDOW_CELLS), 0)
    to_target = transform.inverse()
    src, dst, marked = [], [], 0
    for k, w in enumerate(windows):
        progress.check()
        pair = _align_window(sides, data, w.grid, to_target, cell, max_shift)
        marked += pair is not None
        if pair:
            src.append(pair[0])
            dst.append(pair[1])
        progress.set((k + 1) / len(windows))
    summary = {"windows": len(windows), "with_markings": marked, "aligned": len(src),
               "window_m": window, "cell_size": cell}
    return np.reshape(src, (-1, 2)), np.reshape(dst, (-1, 2)), summary


def _align_window(sides, data, grid, to_target, cell, max_shift):
    """(target point, reference point) at the window's centre; None when the window has too
    few markings; () when the alignment is not believable."""
    ref_view, tgt_view = View(grid), View(grid, to_target)
    a = sides[0].render(ref_view)[0].astype(np.float32)
    b = sides[1].render(tgt_view)[0].astype(np.float32)
    mask = _covered(data, tgt_view, cell) if data else np.ones(a.shape, np.uint8)
    if min(np.mean((a > 127) & (mask > 0)), np.mean(b > 127)) < MIN_MARKING_SHARE:
        return None
    warp = np.eye(2, 3, dtype=np.float32)
    try:
        rho, warp = cv2.findTransformECC(a, b, warp, cv2.MOTION_TRANSLATION, ECC_CRITERIA,
                                         mask, 5)
    except cv2.error:        # no convergence: nothing to learn from this window
        return ()
    dx, dy = float(warp[0, 2]), float(warp[1, 2])
    if rho < MIN_CORRELATION or np.hypot(dx, dy) > max_shift:
        return ()
    # ECC: b(p + shift) ≈ a(p), so the target shows at p + shift what the reference shows at p
    cx, cy = (grid.width - 1) / 2, (grid.height - 1) / 2
    src = np.ravel(tgt_view.to_map(cx + dx, cy + dy))
    dst = np.ravel(ref_view.to_map(cx, cy))
    return src, dst


def _disagreement(summary):
    return (f"the semantic rasters do not meet under the fitted transform: of "
            f"{summary['with_markings']} windows with markings on both sides only "
            f"{summary['aligned']} align within {MAX_SHIFT:g} cells. The matches may have "
            "locked onto a repeated pattern or a wrong rotation: check the kept matches, or "
            "add control points")


def _covered(data, view, cell):
    """uint8 mask of the view's pixels the target has data at, shrunk by a few pixels (the
    blurred edge of what was seen is not to be compared either)."""
    got = data.read(view.footprint(margin=2 * cell), cell, "nearest")
    if got is None:
        return np.zeros((view.grid.height, view.grid.width), np.uint8)
    array, box = got
    seen = view.warp(data.valid(array).astype(np.float32), box, cv2.INTER_NEAREST)
    return cv2.erode((seen > 0.5).astype(np.uint8), np.ones((5, 5), np.uint8))


def _largest_change(before, after, points):
    """Largest distance between where the two transforms put `points` (map units)."""
    x, y = points[:, 0], points[:, 1]
    return float(np.max(np.hypot(*(np.array(before.apply(x, y)) - np.array(after.apply(x, y))))))
