"""From the segments' own transforms to one smooth correction along the drive.

A knot per segment, at the mean GPS time (or distance) of its points. A segment is trusted when
the chain registered it and its verification said ok (or doubtful, when the user accepts that),
and when it agrees with its trusted neighbours: a transform that moves the segment's centre
more than `max_jump` away from what its neighbours say there is an outlier. Every other knot
is bridged: its a–f are interpolated from the nearest trusted knots on either side, and it is
flagged with the reason, so no segment's own estimate is ever used without its verdict.
"""
import numpy as np

from ..errors import RefusedError
from .correction import KEYS, Corridor

MAX_JUMP = 0.25     # metres


def build_corridor(results, crs, parameter, path, accept_doubtful=False, max_jump=MAX_JUMP,
                   track=None):
    """The Corridor of a run's segment results (those with points); `track` is the plan's."""
    rows = sorted((r for r in results if r.get("points")), key=lambda r: r["centre"])
    accepted = ("ok", "doubtful") if accept_doubtful else ("ok",)
    trust = [r.get("status") == "ok" and r.get("verdict") in accepted for r in rows]
    if not any(trust):
        raise RefusedError(_none_trusted(results))
    reasons = [None if t else _why(r) for r, t in zip(rows, trust)]
    for i in _outliers(rows, trust, max_jump):
        trust[i], reasons[i] = False, f"disagrees with its neighbours by more than {max_jump} m"
    good = [i for i, t in enumerate(trust) if t]
    trusted = Corridor([rows[i]["centre"] for i in good], [_coefs(rows[i]) for i in good], crs)
    at = np.array([r["centre"] for r in rows])
    coefs = np.array([_coefs(r) if t else trusted.coefficients([r["centre"]])[0]
                      for r, t in zip(rows, trust)])
    knots = [_meta(r, t, why, _gap(r["centre"], trusted.at))
             for r, t, why in zip(rows, trust, reasons)]
    flagged = [k["segment"] for k in knots if k["bridged"]]
    return Corridor(at, coefs, crs, parameter, path, knots,
                    extra={"flagged_segments": flagged, "trusted_segments": len(good),
                           "max_jump_m": max_jump}, track=track)


def _coefs(result):
    return [result["transform"][k] for k in KEYS]


def _why(result):
    if result.get("status") == "ok":
        return f"verification {result.get('verdict')}"
    return f"{result.get('status')}, verdict {result.get('verdict')}: {result.get('reason', '')}"


def _none_trusted(results):
    parts = [f"segment {r['index']}: {_why(r)}" for r in results]
    return ("no segment of the drive could be registered and verified, so there is nothing to "
            "correct it with (" + "; ".join(parts)[:2000] + "). Try longer segments "
            "(SEGMENT_LENGTH), a larger MAX_OFFSET, or check that the ortho covers the drive")


def _outliers(rows, trust, max_jump):
    """Trusted rows that disagree with the line through their trusted neighbours (one on
    each side) at the row's own centre point: the worst one first, then again without it, so
    one bad segment does not make its neighbours look bad."""
    good = [i for i, t in enumerate(trust) if t]
    out = []
    while len(good) >= 3:
        jumps = [_jump(rows, good[k - 1], good[k], good[k + 1]) for k in range(1, len(good) - 1)]
        worst = int(np.argmax(jumps))
        if jumps[worst] <= max_jump:
            break
        out.append(good.pop(worst + 1))
    return out


def _jump(rows, lo, i, hi):
    """How far row i's transform moves its centre point from where rows lo and hi say."""
    near = Corridor([rows[lo]["centre"], rows[hi]["centre"]],
                    [_coefs(rows[lo]), _coefs(rows[hi])], "")
    x0, y0, x1, y1 = rows[i]["bounds"]
    cx, cy, t = [(x0 + x1) / 2], [(y0 + y1) / 2], [rows[i]["centre"]]
    own = Corridor(t, [_coefs(rows[i])], "").apply(cx, cy, t)
    theirs = near.apply(cx, cy, t)
    return float(np.hypot(own[0] - theirs[0], own[1] - theirs[1])[0])


def _gap(at, trusted_at):
    """How far (in the parameter's units) a knot is from the nearest trusted knot."""
    return float(np.min(np.abs(trusted_at - at)))


def _meta(result, trusted, why, gap):
    meta = {"segment": result["index"], "verdict": result.get("verdict"),
            "status": result.get("status"), "bridged": not trusted,
            "gap_to_trusted": gap, "kept_matches": result.get("kept"),
            "rmse_2d": result.get("rmse_2d")}
    if not trusted:
        meta["reason"] = why
    return meta
