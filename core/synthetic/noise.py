"""Smooth random fields defined on map coordinates, so tiles and sensors agree everywhere."""
import numpy as np


def _hash(ix, iy, seed):
    # integer lattice hash → [0, 1); stable across platforms (uint64 arithmetic wraps)
    h = (ix.astype(np.int64).astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)
         ^ iy.astype(np.int64).astype(np.uint64) * np.uint64(0xC2B2AE3D27D4EB4F)
         ^ np.uint64(seed * 0x165667B19E3779F9 % (1 << 63)))
    h ^= h >> np.uint64(31)
    h *= np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(29)
    return (h >> np.uint64(11)).astype(np.float64) / float(1 << 53)


def value_noise(x, y, scale, seed=0):
    """Value noise in [0, 1) with feature size `scale` metres, at map points (x, y)."""
    with np.errstate(over="ignore"):
        u = np.asarray(x, dtype=np.float64) / scale
        v = np.asarray(y, dtype=np.float64) / scale
        iu, iv = np.floor(u), np.floor(v)
        fu, fv = u - iu, v - iv
        fu, fv = fu * fu * (3 - 2 * fu), fv * fv * (3 - 2 * fv)
        n00, n10 = _hash(iu, iv, seed), _hash(iu + 1, iv, seed)
        n01, n11 = _hash(iu, iv + 1, seed), _hash(iu + 1, iv + 1, seed)
        return (n00 * (1 - fu) + n10 * fu) * (1 - fv) + (n01 * (1 - fu) + n11 * fu) * fv


def fractal_noise(x, y, scale, seed=0, octaves=4):
    """Sum of value-noise octaves, normalised to about [0, 1)."""
    total, amp, norm = 0.0, 1.0, 0.0
    for k in range(octaves):
        total = total + amp * value_noise(x, y, scale / 2 ** k, seed + 101 * k)
        norm += amp
        amp *= 0.5
    return total / norm
