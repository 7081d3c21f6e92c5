"""How far a corridor correction leaves a corridor scene's points from the truth.

Streams the scene's LAZ tiles; for every point, the truth (truth_corridor.json at its GPS
time) against the point as delivered (before) and as corrected (after). Errors are reported
over the whole drive and per stretch of `bin_s` seconds, so stretches can be told apart
(e.g. those near markings from the bare ones).
"""
import laspy
import numpy as np

CHUNK = 1_000_000


def corridor_errors(tiles, truth, corridor, bin_s=2.0):
    """{"before": stats, "after": stats, "bins": [{"t0", "rms_after", "max_after", …}]}."""
    acc = {}
    for tile in tiles:
        with laspy.open(str(tile)) as reader:
            for pts in reader.chunk_iterator(CHUNK):
                _add(acc, pts, truth, corridor, bin_s)
    keys = sorted(acc)
    bins = [{"t0": k * bin_s, "t1": (k + 1) * bin_s, **_stats(acc[k])} for k in keys]
    total = np.array([acc[k] for k in keys])
    whole = [*total[:, :3].sum(axis=0), *total[:, 3:].max(axis=0)]
    return {"points": int(whole[0]), **_stats(whole), "bins": bins}


def _add(acc, pts, truth, corridor, bin_s):
    x, y, t = np.asarray(pts.x), np.asarray(pts.y), np.asarray(pts.gps_time)
    tx, ty = truth.apply(x, y, t)
    cx, cy = corridor.apply(x, y, corridor.parameter_of(x, y, t))
    before, after = np.hypot(x - tx, y - ty), np.hypot(cx - tx, cy - ty)
    k = np.floor(t / bin_s).astype(np.int64)
    for key in np.unique(k):
        m = k == key
        a = acc.setdefault(int(key), [0, 0.0, 0.0, 0.0, 0.0])   # n, Σb², Σa², max b, max a
        a[0] += int(m.sum())
        a[1] += float((before[m] ** 2).sum())
        a[2] += float((after[m] ** 2).sum())
        a[3] = max(a[3], float(before[m].max()))
        a[4] = max(a[4], float(after[m].max()))


def _stats(a):
    n = max(a[0], 1)
    return {"rms_before": (a[1] / n) ** 0.5, "max_before": a[3],
            "rms_after": (a[2] / n) ** 0.5, "max_after": a[4]}
