"""Sub-pixel refinement of a fitted transform by dense alignment of the paint of both sensors.

Keypoints come at whole pixels, and on semantic images seen through a good alignment both
sides' keypoints land on the same pixels wherever the alignment is off by less than about half
a pixel: the matches then lean towards the alignment they were found through (measured on the
demo scene: 80 % of a 0.1 % scale error of the alignment came through into the matches).
Area-based alignment sees sub-pixel shifts. So in each window holding markings on both sides
(half-overlapping, WINDOW a side), ECC (OpenCV's enhanced correlation coefficient) finds the
shift between the reference's paint and the target's seen through the fitted transform; the
window's centre and its shifted point make one pair, weighted by the window's information
(the structure tensor of its paint's edges: a window on one straight line fixes the shift
across it, not along it), and the transform is fitted again on the pairs, in a few rounds.
Paint is drawn as paint whatever its class: the two sensors may class one marking
differently, and a marking's width, segmented wider on one side, does not move the peak of a
correlation. Only the part of a window the point cloud covers is compared (when its raster is
given): a marking the drive only half saw would otherwise pull the window towards its seen half.

With the model `auto`, the windows' fit is an affine whose shear and second scale are drawn
towards the similarity (estimate.fit_weighted, prior DISTORTION); windows far off the
others' agreement are down-weighted (estimate.fit_robust). On 25 randomized scenes
with affine truths (bench_robustness seeds, refined from each run's kept matches) the
check-point RMSE was 1.31 cm median, 2.27 cm 90th percentile, 22 scenes within 2 cm, against
3.06 / 5.06 cm for the matches' own fits; choosing between it and the similarity by held-out
halves of the windows did worse (21 within 2 cm), as did the free affine, which tilts on
markings in a strip, and windows of 4 or 6 m.

Windows need a fit already within MAX_SHIFT cells. A fit from few matches on two markings (a
highway's dashes, one arrow) can be off by decimetres at the far end of the data; then, when
the whole-overlap search is at hand, the fit is polished by ECC on all the paint of the
overlap at the search's fine level (overlap.OverlapSearch.polish) and the windows are tried
again, with a longer reach.
"""
import functools
import os
from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..errors import EstimationError, OverlapError
from ..estimate import AUTO, fit_robust, fit_transform
from .. import threads
from ..matches import Matches
from ..progress import NO_PROGRESS
from .render import Side
from .sources import RasterSource, check_same_crs
from .views import View, common_grid, plan_windows

WINDOW = 2.5          # m a side: the transform's error is a plain shift over this size
MIN_WINDOW_CELLS = 128   # at coarse cells a window must still hold a few markings
MAX_SHIFT = 3.0       # px: the fit is already this close; a larger shift is a false lock
MIN_CORRELATION = 0.6
MIN_MARKING_SHARE = 0.01
MIN_WINDOWS = 6       # fewer pairs: the matches' fit is kept
ROUNDS = 3            # the windows are aligned again under each round's fit …
CONVERGED = 0.05      # … until it moves no point by more than this many cells
DISTORTION = 1e-3     # shear and scale difference a georeferenced pair plausibly has
# a fit polished on the whole overlap (rescued from poor matches) may still be a few cells off
# at the far end of the data: its windows may shift farther, and fewer of them suffice
RESCUE_SHIFT, RESCUE_WINDOWS = 6.0, 4
REACH = 25.0          # cells: how far a window's paint is looked for to call it displaced
ECC_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-4)


def refine_fit(fit, matches, reference_semantic, target_semantic, *, coverage=None,
               cell=None, window=WINDOW, search=None, progress=NO_PROGRESS):
    """(Fit, summary, WindowPairs): `fit` (of `matches`) refined on the semantic rasters,
    and the windows of its last round (those that align under the refined fit, which the
    verification counts).

    The returned fit's transform comes from the window pairs, in the fit's model (with `auto`,
    see _fit_windows), as do its standard errors and sigma0; its residuals are those of
    `matches` under it, so the residual layer and the .points file still describe the
    matches. With fewer than MIN_WINDOWS usable windows the matches' fit is returned
    unchanged and the summary says why. coverage: the target's data raster (the intensity
    raster), whose nodata cells are left out of the comparison. search: the run's
    overlap.OverlapSearch: when the windows do not align under the fit, it is polished on the
    whole overlap and the windows are tried again from there (the polished fit stands when
    they still do not align).
    """
    windows = dict(coverage=coverage, cell=cell, window=window)
    sides = (reference_semantic, target_semantic)
    refined, summary, pairs = _refit_on_windows(fit, matches, sides, windows, progress)
    if summary["applied"] or search is None:
        return refined, summary, pairs
    polished = _polished(fit, matches, search)
    if polished is fit:
        return refined, summary, pairs
    again, tried, pairs = _refit_on_windows(polished, matches, sides, windows, progress,
                                            RESCUE_SHIFT, RESCUE_WINDOWS)
    if not tried["applied"]:
        tried["note"] = (f"{tried['aligned']} windows aligned (at least {RESCUE_WINDOWS} "
                         "needed): the fit polished on the whole overlap is kept")
    return again, {**tried, "polished": True}, pairs


def _refit_on_windows(fit, matches, sides, windows, progress, max_shift=MAX_SHIFT,
                      min_windows=MIN_WINDOWS):
    """(fit, summary, the last round's WindowPairs) after up to ROUNDS rounds of window
    alignment and weighted fit."""
    current, summary, rounds, chosen, visit = fit, None, 0, None, None
    for k in range(ROUNDS):
        pairs = window_pairs(*sides, current.transform, max_shift=max_shift, visit=visit,
                             progress=progress.sub(k / ROUNDS, (k + 1) / ROUNDS), **windows)
        src, dst, info = pairs.src, pairs.dst, pairs.information
        # the next rounds move the fit by a few cells at most: they look again only where
        # there were markings
        summary, visit = {**(summary or {}), **pairs.summary}, pairs.marked
        if len(src) < min_windows:
            break
        try:
            dense, chosen = _fit_windows(src, dst, info, fit)
        except EstimationError as exc:
            summary["note"] = f"refinement not fitted: {exc}"
            break
        moved = _largest_change(current.transform, dense.transform, src)
        current, rounds = dense, k + 1
        summary["rmse_windows"] = dense.stats()["rmse_2d"]
        if moved < CONVERGED * summary["cell_size"]:
            break
    if not rounds:
        return (*_not_refined(fit, summary, min_windows), pairs)
    t = current.transform
    residuals = residuals_under(t, matches)
    summary.update(applied=True, rounds=rounds, model=current.model,
                   change=_largest_change(fit.transform, t, matches.src if len(matches) else src))
    selection = fit.selection and {**fit.selection, "refined": chosen}
    return replace(current, residuals=residuals, warnings=fit.warnings,
                   selection=selection), summary, pairs


def rival_refiner(fit, matches, reference_semantic, target_semantic, *, coverage=None,
                  cell=None, search, done=None):
    """A Rival for the verification: called with an Affine, it gives (WindowPairs, refined
    Affine), the hypothesis refined as a rescued fit is (polished on the whole overlap, then
    window by window with the longer reach), so hypotheses can be weighed by the windows
    that align under each; the pairs are those of the last round, none when the windows did
    not refine it. Each hypothesis is refined once however often it is asked for; `done`, a
    dict, keeps them for other Rivals of the same matches and rasters (the search's
    hypotheses are weighed again when another transform is verified)."""
    return Rival(fit, matches, (reference_semantic, target_semantic),
                 dict(coverage=coverage, cell=cell, window=WINDOW), search,
                 {} if done is None else done)


class Rival:
    def __init__(self, fit, matches, sides, windows, search, done):
        self.fit, self.matches, self.sides = fit, matches, sides
        self.windows, self.search, self.done = windows, search, done

    def __call__(self, transform):
        # the fit's model settings are all of it a refinement depends on besides the transform
        key = (transform.a, transform.b, transform.c, transform.d, transform.e, transform.f,
               self.fit.model, bool(self.fit.selection))
        if key not in self.done:     # the verification asks for the transform's own more than once
            self.done[key] = self._refined(transform)
        return self.done[key]

    def _refined(self, transform):
        polished = _polished(replace(self.fit, transform=transform), self.matches, self.search)
        refined, summary, pairs = _refit_on_windows(polished, self.matches, self.sides,
                                                    self.windows, NO_PROGRESS, RESCUE_SHIFT,
                                                    RESCUE_WINDOWS)
        if not summary["applied"]:
            pairs = replace(pairs, src=pairs.src[:0], dst=pairs.dst[:0],
                            information=pairs.information[:0])
        return pairs, refined.transform

    def agreement(self, transform, visit=None):
        """How the windows with markings on both sides meet under `transform`: `aligned`
        within MAX_SHIFT cells, `displaced` (the same paint, correlated farther off, up to
        REACH cells), the rest unlike (the two segmentations differ there). Unlike windows
        say nothing of the transform; displaced ones speak against it. visit: the indices of
        the windows with markings, when a pass under (nearly) this transform found them
        already; the others are not looked at again."""
        pairs = window_pairs(*self.sides, transform, max_shift=REACH, visit=visit,
                             **self.windows)
        cell = pairs.summary["cell_size"]
        off = np.hypot(*residuals_under(transform, pairs).T) / cell
        aligned = int(np.sum(off <= MAX_SHIFT))
        return {"windows": pairs.summary["windows"],
                "with_markings": pairs.summary["with_markings"], "aligned": aligned,
                "displaced": len(off) - aligned, "reach_cells": REACH}


def window_matches(pairs):
    """WindowPairs as Matches (method "paint window", classes unknown), for the products
    that list the pairs a transform was fitted on."""
    n = len(pairs.src)
    return Matches(pairs.src, pairs.dst, np.ones(n), np.zeros(n, int), np.zeros(n, int),
                   ["paint window"] * n)


def _fit_windows(src, dst, info, fit):
    """(Fit, how its model was chosen) of the window pairs: the user's model, or with `auto`
    (fit.selection set) the affine drawn towards the similarity."""
    if not fit.selection:
        return fit_robust(src, dst, info, fit.model), None
    return fit_robust(src, dst, info, "affine", DISTORTION), (
        f"affine on the refinement's windows, its shear and second scale drawn towards the "
        f"similarity (prior {DISTORTION:g})")


def _not_refined(fit, summary, min_windows):
    summary["applied"] = False
    summary.setdefault("note", f"{summary['aligned']} windows aligned (at least {min_windows} "
                               "needed): the transform of the matches is kept")
    if summary["with_markings"] >= min_windows and summary["aligned"] < min_windows:
        # markings on both sides, yet they do not meet under the fit: it is likely wrong
        return replace(fit, warnings=[*fit.warnings, _disagreement(summary)]), summary
    return fit, summary


def _polished(fit, matches, search):
    """`fit` polished on the whole overlap, in its own model (fitted to where the polished
    affine puts a grid over the target's data), or `fit` as it was when ECC fails or the
    markings agree less under the polished transform."""
    polished = search.polish(fit.transform)
    if polished is None:
        return fit
    t = _grid_fit(polished, search, fit.model).transform
    if search.score(t)["overall"] < search.score(fit.transform)["overall"]:
        return fit
    residuals = residuals_under(t, matches)
    return replace(fit, transform=t, residuals=residuals)


def alignment_fit(alignment, matches, model):
    """The whole-overlap alignment's transform as a Fit in `model` (with `auto`, marked so
    that the refinement chooses as it does for the matches' fit), its residuals those of
    `matches`: the start of a refinement that does not depend on the matches."""
    auto = model == AUTO
    fit = _grid_fit(alignment.transform, alignment.search, "similarity" if auto else model)
    residuals = residuals_under(fit.transform, matches)
    selection = auto and {"chosen": "similarity", "rule": "the alignment is a similarity; "
                          "the refinement's windows choose"}
    return replace(fit, residuals=residuals, selection=selection or None)


def residuals_under(transform, pairs):
    """(n, 2) transform(src) − dst of Matches or WindowPairs."""
    return np.column_stack(transform.apply(*pairs.src.T)) - pairs.dst


def _grid_fit(transform, search, model):
    """`transform` in `model`: fitted to where it puts a grid over the target's data."""
    x0, y0, x1, y1 = search.data_bounds
    gx, gy = (g.ravel() for g in np.meshgrid(np.linspace(x0, x1, 5), np.linspace(y0, y1, 5)))
    return fit_transform(np.column_stack([gx, gy]), np.column_stack(transform.apply(gx, gy)),
                         model)


@dataclass
class WindowPairs:
    src: np.ndarray              # (n, 2) target points …
    dst: np.ndarray              # (n, 2) … and the reference points they align with
    information: np.ndarray      # (n, 2, 2) how well each pair is fixed in each direction
    summary: dict
    marked: list                 # indices of the windows with markings on both sides


def window_pairs(reference_semantic, target_semantic, transform, *, coverage=None,
                 cell=None, window=WINDOW, max_shift=MAX_SHIFT, visit=None,
                 progress=NO_PROGRESS):
    """WindowPairs: per window of the overlap (or of the `visit` indices among them), the
    reference point at its centre, the target point the dense alignment puts there, and how
    well the window fixes that shift in each direction (its paint edges' structure tensor,
    trace 1). Windows shifted by more than `max_shift` cells are not believed."""
    ref, tgt, data = _sources(reference_semantic, target_semantic, coverage)
    check_same_crs([s for s in (ref, tgt, data) if s])
    cell = cell or max(ref.grid.dx, ref.grid.dy, tgt.grid.dx, tgt.grid.dy)
    summary = {"windows": 0, "with_markings": 0, "aligned": 0, "window_m": window,
               "cell_size": cell}
    try:
        grid = common_grid(ref.grid, tgt.grid, cell, (reference_semantic, target_semantic))
    except OverlapError:
        return WindowPairs(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)), summary, [])
    size = max(round(window / cell), MIN_WINDOW_CELLS)
    windows = plan_windows(grid, size, size // 2 - 1)     # overlapping by about half
    visit = _with_paint(ref, windows, 2 * cell) if visit is None else visit
    to_target = transform.inverse()
    readers = threads.PerThread(lambda: _readers(reference_semantic, target_semantic,
                                                 coverage, cell))
    aligned = threads.in_order(lambda i: _align_window(*readers.get(), windows[i].grid,
                                                       to_target, cell, max_shift),
                               visit, threads.THREADS, "semreg-window")
    pairs, marked = [], []
    for k, (i, pair) in enumerate(zip(visit, aligned)):
        progress.check()
        if pair is not None:
            marked.append(i)
        if pair:
            pairs.append(pair)
        progress.set((k + 1) / len(visit))
    summary.update(windows=len(windows), with_markings=len(marked), aligned=len(pairs))
    src, dst, info = (np.reshape([p[i] for p in pairs], shape)
                      for i, shape in enumerate(((-1, 2), (-1, 2), (-1, 2, 2))))
    return WindowPairs(src, dst, info, summary, marked)


def _sources(reference_semantic, target_semantic, coverage):
    return (RasterSource(reference_semantic, "reference semantic", "classes"),
            RasterSource(target_semantic, "target semantic", "classes"),
            RasterSource(coverage, "target", "image") if coverage else None)


def _readers(reference_semantic, target_semantic, coverage, cell):
    """Both sides (paint, at the common cell) and the coverage source, opened anew: one
    set per thread (threads.PerThread)."""
    ref, tgt, data = _sources(reference_semantic, target_semantic, coverage)
    return (Side(None, ref, "paint", cell), Side(None, tgt, "paint", cell)), data


def _with_paint(reference, windows, margin):
    """Indices of the windows whose footprint, and `margin` around it, holds a marked cell
    of the reference semantic raster. The others would render black and be skipped anyway;
    most windows over a drive hold no paint, and rendering them cost half of a pass (9.8 of
    a 5 904-window pass's seconds at 2 cm, 10 M points, 160 m)."""
    total, grid = _paint_blocks(reference)
    keep = []
    for w in windows:
        x0, y0, x1, y1 = w.grid.bounds
        got = grid.pixel_window((x0 - margin, y0 - margin, x1 + margin, y1 + margin))
        if got is None:
            continue
        c0, r0, cols, rows = got
        c1, r1 = c0 + cols, r0 + rows
        if total[r1, c1] - total[r0, c1] - total[r1, c0] + total[r0, c0] > 0:
            keep.append(w.index)
    return keep


def _paint_blocks(reference):
    """(summed-area table of the reference's marked_blocks, their Grid), made once per
    raster file: each refinement, each hypothesis the verification refines, plans a full
    pass over the same reference, which on a raster tens of thousands of pixels a side takes
    seconds to read."""
    try:
        stat = os.stat(reference.path)
    except OSError:         # not a plain file (a GDAL virtual path): read it again
        return _summed(reference)
    return _paint_blocks_of(reference.path, stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=2)
def _paint_blocks_of(path, mtime_ns, size):
    return _summed(RasterSource(path, "reference semantic", "classes"))


def _summed(reference):
    blocks, grid = reference.marked_blocks()
    return cv2.integral(blocks.astype(np.uint8)), grid


def _align_window(sides, data, grid, to_target, cell, max_shift):
    """(target point, reference point, information) at the window's centre; None when the
    window has too few markings; () when the alignment is not believable."""
    ref_view, tgt_view = View(grid), View(grid, to_target)
    a = sides[0].render(ref_view)[0].astype(np.float32)
    if np.mean(a > 127) < MIN_MARKING_SHARE:     # most windows: looked no further
        return None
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
    return src, dst, _information(a, mask, ref_view)


def _information(image, mask, view):
    """The structure tensor of the image's edges over the mask, in map axes, trace 1."""
    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3)[mask > 0].astype(float)
    gy = cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3)[mask > 0].astype(float)
    tensor = np.array([[gx @ gx, gx @ gy], [gx @ gy, gy @ gy]])
    # image gradients → map gradients: through the inverse of the pixel → map Jacobian
    x, y = view.to_map(np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    jac_inv = np.linalg.inv(np.array([[x[1] - x[0], x[2] - x[0]], [y[1] - y[0], y[2] - y[0]]]))
    tensor = jac_inv.T @ tensor @ jac_inv
    return tensor / max(np.trace(tensor), 1e-12)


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
