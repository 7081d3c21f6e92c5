"""Least-squares transform from point pairs, conditioned around a local origin.

Map coordinates run into the millions; squaring them in normal equations loses digits, so the
fit works on coordinates relative to the pairs' centroids and converts back at the end.
Models: `affine` (6 parameters), `similarity` (4), `translation` (2), and `auto`, which takes
the affine only where the pairs cover an area and show its two extra parameters (shear, a
second scale) are real: see select_model.
"""
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import LineString

from .controlpoints import ControlPoint, write_points_file
from .errors import EstimationError
from .transform import Affine, write_transform_json
from .vector_io import write_layer

MODELS = {"affine": 3, "similarity": 2, "translation": 1}  # minimum pairs for each
AUTO = "auto"
CHOICES = (AUTO, *MODELS)    # what a user picks from
AUTO_MIN_SPREAD = 0.4        # pairs in a strip thinner than this never get the affine
AUTO_MIN_PAIRS = 8           # fewer cannot show the affine's two extra parameters
AUTO_MARGIN = 0.05           # the affine must predict held-out halves this much better
# the errors of dense window pairs are correlated (a marking segmented a little wide on one
# side moves every window on it): on randomized scenes the affine's shear and second scale came
# out off by about four times their formal standard errors
SYSTEMATIC = 4.0
# window pairs whose two segmentations differ (a worn marking found on one side only, the
# sparse far edge of a scan) sit centimetres off where the rest agree within millimetres
ROBUST_K = 1.5       # Huber's corner, in robust standard deviations of the pairs' misfit
ROBUST_ROUNDS = 6
PARAM_NAMES = {"affine": ["a", "b", "c", "d", "e", "f"],
               "similarity": ["s_cos", "s_sin", "e", "f"],
               "translation": ["e", "f"]}


@dataclass
class Fit:
    transform: Affine
    model: str
    origin_src: tuple
    origin_dst: tuple
    residuals: np.ndarray            # (n, 2): transformed src − dst
    sigma0: float                    # a-posteriori standard deviation of unit weight (m)
    std_errors: dict                 # parameter name → standard error
    condition: float                 # condition number of the conditioned design
    warnings: list = field(default_factory=list)
    selection: dict = None           # how `auto` chose the model, else None

    def stats(self):
        return residual_stats(self.residuals)


def residual_stats(res):
    """RMSE in x, y and 2D, mean, median and max 2D error of (n, 2) residuals."""
    res = np.asarray(res, dtype=float).reshape(-1, 2)
    if len(res) == 0:
        return {"n": 0}
    d = np.hypot(res[:, 0], res[:, 1])
    return {"n": int(len(res)), "rmse_x": float(np.sqrt(np.mean(res[:, 0] ** 2))),
            "rmse_y": float(np.sqrt(np.mean(res[:, 1] ** 2))),
            "rmse_2d": float(np.sqrt(np.mean(d ** 2))), "mean_2d": float(d.mean()),
            "median_2d": float(np.median(d)), "max_2d": float(d.max())}


def _design(xs, model):
    """Design matrix for stacked observations [X1..Xn, Y1..Yn] in centred coordinates."""
    n = len(xs)
    x, y = xs[:, 0], xs[:, 1]
    one, zero = np.ones(n), np.zeros(n)
    if model == "affine":
        top = np.column_stack([x, y, zero, zero, one, zero])
        bottom = np.column_stack([zero, zero, x, y, zero, one])
    elif model == "similarity":
        top = np.column_stack([x, -y, one, zero])
        bottom = np.column_stack([y, x, zero, one])
    else:
        top = np.column_stack([one, zero])
        bottom = np.column_stack([zero, one])
    return np.vstack([top, bottom])


def _to_affine(p, model):
    if model == "affine":
        return Affine(*p)
    if model == "similarity":
        return Affine(p[0], -p[1], p[1], p[0], p[2], p[3])
    return Affine(1.0, 0.0, 0.0, 1.0, p[0], p[1])


def fit_transform(src, dst, model="affine"):
    """Fit dst ≈ T(src); raises EstimationError when the pairs cannot determine the model."""
    if model == AUTO:
        chosen, selection = select_model(src, dst)
        fit = fit_transform(src, dst, chosen)
        fit.selection = selection
        return fit
    if model not in MODELS:
        raise EstimationError(f"unknown model {model!r}; use one of {', '.join(CHOICES)}")
    src = np.asarray(src, dtype=float).reshape(-1, 2)
    dst = np.asarray(dst, dtype=float).reshape(-1, 2)
    n, need = len(src), MODELS[model]
    if n < need:
        raise EstimationError(f"{n} point pairs cannot determine a {model} transform "
                              f"(at least {need} needed); add control points or matches")
    xs = src - src.mean(axis=0)
    spread = _spread_ratio(xs)
    if model == "affine" and spread < 1e-3:
        raise EstimationError(f"the {n} point pairs are (nearly) collinear; an affine transform "
                              "needs points spread in two directions — add points off the line "
                              "or fit a similarity or a translation")
    if model == "similarity" and not np.abs(xs).max() > 0:
        raise EstimationError(f"the {n} point pairs all sit at one place; a similarity needs "
                              "two distinct points — add points or fit a translation only")
    return _solve(src, dst, model, None, None, spread)


def fit_weighted(src, dst, information, model="affine", distortion=None):
    """Fit dst ≈ T(src) where pair i counts by its 2×2 information matrix (n, 2, 2): a pair
    from a window that sees one straight line fixes the shift across that line only.

    distortion (affine only): the prior standard deviation of the affine's non-conformal
    part (its shear and the difference of its two scales). The affine then keeps those terms
    only as far as the pairs show them beyond their correlated errors (SYSTEMATIC times the
    scatter); where they do not (pairs in a strip along one road), it stays near the
    similarity instead of tilting across the road. Raises EstimationError when the pairs
    fix the transform in fewer directions than it has parameters.
    """
    src = np.asarray(src, dtype=float).reshape(-1, 2)
    dst = np.asarray(dst, dtype=float).reshape(-1, 2)
    if len(src) < MODELS[model]:
        raise EstimationError(f"{len(src)} point pairs cannot determine a {model} transform")
    return _solve(src, dst, model, np.asarray(information, float), distortion,
                  _spread_ratio(src - src.mean(axis=0)))


def fit_robust(src, dst, information, model="affine", distortion=None):
    """fit_weighted, each pair's weight cut by Huber's function of its misfit (iteratively
    reweighted): a pair off by several times the others' scatter, measured in its own
    information metric, counts as if it were off by ROBUST_K of it. Huber's, not a
    redescending one (Cauchy's, Tukey's): its solution does not depend on where the
    reweighting starts, and a redescending weight let a highway's few dash ends be voted
    down, locking a scale 0.6 % off (bench_robustness seed 1021: 15 cm, verdict ok)."""
    information = np.asarray(information, float)
    weight = np.ones(len(information))
    for _ in range(ROBUST_ROUNDS):
        fit = fit_weighted(src, dst, information * weight[:, None, None], model, distortion)
        r = fit.residuals
        weight, _ = huber_weights(np.sqrt(np.einsum("ni,nij,nj->n", r, information, r)))
    return fit


def huber_weights(misfit, floor=1e-12):
    """(weights, robust scale) of misfits: 1 within ROBUST_K robust standard deviations
    (from the median, at least `floor`), falling as 1/misfit beyond."""
    scale = max(1.4826 * float(np.median(misfit)), floor)
    return np.minimum(1.0, ROBUST_K * scale / np.maximum(misfit, 1e-300)), scale


def _solve(src, dst, model, information, distortion, spread):
    """The (weighted, optionally regularised) least-squares Fit, in centred coordinates."""
    n, need = len(src), MODELS[model]
    o_s, o_d = src.mean(axis=0), dst.mean(axis=0)
    blocks = _design(src - o_s, model).reshape(2, n, -1).transpose(1, 0, 2)   # (n, 2, k)
    obs = dst - o_d
    # columns scaled by the pairs' geometry (not by their weights, which would hide a
    # direction no pair fixes)
    scale = np.maximum(np.abs(blocks).max(axis=(0, 1)), 1e-12)
    if information is not None:
        # whiten each pair by U with UᵀU = its information
        root = np.linalg.cholesky(information + 1e-12 * np.eye(2)).transpose(0, 2, 1)
        blocks, obs = root @ blocks, np.einsum("nij,nj->ni", root, obs)
    A, b = blocks.reshape(-1, blocks.shape[2]), obs.ravel()
    cond = float(np.linalg.cond(A / scale))
    if information is not None and not cond < 1e5:
        raise EstimationError("the weighted pairs fix the transform in too few directions "
                              "(all on parallel lines?)")
    p, *_ = np.linalg.lstsq(A, b, rcond=None)
    dof = 2 * n - A.shape[1]
    sigma0 = float(np.sqrt(np.sum((A @ p - b) ** 2) / dof)) if dof > 0 else float("nan")
    normal = A.T @ A
    if distortion and model == "affine" and dof > 0:
        # rows u = (a − d)/2 and v = (b + c)/2 (0 for a similarity), against the data whitened
        # by its correlated error
        data_sd = max(SYSTEMATIC * sigma0, 1e-9)
        prior = np.array([[0.5, 0, 0, -0.5, 0, 0], [0, 0.5, 0.5, 0, 0, 0]]) / distortion
        normal = normal / data_sd ** 2 + prior.T @ prior
        p = np.linalg.solve(normal, A.T @ b / data_sd ** 2)
        normal = normal * sigma0 ** 2      # cov below: the regularised system's inverse
    local = _to_affine(p, model)
    # back to absolute coordinates: X = A·(x − o_s) + t + o_d
    e = local.e + o_d[0] - (local.a * o_s[0] + local.b * o_s[1])
    f = local.f + o_d[1] - (local.c * o_s[0] + local.d * o_s[1])
    transform = Affine(local.a, local.b, local.c, local.d, e, f)
    resid = np.column_stack(transform.apply(src[:, 0], src[:, 1])) - dst
    cov = np.linalg.pinv(normal) * (sigma0 ** 2 if dof > 0 else np.nan)
    std = dict(zip(PARAM_NAMES[model], np.sqrt(np.abs(np.diag(cov))).tolist()))
    fit = Fit(transform, model, tuple(o_s), tuple(o_d), resid, sigma0, std, cond)
    fit.warnings = _warnings(n, need, spread, cond, dof)
    return fit


def select_model(src, dst):
    """('affine' or 'similarity', how it was chosen).

    Matches along one road lie in a thin strip, and their small local biases (a marking
    segmented a little wider in one sensor) tilt an affine's cross-road terms, its second
    scale and shear, by far more than their standard errors admit; the error then grows with
    the distance from the road. Measured on the synthetic scenes, the similarity is then the
    better transform even where the strip's own cross-validation slightly favours the affine.
    So the affine is taken only when the pairs cover an area (spread ratio at least
    AUTO_MIN_SPREAD) and it predicts each half of them, split across either principal axis,
    from the other half clearly better than the similarity does.
    """
    src = np.asarray(src, dtype=float).reshape(-1, 2)
    dst = np.asarray(dst, dtype=float).reshape(-1, 2)
    spread = _spread_ratio(src - src.mean(axis=0)) if len(src) else 0.0
    info = {"spread_ratio": spread, "rule": f"affine when the spread ratio is at least "
            f"{AUTO_MIN_SPREAD} and its held-out RMSE {AUTO_MARGIN:.0%} below the similarity's"}
    if len(src) < AUTO_MIN_PAIRS or spread < AUTO_MIN_SPREAD:
        return "similarity", {"chosen": "similarity", **info}
    cv = {m: _halves_rmse(src, dst, m) for m in ("affine", "similarity")}
    chosen = "affine" if cv["affine"] < (1 - AUTO_MARGIN) * cv["similarity"] else "similarity"
    return chosen, {"chosen": chosen, "cv_rmse": cv, **info}


def _halves_rmse(src, dst, model):
    """2D RMSE of each half of the pairs (split at the median across either principal axis)
    under a fit on the other half: a test of extrapolation, which is how a transform from
    matches on the road is used off it. inf when a half cannot determine the model."""
    centred = src - src.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    along = centred @ axes.T
    errors = []
    for axis in (0, 1):
        upper = along[:, axis] > np.median(along[:, axis])
        for held in (upper, ~upper):
            try:
                t = fit_transform(src[~held], dst[~held], model).transform
            except EstimationError:
                return float("inf")
            errors.append(np.column_stack(t.apply(src[held, 0], src[held, 1])) - dst[held])
    return float(np.sqrt(np.mean(np.sum(np.concatenate(errors) ** 2, axis=1))))


def _spread_ratio(centred):
    """Smaller over larger singular value of centred points: 0 for collinear, 1 for a disc."""
    if len(centred) < 2:
        return 0.0
    s = np.linalg.svd(centred, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def _warnings(n, need, spread, cond, dof):
    out = []
    if dof <= 0:
        out.append(f"only {n} pairs: the fit is exact and has no redundancy, so no accuracy "
                   "can be estimated; add pairs")
    elif n < 4 * need:
        out.append(f"only {n} pairs: accuracy figures are weak; {4 * need} or more are advised")
    if spread < 0.15:
        out.append(f"pairs are poorly spread (spread ratio {spread:.2f}; 1 is even): the "
                   "transform is weak across the main direction of the points")
    if cond > 1e6:
        out.append(f"the fit is ill-conditioned (condition number {cond:.2g})")
    return out


def leave_one_out(src, dst, model="affine"):
    """For each pair, its residual under a transform fitted on all the others ((n, 2))."""
    src = np.asarray(src, dtype=float).reshape(-1, 2)
    dst = np.asarray(dst, dtype=float).reshape(-1, 2)
    out = np.full((len(src), 2), np.nan)
    for i in range(len(src)):
        keep = np.arange(len(src)) != i
        try:
            t = fit_transform(src[keep], dst[keep], model).transform
        except EstimationError:
            continue
        out[i] = np.array(t.apply(src[i, 0], src[i, 1])) - dst[i]
    return out


def estimate_outputs(fit, matches, crs, crs_wkt, json_path, residuals_path=None,
                     points_path=None, extra=None):
    """Write the stage's files: transform JSON, residual vectors layer, `.points` file.

    Residual vectors start at the reference point and end where the transform puts the
    point-cloud point. Returns the transform JSON document.
    """
    stats = fit.stats()
    doc = write_transform_json(
        json_path, fit.transform, crs, model=fit.model,
        conditioning_origin={"src": list(fit.origin_src), "dst": list(fit.origin_dst)},
        residuals=stats, sigma0=fit.sigma0, std_errors=fit.std_errors,
        condition_number=fit.condition, warnings=fit.warnings,
        **({"model_selection": fit.selection} if fit.selection else {}), **(extra or {}))
    pred = np.column_stack(fit.transform.apply(matches.src[:, 0], matches.src[:, 1]))
    if residuals_path:
        fields = [("match", int), ("dx", float), ("dy", float), ("residual", float),
                  ("dst_class", int)]
        feats = ((LineString([matches.dst[i], pred[i]]),
                  {"match": i + 1, "dx": float(fit.residuals[i, 0]),
                   "dy": float(fit.residuals[i, 1]),
                   "residual": float(np.hypot(*fit.residuals[i])),
                   "dst_class": int(matches.dst_class[i])}) for i in range(len(matches)))
        write_layer(residuals_path, "residuals", "LineString", fields, feats, crs_wkt)
    if points_path:
        pts = [ControlPoint(f"M{i + 1}", *matches.src[i], *matches.dst[i], True, "control",
                            "auto") for i in range(len(matches))]
        write_points_file(points_path, pts, crs_wkt,
                          {p.gcp_id: tuple(fit.residuals[i]) for i, p in enumerate(pts)})
    return doc
