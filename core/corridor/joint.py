"""The joint adjustment: one correction fitted to the paint windows of every trusted segment.

A drive's error is its position system's at each moment: a shift of the vehicle and an error
of its heading, a rigid motion that changes along the drive. A segment's own affine takes the
part of that change inside its 40 m as a rotation and a scale, right on the road and wrong
beside it: on the 1 km bench drive 0.1–0.3° and 0.1–0.3 %, 15 cm off at 30 m from the track
down a side street. So each knot here is rigid, a heading error and a shift of the track's
point at the knot's time, a–f linear between knots as the contract has it, and all knots are
fitted together by least squares to the window pairs of every trusted segment (each window at
its own time, where the track passes nearest, turned about the track there), weighted by each
window's information, with priors on how far a knot bends away from the line through its
neighbours and on the heading's size, and Huber weights for windows far off the others
(estimate.huber_weights). Knots between trusted ones that have no windows of their own
follow their neighbours through those priors.

A heading error moves a point along the track by its distance across it, so paint within a
few metres of the track hardly fixes it: 30 m down a side street it is what is left.
"""
import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from ..errors import RefusedError
from ..estimate import ROBUST_ROUNDS, huber_weights
from .correction import track_points

# how far a knot may leave the line through its two neighbours (knots a segment apart): the
# drift's waves and outage ramps bend the shift by up to a few centimetres per 40 m, the
# heading drifts far slower. On the windows of the 1 km winding bench drive's segments: these
# 1.4 cm RMS, 4.9 cm max; 0.05–0.5 m change nothing, 0.0025° 4.9 cm and 0.01° 7.1 cm (without
# HEADING_SIGMA)
SHIFT_BEND = 0.02            # m
HEADING_BEND = 0.005         # degrees
# the heading error of a mobile mapping system's inertial unit (its spec in GNSS outages:
# 0.02–0.1°). Without it the 500 m bench drive's heading drifted to 0.16° off, 7.9 cm at its
# worst point; with it 0.07° and 5.5 cm (1 km: 4.6 -> 4.9 cm)
HEADING_SIGMA = 0.05         # degrees
MIN_WINDOWS = 6
FIRST_SCALE = 0.01
SCALE_FLOOR = 1e-3           # m: windows never count as better than this


def adjust(at, windows, track, per_segment=1):
    """(n, 6) a–f of rigid knots at parameter values `at` (sorted), fitted together.

    windows: (src, dst, information, t) arrays of the trusted segments' window pairs (target
    and reference points, (m, 2, 2) information, each one's parameter value, within `at`'s
    range); track: the plan's [[parameter, x, y], ...], which places each knot;
    per_segment: knots per segment. The bend priors are for knots a segment apart: knots
    k times as close bend 1/k² as far for the same curvature."""
    at, track = np.asarray(at, float), np.asarray(track, float)
    src, dst, info, t = windows
    if len(src) < MIN_WINDOWS:
        raise RefusedError(f"the trusted segments hold {len(src)} paint windows between them "
                           f"(at least {MIN_WINDOWS} are needed to fit the correction)")
    centres = track_points(track, at)
    blend = _Blend(at, t)
    # each window turns about the vehicle's place at its own time, as the heading error does
    # (about the knots' places, the heading would also bend the shift between knots: the fit
    # took a shift's curvature for heading, 0.04° off on windows made exact from the truth)
    pivots = track_points(track, np.clip(t, at[0], at[-1]))
    state = np.zeros((len(at), 3))              # heading (radians), shift x, shift y
    # the first round is plain least squares with windows taken as good to a centimetre;
    # then each window counts by its misfit against the others' scatter
    weight, scale = np.ones(len(src)), FIRST_SCALE
    whiten = _whitening(info)
    prior = sparse.vstack([_bend_prior(at, 1.0 / per_segment ** 2),
                           _heading_prior(len(at))]).tocsr()
    for k in range(ROBUST_ROUNDS):
        residual, jac = _linearised(state, pivots, blend, src, dst)
        r = (whiten @ residual.ravel()).reshape(-1, 2)
        if k:
            weight, scale = huber_weights(np.hypot(r[:, 0], r[:, 1]), SCALE_FLOOR)
        state = state + _step(whiten @ jac, r, weight / scale ** 2, prior, state)
    return _coefficients(state, centres)


class _Blend:
    """Which two knots each window's time falls between, and the weight of the second."""

    def __init__(self, span, t):
        tc = np.clip(t, span[0], span[-1])
        self.i = np.clip(np.searchsorted(span, tc, side="right") - 1, 0, len(span) - 2)
        self.w = (tc - span[self.i]) / (span[self.i + 1] - span[self.i])

    def pairs(self):
        """(knot index, weight) of both ends."""
        return [(self.i, 1.0 - self.w), (self.i + 1, self.w)]


def _linearised(state, pivots, blend, src, dst):
    """dst − the correction of src under `state`, and its sparse Jacobian (2m × 3n) in
    state's unknowns: the corrected point is Σ w·(R(θ)(p − c) + c + shift) over its knots,
    c the track's point at the window's time. The knots' a–f turn about their own track
    points instead; for headings that change as slowly as the prior lets them, the two
    differ by under a millimetre."""
    n, m = len(state), len(src)
    predicted = np.zeros((m, 2))
    rows, cols, vals = [], [], []
    obs = np.arange(m)
    for k, w in blend.pairs():
        th = state[k, 0]
        cos, sin = np.cos(th), np.sin(th)
        d = src - pivots
        turned = np.column_stack([cos * d[:, 0] - sin * d[:, 1], sin * d[:, 0] + cos * d[:, 1]])
        predicted += w[:, None] * (turned + pivots + state[k, 1:])
        # ∂/∂θ of R(θ)d is R(θ + 90°)d = (−turned_y, turned_x)
        for row, (dth, axis) in enumerate(((-turned[:, 1], 1), (turned[:, 0], 2))):
            rows += [2 * obs + row] * 2
            cols += [3 * k, 3 * k + axis]
            vals += [w * dth, w]
    jac = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                            shape=(2 * m, 3 * n))
    return dst - predicted, jac


def _heading_prior(n):
    """Rows θ_k / HEADING_SIGMA: the heading error is small, and where the windows hardly
    fix it (paint within a few metres of the track) it stays small instead of drifting
    along a line the bend prior does not see."""
    if not HEADING_SIGMA:
        return sparse.csr_matrix((0, 3 * n))
    return sparse.csr_matrix((np.full(n, 1.0 / np.radians(HEADING_SIGMA)),
                              (np.arange(n), 3 * np.arange(n))), shape=(n, 3 * n))


def _bend_prior(span, scale=1.0):
    """Sparse rows (one per inner knot and unknown) of the knots' divided second differences,
    times the mean spacing (the plain second difference for even spacing), over their bend."""
    n = len(span)
    if n < 3:
        return sparse.csr_matrix((0, 3 * n))
    h1, h2 = np.diff(span)[:-1], np.diff(span)[1:]
    mean = (h1 + h2) / 2
    coef = np.column_stack([mean / h1, -mean / h1 - mean / h2, mean / h2])
    rows, cols, vals = [], [], []
    bends = np.array([np.radians(HEADING_BEND), SHIFT_BEND, SHIFT_BEND]) * scale
    for unknown, bend in enumerate(bends):
        for k in range(n - 2):
            row = unknown * (n - 2) + k
            rows += [row] * 3
            cols += [3 * (k + j) + unknown for j in range(3)]
            vals += list(coef[k] / bend)
    return sparse.csr_matrix((vals, (rows, cols)), shape=(3 * (n - 2), 3 * n))


def _whitening(info):
    """Block-diagonal sparse matrix of each window's U, UᵀU = its information."""
    u = np.linalg.cholesky(info + 1e-12 * np.eye(2)).transpose(0, 2, 1)
    m = len(u)
    rows = np.repeat(2 * np.arange(m), 4) + np.tile([0, 0, 1, 1], m)
    cols = np.repeat(2 * np.arange(m), 4) + np.tile([0, 1, 0, 1], m)
    return sparse.csr_matrix((u.reshape(-1), (rows, cols)), shape=(2 * m, 2 * m))


def _step(a, r, weight, prior, state):
    """The Gauss–Newton step of the weighted, regularised least squares (a: the whitened
    Jacobian, r: the whitened residuals)."""
    n, m = state.shape[0], len(r)
    w = sparse.diags(np.repeat(weight, 2))
    normal = (a.T @ w @ a + prior.T @ prior + 1e-12 * sparse.identity(3 * n)).tocsc()
    rhs = a.T @ (w @ r.reshape(2 * m)) - prior.T @ (prior @ state.ravel())
    return np.asarray(spsolve(normal, rhs)).reshape(n, 3)


def _coefficients(state, centres):
    """a–f of each knot: turned by its heading about its track point, then shifted."""
    th, shift = state[:, 0], state[:, 1:]
    a, b, c, d = np.cos(th), -np.sin(th), np.sin(th), np.cos(th)
    cx, cy = centres[:, 0], centres[:, 1]
    e = cx + shift[:, 0] - (a * cx + b * cy)
    f = cy + shift[:, 1] - (c * cx + d * cy)
    return np.column_stack([a, b, c, d, e, f])
