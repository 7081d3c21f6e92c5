"""The consistency gate: per window, the matches that agree with the coarse alignment.

Repeated markings (crossing stripes, dashes) make matches that are off by one period yet well
inside the prior offset. Once the whole-overlap alignment (overlap.py) is known, the true
matches of a window all leave the same small residual from it; the gate keeps the matches
within `tolerance` of the residual most matches of the window agree on. That vote counts only
residuals within `radius` of the alignment, which is less than half a crossing's period: a
window whose matches mostly sit a stripe off cannot move the vote there. Voting per window
lets a slow drift or a small scale error along a drive through.
"""
import numpy as np


def consistent(pairs, alignment, tolerance, radius):
    """Mask of the pairs whose residual from `alignment` lies within `tolerance` of the
    residual shared by most of those within `radius` of it."""
    if len(pairs) == 0:
        return np.zeros(0, bool)
    x, y = alignment.apply(pairs.src[:, 0], pairs.src[:, 1])
    residual = pairs.dst - np.column_stack([x, y])
    near = np.hypot(*residual.T) <= radius
    if not near.any():
        return np.zeros(len(pairs), bool)
    # vote in bins of the tolerance; the fullest bin's median is the shared residual
    cells = np.floor(residual[near] / tolerance).astype(np.int64)
    _, bin_of, votes = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    mode = np.median(residual[near][bin_of.ravel() == np.argmax(votes)], axis=0)
    return np.hypot(*(residual - mode).T) <= tolerance
